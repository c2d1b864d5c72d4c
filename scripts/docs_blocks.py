"""The renderers of the documents' generated blocks (records.py): BLOCKS[name](records) -> markdown.

Every figure a block shows comes from a record under docs/data/ (records.py says what a record
holds); the text around the figures -- what they are, what they are compared with, the targets --
is here, and so are the verdicts ('met' / 'not met'), computed from the figures. A block ends with
the provenance of its records: command, UTC time, commit, machine, and the machine's speed where
timing is involved. PLACEMENT says in which document each block must appear.
"""
from __future__ import annotations

import math
import statistics

BLOCKS = {}
PLACEMENT = {"README.md": [], "docs/results.md": [], "docs/benchmarks.md": []}


def block(name: str, doc: str):
    """Register a renderer for the block `name`, which must appear in `doc`."""
    def wrap(fn):
        BLOCKS[name] = fn
        PLACEMENT[doc].append(name)
        return fn
    return wrap


# ---- formatting ---------------------------------------------------------------------------------
def fmt(v, digits: int = 3) -> str:
    """A figure as the tables print it: 3 significant digits, '-' for none, 'nan' kept visible."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.{digits}e}"
    return str(v)


def pct(v, digits: int = 1) -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{100 * v:.{digits}f} %"


def met(ok: bool) -> str:
    """The target column's verdict, from the measured figure."""
    return "met" if ok else "**not met**"


def _speed_value(s: dict) -> str:
    if "probe_s" in s:
        return f"probe {s['probe_s']} s"
    return f"{s['core_realtime_factor']}x"


def _speed_what(s: dict) -> str:
    if "probe_s" in s:
        return f"{s['what']}, sha {s['sha256']}"
    return f"{s['what']}: the old yardstick, the project's own core, which moves with the code it measures"


def speed_text(speed) -> str:
    """A record's machine speed: the frozen probe (scripts/machine_probe.py: seconds of a fixed workload,
    lower is faster) or, in records taken before it existed, the old yardstick named as such."""
    if not speed:
        return ""
    if isinstance(speed, list):
        return " / ".join(_speed_value(s) for s in speed) + f" ({_speed_what(speed[0])}; before / after)"
    return f"{_speed_value(speed)} ({_speed_what(speed)})"


def per_probe(seconds, rec) -> str:
    """A timing [s] as a multiple of its record's probe (empty when the record has none): comparable between
    machines and sittings, as the raw seconds are not."""
    sp = rec.get("machine_speed")
    sp = sp[0] if isinstance(sp, list) else sp
    if not sp or "probe_s" not in sp or seconds is None:
        return ""
    return f" ({seconds / sp['probe_s']:.1f} probes)"


def when(rec) -> str:
    return rec["utc"][:16].replace("T", " ") + " UTC"


def provenance(*recs, lead: str = "Measured") -> str:
    """The closing line of a block: where each of its figures comes from."""
    parts = []
    for rec in recs:
        commit = rec["commit"][:10] + (" with uncommitted changes" if rec.get("dirty") else "")
        sp = speed_text(rec.get("machine_speed"))
        what = "History, measured" if rec.get("history") else lead
        parts.append(f"{what} by `{rec['command']}` on {when(rec)}, commit {commit}, {rec['machine']}"
                     + (f"; machine speed {sp}" if sp else "") + f" (record `docs/data/{rec['name']}.json`)")
        if rec.get("note"):
            parts[-1] += f". {rec['note']}"
        parts[-1] += stale_text(rec)
    return "\n*" + ".*\n*".join(parts) + ".*\n"


def stale_text(rec) -> str:
    """'. **Stale** ...' when files its figures depend on (records.DEPENDS) changed since its commit."""
    files = rec.get("_stale")
    if files is None:
        return ". Whether it is current is unknown: its commit is not in this checkout's history"
    if not files:
        return ""
    tops = {}
    for f in files:
        parts = f.split("/")
        key = "/".join(parts[:2]) if parts[0] in ("src", "scripts") and len(parts) > 2 else (
            parts[0] if len(parts) > 1 else f)
        tops[key] = tops.get(key, 0) + 1
    where = ", ".join(f"{k} ({n})" for k, n in sorted(tops.items(), key=lambda kv: -kv[1]))
    return (f". **Stale**: {len(files)} file(s) its figures depend on changed since that commit ({where}); "
            "rerun the command above to bring it current")


def table(head, rows) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


# ==================================================================================================
# docs/benchmarks.md
# ==================================================================================================
BENCH = "docs/benchmarks.md"


@block("bench-core", BENCH)
def bench_core(R):
    r = R["bench-core"]
    f = r["figures"]
    rows = [(k, f"{v['wall_s']}{per_probe(v['wall_s'], r)}", f"{v['realtime_factor']}x") for k, v in f["runs"].items()]
    t = f["target_realtime_factor"]
    text = (table(("run (paper-4.2, 200 s, plant 1 kHz, control 200 Hz, camera 30 Hz)", "wall [s]", "real-time factor"), rows)
            + f"\nTarget: >= {t}x for the improved run ({met(f['realtime_factor'] >= t)}: {f['realtime_factor']}x).\n")
    fc = f.get("first_compile")
    if fc:
        text += (f"\nFirst compile of the kernels (a 0.5 s run in a fresh process, empty kernel cache / the cache it left): "
                 f"{' / '.join(f'{a:g}' for a in fc['compile_s'])} s against {' / '.join(f'{a:g}' for a in fc['cached_s'])} s: "
                 f"{fc['extra_s']:g} s once a checkout (and again for a changed kernel module).\n")
    sbs = f.get("side_by_side")
    if sbs:
        pb, pa = sbs["probe_before"]["probe_s"], sbs["probe_after"]["probe_s"]
        join = lambda ws: " / ".join(f"{w:g}" for w in ws)  # noqa: E731
        rows = []
        for m, v in sbs["modes"].items():
            rows.append((f"{m}, first run", join(v["before_s"]), join(v["after_s"]), f"{v['speedup']:g}x"))
            if "speedup_warm" in v:
                rows.append((f"{m}, second run", join(v["before_warm_s"]), join(v["after_warm_s"]), f"{v['speedup_warm']:g}x"))
        text += (f"\nSide by side with `{sbs['against_commit'][:7]}` in the same sitting (paper-4.2, {sbs['seconds']:g} s "
                 f"in-process, wall time of the run alone; each process a fresh one that runs it twice: the first run pays "
                 f"what a single `simulate.py` run pays, loading the compiled kernels included, the second what each further "
                 f"run of a sweep worker pays; ABBA order; probe {pb} s before, {pa} s after):\n\n"
                 + table(("mode", f"{sbs['against_commit'][:7]} [s]", "this commit [s]",
                          "speed-up (median before / median after)"), rows))
    return text + provenance(r)


@block("bench-vision", BENCH)
def bench_vision(R):
    r = R["bench-vision"]
    f = r["figures"]
    n = f["frames"]
    rows = [(f"render, 640x480 rgb8 (median of {n})", f"{f['render_ms_median']} ms", f"<= 2 ms ({met(f['render_ms_median'] <= 2)})"),
            (f"detect (median of {n})", f"{f['detect_ms_median']} ms", f"<= 1 ms ({met(f['detect_ms_median'] <= 1)})"),
            (f"centroid vs exact projection of P, median / max ({n} random unoccluded views, noise off)",
             f"{f['accuracy_median_px']} / {f['accuracy_max_px']} px",
             f"<= 0.3 / 1.5 px ({met(f['accuracy_median_px'] <= 0.3 and f['accuracy_max_px'] <= 1.5)})"),
            ("same, pixel noise sigma = 8 (300 views)", f"{f['noise8_accuracy_median_px']} / {f['noise8_accuracy_max_px']} px", "report"),
            ("render with noise (median)", f"{f['noise8_render_ms_median']} ms", "-")]
    out = table(("figure", "value", "target"), rows)
    comp = f.get("compressed")
    if comp:  # the compressed stream (camera_node: encode; detector_node: decode)
        crow = [(k, f"{c['encode_ms_median']} ms", f"{c['decode_ms_median']} ms", f"{c['bytes_median'] / 1e3:.1f} kB",
                 f"{c['raw_bytes'] / c['bytes_median']:.1f}x", f"{c['median_px']} / {c['max_px']} px", c["n"]) for k, c in comp.items()]
        out += ("\nThrough the compressed image stream (`flatservo_vision.encodings`: the camera node's encode, the detector "
                "node's decode, then the same detector), random views as above:\n\n"
                + table(("format", "encode (median)", "decode (median)", "bytes a frame (median)", "vs raw rgb8",
                         "centroid vs P, median / max", "views"), crow))
    mk = f.get("marker")
    if mk:
        mrow = [(k, f"{m['median_px']} / {m['max_px']} px", f"{m['detect_ms_median']} ms", m["views"], "yes" if m["all_visible"] else "NO")
                for k, m in mk.items()]
        out += (f"\nThe marker target (an AprilTag 36h11 of {f['marker_size_m']} m on the hood, `detector.MarkerDetector`; "
                "P = the crossing of the tag's diagonals) against the exact projection of P, random views as above, "
                "grey-level noise sigma 8 and a 3 px motion blur:\n\n"
                + table(("rendering", "P vs exact, median / max", "detect (median)", "views", "tag found in all"), mrow))
    return out + provenance(r)


