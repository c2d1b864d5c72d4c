"""The exit statuses of flatservo's processes: what a node exits with (run_nodes, the plant, the ibvs node)
and what run_graph exits with; run_graph and the tests read a node's status by these names."""

EXIT_BAD_PARAMETER = 2
"""A node refused a parameter at start-up (ParameterError, printed): run_nodes."""
EXIT_STALL = 3
"""A node's inputs stopped (the plant: a partner did not connect or went silent; the ibvs node: no odometry)."""
EXIT_INCOMPLETE_BAG = 4
"""run_graph: the bag lacks messages the publishers counted (or a gap in its stamps): the run says so."""
EXIT_PUBLISH_FAILED = 5
"""A publish could not be completed for publish_timeout_s (block policy): ros_publishing.PublishFailed."""
EXIT_INTRUSION = 5
"""run_graph: the command path was attacked or lost -- a writer of /controller/command that is not the controller,
samples refused as not signed by this run's controller, or the plant's failsafe (commands stopped: hold, land)."""
