"""The run loop of a node process: rclpy.init, the nodes, the executor (LeanExecutor or rclpy's),
SIGINT/SIGTERM, gc.freeze, CPU accounting, the final status and a clean shutdown."""
from __future__ import annotations

import os
import sys

from . import ros_process
from .ros_exits import EXIT_BAD_PARAMETER
from .ros_parameters import ParameterError
from .ros_publishing import deliver
from .ros_readiness import GraphReadiness
from .ros_status import write_status


EXECUTORS = ("lean", "single")




def run_node(make_node, argv=None, drain_s: float = 2.0) -> int:
    """rclpy.init -> make_node() (a node class, e.g. DetectorNode) -> spin until SIGINT/SIGTERM -> clean
    shutdown (exit 0). One node per process; run_nodes composes several.

    A ParameterError at start-up is printed and the process exits with status 2.
    Executor: ros_executor.LeanExecutor (FLATSERVO_EXECUTOR=lean, the default), or rclpy's
    SingleThreadedExecutor (=single, for comparison). (rclpy 7.1.6's experimental EventsExecutor is not
    offered: in our nodes its callbacks never ran, it spun one core at 100 % and ignored SIGINT/SIGTERM;
    seen on this platform, Dec 2026.)
    """
    return run_nodes([make_node], argv, drain_s)


def run_nodes(makers, argv=None, drain_s: float = 2.0) -> int:
    """run_node for several nodes in one process (a component container, flatservo_common.ros_container):
    one rclpy context, one executor spinning every node, each node its own name, parameters
    (`--ros-args -p NODE:NAME:=VALUE`), start-up check, status file and publish counts. Messages
    between nodes of the same process are delivered by Fast DDS in-process (no transport, no
    wake-up of another process). The CPU of each node's callbacks is measured by the executor
    (thread time) and reported as the node's cpu_s; process_cpu_s is the whole process."""
    kind = os.environ.get("FLATSERVO_EXECUTOR", "lean")
    if kind not in EXECUTORS:
        print(f"[ERROR] FLATSERVO_EXECUTOR={kind!r}: expected one of {', '.join(EXECUTORS)}", file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    if kind == "single" and len(makers) > 1:
        print("[ERROR] FLATSERVO_EXECUTOR=single runs one node per process", file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    if len(makers) > 1:
        ros_process.COMPOSED.append(True)
    ros_process.apply_transport_defaults()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    stop = []
    if kind == "lean":  # our handlers: a flag the executor looks at between callbacks
        import signal

        from rclpy.signals import SignalHandlerOptions

        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda signum, _frame: stop.append(signum))
        rclpy.init(args=sys.argv if argv is None else argv, signal_handler_options=SignalHandlerOptions.NO)
    else:
        rclpy.init(args=sys.argv if argv is None else argv)
    nodes = []
    executor = None
    try:
        try:
            for make_node in makers:
                node = make_node()
                nodes.append(node)
                if not hasattr(node, "readiness"):  # the plant makes its own (it waits on the others)
                    node.readiness = GraphReadiness(node, getattr(node, "readiness_namespaces", None),
                                                    getattr(node, "image_streams", None))
        except ParameterError as exc:
            print(f"[ERROR] {exc}", file=sys.stderr, flush=True)
            return EXIT_BAD_PARAMETER
        if kind == "single":
            from rclpy.executors import SingleThreadedExecutor
            executor = SingleThreadedExecutor()
        else:
            from .ros_executor import LeanExecutor
            executor = LeanExecutor(account=True)  # (two thread-time reads per callback: ~1 us)
        for node in nodes:
            executor.add_node(node)
        import gc

        gc.collect()
        gc.freeze()  # start-up objects (modules, messages types, the scene texture) out of every later collection
        try:
            executor.spin(lambda: bool(stop), drain_s) if kind == "lean" else executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except SystemExit as exc:
            if exc.code not in (0, None) or len(nodes) == 1:
                raise
            # a node of a container finished its work (the plant at the end of the scenario): the others
            # still handle what is queued for them (the camera's last frame -> its detection), as they
            # would in processes of their own before being stopped; then the container exits 0
            executor.spin(lambda: True, drain_s)
            raise
        return 0
    finally:
        cpu = getattr(executor, "cpu_s", None) if len(nodes) > 1 else None
        kinds = getattr(executor, "cpu_by_kind", None)
        names = ",".join(n.get_name() for n in nodes)
        for node in nodes:
            r = getattr(node, "readiness", None)
            if r is not None and getattr(r, "diagnostics", None) is not None:
                r.diagnostics.check(force=True)  # the final report: what the node saw, up to its last message
            # lockstep (block): the run is not over until every reader has every message
            late = deliver(node, r.publish_timeout if r is not None and r.policy == "block" else 5.0)
            if late and r is not None:
                r.status.update(unacknowledged=late)
        for node in nodes:
            try:
                write_status(node, cpu_s=None if cpu is None else cpu.get(node.get_name(), 0.0),
                             process=names, cpu_by_kind=kinds if node is nodes[0] else None)
            except OSError as exc:
                print(f"[ERROR] cannot write the status file: {exc}", file=sys.stderr, flush=True)
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
