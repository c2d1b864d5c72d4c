"""Node parameters as a ROS user gives them: a number without a decimal point for a double (command
line and params file), a wrong type or value refused with exit 2 naming the node and the parameter
(never a traceback), run_graph passing a node's refusal on as its own exit 2, the domain id checked
before anything starts."""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_an_integer_is_taken_for_a_double_and_served_as_one(tmp_path):
    from ros_helpers import NodeProcess, RosTestContext

    ros = RosTestContext()
    node = NodeProcess("flatservo_control.controller_node", ros.env, tmp_path, {"mode": "paper", "k11": 12, "kx": "[4, 6, 4, 1]"})
    try:
        k11, kx = ros.get_parameters("controller", ["k11", "kx"], log=node.text)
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
    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env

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


def test_params_file_reading_and_writing(tmp_path):
    from flatservo_common.params_file import ParamsFileError, dump_params, read_params, typed

    assert typed("true") is True and typed("[1.0, 2.0]") == [1.0, 2.0] and typed("20") == 20 and typed("1e-3") == 0.001
    assert typed("paper") == "paper" and typed("") == "" and typed('"{\\"a\\": 1}"') == '{"a": 1}' and typed("nan") == "nan"
    meta = json.dumps({"scenario": "paper-4.2", "camera": {"K": [1.0, 0.5]}, "seed": 3, "eval": None})
    assert typed(meta) == meta  # a JSON object is kept as its text (the recorder's run_metadata, encoded once)
    text = dump_params({"ibvs": {"k1": "20", "mode": "paper"}, "controller": {"kx": "[4.0, 6.0, 4.0, 1.0]"}}, "uav1")
    assert text.startswith("/uav1/ibvs:\n  ros__parameters:\n    k1: 20\n")
    back = read_params(text, ["ibvs", "controller"], "uav1")
    assert back == {"ibvs": {"k1": 20, "mode": "paper"}, "controller": {"kx": [4.0, 6.0, 4.0, 1.0]}}
    nested = ("/**:\n  ros__parameters:\n    use_sim_time: true\n"
              "/ibvs:\n  ros__parameters:\n    qos_overrides:\n      /clock: {subscription: {depth: 1}}\n")
    got = read_params(nested, ["ibvs", "plant"])
    assert got == {"ibvs": {"use_sim_time": True, "qos_overrides./clock.subscription.depth": 1}, "plant": {"use_sim_time": True}}
    for bad, needle in (("/nobody:\n  ros__parameters: {a: 1}\n", "'/nobody' is not a node of this graph"),
                        ("/ibvs: {k1: 2}\n", "expected {ros__parameters"), ("[1, 2]", "expected a mapping"),
                        (": :\n  - [", "not valid YAML")):
        with pytest.raises(ParamsFileError, match=needle.replace("[", r"\[").replace("{", r"\{")):
            read_params(bad, ["ibvs"], source="f.yaml")


def param_dump(ros, node_name: str) -> str:
    """What `ros2 param dump NODE` prints (ros2param: list, get, the dotted names nested), from a running node."""
    import yaml
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(ros.node, node_name)
    assert client.wait_for_services(timeout_sec=30), f"{node_name}: no parameter services"

    def call(request, what, timeout=30.0):
        # a service seen is not a reply reader matched (a match is seen from one side only: CI lost a first
        # list_parameters request): ask again until a reply comes
        deadline = time.monotonic() + timeout
        while True:
            fut = request()
            if ros.spin_until(fut.done, 2.0):
                return fut.result()
            assert time.monotonic() < deadline, f"{node_name}: no reply to {what} for {timeout:g} s of requests"

    names = sorted(call(client.list_parameters, "list_parameters").result.names)
    values = call(lambda: client.get_parameters(names), "get_parameters").values
    tree = {}
    for name, value in zip(names, values):
        d = tree
        *path, leaf = name.split(".")
        for p in path:
            d = d.setdefault(p, {})
        d[leaf] = parameter_value_to_python(value)
    return yaml.dump({f"/{node_name}": {"ros__parameters": tree}}, default_flow_style=False)


