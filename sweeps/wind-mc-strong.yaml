# The strong-wind band of the Monte Carlo (where every unsuccessful run of the 1,000-run sweeps/wind-mc.yaml
# was, 8.9-10 m/s): paper-4.2, improved, 21 wind speeds from 8 to 10 m/s (gusts on, the scenario's direction)
# x 10 seeds each, 200 s per run. A fifth of the full Monte Carlo's cost; the full one is sweeps/wind-mc.yaml.
#   python3 scripts/sweep.py --config sweeps/wind-mc-strong.yaml --out runs/wind-mc-strong --report docs/sweeps/wind-mc-strong --record sweep-wind-mc-strong
scenarios: [paper-4.2]
controllers: [improved]
runs: 10
seed: 2027
axes:
  wind: "8:10:21"
