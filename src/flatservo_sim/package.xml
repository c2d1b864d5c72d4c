<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_sim</name>
  <version>0.1.0</version>
  <description>The plant of flatservo and its in-process twin: quadrotor (eq. 1-2) and car (eq. 36-38) models, the plant node (wind, look-alike traffic, command guard) and the in-process closed-loop simulator.</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flatservo_common</exec_depend>
  <exec_depend>flatservo_vision</exec_depend>
  <exec_depend>flatservo_control</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
