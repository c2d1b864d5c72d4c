"""Helpers for tests that run flatservo nodes as separate processes in an isolated ROS domain."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from flatservo_common.ros_domain import DomainLease
from flatservo_common.ros_process import ros_env


class NodeProcess:
    """`python -m module` in its own session (so a whole process group can be signalled)."""

    def __init__(self, module: str, env: dict, log_dir: Path, params: dict | None = None):
        args = [sys.executable, "-m", module]
        if params:
            args += ["--ros-args"] + sum((["-p", f"{k}:={v}"] for k, v in params.items()), [])
        self.log = Path(log_dir) / (module.split(".")[-1] + ".log")
        self._fh = open(self.log, "w")
        self.proc = subprocess.Popen(args, env=env, stdout=self._fh, stderr=subprocess.STDOUT, start_new_session=True)

    def stop(self, sig=signal.SIGINT, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._fh.close()
        return self.proc.returncode

    def text(self) -> str:
        self._fh.flush()
        return self.log.read_text()


class RosTestContext:
    """A leased domain, its environment, and an rclpy context + node for the test process."""

    def __init__(self, name: str = "flatservo_test"):
        self.lease = DomainLease()
        self.env = ros_env(self.lease.domain_id)
        for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION", "FASTRTPS_DEFAULT_PROFILES_FILE",
                  "RMW_FASTRTPS_PUBLICATION_MODE", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"):
            os.environ[k] = self.env[k]
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.lease.domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def get_parameters(self, node: str, names, timeout: float = 30.0, log=lambda: ""):
        """What `ros2 param get` does: the node's parameter values (rcl_interfaces ParameterValue), asked again
        every 5 s until `timeout`: a service answers a request only once its reply writer has matched the
        client's reader, and rmw_fastrtps drops a reply it cannot deliver within 100 ms (ros2/rmw_fastrtps#390,
        #467; seen once in CI, the container under load). AssertionError naming the node when nothing answers."""
        from rclpy.parameter_client import AsyncParameterClient

        end = time.monotonic() + timeout
        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=timeout), f"{node}: no parameter services within {timeout:g} s\n{log()}"
        while True:
            fut = client.get_parameters(list(names))
            if self.spin_until(fut.done, min(5.0, max(0.0, end - time.monotonic()))):
                return fut.result().values
            assert time.monotonic() < end, f"{node}: no answer to get_parameters {list(names)} within {timeout:g} s\n{log()}"

    def set_parameters(self, node: str, params: dict, timeout: float = 30.0, log=lambda: ""):
        """What `ros2 param set` does, one parameter a request: {name: value} -> [SetParametersResult] in order."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=timeout), f"{node}: no parameter services within {timeout:g} s\n{log()}"
        out = []
        for name, value in params.items():  # asked again every 5 s, as get_parameters (a set to the same value is idempotent)
            fut = self._ask(lambda: client.set_parameters([Parameter(name, value=value)]), timeout,
                            f"{node}: no answer to set_parameters {name} within {timeout:g} s", log)
            out.append(fut.result().results[0])
        return out

    def _ask(self, request, timeout: float, what: str, log):
        """A service request sent again every 5 s until it is answered or `timeout` passes (AssertionError `what`)."""
        end = time.monotonic() + timeout
        while True:
            fut = request()
            if self.spin_until(fut.done, min(5.0, max(0.0, end - time.monotonic()))):
                return fut
            assert time.monotonic() < end, f"{what}\n{log()}"

    def describe_parameters(self, node: str, names, timeout: float = 30.0, log=lambda: ""):
        """What `ros2 param describe` does: the ParameterDescriptors of `names`."""
        from rclpy.parameter_client import AsyncParameterClient

        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=timeout), f"{node}: no parameter services within {timeout:g} s\n{log()}"
        fut = self._ask(lambda: client.describe_parameters(list(names)), timeout,
                        f"{node}: no answer to describe_parameters within {timeout:g} s", log)
        return fut.result().descriptors

    def close(self) -> None:
        self.node.destroy_node()
        self.executor.shutdown()
        self.rclpy.try_shutdown(context=self.context)
        self.lease.release()
