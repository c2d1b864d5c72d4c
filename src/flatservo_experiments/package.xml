<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_experiments</name>
  <version>0.1.0</version>
  <description>Experiments of flatservo: evaluation of a run, summaries, latency timing, figures, sweeps and their reports, and video of a recorded run.</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flatservo_common</exec_depend>
  <exec_depend>flatservo_vision</exec_depend>
  <exec_depend>flatservo_control</exec_depend>
  <exec_depend>flatservo_sim</exec_depend>
  <exec_depend>flatservo_bags</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
