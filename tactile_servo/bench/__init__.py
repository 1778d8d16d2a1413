"""Benchmarks that print numbers (``tactile-servo bench ...``): the skin, the DDMPC's solvers,
the tactile velocity's noise, the node graph's speed and timing, real time on several seeds,
the sweeps' throughput."""
