# Look-alike cars (issue 24): a twin of the target -- same body, same orange hood -- drives in the next
# lane, 3 m beside it, at the same speed for 25 s, then pulls ahead (5 -> 8 m/s) and leaves the image.
# The quadrotor flies at 8 m so that both lanes are in view (3 m is ~170 px at 8 m, ~290 px -- out of the
# 480 px image -- at 5 m). The identity lock (flatservo_vision.identity) must keep the target: a run
# succeeds only with wrong_target_frames = 0.
name: parallel-lanes
description: "a look-alike 3 m beside the target at 5 m/s, then pulling ahead"
model: dynamic
duration: 60
altitude: 8.0
quad_initial: {x: 0.4, y: 0.3, z: 7.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [5, 0, 0]
    - [8, 5, 0]
    - [60, 5, 0]
traffic:
  - name: twin
    car_initial: {x: 0.0, y: 3.0, theta: 0.0}
    motion:
      table:
        - [0, 0, 0]
        - [5, 0, 0]
        - [8, 5, 0]
        - [33, 5, 0]
        - [36, 8, 0]     # pulls ahead: 1 m/s^2 to 8 m/s
        - [60, 8, 0]
evaluation:
  settle_s: 2
