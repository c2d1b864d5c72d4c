"""Paper-style figures from a run's time series (Fig. 6 for Sec. 4.1, Fig. 7-8 for Sec. 4.2).
Matplotlib with the non-interactive Agg backend; no ROS imports.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .evaluation import car_camera_pose


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(frames: dict, ticks: dict, meta: dict, out_dir) -> list[Path]:
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t, st, gen = ticks["t"], ticks["state"], ticks["gen"]
    cx, cy, cth = car_camera_pose(ticks, meta)
    tag = f"{meta['scenario']} / {meta['controller']}"
    files = []
    ft = frames["t"]
    du = frames["u"] - meta["desired_px"][0]
    dv = frames["v"] - meta["desired_px"][1]

    # --- trajectories: car / generated / quadrotor (Fig. 6a-d, Fig. 8a-c) -----------------
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(cx, cy, "r", label="car (x_v, y_v)")
    ax[0, 0].plot(gen[:, 0], gen[:, 1], color="0.5", ls="--", label="generated (x_d, y_d)")
    if meta.get("model") != "kinematic":
        ax[0, 0].plot(st[:, 0], st[:, 1], "b", lw=0.8, label="quadrotor")
    ax[0, 0].set_xlabel("x [m]"); ax[0, 0].set_ylabel("y [m]"); ax[0, 0].axis("equal"); ax[0, 0].legend()
    ax[0, 0].set_title("plane trajectory")
    for a, (name, c, g, q) in zip([ax[0, 1], ax[1, 0]], [("x [m]", cx, gen[:, 0], st[:, 0]), ("y [m]", cy, gen[:, 1], st[:, 1])]):
        a.plot(t, c, "r", label="car"); a.plot(t, g, color="0.5", ls="--", label="generated")
        if meta.get("model") != "kinematic":
            a.plot(t, q, "b", lw=0.8, label="quadrotor")
        a.set_xlabel("t [s]"); a.set_ylabel(name); a.legend()
    ax[1, 1].plot(t, np.unwrap(cth), "r", label="car theta_v")
    ax[1, 1].plot(t, gen[:, 2], color="0.5", ls="--", label="generated psi_d")
    if meta.get("model") != "kinematic":
        ax[1, 1].plot(t, st[:, 5], "b", lw=0.8, label="quadrotor psi")
    ax[1, 1].set_xlabel("t [s]"); ax[1, 1].set_ylabel("yaw [rad]"); ax[1, 1].legend()
    fig.suptitle(f"Trajectories ({tag})"); fig.tight_layout()
    files.append(out / "trajectories.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)

    # --- image error (Fig. 6h, Fig. 8d-e) ----------------------------------------------------
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    ax[0].plot(ft, du, "b", lw=0.8); ax[0].set_ylabel("u - u* [px]"); ax[0].set_xlabel("t [s]")
    ax[1].plot(ft, dv, "b", lw=0.8); ax[1].set_ylabel("v - v* [px]"); ax[1].set_xlabel("t [s]")
    w, h = meta["camera"]["width"], meta["camera"]["height"]
    ax[2].plot(frames["u"], frames["v"], "b.", ms=1)
    ax[2].plot([meta["desired_px"][0]], [meta["desired_px"][1]], "r+", ms=12)
    ax[2].set_xlim(0, w); ax[2].set_ylim(h, 0); ax[2].set_aspect("equal")
    ax[2].set_title("P in the image plane"); ax[2].set_xlabel("u [px]"); ax[2].set_ylabel("v [px]")
    for a in ax[:2]:
        a.axvline(meta["eval_start_s"], color="0.7", ls=":")
    fig.suptitle(f"Image error ({tag})"); fig.tight_layout()
    files.append(out / "image_error.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)

    # --- velocities of the virtual robot (Fig. 6e-g) -----------------------------------------
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(t, gen[:, 3], "b", lw=0.8); ax[0].set_ylabel("v_r [m/s]"); ax[0].set_xlabel("t [s]")
    ax[1].plot(t, gen[:, 4], "b", lw=0.8); ax[1].set_ylabel("omega_r [rad/s]"); ax[1].set_xlabel("t [s]")
    fig.suptitle(f"Virtual robot inputs, eq. 16 ({tag})"); fig.tight_layout()
    files.append(out / "robot_inputs.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)

    if meta.get("model") != "kinematic":
        # --- attitude (Fig. 8f-g) ----------------------------------------------------------
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        ax[0].plot(t, np.degrees(st[:, 4]), "b", lw=0.8); ax[0].set_ylabel("roll phi [deg]")
        ax[1].plot(t, np.degrees(st[:, 3]), "b", lw=0.8); ax[1].set_ylabel("pitch theta [deg]")
        for a in ax:
            a.set_xlabel("t [s]")
        fig.suptitle(f"Attitude ({tag})"); fig.tight_layout()
        files.append(out / "attitude.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)
        # --- altitude and u1 (Fig. 7) ------------------------------------------------------
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        ax[0].plot(t, ticks["ref_z"][:, 0], "r", label="z_d"); ax[0].plot(t, st[:, 2], "b", lw=0.8, label="z")
        ax[0].set_ylabel("altitude [m]"); ax[0].legend()
        ax[1].plot(t, ticks["u_applied"][:, 0], "b", lw=0.8); ax[1].set_ylabel("u1 [m/s^2]")
        for a in ax:
            a.set_xlabel("t [s]")
        fig.suptitle(f"Loop 1: altitude ({tag})"); fig.tight_layout()
        files.append(out / "altitude.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)
    if "target_state" in ticks and len(ticks["target_state"]):
        # --- target loss: state, visibility, pixel error, altitude (beyond the paper) ------------
        fig, ax = plt.subplots(3, 1, figsize=(11, 7.5), sharex=True)
        ts = np.asarray(ticks["target_state"])
        ax[0].step(t, ts, "b", where="post", lw=0.9, label="tracker state")
        vis = frames.get("visible", frames["in_view"])
        ax[0].plot(ft, 2.4 - 0.2 * (vis > 0.5), "g.", ms=1.5, label="P visible (upper) / hidden (lower)")
        from flatservo_control.target_loss import STATE_NAMES

        ax[0].set_yticks(list(STATE_NAMES), list(STATE_NAMES.values())); ax[0].set_ylim(-0.3, 2.6)
        ax[0].legend(loc="upper right", fontsize=8)
        err = np.hypot(du, dv)
        ax[1].semilogy(ft, np.where(vis > 0.5, err, np.nan), "b", lw=0.8)
        ax[1].set_ylabel("|p - p*| [px] (P visible)")
        ax[2].plot(t, ticks["ref_z"][:, 0], "r", lw=0.9, label="z_d + search/guard climb")
        ax[2].plot(t, st[:, 2], "b", lw=0.8, label="z")
        ax[2].set_ylabel("altitude [m]"); ax[2].set_xlabel("t [s]"); ax[2].legend(fontsize=8)
        fig.suptitle(f"Target loss ({tag})"); fig.tight_layout()
        files.append(out / "target_loss.png"); fig.savefig(files[-1], dpi=90); plt.close(fig)
    return files


def world_map(scenarios, path) -> Path:
    """Generated (or any) worlds seen from above, one panel each: the target's path (thick, its start a dot),
    every look-alike's (thin), the occluders (filled rectangles, their kind's colour). -> the PNG's path."""
    import numpy as np

    from flatservo_common.world.occlusion import OCCLUDER_KINDS
    from flatservo_common.world.plausibility import scenario_tracks

    plt = _plt()
    n = len(scenarios)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 5.0 * rows), squeeze=False)
    for ax, sc in zip(axes.flat, scenarios):
        tracks = scenario_tracks(sc, dt=0.1)
        for o in sc.occluders:
            c = o.corners()
            ax.fill(c[:, 0], c[:, 1], color=np.array(OCCLUDER_KINDS[o.kind]) / 255, alpha=0.7, label=o.kind)
        ax.plot(tracks[0]["x"], tracks[0]["y"], color="tab:orange", lw=2.5, label="target")
        ax.plot(tracks[0]["x"][:1], tracks[0]["y"][:1], "o", color="tab:orange")
        for tc, tr in zip(sc.traffic, tracks[1:]):
            ax.plot(tr["x"], tr["y"], lw=1.0, label=tc.name)
        ax.set_aspect("equal", "datalim")
        ax.set_title(f"{sc.name} (wind {np.hypot(*sc.wind.mean[:2]):.1f} m/s)", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        handles, labels = ax.get_legend_handles_labels()
        seen = {}
        for h, lab in zip(handles, labels):
            seen.setdefault(lab, h)
        ax.legend(seen.values(), seen.keys(), fontsize=7, loc="best")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
