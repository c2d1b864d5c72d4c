"""ros_diagnostics.Diagnostics on its own (fast, in-process): /diagnostics at once when a status's level
changes (not only on the 1 Hz period), statuses named 'NODE: what' with their key values, a status
that raises reported as ERROR instead of taking the node down, Growth's one-period WARN."""
import pytest

from flatservo_common.ros_diagnostics import ERROR, OK, WARN, Diagnostics, Growth


def test_growth_warns_for_one_period_after_a_new_count():
    g = Growth()
    assert not g(0, True)
    assert g(1, False) and g(1, True)  # grew: WARN until the period ends
    assert not g(1, False) and not g(1, True)  # the period after: OK again
    assert g(3, False)


def test_a_level_change_is_published_at_once_and_a_failing_status_is_an_error():
    from diagnostic_msgs.msg import DiagnosticArray

    from flatservo_common.graph_table import DIAGNOSTICS
    from flatservo_common.ros_qos import qos
    from ros_helpers import RosTestContext

    ros = RosTestContext("diag_test")
    got = []
    ros.node.create_subscription(DiagnosticArray, DIAGNOSTICS, got.append, qos("diagnostics"))
    level = [OK]
    diag = Diagnostics(ros.node)
    diag.PERIOD_S = 3600.0  # no periodic report during the test: what comes, comes from a change
    diag.add("thing", lambda: (level[0], "the thing", {"n": 3, "x": 0.5}))
    diag.add("broken", lambda: 1 / 0)
    try:
        assert ros.spin_until(lambda: len(got) >= 1, 20), "no first report on /diagnostics"
        first = {s.name: s for s in got[0].status}
        assert first["diag_test: thing"].level == bytes([OK]) and {kv.key: kv.value for kv in first["diag_test: thing"].values} == \
            {"n": "3", "x": "0.5"}
        assert first["diag_test: diagnostics"].level == bytes([ERROR]) and "ZeroDivisionError" in first["diag_test: diagnostics"].message
        assert first["diag_test: thing"].hardware_id == "flatservo"
        n = len(got)
        ros.spin_until(lambda: False, 0.5)
        assert len(got) == n  # nothing changed: nothing published (the period is an hour)
        level[0] = WARN
        assert ros.spin_until(lambda: len(got) > n, 10), "no report after the level change"
        assert {s.name: s.level for s in got[-1].status}["diag_test: thing"] == bytes([WARN])
    finally:
        ros.node.destroy_timer(diag.timer)
        ros.close()


@pytest.mark.parametrize("level", [OK, WARN, ERROR])
def test_levels_are_the_diagnostic_msgs_ones(level):
    from diagnostic_msgs.msg import DiagnosticStatus

    assert bytes([level]) == {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}[level]
