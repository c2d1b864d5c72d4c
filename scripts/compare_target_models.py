#!/usr/bin/env python3
"""Which motion model predicts the car's hood point P best? Offline, on the scenario library.

For each scenario the car alone is driven (eq. 36), P is sampled at 30 Hz with Gaussian noise
(default 5 mm, ~0.5 px at the nominal 4.1 m depth) and fed to each estimator; every 0.25 s of
motion the estimator predicts P `H` seconds ahead from what it has seen so far, and the error
against the true P is recorded. H = 0.1 s is the pipeline latency scale (what tracking needs),
0.5 and 1.0 s the coasting horizon of target_loss.PREDICTING.

    python3 scripts/compare_target_models.py                  # the table (Markdown) on stdout
    python3 scripts/make_results.py --only models             # the same, as the record docs/results.md shows
    python3 scripts/compare_target_models.py --noise 0.02     # noisier points [m]
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()

from flatservo_bringup.arguments import nonneg  # noqa: E402
import numpy as np  # noqa: E402

from flatservo_control.ibvs import TargetEstimator  # noqa: E402
from flatservo_control.target_models import TurnRateEstimator  # noqa: E402
from flatservo_common.world.car_model import CarGeometry  # noqa: E402
from flatservo_sim.car import Car  # noqa: E402
from flatservo_common.world.scenario import load_scenario  # noqa: E402

LIBRARY = ("paper-4.2", "stop-and-go", "u-turns", "slalom", "occlusion")
HORIZONS = (0.1, 0.5, 1.0)
MODELS = {
    "CA q=2": lambda r: TargetEstimator(2.0, r, True),
    "CA q=10": lambda r: TargetEstimator(10.0, r, True),
    "CA q=30 (improved)": lambda r: TargetEstimator(30.0, r, True),
    "CA q=50": lambda r: TargetEstimator(50.0, r, True),
    "CT qa=1 qw=1": lambda r: TurnRateEstimator(1.0, 1.0, r),
    "CT qa=4 qw=2": lambda r: TurnRateEstimator(4.0, 2.0, r),
    "CT qa=10 qw=4": lambda r: TurnRateEstimator(10.0, 4.0, r),
}


def track(name: str, rate: float = 30.0):
    sc = load_scenario(name)
    car = Car(sc.wheels, CarGeometry(), pose=sc.car_initial)
    n = int(sc.duration * rate)
    t = np.arange(n + 1) / rate
    pts = np.array([car.advance_to(ti) and car.hood_point()[:2] for ti in t])
    return t, pts, sc.motion_start


def errors(make, t, pts, t0, noise, seed=0):
    rng = np.random.default_rng(seed)
    meas = pts + rng.normal(0.0, noise, pts.shape)
    out = {h: [] for h in HORIZONS}
    est = make(max(noise, 1e-4))
    step = int(round(0.25 * 30))
    for k in range(len(t)):
        est.update(t[k], meas[k])
        if t[k] < t0 + 1.0 or k % step:
            continue
        for h in HORIZONS:
            j = k + int(round(h * 30))
            if j < len(t):
                p, _, _ = est.at(t[j])
                out[h].append(float(np.hypot(p[0] - pts[j, 0], p[1] - pts[j, 1])))
    return {h: np.asarray(v) for h, v in out.items()}


def measure(noise: float = 0.005) -> dict:
    """Prediction errors p50 / p95 [m] per scenario, model and horizon (what make_results.py records)."""
    out = {"noise_m": noise, "rate_hz": 30.0, "horizons_s": list(HORIZONS), "rows": []}
    for name in LIBRARY:
        t, pts, t0 = track(name)
        for m, make in MODELS.items():
            e = errors(make, t, pts, t0, noise)
            out["rows"].append({"scenario": name, "model": m, "p50": [float(np.percentile(e[h], 50)) for h in HORIZONS],
                                "p95": [float(np.percentile(e[h], 95)) for h in HORIZONS]})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--noise", type=nonneg(float), default=0.005, metavar="M",
                    help="std of the measurement noise added to P [m] (default: %(default)s)")
    args = ap.parse_args(argv)
    cols = " | ".join(f"{h:g} s p50 / p95" for h in HORIZONS)
    print(f"prediction error of P [m], noise {args.noise:g} m, 30 Hz\n")
    print(f"| scenario | model | {cols} |")
    print("|---|---|" + "---|" * len(HORIZONS))
    for r in measure(args.noise)["rows"]:
        cells = " | ".join(f"{a:.3f} / {b:.3f}" for a, b in zip(r["p50"], r["p95"]))
        print(f"| {r['scenario']} | {r['model']} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
