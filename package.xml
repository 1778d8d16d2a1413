<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tactile_servo</name>
  <version>0.1.0</version>
  <description>
    Tactile servoing on a simulated robot skin: skin readout emulation (PyBullet), tactile features,
    an incremental PID and a robust data-driven MPC controller, IK to joint commands, MCAP recording.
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
  <!-- tf2_msgs: optional (scene_publisher publishes /tf with it; without it the Foxglove
       bridge writes the TFMessage bytes itself) -->
  <!-- Python libraries (rosdep keys; install_requires in setup.py says the same for pip) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>proxsuite</exec_depend>
  <exec_depend>python3-pybullet</exec_depend>
  <!-- mcap (the bag writer), daqp (a QP solver of the DDMPC) and foxglove-sdk (the live view's
       WebSocket server) have no rosdep key we could verify: `pip install .` brings them
       (setup.py install_requires). -->

  <test_depend>python3-pytest</test_depend>
  <!-- rosbags, mcap-ros2-support (independent bag readers), osqp, cvxpy (independent QP
       solvers), websockets (a Foxglove client), colcon-common-extensions: the pip extra
       `test`; no verified rosdep keys. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