@block("bench-transport", BENCH)
def bench_transport(R):
    r = R["bench-transport"]
    f = r["figures"]
    rows = [(k, v["what"], f"{v['width']}x{v['height']}", f"{v['latency_ms_median']} ms", f"{v['latency_ms_p99']} ms",
             f"{v['latency_ms_max']} ms", v["frames_sent"], v["frames_lost"]) for k, v in f["variants"].items()]
    d = f["variants"]["flatservo_defaults"]
    t = f["target_latency_ms_median"]
    return (table(("variant", "what", "image", "median", "p99", "max", "sent", "lost"), rows)
            + "\nEach variant: rgb8 images at 30 Hz for 30 s between two processes, reliable keep-all, publish stamp -> "
              "callback; the rows add flatservo's transport defaults one at a time (`flatservo_common.ros_process.ros_env`): "
              "the Fast DDS profile with a 64 MiB shared-memory segment "
              "(`src/flatservo_common/flatservo_common/config/fastdds_shm.xml`), synchronous publication, glibc malloc "
              "thresholds that keep image buffers on the heap; images are pre-serialised (`image_cdr.py`) in every row.\n"
            + f"\nTarget: median <= {t:g} ms and no frame lost with flatservo's defaults "
              f"({met(d['latency_ms_median'] <= t and d['frames_lost'] == 0)}: {d['latency_ms_median']} ms, "
              f"{d['frames_lost']} lost).\n" + provenance(r))


@block("bench-graph", BENCH)
def bench_graph(R):
    r = R["bench-graph"]
    f = r["figures"]
    j = f["platform_jitter"]
    miss_pp = 100 * f["deadline_misses"] / f["steps"]
    late_pp = 100 * j["late_over_5ms"] / j["ticks"]
    speed = r.get("machine_speed") or [{"core_realtime_factor": None, "what": ""}] * 2
    rows = [("lockstep wall time, 200 s paper-4.2 (render + detect + record, 640x480 / 30 Hz), whole run", f"{f['wall_s']} s", "-"),
            ("real-time factor, whole run (start-up and bag closing included)", f"{f['realtime_factor']}x",
             f">= 4x, goal 5x ({met(f['realtime_factor'] >= 4)})"),
            ("total CPU, all processes", f"{f['cpu_s_total']} s", f"<= 90 s ({met(f['cpu_s_total'] <= 90)})"),
            (f"real-time factor, flight alone ({f['flight_wall_s']} s)", f"{f['flight_realtime_factor']}x", "-")]
    rows += [(f"CPU, process {n.replace(',', ', ')}", f"{v} s", "-") for n, v in f["cpu_s_per_process"].items()]
    rows += [(f"CPU, node {n} (its callbacks)", f"{v} s", "-") for n, v in f["cpu_s_per_node"].items()]
    rows += [(f"CPU, callbacks taking `{k}`", f"{v} s", "-") for k, v in f["cpu_s_per_message_kind"].items()]
    rows += [("lockstep, `--latency-steps 8` (40 ms image latency): real-time factor whole / flight",
              f"{f['latency8_realtime_factor']}x / {f['latency8_flight_realtime_factor']}x", "-"),
             ("`--realtime` end-to-end latency (pose stamp -> first command using the frame) median / p99",
              f"{f['latency_ms_median']} ms / {f['latency_ms_p99']} ms", f"median <= 10 ms ({met(f['latency_ms_median'] <= 10)})"),
             ("`--realtime` deadline misses (command not back before the next 5 ms step)",
              f"{f['deadline_misses']} of {f['steps']} (+ {f['plant_overruns']} plant overruns)",
              f"<= platform late ticks + 1 pp ({met(miss_pp <= late_pp + 1)})"),
             ("machine speed just before / after the lockstep run (" + _speed_what(speed[0]) + ")",
              f"{_speed_value(speed[0])} / {_speed_value(speed[1])}", "-"),
             ("platform: bare Python 200 Hz sleep loop, ticks > 5 ms late",
              f"{j['late_over_5ms']} of {j['ticks']} (p99 {j['lateness_ms_p99']} ms, max {j['lateness_ms_max']} ms)", "-")]
    procs = len(f["cpu_s_per_process"])
    cpu = f["cpu_s_total"]
    text = (table(("figure", "value", "target"), rows)
            + f"\nTracking: lockstep fov_fraction {f['fov_fraction']}, pixel RMS {f['pixel_rms_px']} px; latency 8: "
              f"{f['latency8_pixel_rms_px']} px; realtime: fov {fmt(f['realtime_fov_fraction'])}, {fmt(f['realtime_pixel_rms_px'])} px. "
              f"Lockstep plant: {f['lockstep_plant']}.\n"
            + f"\n`--realtime` CPU per node: {f['realtime_cpu_s_per_node']}; frames whose detection was never used: "
              f"{f['realtime_frames_never_used']}.\n"
            + f"\nLockstep: {cpu:.0f} CPU-s for 200 s of flight on 2 cores (so at most {2 * 200 / cpu:.2f}x at this cost), "
              f"{procs} processes ({', '.join(f['cpu_s_per_process'])}), bag chunks {f['compression']}. What keeps the "
              "CPU down (docs/decisions.md, *Speed of the graph*): every message between processes wakes a thread in the "
              "receiving one, so the five "
              "nodes of the 200 Hz loop run composed in one process (`--processes`, flatservo_common.ros_container) and the "
              "recorder in its own; the 200 Hz messages are hand-encoded CDR (flatservo_common.msg_cdr) instead of "
              "rclpy's generic conversion; the ground texture is pre-wrapped (no BORDER_WRAP in the warp); in a process, "
              "a publish is taken by the readers of that process straight away, without a wait-set wake-up "
              "(flatservo_common.ros_executor.HOT_PASSES). The CPU per message kind above is where it goes now.\n")
    if miss_pp > late_pp + 1 or (f["latency_ms_median"] or 1e9) > 10:
        text += (f"\nRealtime: {miss_pp:.1f} % of the steps missed (platform: a bare 200 Hz loop late on {late_pp:.1f} % of its "
                 "ticks); the latency is render + image transport + detection + the wait for the next control step.\n")
    else:
        text += (f"\nRealtime (`--processes split`, the default with --realtime: rendering never holds up a control step): "
                 f"{miss_pp:.2f} % of the steps missed; the references after a frame's pose wait up to "
                 f"{1000 * f['hold_max_s']:g} ms for its detection (ibvs `hold_max_s`), so it reaches the next command; "
                 "the recorder runs at nice 19.\n")
    return text + provenance(r)


@block("bench-startup", BENCH)
def bench_startup(R):
    r = R["bench-startup"]
    f = r["figures"]
    n = f["starts"]
    rows = [("starts of the full graph (6 nodes, 2 processes, 2 s flight, recording), back to back", n, 30),
            ("failed starts (non-zero exit, or a bag without every message from t = 0)", f["failures"],
             f"0 ({met(not f['failures'] and n >= 30)})"),
            ("starts that needed run_graph's retry in a fresh domain (a pair Fast DDS never matched)", f["retried"], "report"),
            ("wall per run (start-up + 2 s flight + bag closing), median / max", f"{f['wall_s_median']} s / {f['wall_s_max']} s", "-")]
    text = table(("figure", "value", "target"), rows)
    if f["failed"]:
        text += "\nFailures: " + "; ".join(f"start {x['start']}: {x['why']}" for x in f["failed"]) + "\n"
    return text + provenance(r)


def _profile_rows(f):
    return [(n, f"{v['cpu_fraction']:.0%}", "; ".join(f"{fr} {pc} %" for fr, pc in v["own"])) for n, v in f.items()]


@block("bench-profile", BENCH)
def bench_profile(R):
    r = R["bench-profile"]
    f = r["figures"]
    return (f"py-spy, {f['seconds']:g} s of a lockstep flight, {f['rate_hz']} samples/s per process (non-blocking); a sample "
            "is a moment the process was running (a process of several nodes: the sum of its nodes). "
            "`publisher.py` / `ros_executor.py` lines are rclpy's C calls into rcl / Fast DDS (publish: a "
            "write to every reader; wait: the wait set), so that is transport, not Python.\n\n"
            + table(("process", "busy", "most samples, own time"), _profile_rows(f["processes"])) + provenance(r))


@block("bench-profile-history", BENCH)
def bench_profile_history(R):
    r = R["history-bench-profile-2026-12-14"]
    f = r["figures"]
    return (f"The profile the graph's speed work (docs/decisions.md) started from (one process per node, rclpy's message "
            f"conversion, zstd 3 "
            f"chunks): py-spy, {f['seconds']:g} s of a lockstep flight, {f['rate_hz']} samples/s per node.\n\n"
            + table(("node", "busy", "most samples, own time"), _profile_rows(f["processes"])) + provenance(r))


@block("bench-sweep", BENCH)
def bench_sweep(R):
    r = R["bench-sweep"]
    f = r["figures"]
    n, ns = f["runs"], f["serial_runs"]
    rows = [(f"sweep of {n} runs, paper-4.2 improved, 200 s each, wind uniform 0-10 m/s: wall (cluster start, tables incl.)",
             f"{f['wall_s']} s", "-"),
            ("runs per hour", f["runs_per_hour"], "-"),
            (f"serial reference: {ns} of the points (every {max(1, n // ns)}th) one after another in one process",
             f"{f['serial_s_per_run']} s/run", "-"),
            (f"speed-up over serial on {f['workers']} workers", f"{f['speedup']}x",
             f">= {f['target_speedup']}x ({met(f['speedup'] >= f['target_speedup'])})"),
            ("CPU per run (in the workers)", f"{f['cpu_s_per_run']} s", "-"),
            ("rows ok", f"{f['ok']} of {n}", "all")]
    return table(("figure", "value", "target"), rows) + provenance(r)


