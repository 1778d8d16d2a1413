"""tactile_servo: a robot servoing on what its skin feels, two published methods in ROS 2.

Paper 000 (a bottle balanced on a skinned forearm, DDMPC against a PID) lives in
``core/bottle`` and ``sim_bridge/bottle``; paper 001 (a pad following taught pressure images
with a dynamic tactile Jacobian) in ``core/pad`` and ``sim_bridge/pad``. The layers, lowest
first: ``core`` (algorithms, no ROS), ``ros`` (plumbing), ``spec`` (what a run is),
``sim_bridge`` (PyBullet worlds and their nodes), ``analysis``, ``nodes``, ``run`` (one facade,
two drivers), ``studies``, ``bench``, ``tools`` and the ``tactile-servo`` command (``cli``).
"""
