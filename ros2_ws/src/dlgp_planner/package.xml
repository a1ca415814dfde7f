<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlgp_planner</name>
  <version>0.1.0</version>
  <description>D-LGP planner: target-centric LGP (Dynamic Tree Search, placement MIQP, full optimisation) and benchmark problems</description>
  <maintainer email="dlgp@example.org">D-LGP stack developers</maintainer>
  <license>MIT</license>

  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>dlgp_description</exec_depend>
  <exec_depend>dlgp_interfaces</exec_depend>
  <exec_depend>python3-casadi-pip</exec_depend>
  <exec_depend>python3-cvxpy-pip</exec_depend>
  <exec_depend>python3-gurobipy-pip</exec_depend>
  <exec_depend>python3-highspy-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyscipopt-pip</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
