# improved vs classic over image latency x pixel noise (docs/results.md): paper-4.2, 100 s, 5 runs per
# cell with wind uniform 0-5 m/s; pixel_noise is Gaussian noise on the measured image point [px].
#   python3 scripts/sweep.py --config sweeps/compare-latency-noise.yaml --out runs/compare-ln --report docs/sweeps/compare-latency-noise --record sweep-compare-latency-noise
scenarios: [paper-4.2]
controllers: [improved, classic]
runs: 5
seed: 7
duration: 100
axes:
  latency_steps: [1, 4, 8, 16]
  pixel_noise: [0, 1, 3]
  wind: "0:5"
