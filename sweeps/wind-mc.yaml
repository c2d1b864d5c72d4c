# The 1,000-run Monte Carlo of docs/sweeps/wind-mc: paper-4.2, improved, 100 wind speeds from 0 to
# 10 m/s (gusts on, the scenario's direction) x 10 seeds each, 200 s per run.
#   python3 scripts/sweep.py --config sweeps/wind-mc.yaml --out runs/wind-mc --report docs/sweeps/wind-mc --record sweep-wind-mc
scenarios: [paper-4.2]
controllers: [improved]
runs: 10
seed: 2026
axes:
  wind: "0:10:100"
