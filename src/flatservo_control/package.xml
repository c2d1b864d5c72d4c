<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_control</name>
  <version>0.1.0</version>
  <description>Controllers for flatservo: Dynamic IBVS trajectory generation (eq. 6-17), target loss and target models, reference smoothing, altitude loop (eq. 3-5), flatness-based tracking (eq. 28-35), the classic IBVS baseline and the controller modes, and their ibvs and controller nodes.</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flatservo_common</exec_depend>
  <exec_depend>flatservo_vision</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
