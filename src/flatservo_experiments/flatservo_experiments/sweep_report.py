"""The report of a sweep (scripts/sweep.py --report DIR): report.md with the success rate and pixel
RMS percentiles per cell, and small PNG figures (success rate and pixel RMS against each axis that
varies, one line per controller; a success-rate heatmap when two axes vary). No ROS, no Dask.

Success (evaluation.success): P in the image on every frame (fov 1.0) and the run inside the safety
envelope (evaluation.SAFETY_ENVELOPE). A failed run (an exception) counts as not successful.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .evaluation import SAFETY_ENVELOPE

MAX_BINS = 10
SAFETY_TILT_DEG = next(b for k, _, b in SAFETY_ENVELOPE if k == "max_tilt_deg")


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def varying_axes(rows, spec) -> list[str]:
    out = []
    for name in spec.axes:
        vals = {r.get(name) for r in rows}
        if len(vals) > 1:
            out.append(name)
    return out


def bins_of(values: np.ndarray, spec_axis: dict):
    """Edges that group an axis' values: the grid values themselves, or <= MAX_BINS equal bins."""
    if "values" in spec_axis and len(spec_axis["values"]) <= MAX_BINS:
        v = np.unique(values)
        return v, [f"{a:g}" for a in v], lambda x: np.searchsorted(v, x)
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    n = MAX_BINS if hi > lo else 1
    edges = np.linspace(lo, hi, n + 1)
    centres = (edges[:-1] + edges[1:]) / 2
    labels = [f"{a:.3g}-{b:.3g}" for a, b in zip(edges[:-1], edges[1:])]
    return centres, labels, lambda x: np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n - 1)


RECORD_KEYS = ("scenario", "controller", "run", "seed", "status", "success", "safety_violations", "fov_fraction", "pixel_rms_px",
               "pixel_max_px", "max_tilt_deg", "rotor_saturation_fraction", "min_altitude_m", "losses", "time_lost_s",
               "reacquire_s_max", "max_altitude_m", "time_above_zd_s", "wrong_target_frames", "id_switches",
               "time_on_wrong_target_s", "ambiguous_s", "lock_coasting_s", "visible_fraction", "occlusions", "occluded_s",
               "longest_occlusion_s", "lost_while_visible_s", "late_reacquisitions", "command")


def record_figures(rows, spec) -> dict:
    """What a sweep's measurement record holds (scripts/sweep.py --record): the sweep and, per run, its
    parameters and key figures -- enough to render any table of the report again."""
    keep = RECORD_KEYS + tuple(spec.axes)
    return {"spec": {"scenarios": spec.scenarios, "controllers": spec.controllers, "axes": spec.axes, "runs": spec.runs,
                     "seed": spec.master_seed, "duration": spec.duration, "render": spec.render},
            "rows": [{k: r.get(k) for k in keep if k in r} for r in rows]}


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a success rate (95 % for z = 1.96): (low, high); (nan, nan) for n = 0."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def rate_text(s: dict) -> str:
    """'99.9 % [99.4, 100.0]': a success rate with its Wilson 95 % interval."""
    if not s["runs"]:
        return "–"
    lo, hi = s["wilson"]
    return f"{100 * s['success_rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def summarise(rows):
    n = len(rows)
    succ = sum(1 for r in rows if r.get("success") is True)
    px = np.array([_num(r.get("pixel_rms_px")) for r in rows if r.get("status") == "ok"])
    px = px[np.isfinite(px)]
    fov = np.array([_num(r.get("fov_fraction")) for r in rows if r.get("status") == "ok"])
    tilt = np.array([_num(r.get("max_tilt_deg")) for r in rows if r.get("status") == "ok"])
    pct = (lambda a, q: float(np.percentile(a, q)) if a.size else math.nan)
    return {"runs": n, "success_rate": succ / n if n else math.nan, "successes": succ, "wilson": wilson(succ, n),
            "failed": sum(1 for r in rows if r.get("status") != "ok"),
            "px_p50": pct(px, 50), "px_p90": pct(px, 90), "px_max": float(px.max()) if px.size else math.nan,
            "fov_mean": float(np.nanmean(fov)) if fov.size else math.nan,
            "tilt_p90": pct(tilt[np.isfinite(tilt)], 90) if tilt.size else math.nan}


