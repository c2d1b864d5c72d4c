# Occluders (beyond the paper): the car drives at 4 m/s along the x axis and passes under a gantry
# sign (P hidden ~0.5 s), a footbridge (~1.5 s) and a row of tree crowns (~3 s), then into a curve.
# Occluders are horizontal rectangles at a height, visual only: the renderer draws them and the
# projection-only measurement model hides P when the ray from the camera to P crosses one.
# A hidden time is roughly length / speed (the camera follows the car, so the ray's crossing point
# moves with P).
name: occlusion
description: "4 m/s under a gantry (0.5 s), a footbridge (1.5 s) and trees (3 s)"
model: dynamic
duration: 80
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [10, 0, 0]
    - [12, 4, 0]
    - [60, 4, 0]
    - [61, 4, 0.15]     # a gentle curve after the trees
    - [70, 4, 0.15]
    - [71, 4, 0]
    - [80, 4, 0]
occluders:
  - {kind: gantry, x: 44, y: 0, length: 2.0, width: 14, height: 3.5}
  - {kind: bridge, x: 104, y: 0, length: 6.0, width: 24, height: 3.5}
  - {kind: trees, x: 166, y: 0, length: 12.0, width: 8, height: 3.0}
evaluation:
  settle_s: 2
