"""Node parameters as a ROS user gives them: a number without a decimal point for a double (command
line and params file), a wrong type or value refused with exit 2 naming the node and the parameter
(never a traceback), run_graph passing a node's refusal on as its own exit 2, the domain id checked
before anything starts."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_an_integer_is_taken_for_a_double_and_served_as_one(tmp_path):
    from rclpy.parameter_client import AsyncParameterClient

    from ros_helpers import NodeProcess, RosTestContext

    ros = RosTestContext()
    node = NodeProcess("flatservo_control.controller_node", ros.env, tmp_path, {"mode": "paper", "k11": 12, "kx": "[4, 6, 4, 1]"})
    try:
        client = AsyncParameterClient(ros.node, "controller")
        assert client.wait_for_services(timeout_sec=30), node.text()
        fut = client.get_parameters(["k11", "kx"])
        assert ros.spin_until(fut.done, 30), "no answer to get_parameters"
        k11, kx = fut.result().values
        assert k11.type == 3 and k11.double_value == 12.0, k11  # 3: PARAMETER_DOUBLE
        assert list(kx.double_array_value) == [4.0, 6.0, 4.0, 1.0], kx
    finally:
        node.stop()
        ros.close()


@pytest.mark.parametrize("module, param, needle", [
    ("flatservo_control.ibvs_node", "k1:=abc", "ibvs: parameter 'k1' must be of type double"),
    ("flatservo_control.ibvs_node", "control_rate:=250.5", "ibvs: parameter 'control_rate' must be of type integer"),
    ("flatservo_control.ibvs_node", "altitude_amp:=[a, b]", "ibvs: parameter 'altitude_amp' must be an array of numbers"),
    ("flatservo_vision.camera_node", "fx:=-3", "camera: parameter 'fx' = -3.0 is refused"),
])
def test_a_wrong_type_or_value_is_exit_2_naming_it(module, param, needle):
    from flatservo_common.ros_common import DomainLease, ros_env

    with DomainLease() as lease:
        r = subprocess.run([sys.executable, "-m", module, "--ros-args", "-p", param], env=ros_env(lease.domain_id),
                           capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stdout + r.stderr


def run_graph(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "run_graph.py"), *args], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("args, needle", [
    (["--param", "ibvs.k1=-3.0"], "refused its parameters: ibvs: parameter 'k1' = -3.0 is refused: must be > 0"),
    (["--param", "ibvs.k1=abc", "--processes", "isolated"], "node 'ibvs' refused its parameters: ibvs: parameter 'k1' must be"),
    (["--domain-id", "999"], "a ROS domain id is 0..232, got 999"),
    (["--domain-id", "-1"], "a ROS domain id is 0..232, got -1"),
])
def test_run_graph_exits_2_naming_a_refused_parameter(args, needle, tmp_path):
    r = run_graph("--duration", "1", "--no-record", *args)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stdout + r.stderr