def test_run_graph_takes_back_what_ros2_param_dump_prints(tmp_path):
    """Dump a running ibvs node's parameters (as ros2 param dump does), edit one (an integer for a double),
    hand the file to run_graph --params: the run goes (exit 0) with the edited value in its params.yaml."""
    import yaml

    from ros_helpers import NodeProcess, RosTestContext

    ros = RosTestContext()
    node = NodeProcess("flatservo_control.ibvs_node", ros.env, tmp_path, {"mode": "improved"})
    try:
        dump = param_dump(ros, "ibvs")
    finally:
        node.stop()
        ros.close()
    doc = yaml.safe_load(dump)
    assert doc["/ibvs"]["ros__parameters"]["k1"] == 28.0 and "altitude_offset" in doc["/ibvs"]["ros__parameters"]
    doc["/ibvs"]["ros__parameters"]["k2"] = 26
    f = tmp_path / "ibvs.yaml"
    f.write_text(yaml.safe_dump(doc))
    run = tmp_path / "run"
    r = run_graph("--duration", "1", "--record", str(run / "bag"), "--params", str(f), "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    used = yaml.safe_load((run / "params.yaml").read_text())["/ibvs"]["ros__parameters"]
    assert used["k2"] == 26 and used["k1"] == 28.0 and used["status_file"] == str(run / "status-ibvs.json")  # the run's own kept
    bad = tmp_path / "bad.yaml"
    bad.write_text("/nobody:\n  ros__parameters: {a: 1}\n")
    r = run_graph("--duration", "1", "--no-record", "--params", str(bad))
    assert r.returncode == 2 and "'/nobody' is not a node of this graph" in r.stderr, r.stderr


def test_print_params_is_a_file_run_graph_takes_back(tmp_path):
    import yaml

    r = run_graph("--print-params", "--namespace", "uav1", "--param", "ibvs.k1=20")
    assert r.returncode == 0, r.stderr
    doc = yaml.safe_load(r.stdout)
    assert doc["/uav1/ibvs"]["ros__parameters"]["k1"] == 20 and doc["/uav1/ibvs"]["ros__parameters"]["altitude_offset"] == 5.0
    assert not Path("RUN_DIR").exists()  # nothing created
    doc["/uav1/ibvs"]["ros__parameters"]["k1"] = -1.0
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump(doc))
    r = run_graph("--duration", "1", "--no-record", "--namespace", "uav1", "--params", str(f))
    assert r.returncode == 2 and "parameter 'k1' = -1.0 is refused" in r.stderr, r.stderr


def test_a_live_set_is_applied_or_refused_with_its_reason_never_accepted_and_ignored(tmp_path):
    """`ros2 param set` on running nodes (the parameter services, as ros2cli calls them): a gain is applied (an
    integer taken as the double), a value the start-up would refuse is refused with the same reason, a
    non-Hurwitz gain set is refused with the root, and a parameter taken at start is read-only (its descriptor says
    so and a set answers why)."""
    from ros_helpers import NodeProcess, RosTestContext

    ros = RosTestContext()
    ibvs = NodeProcess("flatservo_control.ibvs_node", ros.env, tmp_path)
    ctrl = NodeProcess("flatservo_control.controller_node", ros.env, tmp_path)
    try:
        ok, neg, rate = ros.set_parameters("ibvs", {"k1": 5, "k2": -3.0, "control_rate": 250}, log=ibvs.text)
        assert ok.successful, ok.reason
        assert not neg.successful and "parameter 'k2' = -3.0 is refused: must be > 0 (eq. 17)" in neg.reason, neg.reason
        assert not rate.successful and "read-only parameter: control_rate" in rate.reason, rate.reason  # rclpy's own answer
        k1, k2, cr = ros.get_parameters("ibvs", ["k1", "k2", "control_rate"], log=ibvs.text)
        assert (k1.type, k1.double_value, k2.double_value, cr.integer_value) == (3, 5.0, 28.0, 200)
        d_k1, d_rate = ros.describe_parameters("ibvs", ["k1", "control_rate"], log=ibvs.text)
        assert not d_k1.read_only and d_rate.read_only
        bad, good, mode = ros.set_parameters("controller", {"kx": [1.0, -1.0, 1.0, 1.0], "k11": 12, "mode": "paper"},
                                             log=ctrl.text)
        assert not bad.successful and "x-channel gains" in bad.reason, bad.reason
        assert good.successful and not mode.successful and "read-only" in mode.reason, (good.reason, mode.reason)
        (k11,) = ros.get_parameters("controller", ["k11"], log=ctrl.text)
        assert k11.double_value == 12.0
        assert "parameter 'k1' set to 5.0 (applied)" in ibvs.text() and "parameter 'k11' set to 12.0 (applied)" in ctrl.text()
    finally:
        ibvs.stop()
        ctrl.stop()
        ros.close()


