"""Studies over many runs: sweeps on Dask (scenario sets times parameter spaces), the tuning of
both papers' controllers on the same engine, and the comparisons of the papers' experiments."""
