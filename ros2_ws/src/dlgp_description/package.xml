<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlgp_description</name>
  <version>0.1.0</version>
  <description>The Franka Panda as the stack describes it: example-robot-data's URDF, joint names, torque and torque-rate limits, armature, home configuration</description>
  <maintainer email="dlgp@example.org">D-LGP stack developers</maintainer>
  <license>MIT</license>

  <exec_depend>example-robot-data</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
