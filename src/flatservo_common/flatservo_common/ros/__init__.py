"""flatservo's ROS edge, one module per concern: process, domain, qos, endpoints, parameters,
readiness, diagnostics, publishing, status, run, exits; the executor, the container, message introspection,
message conversions and params files."""
