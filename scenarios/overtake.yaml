# Look-alike cars (issue 24): a faster twin of the target overtakes it in the next lane, 3 m aside,
# passing through the whole image (it enters behind, 8 m/s against the target's 5 m/s, and leaves ahead).
# At 8 m altitude; a run succeeds only with wrong_target_frames = 0.
name: overtake
description: "a look-alike at 8 m/s overtakes the target (5 m/s) through the image"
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
  - name: overtaker
    car_initial: {x: -40.0, y: 3.0, theta: 0.0}
    motion:
      table:
        - [0, 0, 0]
        - [5, 0, 0]
        - [10, 8, 0]     # 1.6 m/s^2 to 8 m/s: level with the target at t ~ 21 s
        - [50, 8, 0]
evaluation:
  settle_s: 2
