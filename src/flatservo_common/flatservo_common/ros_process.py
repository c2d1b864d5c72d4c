"""The process a flatservo node runs in: its environment (own domain, localhost-only discovery, Fast DDS
with the shared-memory profile, synchronous publication), malloc tuning, and whether several nodes
share it (a container). No rclpy import: launchers use it before any ROS library is loaded."""
from __future__ import annotations

import os
from pathlib import Path


FASTDDS_PROFILE = Path(__file__).resolve().parent / "config" / "fastdds_shm.xml"


MALLOC_MMAP_THRESHOLD = 16 * 1024 * 1024


MALLOC_TRIM_THRESHOLD = 128 * 1024 * 1024


def tune_malloc() -> bool:
    """Same as the MALLOC_* variables of ros_env(), for a process that is already running
    (glibc reads the variables only at start-up): mallopt(M_MMAP_THRESHOLD), mallopt(M_TRIM_THRESHOLD)."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
        return bool(libc.mallopt(M_MMAP_THRESHOLD, MALLOC_MMAP_THRESHOLD)) and bool(libc.mallopt(M_TRIM_THRESHOLD, MALLOC_TRIM_THRESHOLD))
    except (OSError, AttributeError):  # not glibc: nothing to tune
        return False


def ros_env(domain_id: int | None = None, base=None) -> dict:
    """Environment for a flatservo process: its own domain, localhost-only discovery, Fast DDS with
    the shared-memory profile (unless the user configured Fast DDS themselves), synchronous
    publication."""
    env = dict(os.environ if base is None else base)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    # publish from the calling thread: no hand-off to Fast DDS's asynchronous writer thread
    # (measured: 640x480 image latency median 4.0 ms vs 5.3-5.6 ms asynchronous, docs/benchmarks.md)
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")
    # keep ~1 MB image buffers on the heap instead of a fresh mmap (and ~225 page faults) per
    # message and per copy along the path: measured median 2.9 ms vs 4.1 ms (docs/benchmarks.md)
    env.setdefault("MALLOC_MMAP_THRESHOLD_", str(MALLOC_MMAP_THRESHOLD))
    env.setdefault("MALLOC_TRIM_THRESHOLD_", str(MALLOC_TRIM_THRESHOLD))
    if "FASTRTPS_DEFAULT_PROFILES_FILE" not in env and "FASTDDS_DEFAULT_PROFILES_FILE" not in env:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)
    return env


def apply_transport_defaults() -> None:
    """Called by every node's main() before rclpy.init: same defaults as ros_env()."""
    for k, v in ros_env().items():
        if os.environ.get(k) != v:
            os.environ[k] = v
    tune_malloc()


COMPOSED: list = []
"""Set by ros_run.run_nodes when several nodes share this process (flatservo_common.ros_container): a node's
`nice` parameter then does not renice the process (it would renice its neighbours too)."""



CONTROL_NICE = -10
"""--realtime: the niceness of the processes of the 200 Hz control loop (plant, ibvs, controller), as an
autopilot's loop runs above everything else on its computer. Measured (tests/test_graph_hosts.py, a 2 kHz
writer at normal priority and a busy loop on one of 2 cores): with every process at nice 0 the controller and
the image pipeline fell behind (late detections, reference jumps, once a crash) though none of the writer's
samples was applied. Raising priority needs root or CAP_SYS_NICE (RLIMIT_NICE); without it the loop runs at
nice 0, with a warning (renice)."""


def renice(n: int) -> str | None:
    """Add n (-20..19) to this process's niceness; returns None, or why it could not (a negative n without the
    permission to raise priority: the process goes on at the niceness it had).

    With the kernel's autogroup scheduling (sched_autogroup_enabled, the default of most distributions) CPU is
    shared between *sessions* first, and a process's niceness counts only inside its own session. run_graph
    starts every process in a session of its own (start_new_session), so niceness alone changes nothing
    between them. A raise (n < 0: the control loop, CONTROL_NICE) in a process that leads its own session is
    therefore also applied to its autogroup (/proc/self/autogroup, sched(7)); a process that does not lead
    its session (a node started from a shell) leaves the session's group alone (it would raise the shell and
    everything in it). A positive n (the image pipeline's 5, the recorder's 10 or 19) stays the process's
    own: measured, the same value on the autogroup starved the recorder of the images crossing the
    two-host link (13 of 51 received in lockstep beside a busy loop; bag gaps), so those processes share the
    CPU as equals of the others, as every figure in docs/ was measured with."""
    if not n:
        return None
    try:
        os.nice(n)
    except PermissionError as exc:
        return (f"could not raise this process's priority (nice {n}): {exc.strerror}; it runs at nice "
                f"{os.nice(0)} (raising it needs root or CAP_SYS_NICE)")
    return _autogroup_nice(os.nice(0)) if n < 0 else None


def _autogroup_nice(nice: int) -> str | None:
    try:
        enabled = open("/proc/sys/kernel/sched_autogroup_enabled").read().strip() == "1"
    except OSError:
        return None  # no autogroup scheduling: niceness is what counts
    if not enabled or os.getsid(0) != os.getpid():
        return None
    try:
        with open("/proc/self/autogroup", "w") as f:
            f.write(str(nice))
    except OSError as exc:
        return f"could not set this session's autogroup niceness to {nice}: {exc.strerror}"
    return None