@block("bench-video", BENCH)
def bench_video(R):
    r = R["bench-video"]
    f = r["figures"]
    names = {".webm": "webm (VP9)", ".mp4": "mp4 (mp4v)"}
    rows = [(names[k], v["frames"], v["wall_s"], v["fps"], v["peak_rss_mib"], v["file_mib"]) for k, v in f["videos"].items()]
    return (f"Bag: {f['bag']}, {f['bag_mib']} MiB of MCAP; video 1280x560, 25 fps, 4x real time (`bag.py video` defaults).\n\n"
            + table(("container (codec)", "frames", "wall [s]", "frames per second", "peak memory [MiB]", "file [MiB]"), rows)
            + "\nPeak memory is the whole process's (Python, numpy, OpenCV, rosbags); the bag is streamed, not loaded.\n"
            + provenance(r))


@block("bench-tests", BENCH)
def bench_tests(R):
    r = R["bench-tests"]
    f = r["figures"]
    rows = []
    for label in ("fast", "all"):
        t = f[label]
        rows.append((f"`{t['command']}`", t["tests"],
                     f"{t['passed']} / {t['failed']} / {t['skipped']}", f"{t['pytest_s']} s", f"{t['wall_s']} s"))
    slow = "; ".join(f"`{c['id'].split('.')[-1]}` {c['s']} s" for c in f["all"]["slowest"])
    return (table(("command (fresh clone, CI=true)", "tests", "passed / failed / skipped", "pytest", "wall"), rows)
            + f"\nSet-up first (`python3 scripts/bootstrap.py`, .venv from nothing): {f['setup_s']} s. Slowest tests: {slow}.\n"
            + provenance(r))


# ==================================================================================================
# docs/results.md
# ==================================================================================================
RESULTS = "docs/results.md"
COLS = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "generated_vs_car_rms_m",
        "generated_heading_error_rms_deg", "first_frame_out_of_view_s", "realtime_factor")
VCOLS = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "measurement_error_rms_px",
         "frames_without_measurement", "realtime_factor")
LCOLS = ("fov_fraction", "visible_fraction", "pixel_rms_px", "pixel_max_px", "time_lost_s", "losses", "reacquire_s_max",
         "max_tilt_deg", "min_altitude_m", "max_altitude_m", "rotor_saturation_fraction")


def rows_table(rows, cols) -> str:
    return table(("run",) + cols, [(r["label"],) + tuple(fmt(r["metrics"].get(c)) for c in cols) for r in rows])


def by_label(rows) -> dict:
    return {r["label"]: r["metrics"] for r in rows}


@block("results-main", RESULTS)
def results_main(R):
    r = R["results-main"]
    f = r["figures"]
    m = by_label(f["rows"])
    i42, w0, w1 = m["paper-4.2 improved, no wind"], m["paper-4.2 improved, --wind 5 (seed 0)"], m["paper-4.2 improved, --wind 5 (seed 1)"]
    i41, p41 = m["paper-4.1 improved"], m["paper-4.1 paper"]
    s, pl = f["improved_step"], f["paper_loss"]
    ok42 = i42["fov_fraction"] == 1 and i42["pixel_rms_px"] <= 2 and i42["max_tilt_deg"] <= 35 and i42["position_rms_m"] <= 0.05
    okw = all(x["fov_fraction"] == 1 and x["pixel_rms_px"] <= 5 for x in (w0, w1))
    back = f"is back on z_d(t) at t = {fmt(s['back_on_zd_t_s'])} s" if s["back_on_zd_t_s"] is not None else "stays above z_d(t)"
    text = rows_table(f["rows"], COLS) + (
        f"\n**Against the core issue's targets** (paper-4.2 improved, no wind: fov 1.0, ≤ 2 px RMS, ≤ 35° tilt, ≤ 0.05 m "
        f"position RMS; with `--wind 5`: fov 1.0, ≤ 5 px RMS): {'all met' if ok42 and okw else '**not all met**'} — "
        f"{fmt(i42['pixel_rms_px'])} px, {fmt(i42['max_tilt_deg'])}°, {fmt(i42['position_rms_m'])} m without wind; "
        f"{fmt(w0['pixel_rms_px'])} / {fmt(w1['pixel_rms_px'])} px with wind (seeds 0, 1). At the car's 0 → 3 m/s step at "
        f"t = {fmt(s['step_t_s'])} s, P peaks {fmt(s['peak_px'])} px from the desired point (t = {s['peak_t_s']:.2f} s, "
        f"u = {s['peak_u_px']:.0f} px), which sets off the field-of-view guard: the altitude reference rises by up to "
        f"{s['climb_max_m']:.1f} m (t = {s['climb_max_t_s']:.1f} s) and {back}; P is within 1 px of the desired point "
        f"from t = {s['within_1px_from_t_s']:.1f} s on.\n"
        f"\n**paper-4.1** (kinematic, as Sec. 4.1): P stays in view in both modes (fov {fmt(i41['fov_fraction'])} / "
        f"{fmt(p41['fov_fraction'])}). The generated (x_d, y_d) follows the car ({fmt(i41['generated_vs_car_rms_m'])} m RMS "
        f"improved, {fmt(p41['generated_vs_car_rms_m'])} m paper) and ψ_d converges to θ_v while the car drives forward "
        "(tested: `tests/test_closed_loop.py`). eq. 37 reverses the car every ~4.8 s and spins it at up to 4 rad/s; the "
        "unicycle law's heading dynamics are δ̇ = −(V/d) sin δ + …, unstable for V < 0, so ψ_d slips off θ_v during "
        f"reversals (heading RMS {fmt(i41['generated_heading_error_rms_deg'])}° / {fmt(p41['generated_heading_error_rms_deg'])}°) "
        "and the camera then sits on the other side of P — that is the paper's law, not a tracking failure; the image "
        f"error stays ≤ {fmt(i41['pixel_max_px'])} px (improved) / {fmt(p41['pixel_max_px'])} px (paper). Improved's "
        f"residual {fmt(i41['pixel_rms_px'])} px RMS is the lag of its target estimator behind eq. 37's large accelerations.\n"
        f"\n**paper mode on paper-4.2** loses the target at t = {pl['loss_t_s']:.1f} s: between the car's velocity step "
        f"and the loss its unlimited reference asks for up to {pl['ref_acc_max']:.1f} m/s² ({pl['ref_tilt_deg']:.0f}° tilt) "
        f"and a yaw acceleration of {pl['ref_yaw_acc_max']:.1f} rad/s², beyond the rotors' authority; "
        f"{pl['saturated_steps']} of those {pl['steps']} control steps saturate the rotors, the quadrotor falls up to "
        f"{pl['behind_max_m']:.1f} m behind its reference and P leaves the image. The ablation below shows which of "
        "improved's limits keeps P in view.\n")
    return text + provenance(r)


@block("results-ablation", RESULTS)
def results_ablation(R):
    r = R["results-ablation"]
    f = r["figures"]
    m = by_label(f["rows"])
    comp, lim = m["paper + both limits + compensation"], m["paper + both limits"]
    yaw, tilt = m["paper + yaw-acceleration limit"], m["paper + tilt limit"]
    return (rows_table(f["rows"], COLS)
            + f"\nLimits as in the ablation: tilt ≤ {f['tilt_limit_deg']:g}°, yaw acceleration ≤ {f['psi_dd_max']:g} rad/s². "
              f"The yaw-acceleration limit alone keeps P in view {pct(yaw['fov_fraction'])} of the frames (first frame out "
              f"at t = {fmt(yaw['first_frame_out_of_view_s'])} s, at {fmt(yaw['max_tilt_deg'])}° of tilt during the initial "
              f"convergence); the tilt limit alone {pct(tilt['fov_fraction'])}; both {pct(lim['fov_fraction'])}. Without "
              f"target-motion compensation the paper's proportional law trails the car by {fmt(lim['pixel_rms_px'])} px RMS "
              "(f v / (Z k) = 400 · 3 / (4.1 · 28) = 10.5 px from the law alone, plus the per-frame hold); with both limits "
              f"and the compensation the `paper` flatness controller reaches {fmt(comp['pixel_rms_px'])} px RMS.\n"
            + "\nReal-time factors in these tables are from the same runs (2 cores, shared with the other runs of the "
              "script); `python3 scripts/bench.py core` measures them alone (docs/benchmarks.md).\n" + provenance(r))


@block("results-vision", RESULTS)
def results_vision(R):
    r = R["results-vision"]
    return rows_table(r["figures"]["rows"], VCOLS) + provenance(r)


@block("results-graph", RESULTS)
def results_graph(R):
    r = R["results-graph"]
    f = r["figures"]
    g, sim = f["graph"], f["in_process"]["metrics"]
    cols = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "wall_s", "realtime_factor")
    n = len(f["processes"])
    rows = [(f"graph ({n} processes: {'; '.join(f['processes'])}; bag)",) + tuple(fmt(g.get(c)) for c in cols),
            ("in-process `--render`",) + tuple(fmt(sim.get(c)) for c in cols)]
    diff = {c: abs(g[c] - sim[c]) / abs(sim[c]) * 100 for c in ("pixel_rms_px", "position_rms_m", "max_tilt_deg")}
    counts = ", ".join(f"{t} {k}" for t, k in f["topic_counts"].items())
    return (table(("run",) + cols, rows)
            + "\nThe graph run exited 0 (make_results.py refuses a run that does not).\n"
            + f"\nDifferences: pixel RMS {diff['pixel_rms_px']:.1f} %, position RMS {diff['position_rms_m']:.1f} %, max tilt "
              f"{diff['max_tilt_deg']:.2f} % (requirement: within 10 %: {met(max(diff.values()) <= 10)}). Both sample the frames "
              "on the 5 ms control grid and use a detection one control step after its image; what differs is the pose's "
              "round trip through odometry messages (last-bit differences), which the detector's pixel quantisation turns "
              f"into a different sequence of sub-pixel measurement errors. Flight alone: {fmt(g.get('flight_wall_s'))} s "
              f"({fmt(g.get('flight_realtime_factor'))}x real time; docs/benchmarks.md 'graph' measures the graph's speed "
              f"alone). Recorded per topic: {counts} (/clock is best effort, as rclpy subscribes it; every other count "
              f"equals what was published). The bag is {_size(f['bag_bytes'])} ({f['compression']} chunks; the "
              f"images dominate: {f.get('recorded_images', '/camera/image_raw')}).\n" + _graph_transport(f) + provenance(r))


