"""ros_publishing.count_publishes: what a node does when a publish fails (a reader not acknowledging)."""
import pytest

pytest.importorskip("rclpy")
from rclpy._rclpy_pybind11 import RCLError  # noqa: E402

from flatservo_common.ros_publishing import EXIT_PUBLISH_FAILED, count_publishes, PublishFailed  # noqa: E402
from flatservo_common.ros_status import StatusFile


class Logger:
    def __init__(self):
        self.lines = []

    def warn(self, text, **_):
        self.lines.append(("warn", text))

    def error(self, text, **_):
        self.lines.append(("error", text))


class FlakyPublisher:
    """Fails the first `fails` publishes with the RCLError rclpy raises for a full writer history."""

    def __init__(self, topic, fails):
        self.topic_name, self.fails, self.sent = topic, fails, []

    def publish(self, msg):
        if self.fails > 0:
            self.fails -= 1
            raise RCLError("Failed to publish: cannot publish data")
        self.sent.append(msg)


class Node:
    def __init__(self, *pubs):
        self.publishers, self.log = list(pubs), Logger()

    def get_logger(self):
        return self.log

    def get_name(self):
        return "controller"


def test_block_policy_retries_until_the_reader_takes_it():
    pub = FlakyPublisher("/controller/command", fails=3)
    node = Node(pub)
    counts, failures = count_publishes(node, "block", timeout_s=30.0)
    pub.publish("m1")
    pub.publish("m2")
    assert pub.sent == ["m1", "m2"] and counts["/controller/command"] == 2 and failures["/controller/command"] == 3
    assert any("not keeping up" in t for _, t in node.log.lines)


def test_block_policy_gives_up_naming_node_and_topic(tmp_path):
    pub = FlakyPublisher("/ibvs/reference", fails=10**9)
    node = Node(pub)
    status = StatusFile(str(tmp_path / "s.json"), "controller")
    counts, _ = count_publishes(node, "block", timeout_s=0.3, status=status)
    with pytest.raises(PublishFailed) as e:
        pub.publish("m")
    assert e.value.code == EXIT_PUBLISH_FAILED and counts["/ibvs/reference"] == 0
    level, text = node.log.lines[-1]
    assert level == "error" and "controller" in text and "/ibvs/reference" in text
    import json

    st = json.loads((tmp_path / "s.json").read_text())
    assert st["phase"] == "failed" and st["reason"] == "publish_failed" and st["topic"] == "/ibvs/reference"


def test_drop_policy_counts_and_goes_on():
    pub = FlakyPublisher("/quad/odom", fails=1)
    node = Node(pub)
    counts, failures = count_publishes(node, "drop")
    pub.publish("lost")
    pub.publish("kept")
    assert pub.sent == ["kept"] and counts["/quad/odom"] == 1 and failures["/quad/odom"] == 1


def test_other_errors_are_not_swallowed():
    class Broken(FlakyPublisher):
        def publish(self, msg):
            raise TypeError("wrong message type")

    pub = Broken("/x", 0)
    count_publishes(Node(pub), "block")
    with pytest.raises(TypeError):
        pub.publish("m")
