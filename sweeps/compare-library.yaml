# The scenario library flown by the three controllers, one run each (the scenario's own wind and faults),
# including our three harder scenarios (fast-weave, lane-change, hard-brake); docs/results.md, "Classic IBVS vs
# Dynamic IBVS + flatness".
#   python3 scripts/sweep.py --config sweeps/compare-library.yaml --out runs/compare-library --report docs/sweeps/compare-library --record sweep-compare-library
scenarios: [paper-4.1, paper-4.2, stop-and-go, u-turns, slalom, gusty, occlusion, frame-drops, latency, fast-weave, lane-change, hard-brake]
controllers: [improved, classic, paper]
runs: 1
seed: 5
