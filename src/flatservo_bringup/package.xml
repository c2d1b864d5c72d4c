<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of flatservo: the graph's process layouts and node parameters (from the scenario), starting, supervising and stopping the node processes, onboard and ground on two network namespaces, and the end-of-run report; scripts/run_graph.py is its command line.</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flatservo_common</exec_depend>
  <exec_depend>flatservo_vision</exec_depend>
  <exec_depend>flatservo_control</exec_depend>
  <exec_depend>flatservo_sim</exec_depend>
  <exec_depend>flatservo_bags</exec_depend>
  <exec_depend>flatservo_experiments</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
