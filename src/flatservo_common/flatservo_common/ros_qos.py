"""The project's QoS choices, one per kind of topic (graph_table's QoS column, docs/topics.md)."""
from __future__ import annotations


def qos(kind: str):
    """The project's QoS choices (docs/topics.md):
    state   reliable, keep all, volatile — odometry, references, commands, detections: every sample
            matters for determinism and for the bag; keep-all makes a slow reader (the recorder)
            throttle the writers instead of losing samples (keep-last lost ~4 % of them);
    image   reliable, keep all — lossless; in lockstep a slow reader throttles the camera (with keep
            last 5 the recorder lost ~1 % of the images while compressing chunks);
    latched reliable, keep last 1, transient local — camera_info-like configuration;
    clock   best effort, keep last 1 — what rclpy's TimeSource subscribes with;
    diagnostics reliable, keep last 100, volatile — /diagnostics (what diagnostic_updater and the
            aggregator use, deeper): monitoring at 1 Hz, never worth blocking a node for;
    link_image best effort, keep last 10 — images to a ground station across a radio link (run_graph --hosts):
            a reliable writer keeps nothing for a best-effort reader, so a thin or broken link never makes
            the camera wait; the ground records what arrives.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    if kind == "state":
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "image":
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "latched":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if kind == "clock":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    if kind == "link_image":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "diagnostics":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f"unknown QoS kind {kind!r}")