def _size(n: int) -> str:
    return f"{n / 2**30:.2f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def _graph_transport(f) -> str:
    """results-graph: the detector on the JPEG stream, and the recording against the record this one replaced."""
    out = ""
    c = f.get("compressed_transport")
    if c:
        gc, g = c["graph"], f["graph"]
        ok = gc["fov_fraction"] == 1 and gc["pixel_rms_px"] <= 1
        out += (f"\n**The detector on the JPEG stream** (`{c['command']}`, camera quality 90): fov {fmt(gc['fov_fraction'])}, "
                f"pixel RMS {fmt(gc['pixel_rms_px'])} px (raw stream: {fmt(g['pixel_rms_px'])}), max {fmt(gc['pixel_max_px'])} px, "
                f"flight {fmt(gc['flight_realtime_factor'])}x real time; the look-alike target (docs/decisions.md) fov 1.0 and "
                f"≤ 1 px RMS: {met(ok)}.\n")
    b = f.get("before")
    if b:
        g, bg = f["graph"], b["graph"]
        d_rtf = (g["flight_realtime_factor"] - bg["flight_realtime_factor"]) / bg["flight_realtime_factor"] * 100
        same = g["pixel_rms_px"] == bg["pixel_rms_px"] and g["pixel_max_px"] == bg["pixel_max_px"]
        out += (f"\n**Recording the JPEG stream instead of the raw one** (against the record this one replaced, commit "
                f"{b['commit'][:10]}, which recorded {b['recorded_images']}): bag {_size(b['bag_bytes'])} → {_size(f['bag_bytes'])}; "
                f"tracking figures {'identical' if same else 'changed'} (pixel RMS {fmt(bg['pixel_rms_px'])} → "
                f"{fmt(g['pixel_rms_px'])} px); flight {fmt(bg['flight_realtime_factor'])}x → "
                f"{fmt(g['flight_realtime_factor'])}x real time ({d_rtf:+.1f} %; target: within 10 %: {met(abs(d_rtf) <= 10)}).\n")
    return out


@block("results-guard-rows", RESULTS)
def results_guard_rows(R):
    r = R["results-guard-rows"]
    f = r["figures"]
    body = [(f"`{x['command']}`", f"{fmt(x['before']['pixel_rms_px'])} → {fmt(x['now']['pixel_rms_px'])}",
             f"{fmt(x['before']['pixel_max_px'])} → {fmt(x['now']['pixel_max_px'])}",
             f"{x['before']['max_tilt_deg']:.2f} → {x['now']['max_tilt_deg']:.2f}",
             f"{fmt(x['before']['fov_fraction'])} → {fmt(x['now']['fov_fraction'])}") for x in f["rows"]]
    return (f"{len(f['rows'])} of the {f['improved_rows']} improved rows reached {f['guard_deg']:g}° (the sweep's record: commit "
            f"{f['sweep_record']['commit'][:10]}, {f['sweep_record']['utc']}):\n\n"
            + table(("row", "px RMS", "px max", "max tilt [deg]", "fov"), body) + provenance(r))


@block("results-marker", RESULTS)
def results_marker(R):
    r = R["results-marker"]
    rows = r["figures"]["rows"]
    cols = ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "losses")
    body = [(x["label"],) + tuple(fmt(x["metrics"].get(c)) for c in cols) for x in rows]
    graph = [x for x in rows if "graph" in x["label"]]
    ok = all(x["metrics"]["fov_fraction"] == 1 for x in graph)
    return (table(("run",) + cols, body)
            + f"\nIssue 24's target for the marker through the graph (paper-4.2 and u-turns, fov 1.0): {met(ok)}.\n"
            + provenance(r))


@block("results-library", RESULTS)
def results_library(R):
    r = R["results-library"]
    rg = R.get("results-library-graph")
    f = r["figures"]
    rows = f["rows"] + (rg["figures"]["rows"] if rg else [])
    m = by_label(rows)

    def g(name, kind="--render"):
        return m[f"{name}, improved, {kind}"]

    lines = []
    four = [n for n in ("u-turns", "slalom", "gusty", "latency") if n in f["library"]]
    ok4 = all(g(n)["fov_fraction"] == 1 and g(n)["pixel_rms_px"] <= 10 and not g(n)["losses"] for n in four)
    lines.append(f"* {', '.join(f'`{n}`' for n in four)}: fov_fraction 1.0 and px RMS ≤ 10, no loss — {met(ok4)} (render: "
                 + ", ".join(f"{fmt(g(n)['pixel_rms_px'])} px" for n in four) + ").")
    sg = g("stop-and-go")
    lines.append(f"* `stop-and-go`: fov_fraction {fmt(sg['fov_fraction'])}, {fmt(sg['losses'])} losses; px RMS "
                 f"{fmt(sg['pixel_rms_px'])} px (render; target ≤ 10: {met(sg['pixel_rms_px'] <= 10)}). Without the 3 s after "
                 f"the unphysical step at t = {f['stop_and_go_step_t_s']:.3f} s the projection run is at "
                 f"{fmt(f['stop_and_go_without_step_rms_px'])} px RMS.")
    for n in ("occlusion", "frame-drops"):
        x = g(n)
        lines.append(f"* `{n}`: tracking again ≤ 1.0 s after P is visible again and px RMS ≤ 10 over the visible frames — "
                     f"{met((x['reacquire_s_max'] or 0) <= 1.0 and x['pixel_rms_px'] <= 10)}: {fmt(x['pixel_rms_px'])} px, "
                     f"{fmt(x['losses'])} losses, re-acquired after at most {fmt(x['reacquire_s_max'])} s (render).")
    imp = [m[k] for k in m if ", improved," in k and "graph" not in k]
    lines.append(f"* Every scenario, improved: max tilt at most {fmt(max(x['max_tilt_deg'] for x in imp))}°, altitude at least "
                 f"{fmt(min(x['min_altitude_m'] for x in imp))} m, rotor saturation at most "
                 f"{pct(max(x['rotor_saturation_fraction'] or 0 for x in imp), 2)} of the steps.")
    pap = {k.split(",")[0]: m[k] for k in m if ", paper," in k}
    lost = [n for n, x in pap.items() if x["fov_fraction"] < 1]
    lines.append(f"* paper mode (the paper as published) on the same cars loses P in {len(lost)} of {len(pap)} scenarios ("
                 + ", ".join(f"{n} fov {fmt(pap[n]['fov_fraction'])}" for n in lost) + ").")
    if rg:
        parts, within = [], 0
        for x in rg["figures"]["rows"]:
            gpx, rpx = x["metrics"]["pixel_rms_px"], g(x["scenario"])["pixel_rms_px"]
            close = abs(gpx - rpx) <= 0.1 * rpx
            within += close
            parts.append(f"{x['scenario']} {fmt(gpx)} px (in-process --render {fmt(rpx)} px, {'within' if close else 'not within'} "
                         f"10 %), fov {fmt(x['metrics']['fov_fraction'])}")
        lines.append(f"* Through the graph (lockstep, bag; {within} of {len(parts)} within 10 % of the in-process --render run): "
                     + "; ".join(parts) + ".")
    return (rows_table(rows, LCOLS) + "\n**Against the targets.**\n\n" + "\n".join(lines) + "\n"
            + provenance(r, *([rg] if rg else [])))


@block("results-hoods", RESULTS)
def results_hoods(R):
    r = R["results-hoods"]
    f = r["figures"]
    s = f["scenarios"]
    clear = [n for n in s if n != "occlusion"]
    return (f"The ratio of the detected blob area to the hood's expected image area (fx fy A / Z², pixel noise "
            f"{f['noise_sigma']:g}): " + "; ".join(
                f"{n} ({s[n]['duration_s']:g} s, {s[n]['frames']} frames) min {s[n]['min']:.3f}, median {s[n]['median']:.3f}"
                for n in clear)
            + f" (above 1: anti-aliased edges); under the occluders of `occlusion` it falls to {s['occlusion']['min']:.2f}. "
              f"improved refuses detections below {f['min_area_ratio']:g} (`MIN_AREA_RATIO`): a partly covered hood biases the "
              "centroid, and a biased detection decelerates the constant-acceleration filter.\n" + provenance(r))


@block("results-models", RESULTS)
def results_models(R):
    r = R["results-models"]
    f = r["figures"]
    head = ("scenario", "model") + tuple(f"{h:g} s p50 / p95" for h in f["horizons_s"])
    rows = [(x["scenario"], x["model"]) + tuple(f"{a:.3f} / {b:.3f}" for a, b in zip(x["p50"], x["p95"])) for x in f["rows"]]
    return (f"P sampled at {f['rate_hz']:g} Hz with {1000 * f['noise_m']:g} mm of Gaussian noise; prediction error of P [m] "
            "from what the estimator has seen so far, p50 / p95.\n\n" + table(head, rows) + provenance(r))


# ==================================================================================================
# README.md
# ==================================================================================================
README = "README.md"


