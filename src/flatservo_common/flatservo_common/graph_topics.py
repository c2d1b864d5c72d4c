"""The graph's topics (docs/topics.md) as (topic, type, QoS kind): a view of the one table in
flatservo_common.graph_table (which also says who publishes and subscribes). No ROS imports."""
from .graph_table import GRAPH_TOPICS as _TABLE

GRAPH_TOPICS = tuple((topic, msgtype, kind) for topic, msgtype, kind, _, _ in _TABLE)