def identity_table(rows, scenarios, controllers) -> list[str]:
    """Look-alike traffic (evaluation.identity_metrics): per scenario, the runs that never measured a look-alike
    (wrong_target_frames = 0) with the Wilson interval, identity switches, and the loss / re-acquisition figures."""
    out = ["", "## Identity among look-alike cars", "",
           "Runs on the target throughout = wrong_target_frames 0 (no measured frame nearer a look-alike's P than the "
           "target's). Holding = the lock's AMBIGUOUS frames, coasting = none in its gate; losses and re-acquisition "
           "as in the target-loss figures.", "",
           "| scenario | controller | runs | on the target throughout [Wilson 95 %] | wrong frames (all runs) | id switches "
           "| holding s p90 / max | coasting s p90 / max | losses | re-acquisition s max |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for sc in scenarios:
        for c in controllers:
            sel = [r for r in rows if r["scenario"] == sc and r["controller"] == c and r.get("status") == "ok"]
            if not sel:
                continue
            n = len(sel)
            clean = sum(1 for r in sel if _num(r.get("wrong_target_frames")) == 0)
            lo, hi = wilson(clean, n)

            def col(key, rows=sel):
                a = np.array([_num(r.get(key)) for r in rows])
                return a[np.isfinite(a)]

            hold, coast, reacq = col("ambiguous_s"), col("lock_coasting_s"), col("reacquire_s_max")
            pq = (lambda a: f"{_fmt(float(np.percentile(a, 90)))} / {_fmt(float(a.max()))}" if a.size else "–")
            out.append(f"| {sc} | {c} | {n} | {100 * clean / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] | "
                       f"{int(col('wrong_target_frames').sum())} | {int(col('id_switches').sum())} | {pq(hold)} | {pq(coast)} | "
                       f"{int(col('losses').sum())} | {_fmt(float(reacq.max())) if reacq.size else '–'} |")
    return out


def _fmt(v, pct=False):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{100 * v:.1f} %" if pct else f"{v:.3g}"


def _log_if_wide(ax, which: str) -> None:
    """A log axis when the data span more than 20x (one decade or less reads better linear)."""
    data = np.concatenate([ln.get_ydata() if which == "y" else ln.get_xdata() for ln in ax.get_lines()] or [np.array([])])
    data = data[np.isfinite(data) & (data > 0)]
    if data.size and data.max() > 20 * data.min():
        (ax.set_yscale if which == "y" else ax.set_xscale)("log")


def _save(fig, path: Path, written: list) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    written.append(path)
    return path


def write_report(rows, spec, out_dir, command: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    axes = varying_axes(rows, spec)
    lines = ["# Sweep report", "", f"Command: `{command}`", "",
             f"{len(rows)} runs: scenarios {', '.join(spec.scenarios)}; controllers {', '.join(spec.controllers)}; "
             f"{spec.runs} run(s) per grid cell, master seed {spec.master_seed}; duration "
             + (f"{spec.duration:g} s." if spec.duration is not None else "the scenario's."),
             "", "Success = P in the image on every frame (fov 1.0) and no safety violation (tilt ≤ 38°, rotor saturation < 1 %, "
             "altitude ≥ 2 m, speed ≤ 13.5 m/s) and, among look-alike cars, no frame measured on a look-alike. "
             "px RMS over the successful and unsuccessful runs that ran (NaN-free).", ""]
    lines += ["## Overall", "",
              "| scenario | controller | runs | success rate [Wilson 95 %] | failed | px RMS p50 | p90 | max | mean fov | tilt p90 [deg] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for sc in spec.scenarios:
        for c in spec.controllers:
            sel = [r for r in rows if r["scenario"] == sc and r["controller"] == c]
            if not sel:
                continue
            s = summarise(sel)
            lines.append(f"| {sc} | {c} | {s['runs']} | {rate_text(s)} | {s['failed']} | {_fmt(s['px_p50'])} | "
                         f"{_fmt(s['px_p90'])} | {_fmt(s['px_max'])} | {_fmt(s['fov_mean'])} | {_fmt(s['tilt_p90'])} |")
    if any("wrong_target_frames" in r for r in rows):
        lines += identity_table(rows, spec.scenarios, spec.controllers)
    grid_axes = [n for n in axes if "values" in spec.axes[n]]
    cells = {}
    for r in rows:
        cells.setdefault((r["scenario"], r["controller"]) + tuple(r.get(n) for n in grid_axes), []).append(r)
    if len(grid_axes) >= 2 and len(cells) <= 80:
        lines += ["", "## By grid cell (best success rate first, then lowest mean px RMS)", "",
                  "| scenario | controller | " + " | ".join(grid_axes)
                  + " | runs | success rate [Wilson 95 %] | px RMS mean | p50 | p90 | tilt p90 |",
                  "|---|---|" + "---|" * len(grid_axes) + "---|---|---|---|---|---|"]

        def order(item):
            s = summarise(item[1])
            px = [_num(r.get("pixel_rms_px")) for r in item[1]]
            mean = float(np.nanmean(px)) if np.isfinite(px).any() else math.inf
            return (-s["success_rate"], mean)

        for key, cell in sorted(cells.items(), key=order):
            s = summarise(cell)
            px = np.array([_num(r.get("pixel_rms_px")) for r in cell])
            mean = float(np.nanmean(px)) if np.isfinite(px).any() else math.nan
            lines.append(f"| {key[0]} | {key[1]} | " + " | ".join(_fmt(_num(v)) for v in key[2:]) +
                         f" | {s['runs']} | {rate_text(s)} | {_fmt(mean)} | {_fmt(s['px_p50'])} | {_fmt(s['px_p90'])} | "
                         f"{_fmt(s['tilt_p90'])} |")
    for name in axes:
        vals = np.array([_num(r.get(name)) for r in rows])
        centres, labels, index = bins_of(vals, spec.axes[name])
        lines += ["", f"## By {name}", "",
                  "| scenario | controller | " + name + " | runs | success rate [Wilson 95 %] | px RMS p50 | p90 |",
                  "|---|---|---|---|---|---|---|"]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2), dpi=80)
        for sc in spec.scenarios:
            for c in spec.controllers:
                sel = [r for r in rows if r["scenario"] == sc and r["controller"] == c]
                if not sel:
                    continue
                idx = index(np.array([_num(r.get(name)) for r in sel]))
                rate, p50 = [], []
                for b, lab in enumerate(labels):
                    cell = [r for r, i in zip(sel, idx) if i == b]
                    s = summarise(cell) if cell else None
                    rate.append(s["success_rate"] if s else math.nan)
                    p50.append(s["px_p50"] if s else math.nan)
                    if s:
                        lines.append(f"| {sc} | {c} | {lab} | {s['runs']} | {rate_text(s)} | {_fmt(s['px_p50'])} | "
                                     f"{_fmt(s['px_p90'])} |")
                lab = c if len(spec.scenarios) == 1 else f"{sc} {c}"
                a1.plot(centres, 100 * np.array(rate), "o-", label=lab, ms=3)
                a2.plot(centres, p50, "o-", label=lab, ms=3)
        a1.set_xlabel(name); a1.set_ylabel("success rate [%]"); a1.set_ylim(-5, 105); a1.grid(alpha=0.3)
        a2.set_xlabel(name); a2.set_ylabel("pixel RMS, median [px]"); a2.grid(alpha=0.3)
        _log_if_wide(a2, "y")
        a1.legend(fontsize=7)
        f = _save(fig, out_dir / f"by_{name.replace('.', '_')}.png", written)
        lines += ["", f"![success rate and pixel RMS vs {name}]({f.name})"]
    if len(axes) >= 2:
        ax_a, ax_b = axes[:2]
        for c in spec.controllers:
            sel = [r for r in rows if r["controller"] == c]
            va, vb = np.array([_num(r.get(ax_a)) for r in sel]), np.array([_num(r.get(ax_b)) for r in sel])
            ca, la, ia = bins_of(va, spec.axes[ax_a])
            cb, lb, ib = bins_of(vb, spec.axes[ax_b])
            grid = np.full((len(lb), len(la)), np.nan)
            ii, jj = ia(va), ib(vb)
            for j in range(len(lb)):
                for i in range(len(la)):
                    cell = [r for r, a, b in zip(sel, ii, jj) if a == i and b == j]
                    if cell:
                        grid[j, i] = summarise(cell)["success_rate"] * 100
            fig, ax = plt.subplots(figsize=(5, 3.6), dpi=80)
            im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0, vmax=100, cmap="viridis")
            ax.set_xticks(range(len(la)), la, rotation=45, fontsize=7); ax.set_yticks(range(len(lb)), lb, fontsize=7)
            ax.set_xlabel(ax_a); ax.set_ylabel(ax_b); ax.set_title(f"success rate [%], {c}", fontsize=9)
            fig.colorbar(im, ax=ax)
            f = _save(fig, out_dir / f"heatmap_{c}.png", written)
            lines += ["", f"![success rate over {ax_a} x {ax_b}, {c}]({f.name})"]
    # distributions over all runs: pixel RMS and max tilt, one curve per scenario x controller
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2), dpi=80)
    for sc in spec.scenarios:
        for c in spec.controllers:
            ok = [r for r in rows if r["scenario"] == sc and r["controller"] == c and r.get("status") == "ok"]
            lab = c if len(spec.scenarios) == 1 else f"{sc} {c}"
            for ax, key in ((a1, "pixel_rms_px"), (a2, "max_tilt_deg")):
                v = np.sort([x for x in (_num(r.get(key)) for r in ok) if math.isfinite(x)])
                if v.size:
                    ax.step(v, np.arange(1, v.size + 1) / v.size * 100, where="post", label=lab)
    _log_if_wide(a1, "x")
    a1.set_xlabel("pixel RMS [px]"); a1.set_ylabel("runs at or below [%]"); a1.grid(alpha=0.3)
    a2.axvline(SAFETY_TILT_DEG, color="r", lw=0.8, ls="--", label="safety bound")
    a2.set_xlabel("max tilt [deg]"); a2.set_ylabel("runs at or below [%]"); a2.grid(alpha=0.3); a2.legend(fontsize=7)
    f = _save(fig, out_dir / "distributions.png", written)
    lines += ["", "## Distributions over all runs", "", f"![pixel RMS and max tilt over all runs]({f.name})"]
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        lines += ["", "## Failed runs", ""] + [f"- `{r.get('command', '')}`: {str(r.get('error', '')).splitlines()[0]}"
                                             for r in failed[:20]]
    f = out_dir / "report.md"
    f.write_text("\n".join(lines) + "\n")
    return [f] + written