def _minutes(s: float) -> str:
    """'about N minutes' for a duration in seconds (to the half minute; seconds under 90 s)."""
    if s < 90:
        return f"about {s:.0f} s"
    m = round(s / 30) / 2
    return f"about {m:g} minutes"


def summary_excerpt(summary: dict, targets) -> str:
    """The lines of run_graph's end-of-run summary (flatservo_experiments.summary.format_summary, the code that
    prints it) that the README shows: the headline and verdict, the first tracking lines, the timing."""
    from flatservo_experiments.summary import format_summary

    lines = format_summary(summary, tuple(tuple(t) for t in targets), diagnostics=False).splitlines()
    out, group = [], None
    shown = {"tracking:": 2, "timing:": 2}
    for ln in lines:
        if not ln.startswith(" "):
            group = ln if ln.endswith(":") else None
            if group is None:
                out.append(ln)
            elif group in shown:
                out.append(ln)
            continue
        if group is None:
            out.append(ln)
        elif group in shown:
            if shown[group] > 0:
                out.append(ln)
            elif shown[group] == 0:
                out.append("  ...")
            shown[group] -= 1
    return "\n".join(out)


@block("readme-default-run", README)
def readme_default_run(R):
    r, core, tests = R["results-default-run"], R["bench-core"], R.get("bench-tests")
    f = r["figures"]
    s = f["summary"]
    setup = f" (plus {_minutes(tests['figures']['setup_s'])} for the first set-up)" if tests else ""
    images = ("mostly the JPEG images; `--record-raw` adds the raw ones" if "/camera/image_raw/compressed" in s.get("topic_counts", {})
              else "the raw images")
    return ("What you will see at the end of the default run (the excerpt below is rendered from a real one, with the code that "
            "prints it; the full key set goes to `--summary-json FILE`):\n\n```text\n"
            + summary_excerpt(s, f["targets"]) + "\nbag: runs/<time>/bag\n```\n\n"
            + f"It takes {_minutes(f['command_wall_s'])} on 2 cores{setup}; the bag ({_size(f['bag_bytes'])} for "
              f"the 200 s, {images}), the nodes' logs and status files "
              f"are in `runs/<time>/` (`--plots DIR` adds the "
              f"paper-style figures). `python3 scripts/simulate.py` gives the same summary in-process in "
              f"{_minutes(core['figures']['runs']['improved']['wall_s'])}.\n" + _compile_note(core)
            + provenance(r, core, *([tests] if tests else [])))


def _compile_note(core) -> str:
    fc = core["figures"].get("first_compile")
    if not fc:
        return ""
    return (f"\nThe first run of a checkout also compiles the core's kernels (numba, `flatservo_common/jit.py`): about "
            f"{fc['extra_s']:g} s once, then they load from `~/.cache/flatservo/numba` (a changed kernel module compiles "
            "again).\n")


@block("readme-tests", README)
def readme_tests(R):
    r = R["bench-tests"]
    f = r["figures"]
    fast, full = f["fast"], f["all"]
    return (f"`python3 scripts/test.py -m \"not slow\"` runs the fast tier alone ({fast['tests']} tests, "
            f"{_minutes(fast['pytest_s'])} of pytest, of which {fast['fuzz_s']:g} s are the safety fuzz test); the slow tier "
            "(node, graph, replay and bag processes, the scenario library in-process and through the graph) brings the "
            f"whole suite to {full['tests']} tests in {_minutes(full['pytest_s'])} of pytest on 2 cores "
            f"({_minutes(full['wall_s'])} for the command; the first command on a fresh clone also spends "
            f"{_minutes(f['setup_s'])} creating `.venv`). CI (`.ci/run`) runs exactly `python3 scripts/test.py`. It runs in two "
            "passes: the tests side by side on one pytest-xdist worker per core (each has its own ROS domain), then the ones "
            "marked `serial` alone (realtime flights, rates measured against the controller's: pytest.ini).\n"
            + provenance(r))


@block("readme-golden", README)
def readme_golden(R):
    """The golden bags' sizes, from the committed files themselves (their metadata.yaml is their record)."""
    golden = R.root / "tests" / "data" / "golden"
    sizes = {d.name: sum(f.stat().st_size for f in d.iterdir()) for d in sorted(golden.iterdir()) if d.is_dir()}
    return ("CI replays the golden bags in `tests/data/golden/` (" + ", ".join(f"`{n}` {b / 1e6:.1f} MB" for n, b in sizes.items())
            + "; a 6 s paper-4.2-like flight with 3 m/s wind, `improved` with 30 camera frames, and `paper`) into freshly "
              "started nodes (`tests/test_replay.py`): the detector must reproduce the recorded detections within 1e-6 px, "
              "ibvs + controller the recorded references and commands within 1e-7 (relative above 1: the last bits of a "
              "floating-point result differ between CPUs, and the bags were recorded on another one). A change that is *meant* to change "
              "behaviour regenerates them with `python3 scripts/make_golden_bags.py` (the command and commit that made a bag "
              "are in its `metadata.yaml` custom_data).\n")


@block("readme-video", README)
def readme_video(R):
    r = R["bench-video"]
    v = r["figures"]["videos"]
    return ("```bash\npython3 scripts/bag.py video runs/<time>/bag --out run.webm     # the chase: camera view + map + strip "
            "(VP9, plays in browsers)\npython3 scripts/bag.py video runs/<time>/bag --out run.mp4      # mp4v: VLC, most "
            "players; not every browser\npython3 scripts/run_graph.py --duration 60 --video run.webm     # the same at the end "
            f"of a run\n```\n\nWriting mp4 is {v['.mp4']['fps'] / v['.webm']['fps']:.0f}x faster than webm "
            f"({v['.mp4']['fps']:g} against {v['.webm']['fps']:g} frames per second).\n" + provenance(r))


# ---- sweeps (records written by `sweep.py ... --record NAME`) -------------------------------------
def _sweep_row(sel) -> tuple:
    """runs, success [Wilson 95 %], fov mean, px RMS p50 / p90 / max, tilt p90, rotor saturation max of a set of runs."""
    from flatservo_experiments.sweep_report import rate_text, summarise

    s = summarise(sel)
    sat = [r.get("rotor_saturation_fraction") for r in sel if r.get("rotor_saturation_fraction") is not None]
    return (s["runs"], rate_text(s), fmt(s["fov_mean"]), fmt(s["px_p50"]), fmt(s["px_p90"]), fmt(s["px_max"]), fmt(s["tilt_p90"]),
            pct(max(sat), 2) if sat else "–")


SWEEP_HEAD = ("runs", "success [Wilson 95 %]", "fov mean", "px RMS p50", "p90", "max", "tilt p90 [deg]", "rotor sat. max")


def _bins(rows, key, edges):
    for lo, hi in zip(edges[:-1], edges[1:]):
        last = hi == edges[-1]
        yield f"{lo:g}-{hi:g}", [r for r in rows if r.get(key) is not None and lo <= r[key] and (r[key] < hi or (last and r[key] <= hi))]


def sweep_by_wind(rec, edges=(0, 2, 4, 6, 8, 10)) -> str:
    f = rec["figures"]
    rows = f["rows"]
    out = []
    for c in f["spec"]["controllers"]:
        sel = [r for r in rows if r["controller"] == c]
        out += [(c, lab) + _sweep_row(b) for lab, b in _bins(sel, "wind", list(edges)) if b]
    overall = [(c, "all") + _sweep_row([r for r in rows if r["controller"] == c]) for c in f["spec"]["controllers"]]
    return table(("controller", "wind [m/s]") + SWEEP_HEAD, out) + "\n" + table(("controller", "wind [m/s]") + SWEEP_HEAD, overall)


def sweep_by_cells(rec, keys) -> str:
    f = rec["figures"]
    rows = f["rows"]
    cells = {}
    for r in rows:
        cells.setdefault((r["controller"],) + tuple(r.get(k) for k in keys), []).append(r)
    order = sorted(cells.items(), key=lambda kv: tuple((x if x is not None else -1) for x in kv[0]))
    out = [tuple(fmt(x) if not isinstance(x, str) else x for x in key) + _sweep_row(v) for key, v in order]
    return table(("controller",) + tuple(keys) + SWEEP_HEAD, out)


def sweep_library_table(rec) -> str:
    f = rec["figures"]
    rows = sorted(f["rows"], key=lambda r: (r["scenario"], r["controller"]))
    return table(("scenario", "controller", "success", "fov", "px RMS", "px max", "max tilt [deg]", "min alt [m]", "losses", "rotor sat."),
                 [(r["scenario"], r["controller"], "yes" if r.get("success") else "no", fmt(r.get("fov_fraction")),
                   fmt(r.get("pixel_rms_px")), fmt(r.get("pixel_max_px")), fmt(r.get("max_tilt_deg")), fmt(r.get("min_altitude_m")),
                   fmt(r.get("losses")), pct(r.get("rotor_saturation_fraction"), 2)) for r in rows])


def _cmd_line(rec) -> str:
    return f"`{rec['command']}`"


def _violations(r) -> list[str]:
    """A run's SAFETY_ENVELOPE violations as short texts (its figures to 3 digits)."""
    import re

    v = r.get("safety_violations")
    items = ([x for x in v.split(";") if x.strip()] if v else []) if isinstance(v, str) else list(v or [])
    return [re.sub(r"\d+\.\d{4,}", lambda m: fmt(float(m.group(0))), x.strip()) for x in items]


