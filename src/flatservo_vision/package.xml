<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_vision</name>
  <version>0.1.0</version>
  <description>Vision for flatservo: the gimbaled down-facing pinhole camera (eq. 8-14), the scene renderer, the hood and marker detectors and the identity lock among look-alike cars, their camera and detector nodes, and the Image / CameraInfo / candidate-cloud conversions.</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flatservo_common</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-stonesoup-pip</test_depend>  <!-- the lock's Kalman track is held to Stone Soup's in the tests -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
