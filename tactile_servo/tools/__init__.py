"""Tools around the runs: the demo, nodes replayed on a bag, ``/tf`` added to a bag, paper 001's
initial Jacobian, a node's parameter file, a skin calibration."""