@block("sweep-compare-library", RESULTS)
def sweep_compare_library(R):
    """The library, one run per scenario and controller, against the library rule (docs/decisions.md): improved px RMS <= classic's
    (or both <= 0.1 px), fov 1.0, inside the envelope; stop-and-go <= 10 px."""
    rec = R["sweep-compare-library"]
    rows = rec["figures"]["rows"]
    by = {(r["scenario"], r["controller"]): r for r in rows}
    verdicts, wins = [], 0
    scen = [s for s in rec["figures"]["spec"]["scenarios"] if (s, "improved") in by and (s, "classic") in by]
    for s in scen:
        i, c = by[(s, "improved")], by[(s, "classic")]
        pi, pc = i.get("pixel_rms_px"), c.get("pixel_rms_px")
        c_ok = bool(c.get("success"))
        tighter = pi is not None and (pc is None or not math.isfinite(pc) or pi <= pc or (pi <= 0.1 and pc <= 0.1))
        ok = tighter and i.get("fov_fraction") == 1 and not _violations(i) and bool(i.get("success"))
        if s == "stop-and-go":
            ok = ok and pi <= 10
        wins += ok
        extra = "" if c_ok else " (classic itself unsuccessful: " + (", ".join(_violations(c)) or f"fov {fmt(c.get('fov_fraction'))}") + ")"
        verdicts.append((s, fmt(pi), fmt(pc), fmt(i.get("fov_fraction")), fmt(i.get("max_tilt_deg")),
                         pct(i.get("rotor_saturation_fraction"), 2), met(ok) + extra))
    head = ("scenario", "improved px RMS", "classic px RMS", "improved fov", "improved max tilt [deg]", "improved rotor sat.",
            "rule (improved ≤ classic or both ≤ 0.1 px; fov 1; envelope; stop-and-go ≤ 10 px)")
    return (f"{_cmd_line(rec)}\n\n" + sweep_library_table(rec) + "\n**Against the library rule** (docs/decisions.md) "
            f"({wins} of {len(scen)} scenarios met):\n\n" + table(head, verdicts)
            + "\n![pixel RMS and tilt per run](sweeps/compare-library/distributions.png)\n" + provenance(rec))


@block("results-px-time", RESULTS)
def results_px_time(R):
    rec = R["results-px-time"]
    runs = rec["figures"]["runs"]
    parts = "; ".join(f"{k.replace('/', ' ')} {fmt(v['pixel_rms_px'])} px RMS (max {fmt(v['pixel_max_px'])})" for k, v in runs.items())
    return ("Image error against time, improved and classic side by side, on the two scenarios where the classic cascade "
            f"used to win (the sweep's runs redone in-process with its seeds): {parts}.\n\n"
            "![pixel error vs time, improved and classic, slalom and stop-and-go](sweeps/compare-library/px_vs_time.png)\n"
            + provenance(rec))


@block("sweep-compare-wind", RESULTS)
def sweep_compare_wind(R):
    rec = R["sweep-compare-wind"]
    return (f"{_cmd_line(rec)} (wind uniform 0–10 m/s with gusts; each run's wind and gusts are the same for both "
            "controllers).\n\n" + sweep_by_wind(rec) + "\n![success rate and median pixel RMS vs wind](sweeps/compare-wind/by_wind.png)\n"
            + provenance(rec))


@block("sweep-compare-latency-noise", RESULTS)
def sweep_compare_latency_noise(R):
    rec = R["sweep-compare-latency-noise"]
    rows = [r for r in rec["figures"]["rows"] if r["controller"] == "improved"]
    verdict = []
    for noise, bound in ((1.0, 2.0), (3.0, 5.0)):
        sel = [r for r in rows if r.get("pixel_noise") == noise]
        if sel:
            worst = max(r.get("pixel_rms_px") or math.inf for r in sel)
            ok = worst <= bound and all(r.get("success") for r in sel)
            verdict.append(f"at {fmt(noise)} px of noise px RMS ≤ {fmt(bound)} in all {len(sel)} runs, every latency, inside the envelope: "
                           f"{met(ok)} (worst run {fmt(worst)} px)")
    return (f"{_cmd_line(rec)} (pixel noise: Gaussian, per frame, on the measured image point).\n\n"
            + sweep_by_cells(rec, ("latency_steps", "pixel_noise"))
            + ("\n**Against the noise target** (docs/decisions.md, *The library rule*), improved: " + "; ".join(verdict) + ".\n"
               if verdict else "")
            + "\n![success rate and pixel RMS vs pixel noise](sweeps/compare-latency-noise/by_pixel_noise.png)\n" + provenance(rec))


def _wind_mc(rec, report: str, bins: int) -> str:
    """A wind Monte Carlo's block: runs, speeds and seeds, the by-wind table in `bins` bands, the unsuccessful runs."""
    rows = rec["figures"]["rows"]
    bad = [r for r in rows if not r.get("success")]
    spec = rec["figures"]["spec"]
    ax = spec["axes"].get("wind")
    if isinstance(ax, dict) and "values" in ax:
        winds = sorted(ax["values"])
    else:
        winds = sorted({r["wind"] for r in rows if r.get("wind") is not None})
    lo, hi = winds[0], winds[-1]
    text = (f"{_cmd_line(rec)}: {len(rows)} runs, {len(winds)} wind speeds from {fmt(lo)} to {fmt(hi)} m/s × {spec['runs']} "
            "seed(s) each.\n\n" + sweep_by_wind(rec, edges=tuple(lo + (hi - lo) * k / bins for k in range(bins + 1))))
    if bad:
        winds = [r["wind"] for r in bad if r.get("wind") is not None]
        tilts = [r["max_tilt_deg"] for r in bad if r.get("max_tilt_deg") is not None]
        lost = sum(1 for r in bad if _lost(r))
        text += (f"\n{len(bad)} of {len(rows)} runs unsuccessful (wind {fmt(min(winds))}–{fmt(max(winds))} m/s, max tilt "
                 f"{fmt(min(tilts)) if tilts else '-'}–{fmt(max(tilts)) if tilts else '-'}°; {lost} of them lost P).\n")
    else:
        text += f"\nAll {len(rows)} runs successful (P in the image on every frame, inside the envelope).\n"
    return (text + f"\n![success rate and pixel RMS vs wind](sweeps/{report}/by_wind.png)\n"
            f"![pixel RMS and max tilt over the runs](sweeps/{report}/distributions.png)\n" + provenance(rec))


@block("sweep-wind-mc-strong", RESULTS)
def sweep_wind_mc_strong(R):
    return _wind_mc(R["sweep-wind-mc-strong"], "wind-mc-strong", 4)


@block("sweep-wind-mc", RESULTS)
def sweep_wind_mc(R):
    from flatservo_experiments.sweep_report import rate_text, summarise

    rec = R["sweep-wind-mc"]
    rows = rec["figures"]["rows"]
    ok = sum(1 for r in rows if r.get("success"))
    fov_all = all(r.get("fov_fraction") == 1 for r in rows)
    verdict = (f"**Against the wind target** (docs/decisions.md, *The library rule*) (at least 99.9 % of the 1,000 runs "
               f"successful, i.e. at most one outside "
               f"the envelope, and fov 1.0 in all): {ok} of {len(rows)} successful, {rate_text(summarise(rows))} (Wilson 95 %); "
               f"fov 1.0 in {sum(1 for r in rows if r.get('fov_fraction') == 1)} of {len(rows)}: "
               f"{met(len(rows) >= 1000 and len(rows) - ok <= len(rows) // 1000 and fov_all)}.\n\n")
    return verdict + _wind_mc(rec, "wind-mc", 5)


def _ratio(x: float) -> str:
    return f"{x:.0f}x" if x >= 100 else f"{x:.3g}x"


@block("sweep-claim", RESULTS)
def sweep_claim(R):
    """What the sweeps say about the paper's claim, each statement computed from the records."""
    lib, wind, ln = R["sweep-compare-library"], R["sweep-compare-wind"], R["sweep-compare-latency-noise"]
    from flatservo_experiments.sweep_report import summarise

    rows = lib["figures"]["rows"]
    by = {(r["scenario"], r["controller"]): r for r in rows}
    scen = [s for s in lib["figures"]["spec"]["scenarios"] if (s, "improved") in by and (s, "classic") in by]
    def px(s, c):
        return by[(s, c)].get("pixel_rms_px") or math.inf

    tighter = [s for s in scen if px(s, "improved") <= px(s, "classic")]
    c_out = [s for s in scen if not by[(s, "classic")].get("success")]
    p_lost = [s for s in scen if (s, "paper") in by and by[(s, "paper")].get("fov_fraction") != 1]
    lines = [f"* **Noise-free manoeuvres (library, one run each):** improved tracks tighter than classic on {len(tighter)} of "
             f"{len(scen)} scenarios; classic is itself unsuccessful (out of the envelope or lost P) on "
             f"{len(c_out)} ({', '.join(c_out) or 'none'}). Ratios classic/improved px RMS: " + ", ".join(
                 f"{s} {_ratio(by[(s, 'classic')]['pixel_rms_px'] / by[(s, 'improved')]['pixel_rms_px'])}" for s in scen
                 if by[(s, "improved")].get("pixel_rms_px") and by[(s, "classic")].get("pixel_rms_px")) + "."]
    wr = wind["figures"]["rows"]
    sw = {c: summarise([r for r in wr if r["controller"] == c]) for c in wind["figures"]["spec"]["controllers"]}
    lines.append("* **Wind (paired runs, 0–10 m/s):** " + "; ".join(
        f"{c} median {fmt(s['px_p50'])} px RMS, success {pct(s['success_rate'])}" for c, s in sw.items()) + ".")
    cells = {}
    for r in ln["figures"]["rows"]:
        cells.setdefault((r["controller"], r.get("pixel_noise")), []).append(r)
    parts = []
    for (c, noise), sel in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0)):
        s = summarise(sel)
        parts.append(f"{c} at {fmt(noise)} px: success {pct(s['success_rate'])}, px RMS p50 {fmt(s['px_p50'])}, max {fmt(s['px_max'])}")
    lines.append("* **Pixel noise (all latencies, wind 0–5 m/s):** " + "; ".join(parts) + ".")
    lines.append(f"* The paper's own controller (`paper`) loses P in {len(p_lost)} of {len(scen)} library scenarios "
                 f"({', '.join(p_lost) or 'none'}).")
    return "\n".join(lines) + "\n" + provenance(lib, wind, ln)


