<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flatservo_common</name>
  <version>0.1.0</version>
  <description>Shared base of flatservo: CDR codecs (cdr, image_cdr, msg_cdr), the topic table (graph_table), frames and rotations (frames), state and odometry (kinematics), the time grid and the lockstep frame/latency rule (timegrid), the run description (run_meta), the world models and the scenario schema (world: car, wheel profiles, wind, occluders, vehicle, geofence), ROS 2 params files (params_file), and the ROS edge one module per concern (ros_process, ros_domain, ros_qos, ros_endpoints, ros_parameters, ros_readiness, ros_diagnostics, ros_publishing, ros_status, ros_run, ros_exits, ros_executor, ros_container, ros_introspect, ros_conv).</description>
  <maintainer email="maintainers@flatservo.invalid">flatservo maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
