"""Publishers and subscriptions of the topics of the table (graph_table.GRAPH_TOPICS): type, QoS and
namespace from the table, no QoS-event handlers."""
from __future__ import annotations

from .ros_qos import qos


def publisher(node, topic: str, namespace: str | None = None):
    """node's publisher of a topic of the table (graph_table.GRAPH_TOPICS): type and QoS from the table;
    in the node's namespace, or in `namespace` (the plant and the recorder serving several vehicles)."""
    from flatservo_common.graph_table import in_namespace, relative, topic_spec
    from .ros_introspect import message_class

    from rclpy.event_handler import PublisherEventCallbacks

    msgtype, kind = topic_spec(topic)
    # no QoS-event handlers (rclpy's default: an incompatible-QoS warning): the table fixes every graph
    # pair's QoS, a foreign endpoint with an incompatible QoS is warned about on its own side, and each
    # handler is an entity every wake-up of the executor has to look at (~3 us a handler in Python)
    name = relative(topic) if namespace is None else in_namespace(topic, namespace)
    return node.create_publisher(message_class(msgtype), name, qos(kind),
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def subscription(node, topic: str, callback, raw: bool = False, namespace: str | None = None):
    """node's subscription to a topic of the table: type and QoS from the table; raw=True hands the
    callback the CDR bytes (deserialise only what is used); in `namespace` as publisher()."""
    from flatservo_common.graph_table import in_namespace, relative, topic_spec
    from .ros_introspect import message_class

    from rclpy.event_handler import SubscriptionEventCallbacks

    msgtype, kind = topic_spec(topic)
    name = relative(topic) if namespace is None else in_namespace(topic, namespace)
    return node.create_subscription(message_class(msgtype), name, callback, qos(kind), raw=raw,
                                    event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