# ---- look-alike cars (docs/decisions.md) -------------------------------------------------------------------
_ID_COLS = ("fov_fraction", "pixel_rms_px", "wrong_target_frames", "id_switches", "ambiguous_s", "lock_coasting_s", "losses",
            "max_tilt_deg")


@block("results-lookalikes", RESULTS)
def results_lookalikes(R):
    r = R["results-lookalikes"]
    rows = r["figures"]["rows"]
    body = [(x["scenario"], x["identity"], x["measurement"]) + tuple(fmt(x["metrics"].get(c)) for c in _ID_COLS)
            + (fmt(x["metrics"].get("success")),) for x in rows]
    lock = [x for x in rows if x["identity"] == "lock"]
    ok = all(x["metrics"]["success"] and x["metrics"]["wrong_target_frames"] == 0 for x in lock)
    rivals = [x for x in rows if x["identity"] != "lock"]
    beaten = sorted({x["scenario"] for x in rivals if x["metrics"]["wrong_target_frames"]})
    return ("In-process, seed 0, each scenario's own duration (`projection`: the exact projection of every car's P; "
            "`rendered`: the renderer and the detector's blobs):\n\n"
            + table(("scenario", "selector", "images") + _ID_COLS + ("success",), body)
            + f"\nIssue 24's target (success, `wrong_target_frames` = 0, in all five with `--render`): {met(ok)}. "
            f"The rivals took a look-alike in {len(beaten)} of {len(LOOKALIKE_NAMES)} scenarios ({', '.join(beaten) or 'none'}); "
            "the lock in none.\n\n"
            f"![crossing: the answered point vs the true image points]({r['figures']['figure'].replace('docs/', '')})\n"
            + _lock_limits(r["figures"].get("limits") or []) + provenance(r))


def _lock_limits(limits) -> str:
    """The lock (the default) on every single-car hood scenario against the one-car detector (make_results.py
    section_lookalikes: 'single' and 'lock' per scenario)."""
    if not limits or "lock" not in limits[0]:
        return ""

    def worse(x):
        a, b = x["single"], x["lock"]
        return b["fov_fraction"] < a["fov_fraction"] or b["pixel_rms_px"] > 1.1 * a["pixel_rms_px"] + 0.05

    body = [(x["scenario"], fmt(x["duration_s"]), fmt(x["single"]["fov_fraction"]), fmt(x["lock"]["fov_fraction"]),
             fmt(x["single"]["pixel_rms_px"]), fmt(x["lock"]["pixel_rms_px"]), fmt(x["lock"]["losses"]),
             fmt(x.get("continued", 0)), "worse" if worse(x) else "") for x in limits]
    bad = [x["scenario"] for x in limits if worse(x)]
    return ("\n**The lock on single-car scenarios** — every single-car hood scenario of the library, rendered, seed 0, "
            "with the one-car detector (`--identity single`: the largest blob, the default before issue 33) and with the "
            "lock (`lock`, the default of the simulator, run_graph and the detector node, look-alikes in view or not). "
            "Worse: a lower fov, or a px RMS more than 10 % (+0.05 px) higher:\n\n"
            + table(("scenario", "duration [s]", "fov single", "fov lock", "px RMS single", "px RMS lock", "losses (lock)",
                     "continued frames", ""), body)
            + "\nThe lock's constant-velocity gate (3.5 σ of about 1 px) does not follow an image point whose velocity "
            "jumps — eq. 38's step start moves the hood 10 px a frame at once; the lock then keeps the blob that continues "
            "the target's own blob of the last frame (the only one within the coasting gate's radius of it, nothing else "
            "near, hood-shaped: `TargetLock._continued`, counted above), which before this rule it coasted past and lost "
            "(paper-4.2: fov 0.35). "
            + (f"**Worse with the lock: {', '.join(bad)}.**\n" if bad else "No scenario is worse with the lock.\n"))


LOOKALIKE_NAMES = ("parallel-lanes", "overtake", "crossing", "convoy", "bridge-swap")


@block("results-lookalikes-graph", RESULTS)
def results_lookalikes_graph(R):
    r = R["results-lookalikes-graph"]
    rows = r["figures"]["rows"]
    body = [(x["label"],) + tuple(fmt(x["metrics"].get(c)) for c in _ID_COLS) for x in rows]
    graph = [x for x in rows if "graph" in x["label"]]
    ok = all(x["metrics"]["wrong_target_frames"] == 0 and x["metrics"]["fov_fraction"] == 1 and x["metrics"].get("bag_complete")
             for x in graph)
    return (table(("run",) + _ID_COLS, body)
            + f"\nIssue 24's target through the graph (two scenarios: no frame on a look-alike, fov 1.0, the bag complete): "
            f"{met(ok)}.\n\nA frame of the convoy's video (`{r['figures']['frame_command'].partition(' (')[0]}`, the middle "
            "frame), at the first lane change: the "
            "camera view with the detection (green) among the three identical hoods, the map with the look-alikes in grey.\n\n"
            f"![convoy: a video frame]({r['figures']['frame'].replace('docs/', '')})\n" + provenance(r))


@block("sweep-lookalikes", RESULTS)
def sweep_lookalikes(R):
    from flatservo_experiments.sweep_report import identity_table, rate_text, summarise

    rec = R["sweep-lookalikes"]
    rows = rec["figures"]["rows"]
    spec = rec["figures"]["spec"]
    clean = sum(1 for r in rows if r.get("wrong_target_frames") == 0)
    ok = len(rows) >= 200 and clean == len(rows)
    axes = ", ".join(f"{k} {v['uniform'][0]:g}..{v['uniform'][1]:g}" if "uniform" in v else f"{k} {v}" for k, v in spec["axes"].items())
    return (f"{_cmd_line(rec)}: {len(rows)} runs, {'rendered images and the detector' if spec.get('render') else 'exact projection'}, "
            f"each with its own seed and uniform samples of {axes}. Success (all criteria): {rate_text(summarise(rows))} "
            "(Wilson 95 %).\n\n" + "\n".join(identity_table(rows, spec["scenarios"], spec["controllers"])[3:])
            + f"\n\nIssue 24's target (≥ 200 runs, `wrong_target_frames` = 0 in every one): {clean} of {len(rows)}: {met(ok)}.\n\n"
            "![success rate and pixel RMS vs the look-alikes' speed factor](sweeps/lookalikes/by_traffic_speed.png)\n"
            + provenance(rec))


@block("bench-hosts", BENCH)
def bench_hosts(R):
    r = R["bench-hosts"]
    f = r["figures"]
    body = []
    for label, x in f["runs"].items():
        imgs = x.get("link_images_received") or {}
        img = next(iter(imgs.values()), None)
        bps = x.get("link_bytes_per_s") or {}
        gaps = x.get("bag_gaps") or {}
        body.append((label, fmt(x["deadline_misses"]), f"{100 * x['deadline_misses'] / x['steps']:.2f} %" if x.get("steps") else "-",
                     fmt(x["pixel_rms_px"]), fmt(x["fov_fraction"]), fmt(x["bag_complete"]),
                     f"{img[0]} of {img[1]}" if img else "-",
                     "; ".join(f"{t} {a:g}–{b:g} s" for t, g in gaps.items() for a, b in g) or "none",
                     f"{bps['ground'] / 1e6:.2f}" if bps else "-"))
    return (f"paper-4.2, realtime, {f['duration_s']} s per run (`run_graph.py --realtime [--hosts onboard,ground ...]`); the "
            "ground's bag: every state topic checked against what its publisher sent (complete: yes/no), the images "
            "best effort to the ground at 5 Hz (received of sent), and the gaps in its stamps:\n\n"
            + table(("run", "deadline misses", "of the steps", "px RMS", "fov", "ground bag complete", "images to the ground",
                     "gaps in the ground's bag", "link MB/s to the ground"), body) + provenance(r))


@block("bench-command", BENCH)
def bench_command(R):
    r = R["bench-command"]
    f = r["figures"]
    ps = f["per_sample"]
    med = lambda rows, k: statistics.median(x[k] for x in rows if x.get(k) is not None)  # noqa: E731
    runs = f["runs"]
    lines = [(f"per sample ({ps['samples']} in a row)", f"{fmt(ps['encode_unsigned_us'])} + {fmt(ps['decode_unsigned_us'])} µs "
              f"({ps['message_bytes_unsigned']} B)", f"{fmt(ps['sign_encode_us'])} + {fmt(ps['decode_verify_us'])} µs "
              f"({ps['message_bytes_signed']} B)", "encode + decode (controller + plant)")]
    for what, key in (("lockstep step round trip, median [ms]", "round_trip_ms_median"),
                      ("lockstep step round trip, p90 [ms]", "round_trip_ms_p90"),
                      ("lockstep flight wall time [s]", "flight_wall_s"),
                      ("lockstep CPU of every process [s]", "cpu_s_graph")):
        lines.append((what, fmt(med(runs["before lockstep"], key)), fmt(med(runs["after lockstep"], key)), "median of the runs"))
    for what, key in (("realtime end-to-end latency, median [ms]", "latency_ms_median"),
                      ("realtime end-to-end latency, p99 [ms]", "latency_ms_p99"),
                      ("realtime deadline misses (of 12,000 steps)", "deadline_misses")):
        lines.append((what, fmt(med(runs["before realtime"], key)), fmt(med(runs["after realtime"], key)), "median of the runs"))
    n, nr = len(runs["after lockstep"]), len(runs["after realtime"])
    return (f"paper-4.2, 60 s, {n} lockstep and {nr} realtime runs each of {f['against']} (before: no tags) and this commit "
            "(after), side by side in one sitting, in ABBA order (this machine slows down over a sitting):\n\n"
            + table(("", f"before ({f['against']})", "after (signed commands)", ""), lines)
            + provenance(r))


