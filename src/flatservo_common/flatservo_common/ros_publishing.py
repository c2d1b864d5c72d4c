"""What a node does with its publishers: counts what it publishes (what run_graph compares with the
bag), handles a publish that fails (block or drop), hands what it published to the executor that
spins it (HandOff), and lets its reliable publishers deliver before it goes away."""
from __future__ import annotations

from .ros_exits import EXIT_PUBLISH_FAILED

PUBLISH_POLICIES = ("block", "drop")


class HandOff:
    """The in-process hand-off between a node's publishers and the executor that spins it
    (ros_executor.HOT_PASSES): `topics` is that executor's dict of the topics published by its nodes since it
    last looked (dict keys, in the order first published: a set's order would change with the hash seed).
    The node owns the HandOff (node.readiness.handoff); LeanExecutor.add_node attaches its own dict to it,
    so every node of a process (a container) notes into the executor that spins them. Unattached (rclpy's
    executors), nothing is noted."""

    __slots__ = ("topics",)

    def __init__(self):
        self.topics: dict | None = None


class PublishFailed(SystemExit):
    """A publish that could not be completed (block policy, after publish_timeout_s): the node exits
    with EXIT_PUBLISH_FAILED after logging node and topic."""

    def __init__(self):
        super().__init__(EXIT_PUBLISH_FAILED)


def count_publishes(node, policy: str = "block", timeout_s: float = 90.0, status=None, handoff: HandOff | None = None) -> tuple[dict, dict]:
    """Wrap every publisher the node has now: count what it publishes ({topic: n}, what run_graph
    compares with the bag) and handle a publish that fails ({topic: n failed attempts}).

    A reliable keep-all writer whose history is full of samples a reader has not acknowledged (a
    paused or slow recorder) blocks in publish for Fast DDS's max_blocking_time and then fails with
    RCLError "cannot publish data" (seen: the controller died of it behind the niced recorder).
    policy "block" (lockstep): the publish is attempted again -- each attempt itself waits inside the
    DDS writer for room in its history -- so the graph slows to the slowest reader's pace and loses
    nothing; after timeout_s of failing it logs node and topic and raises PublishFailed.
    policy "drop" (realtime): the message is dropped, counted and logged (throttled); the control
    loop goes on. A publish that went out is noted in `handoff` (HandOff), for the executor's in-process
    hand-off.
    """
    import time

    from rclpy._rclpy_pybind11 import RCLError

    handoff = handoff or HandOff()

    counts, failures = {}, {}
    log = node.get_logger()
    for pub in list(node.publishers):
        topic, inner = pub.topic_name, pub.publish
        counts.setdefault(topic, 0)
        failures.setdefault(topic, 0)

        def publish(msg, _inner=inner, _topic=topic):
            first = None
            while True:
                try:
                    _inner(msg)
                    break
                except RCLError as exc:
                    failures[_topic] += 1
                    now = time.monotonic()
                    first = first or now
                    if policy == "drop":
                        log.warn(f"{_topic}: publish failed ({exc}); dropped ({failures[_topic]} so far)",
                                 throttle_duration_sec=2.0)
                        return
                    if now - first > timeout_s:
                        log.error(f"{node.get_name()}: cannot publish on {_topic} for {timeout_s:g} s ({exc}): "
                                  "a subscriber stopped acknowledging; stopping")
                        if status is not None:
                            status.update("failed", reason="publish_failed", topic=_topic, force=True)
                        raise PublishFailed() from None
                    if failures[_topic] % 50 == 1:
                        log.warn(f"{_topic}: a subscriber is not keeping up (publish blocked); waiting for it")
                    if status is not None:  # alive, waiting: what run_graph's silence watchdog looks at
                        status.update(publish_blocked=_topic)
            counts[_topic] += 1  # after: a publish that failed was not sent
            if (noted := handoff.topics) is not None:  # this process's readers of it have it now (ros_executor.HOT_PASSES)
                noted[_topic] = None
        pub.publish = publish
    return counts, failures


def deliver(node, timeout_s: float = 5.0) -> list[str]:
    """Before a node goes away: let its reliable publishers deliver what they sent (a subscriber
    that has not acknowledged the last messages would lose them with the writer: seen when the
    recorder was paused (SIGSTOP) for 20 s and the publishers exited after 5 s of waiting, 3201 of
    4001 odometry messages lost). At most timeout_s in all (a subscriber that died never
    acknowledges). -> the topics not acknowledged in time (logged)."""
    import time

    from rclpy.duration import Duration

    end = time.monotonic() + timeout_s
    late = []
    for pub in list(node.publishers):
        try:
            if not pub.wait_for_all_acked(Duration(seconds=max(0.0, end - time.monotonic()))):
                late.append(pub.topic_name)
                node.get_logger().error(f"{pub.topic_name}: not every subscriber acknowledged the last messages "
                                        f"within {timeout_s:g} s; what they did not take is lost")
        except Exception:  # a publisher already destroyed, or a context shut down
            pass
    return late
