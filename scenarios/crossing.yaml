# Look-alike cars (issue 24): at an intersection a twin of the target crosses its path from the right at
# 8 m/s, its centre line 2.6 m ahead of the target's hood centre P (0.6 m in front of the target's bumper: a
# near miss), in view for ~1.5 s; then the target turns left at 0.25 rad/s. At 8 m altitude; a run succeeds
# only with wrong_target_frames = 0 (docs/results.md, the crossing figure).
name: crossing
description: "a look-alike crosses 2.6 m ahead of the target at an intersection (8 m/s vs 4 m/s)"
model: dynamic
duration: 50
altitude: 8.0
quad_initial: {x: 0.4, y: 0.3, z: 7.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [5, 0, 0]
    - [7, 4, 0]        # x_v = 4 + 4 (t - 7) m: P at x = 57.1 m at t = 20 s
    - [26, 4, 0]
    - [27, 4, 0.25]    # a left turn after the intersection
    - [33, 4, 0.25]
    - [34, 4, 0]
    - [50, 4, 0]
traffic:
  - name: crosser
    car_initial: {x: 59.7, y: -113.1, theta: 1.5707963267948966}   # P crosses y = 0 at t = 20 s
    motion:
      table:
        - [0, 0, 0]
        - [5, 0, 0]
        - [7, 8, 0]
        - [50, 8, 0]
evaluation:
  settle_s: 2
