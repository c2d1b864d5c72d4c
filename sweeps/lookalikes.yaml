# Look-alike cars (issue 24): the five traffic scenarios of the library, 40 runs each, rendered images and the
# hood detector in the loop, the identity lock choosing among every blob; per run the look-alikes moved along
# (traffic_dx) and across (traffic_dy) their heading, their speed scaled (traffic_speed: the same paths, driven
# faster or slower) and a mean wind with gusts. docs/results.md, "Look-alike cars".
#   python3 scripts/sweep.py --config sweeps/lookalikes.yaml --out runs/lookalikes --report docs/sweeps/lookalikes --record sweep-lookalikes
scenarios: [parallel-lanes, overtake, crossing, convoy, bridge-swap]
controllers: [improved]
runs: 40
seed: 2412
render: true
axes:
  traffic_dx: "-1:1"       # m along their heading (convoy: gaps 0.8-2.8 m)
  traffic_dy: "-0.5:0.5"   # m to their left (the next lane 2.5-3.5 m aside; the crosser 0.5-1.5 m from the bumper)
  traffic_speed: "0.85:1.15"
  wind: "0:6"
