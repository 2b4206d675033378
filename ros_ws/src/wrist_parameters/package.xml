<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wrist_parameters</name>
  <version>0.1.0</version>
  <description>Node parameters as data: specs, their YAML defaults, cross-parameter rules, and the batch protocol (validate the whole candidate, build, then apply) every node of the wrist uses.</description>
  <maintainer email="wrist-dev@example.com">Wrist developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
