"""What a run is, with no ROS: the experiment file and the run's description, the scenario sets
of the sweeps, paper 001's objects, and every node's parameters with the core object they build
(:mod:`~tactile_servo.spec.bottle_nodes`, :mod:`~tactile_servo.spec.pad_nodes`)."""
