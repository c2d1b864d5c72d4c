"""flatservo_common.ros_executor.LeanExecutor with several nodes in one process: the in-process hand-off (HOT_PASSES)
delivers every message in order, and a chain of nodes that never runs dry does not starve timers or a
stop request."""
import os
import time
from types import SimpleNamespace

import pytest

pytest.importorskip("rclpy")

from flatservo_common.ros_executor import LeanExecutor  # noqa: E402
from flatservo_common.ros_domain import DomainLease  # noqa: E402
from flatservo_common.ros_process import ros_env
from flatservo_common.ros_publishing import HandOff, count_publishes


@pytest.fixture
def context():
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    yield ctx
    rclpy.try_shutdown(context=ctx)
    lease.release()
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def make_ping_pong(ctx, limit):
    """Two nodes: 'ping' publishes n on /ping, 'pong' answers n on /pong, ping answers n + 1 ... until
    `limit` (or for ever with limit None). ping also has a 20 ms timer."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Int64

    # transient local: a message published before its reader is matched is delivered at the match, so the
    # test starts the chain without waiting for discovery
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ping = rclpy.create_node("ping", context=ctx)
    pong = rclpy.create_node("pong", context=ctx)
    got = {"ping": [], "pong": [], "ticks": 0}
    pub_ping = ping.create_publisher(Int64, "/ping", qos)
    pub_pong = pong.create_publisher(Int64, "/pong", qos)

    def on_ping(m):
        got["pong"].append(m.data)
        pub_pong.publish(Int64(data=m.data))

    def on_pong(m):
        got["ping"].append(m.data)
        if limit is None or m.data + 1 < limit:
            pub_ping.publish(Int64(data=m.data + 1))

    pong.create_subscription(Int64, "/ping", on_ping, qos)
    ping.create_subscription(Int64, "/pong", on_pong, qos)
    ping.create_timer(0.02, lambda: got.__setitem__("ticks", got["ticks"] + 1))
    for node in (ping, pong):  # as every flatservo node (GraphReadiness): the wrapper notes the topic in the node's
        node.readiness = SimpleNamespace(handoff=HandOff())  # HandOff, which the executor attaches to in add_node
        count_publishes(node, handoff=node.readiness.handoff)
    return ping, pong, pub_ping, got


def test_in_process_chain_delivers_every_message_in_order_mostly_without_waiting(context):
    from std_msgs.msg import Int64

    ping, pong, pub_ping, got = make_ping_pong(context, limit=2000)
    ex = LeanExecutor(context)
    ex.add_node(ping)
    ex.add_node(pong)
    pub_ping.publish(Int64(data=0))
    end = time.monotonic() + 60.0
    ex.spin(lambda: len(got["ping"]) >= 2000 or time.monotonic() > end, drain_s=0.5)
    assert got["pong"] == list(range(2000)), "the chain lost or reordered messages"
    assert got["ping"] == list(range(2000))
    # 4000 deliveries: most of them handed off without a wait-set wake-up (at most 1 in HOT_PASSES + 1
    # wake-ups is a full wait while the chain runs)
    assert ex.hot_takes >= 0.6 * 4000, f"only {ex.hot_takes} of 4000 deliveries by the in-process hand-off"
    ping.destroy_node()
    pong.destroy_node()


def test_a_chain_that_never_runs_dry_does_not_starve_timers_or_the_stop(context):
    from std_msgs.msg import Int64

    ping, pong, pub_ping, got = make_ping_pong(context, limit=None)
    ex = LeanExecutor(context)
    ex.add_node(ping)
    ex.add_node(pong)
    pub_ping.publish(Int64(data=0))
    t0 = time.monotonic()
    ex.spin(lambda: got["ticks"] >= 10 or time.monotonic() - t0 > 30.0, drain_s=0.2)
    assert got["ticks"] >= 10, f"the 20 ms timer fired {got['ticks']} times in 30 s under an endless in-process chain"
    assert time.monotonic() - t0 < 20.0, "the stop request was not honoured while the chain ran"
    assert len(got["pong"]) > 100, "the chain did not run"
    ping.destroy_node()
    pong.destroy_node()
