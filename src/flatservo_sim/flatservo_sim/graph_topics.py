"""The graph's topics (docs/topics.md) as data: (topic, type, QoS kind). No ROS imports."""
GRAPH_TOPICS = (
    ("/clock", "rosgraph_msgs/msg/Clock", "clock"),
    ("/quad/odom", "nav_msgs/msg/Odometry", "state"),
    ("/car/odom", "nav_msgs/msg/Odometry", "state"),
    ("/camera/image_raw", "sensor_msgs/msg/Image", "image"),
    ("/camera/camera_info", "sensor_msgs/msg/CameraInfo", "image"),
    ("/vision/target", "geometry_msgs/msg/PointStamped", "state"),
    ("/vision/status", "diagnostic_msgs/msg/DiagnosticArray", "state"),
    ("/ibvs/reference", "trajectory_msgs/msg/JointTrajectory", "state"),
    ("/controller/command", "geometry_msgs/msg/AccelStamped", "state"),
)
