<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wrist_sim</name>
  <version>0.1.0</version>
  <description>The simulated rig: plant dynamics, firmware emulation on a pseudo-terminal, camera rendering and /clock.</description>
  <maintainer email="wrist-dev@example.com">Wrist developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>wrist_model</exec_depend>
  <exec_depend>wrist_parameters</exec_depend>
  <exec_depend>wrist_driver</exec_depend>
  <exec_depend>aruco_tracker</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>wrist_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