def test_a_live_gain_reaches_the_law_it_names():
    """In-process (the callbacks the parameter service calls): k1 on a running ibvs node changes the eq. 17 law's
    gain, kx and k12 on the controller its eq. 35 and eq. 5 gains; a refused set leaves them as they were."""
    import os

    import rclpy
    from rclpy.parameter import Parameter

    from flatservo_common.ros_domain import DomainLease
    from flatservo_common.ros_process import ros_env
    from flatservo_control.controller_node import ControllerNode
    from flatservo_control.ibvs_node import IBVSNode

    with DomainLease() as lease:
        env = ros_env(lease.domain_id)
        saved = {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")}
        os.environ.update({k: env[k] for k in saved})
        rclpy.init(domain_id=lease.domain_id)
        try:
            ibvs, ctrl = IBVSNode(), ControllerNode()
            r = ibvs.set_parameters_atomically([Parameter("k1", value=7.5)])
            assert r.successful and ibvs.mode.ibvs_gains.k1 == 7.5 and ibvs.mode.ibvs_gains.k2 == 28.0
            r = ctrl.set_parameters_atomically([Parameter("kx", value=[8.0, 24.0, 32.0, 16.0])])
            assert r.successful and ctrl.ctrl.gains.kx == (8.0, 24.0, 32.0, 16.0)
            before = ctrl.ctrl.gains
            r = ctrl.set_parameters_atomically([Parameter("ky", value=[1.0, 1.0, 1.0, -1.0])])
            assert not r.successful and "y-channel gains" in r.reason and ctrl.ctrl.gains is before
            r = ctrl.set_parameters_atomically([Parameter("k12", value=30.0)])
            assert r.successful and ctrl.ctrl.altitude_gains.k12 == 30.0
            r = ibvs.set_parameters_atomically([Parameter("latency_steps", value=3)])
            assert not r.successful and "read-only" in r.reason and ibvs.lag.steps != 3
            ibvs.destroy_node()
            ctrl.destroy_node()
        finally:
            rclpy.try_shutdown()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


def test_the_defaults_file_and_the_parameter_tables_are_what_the_declarations_give(tmp_path):
    """ros2_ws/config/defaults.yaml and docs/parameters.md, regenerated from the six nodes' declarations, equal the
    checked-in files; the defaults file is a parameter file run_graph takes (--params) and its live gains are the
    ones docs/topics.md names."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import param_defaults

    decl = param_defaults.declarations()
    assert set(decl) == {"plant", "camera", "detector", "ibvs", "controller", "recorder"}
    assert param_defaults.YAML.read_text() == param_defaults.render_yaml(decl), "run python3 scripts/param_defaults.py"
    assert param_defaults.DOC.read_text() == param_defaults.render_doc(decl), "run python3 scripts/param_defaults.py"
    live = {(n, p["name"]) for n, ps in decl.items() for p in ps if p["live"]}
    assert live == {("ibvs", "k1"), ("ibvs", "k2"), ("controller", "kx"), ("controller", "ky"), ("controller", "kpsi"),
                    ("controller", "k11"), ("controller", "k12")}
    r = run_graph("--print-params", "--params", str(param_defaults.YAML))
    assert r.returncode == 0, r.stdout + r.stderr