@block("readme-hosts", "README.md")
def readme_hosts(R):
    r = R["bench-hosts"]
    runs = r["figures"]["runs"]
    parts = []
    for label, x in runs.items():
        img = next(iter((x.get("link_images_received") or {}).values()), None)
        bps = (x.get("link_bytes_per_s") or {}).get("ground")
        parts.append(f"{label}: {x['deadline_misses']} deadline misses of {x['steps']} steps, {fmt(x['pixel_rms_px'])} px RMS, fov "
                     f"{fmt(x['fov_fraction'])}" + (f", ground bag complete {fmt(x['bag_complete'])}" if bps else "")
                     + (f", {img[0]} of {img[1]} images" if img else "") + (f", {bps / 1e6:.2f} MB/s over the link" if bps else ""))
    return "- " + "\n- ".join(parts) + "\n" + provenance(r)


# ---- generated worlds (docs/decisions.md) ----------------------------------------------------------------
CONVENTIONS = "docs/conventions.md"
PLACEMENT.setdefault(CONVENTIONS, [])


@block("conventions-worlds", CONVENTIONS)
def conventions_worlds(R):
    """The generator's knobs per difficulty, from the code (flatservo_common.world.generate.DIFFICULTIES)."""
    from flatservo_common.world.generate import OCCLUDER_SIZES, knobs_table

    rows = knobs_table()
    names = [k for k in rows[0] if k not in ("difficulty", "manoeuvres")]
    unit = {"duration": "s", "v_max": "m/s", "v_min": "m/s", "accel": "m/s²", "brake_hard": "m/s²", "jerk": "m/s³",
            "lat_max": "m/s²", "yaw_acc": "rad/s²", "angle_max_deg": "deg", "wind_max": "m/s", "noise_px_max": "px",
            "altitude": "m", "altitude_amp_max": "m"}
    body = [(f"`{n}`" + (f" [{unit[n]}]" if n in unit else ""),) + tuple(
        "–".join(fmt(x) for x in r[n]) if isinstance(r[n], (list, tuple)) else fmt(r[n]) for r in rows) for n in names]
    body.append(("manoeuvres (weight)",) + tuple(", ".join(f"{m} ({w})" for m, w in r["manoeuvres"]) for r in rows))
    occ = "; ".join(f"{k}: length {fmt(a[0])}–{fmt(a[1])} m, width {fmt(b[0])}–{fmt(b[1])} m, height {fmt(c[0])}–{fmt(c[1])} m"
                    for k, (a, b, c) in OCCLUDER_SIZES.items())
    return (table(("knob",) + tuple(r["difficulty"] for r in rows), body)
            + f"\nOccluders (every difficulty, heights also ≤ the lowest altitude setpoint − 1.5 m): {occ}.\n"
            "\n*Rendered from `flatservo_common/world/generate.py` (`DIFFICULTIES`, `OCCLUDER_SIZES`) by "
            "`python3 scripts/make_results.py --render`.*\n")


def _world_failure(r) -> str:
    why = []
    if r.get("status") != "ok":
        return "run failed"
    if _lost(r):
        parts = []
        if (r.get("lost_while_visible_s") or 0) > 0:
            parts.append(f"{fmt(r['lost_while_visible_s'])} s out of the image while not under an occluder")
        if r.get("late_reacquisitions"):
            parts.append(f"{r['late_reacquisitions']} occlusion(s) not re-acquired within 2 s")
        parts.append(f"fov {fmt(r.get('fov_fraction'))}, {fmt(r.get('time_lost_s'))} s not tracking")
        why.append(f"P lost ({'; '.join(parts)})")
    if r.get("wrong_target_frames"):
        why.append(f"wrong target ({r['wrong_target_frames']} frames)")
    why += [f"envelope: {v}" for v in _violations(r)]
    return "; ".join(why) or "-"


def _lost(r) -> bool:
    """Did the run lose P by the success rule it was judged with (evaluation.lost_view)?"""
    from flatservo_experiments.evaluation import lost_view

    return lost_view(r)


def _strict_rate(rows) -> str:
    from flatservo_experiments.sweep_report import wilson

    k = sum(1 for r in rows if r.get("status") == "ok" and r.get("fov_fraction") == 1 and not r.get("wrong_target_frames")
            and not r.get("safety_violations"))
    lo, hi = wilson(k, len(rows))
    return f"{100 * k / len(rows):.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _worlds_set(rec, label: str) -> tuple:
    from flatservo_experiments.sweep_report import rate_text, summarise

    rows = rec["figures"]["rows"]
    seeds = sorted(int(r["scenario"].rsplit(":", 1)[1]) for r in rows)
    s = summarise(rows)
    bad = [r for r in rows if not r.get("success")]
    lost = sum(1 for r in bad if _lost(r))
    wrong = sum(1 for r in bad if r.get("wrong_target_frames"))
    env = sum(1 for r in bad if _violations(r))
    ok_px = [r["pixel_rms_px"] for r in rows if r.get("success") and r.get("pixel_rms_px") is not None]
    p90 = statistics.quantiles(ok_px, n=10)[-1] if len(ok_px) >= 2 else math.nan
    return (label, f"{seeds[0]}–{seeds[-1]}", len(rows), rate_text(s), _strict_rate(rows), lost, wrong, env, fmt(p90))


def _worst_worlds(rec, n: int = 10) -> list:
    rows = [r for r in rec["figures"]["rows"] if not r.get("success")]
    rows.sort(key=lambda r: (r.get("fov_fraction") if r.get("fov_fraction") is not None else -1, -(r.get("pixel_rms_px") or 0)))
    return [(r["scenario"], fmt(r.get("fov_fraction")), fmt(r.get("pixel_rms_px")), _world_failure(r), f"`{r['command']}`")
            for r in rows[:n]]


@block("sweep-worlds", RESULTS)
def sweep_worlds(R):
    """Generated worlds, projection model, improved: the tuning set and the report set (never looked at while tuning)."""
    tune, rep, hard = R["sweep-worlds-tune"], R["sweep-worlds-report"], R["sweep-worlds-hard"]
    head = ("set", "difficulty", "seeds", "runs", "success [Wilson 95 %]", "strict: P in the image on every frame",
            "P lost", "wrong target", "outside the envelope", "px RMS p90 (successful runs)")
    sets = [(tune, "tuning", "default"), (rep, "report", "default"), (hard, "hard (no target: where the limit is)", "hard")]
    text = (f"Tuning set: {_cmd_line(tune)}. Report set: {_cmd_line(rep)}. Hard: {_cmd_line(hard)} (not looked at while "
            "tuning either).\n\n"
            + table(head, [(lab, diff) + _worlds_set(rec, lab)[1:] for rec, lab, diff in sets])
            + "\nEach world brings its own point noise (0–3 px at default, 0–4 at hard), latency, drops and wind "
              "(`docs/conventions.md`, \"Generated worlds\").\n\n**The ten worst worlds of the report set**, with the command "
              "that reproduces each:\n\n"
            + table(("world", "fov", "px RMS", "what failed", "reproduce"), _worst_worlds(rep)))
    return text + provenance(tune, rep, hard)


@block("results-visible-part", RESULTS)
def results_visible_part(R):
    r = R["results-visible-part"]
    f = r["figures"]

    def q(d):
        return " / ".join(fmt(d.get(k)) for k in ("p50", "p90", "p99", "max")) if d.get("n") else "-"

    rows = []
    for name, what in (("whole", "the whole hood in view (every %dth frame)" % f["every"]),
                       ("clipped", "clipped: an occluder, the car's glass or the border over the hood, or none of it left")):
        c = f[name]
        rows.append([what, c["frames"], c["new_px"]["n"], q(c["new_px"]), c["old_px"]["n"], q(c["old_px"]),
                     f"{c['only_detector']} / {c['only_model']}", f"{c['old_only_detector']} / {c['old_only_model']}"])
    worst = "; ".join(f"world {w['world']} at {w['t']:.2f} s: {fmt(w['new_px'])} px (fraction {fmt(w['fraction'])})"
                      for w in f["worst"])
    return ("Rendered against projection at the same poses: generated worlds "
            f"{f['worlds'][0]}–{f['worlds'][1]} (default difficulty) flown with the projection model, each frame where the "
            "model clips the hood and every %dth other frame rendered and run through the single-car hood detector; the "
            "detected point against the projection model's (its visible part, now) and against the earlier model's (P's "
            "exact image whenever P itself is visible), in px, p50 / p90 / p99 / max.\n\n" % f["every"]
            + table(["frames", "count", "visible part: n", "visible part: px", "P's image (before): n", "P's image: px",
                     "seen only by detector / only by the visible part", "only by detector / only by P's image"], rows)
            + f"\nOf the clipped frames, {f['clipped']['neither']} show no hood to either (P under an occluder or out of the "
              f"image). The largest differences of the visible part, each with at most {pct(max(w['fraction'] for w in f['worst']))} "
              f"of the hood in view (a sliver whose anti-aliased edge pixels fail the detector's colour threshold): {worst}.\n"
            + provenance(r))
