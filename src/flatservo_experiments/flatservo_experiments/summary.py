"""The end-of-run summary for people: headline figures first, grouped (tracking, target loss,
safety, timing) with units, a verdict against the scenario's targets (evaluation.targets) where it
has them, diagnostics after. One formatter for simulate.py, run_graph.py and `bag.py plot`; the full
key set stays in --summary-json. Plain aligned text (logs and CI keep it readable). No ROS imports.
"""
from __future__ import annotations

import math

# (key, label, unit, scale): shown in this order, in these groups; every other key is a diagnostic
GROUPS = (
    ("tracking", (
        ("fov_fraction", "P in the image", "% of frames", 100.0),
        ("pixel_rms_px", "pixel error, RMS", "px", 1.0),
        ("pixel_max_px", "pixel error, max", "px", 1.0),
        ("position_rms_m", "position vs reference, RMS", "m", 1.0),
        ("altitude_rms_m", "altitude vs reference, RMS", "m", 1.0),
        ("quad_vs_car_rms_m", "quadrotor vs car, RMS", "m", 1.0),
        ("frames_in_window", "frames evaluated", "", 1.0),
    )),
    ("target loss", (
        ("visible_fraction", "P visible (in the image, not hidden)", "% of frames", 100.0),
        ("losses", "losses of the target", "", 1.0),
        ("time_lost_s", "time not tracking", "s", 1.0),
        ("reacquire_s_max", "re-acquisition, longest", "s", 1.0),
    )),
    ("identity (look-alike cars)", (
        ("wrong_target_frames", "frames on a look-alike", "", 1.0),
        ("id_switches", "identity switches", "", 1.0),
        ("time_on_wrong_target_s", "time on a look-alike", "s", 1.0),
        ("ambiguous_s", "lock holding (two plausible)", "s", 1.0),
        ("lock_coasting_s", "lock coasting (none in the gate)", "s", 1.0),
    )),
    ("safety", (
        ("max_tilt_deg", "tilt, max", "deg", 1.0),
        ("rotor_saturation_fraction", "rotor saturation", "% of steps", 100.0),
        ("min_altitude_m", "altitude, min", "m", 1.0),
        ("max_altitude_m", "altitude, max", "m", 1.0),
        ("max_speed_mps", "horizontal speed, max", "m/s", 1.0),
    )),
    ("timing", (
        ("wall_s", "wall time, whole run", "s", 1.0),
        ("realtime_factor", "real-time factor, whole run", "x", 1.0),
        ("flight_wall_s", "wall time, flight alone", "s", 1.0),
        ("flight_realtime_factor", "real-time factor, flight alone", "x", 1.0),
        ("latency_ms_median", "end-to-end latency, median", "ms", 1.0),
        ("deadline_misses", "deadline misses", "steps", 1.0),
        ("cpu_s_per_node", "CPU per node", "s", 1.0),
        ("cpu_s_per_process", "CPU per process", "s", 1.0),
        ("cpu_s_per_message_kind", "CPU of the callbacks per message kind", "s", 1.0),
    )),
    ("recording", (
        ("bag_complete", "every published message in the bag", "", 1.0),
        ("topic_counts", "messages per topic", "", 1.0),
    )),
)
HEADLINE = ("scenario", "controller", "duration_s", "measurement")


def _value(v, scale: float = 1.0) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_value(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        return f"{v * scale:.4g}"
    return str(v)


def verdict(m: dict, targets=()) -> tuple[bool | None, list[str]]:
    """(all met, one line per target) against ((metric, '<=' | '>=', bound), ...); None: no targets."""
    if not targets:
        return None, []
    lines, ok = [], True
    for key, op, bound in targets:
        v = m.get(key)
        good = isinstance(v, (int, float)) and not (isinstance(v, float) and math.isnan(v)) and (
            v <= bound if op == "<=" else v >= bound)
        ok &= bool(good)
        lines.append(f"{'met' if good else 'NOT MET':>7}  {key} {_value(v)} (target {op} {bound:g})")
    return ok, lines


def format_summary(m: dict, targets=(), diagnostics: bool = True) -> str:
    """The summary text of a metrics dict (flatservo_experiments.evaluation.evaluate + the run's extras)."""
    head = " / ".join(_value(m[k]) for k in ("scenario", "controller") if k in m)
    dur = m.get("duration_s")
    out = [f"{head}: {_value(dur)} s simulated" + (f" ({m['measurement']})" if m.get("measurement") else "")]
    key_line = [f"P in the image {_value(m.get('fov_fraction'), 100.0)} %",
                f"pixel RMS {_value(m.get('pixel_rms_px'))} px", f"max tilt {_value(m.get('max_tilt_deg'))} deg"]
    out.append("  " + ", ".join(key_line))
    ok, lines = verdict(m, targets)
    if ok is not None and m.get("eval_window_note"):
        out.append("  verdict: not judged -- the scenario's targets are for its full evaluation window, which this run "
                   "does not reach")
    elif ok is not None:
        out.append(f"  verdict: {'all targets met' if ok else 'TARGETS NOT MET'}")
        out += ["    " + ln for ln in lines]
    window = m.get("eval_window_s")
    if window:
        out.append(f"  evaluated from t = {_value(window[0])} s" + (f" -- {m['eval_window_note']}" if m.get("eval_window_note") else ""))
    if m.get("bag_complete") is False:
        out.append("  BAG INCOMPLETE (see the error below)")
    shown = set(HEADLINE) | {"eval_window_s", "eval_window_note"}
    width = max(len(f"{lab} [{u}]") for _, rows in GROUPS for _, lab, u, _ in rows)
    for group, rows in GROUPS:
        present = [(k, lab, u, sc) for k, lab, u, sc in rows if k in m]
        if not present:
            continue
        out.append(f"{group}:")
        for k, lab, u, sc in present:
            shown.add(k)
            name = f"{lab} [{u}]" if u else lab
            out.append(f"  {name:<{width}}  {_value(m[k], sc)}")
        if group == "timing" and "realtime_factor" in m:
            out.append("  (real-time factor = simulated s / wall s; whole run: start-up, imports and bag closing "
                       "included; flight alone: step 0 to the last step)")
    rest = [(k, v) for k, v in m.items() if k not in shown]
    if diagnostics and rest:
        w = max(len(k) for k, _ in rest)
        out.append("diagnostics (keys as in --summary-json):")
        out += [f"  {k:<{w}}  {_value(v)}" for k, v in rest]
    return "\n".join(out)
