<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tactile_servo</name>
  <version>0.1.0</version>
  <description>
    Tactile servoing on a simulated robot skin: skin readout emulation (PyBullet), tactile features,
    an incremental PID and a robust data-driven MPC controller, IK to joint commands, MCAP recording.
    Reproduces "A Robust Model Predictive Controller for Tactile Servoing" (paper 000: a bottle
    balanced on a skinned forearm) and "Tactile Servo Using Dynamic Tactile Jacobian Estimator"
    (C.-T. Wen, J. Kinugawa, S. Arai, K. Kosuge, Tohoku University; paper 001: a pad following
    taught pressure images).
  </description>
  <maintainer email="tactile-servo@example.org">tactile_servo developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS: what the nodes import -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- Python libraries: rosdep keys, each checked against rosdep/python.yaml of ros/rosdistro
       (commit 8468e88, 2026-08-22); pinocchio and proxsuite are ROS packages of jazzy. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>proxsuite</exec_depend>
  <!-- the TFMessage serialiser of /tf and /tf_static (tf2_msgs may be absent) -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- No rosdep key exists in ros/rosdistro for these install_requires of setup.py:
       mcap (the bag writer), daqp (a QP solver of the DDMPC), foxglove-sdk (the live view's
       WebSocket server), dask[distributed] (sweeps on a cluster), optuna (the tuner's search),
       threadpoolctl (the node processes' BLAS on one thread).
       `pip install .` brings them; `rosdep check` cannot. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <test_depend>python3-cvxpy-pip</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- No rosdep key: mcap-ros2-support (an independent bag reader) and osqp (an independent
       QP solver): the pip extra `test`; py-spy (`tactile-servo bench profile`): the pip extra
       `profile`. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
