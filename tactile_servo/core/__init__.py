"""The algorithms, plain Python and numpy (pinocchio, scipy and the QP solvers besides): no
rclpy, no PyBullet. Shared by both papers here (configuration, input rules, stamps, joint
commands, skin layouts, the robots and their frames); each paper in its folder:
:mod:`tactile_servo.core.bottle` (paper 000) and :mod:`tactile_servo.core.pad` (paper 001)."""
