# Look-alike cars (issue 24): the target (5 m/s) passes under a bridge over its own lane (8 m long: hidden
# ~1.6 s; a footbridge that ends at the lane's edge) while its twin drives beside it, 3 m aside, in view
# the whole time. The lock must coast through the loss and never take the twin, the only hood in view;
# the target-loss estimator carries the flight meanwhile. At 8 m altitude; a run succeeds only with
# wrong_target_frames = 0.
name: bridge-swap
description: "the target under a bridge (1.6 s) while a look-alike 3 m aside stays in view"
model: dynamic
duration: 50
altitude: 8.0
quad_initial: {x: 0.4, y: 0.3, z: 7.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [5, 0, 0]
    - [8, 5, 0]
    - [50, 5, 0]
traffic:
  - name: twin
    car_initial: {x: 0.0, y: 3.0, theta: 0.0}
    motion:
      table:
        - [0, 0, 0]
        - [5, 0, 0]
        - [8, 5, 0]
        - [50, 5, 0]
occluders:
  - {kind: bridge, x: 90, y: -0.25, length: 8.0, width: 3.5, height: 3.5}
evaluation:
  settle_s: 2
