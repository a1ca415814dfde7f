<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlgp_interfaces</name>
  <version>0.1.0</version>
  <description>The stack's contracts: problem, plan, action and status documents with their JSON Schemas, block-pose messages, frames and rotations, the hook's and the hand's geometry, the camera and marker board, and the nodes' shared parameter and logging helpers</description>
  <maintainer email="dlgp@example.org">D-LGP stack developers</maintainer>
  <license>MIT</license>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>dlgp_description</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
