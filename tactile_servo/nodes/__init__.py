"""The project's ROS 2 nodes: one module per executable, each a thin class around its core object
and a ``main()`` (:mod:`tactile_servo.nodes.registry` lists them; the simulators' nodes are in
``sim_bridge``)."""
