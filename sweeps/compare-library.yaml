# The scenario library (dynamic scenarios; paper-4.1 is kinematic) flown by the three controllers, one run each.
#   python3 scripts/sweep.py --config sweeps/compare-library.yaml --out runs/compare-library --report docs/sweeps/compare-library
scenarios: [paper-4.2, stop-and-go, u-turns, slalom, gusty, occlusion, frame-drops, latency]
controllers: [improved, classic, paper]
runs: 1
seed: 5
