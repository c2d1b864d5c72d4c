# Dynamic IBVS + flatness (improved) and the classic IBVS baseline side by side over wind (docs/results.md, "Classic IBVS vs Dynamic IBVS"):
# paper-4.2, 100 runs each, wind uniform 0-10 m/s (gusts on), paired (the same wind and gusts per run).
#   python3 scripts/sweep.py --config sweeps/compare-wind.yaml --out runs/compare-wind --report docs/sweeps/compare-wind --record sweep-compare-wind
scenarios: [paper-4.2]
controllers: [improved, classic]
runs: 100
seed: 42
axes:
  wind: "0:10"
