# Two quadrotors, each following its own car; the cars' paths cross at (45, 0) five seconds apart
# (uav2's car first), and uav2 flies a metre higher. Each vehicle is this file with its own entries
# (scenario.py, `vehicles`); the summary gives each vehicle's metrics and the closest approach.
#   python3 scripts/simulate.py --scenario two-vehicles
name: two-vehicles
description: two quadrotors, two cars, crossing paths (5 s apart at the crossing), 6 and 7 m altitude
model: dynamic
duration: 60
altitude: {offset: 6.0}
quad_initial: {x: 0.4, y: 0.3, z: 5.9, psi: 0.0}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table: [[0, 0, 0], [5, 3, 0], [60, 3, 0]]
vehicles:
  - name: uav1
  - name: uav2
    altitude: {offset: 7.0}
    quad_initial: {x: 45.3, y: -29.6, z: 6.9, psi: 1.5708}
    car_initial: {x: 45.0, y: -30.0, theta: 1.5708}
evaluation:
  settle_s: 10
  targets:
    fov_fraction: ">= 1.0"
