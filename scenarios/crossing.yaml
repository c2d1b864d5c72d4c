# Look-alike cars (issue 24): at an intersection the target (4 m/s) stops at the line; a twin of it crosses
# from the right at 8 m/s, 1 m in front of the target's bumper (its hood centre passes 2.9 m, ~160 px,
# ahead of the target's P, through the image), then the target drives on and turns left at 0.25 rad/s.
# At 8 m altitude; a run succeeds only with wrong_target_frames = 0 (docs/results.md, the crossing figure).
name: crossing
description: "the target stops at an intersection; a look-alike crosses 1 m in front of it at 8 m/s"
model: dynamic
duration: 50
altitude: 8.0
quad_initial: {x: 0.4, y: 0.3, z: 7.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [5, 0, 0]
    - [7, 4, 0]        # x_v = 4 m at t = 7 s
    - [19, 4, 0]
    - [21, 0, 0]       # stopped at the line, x_v = 56 m (its bumper at 58.1 m)
    - [24, 0, 0]
    - [26, 4, 0]
    - [30, 4, 0]
    - [31, 4, 0.25]    # a left turn after the intersection
    - [37, 4, 0.25]
    - [38, 4, 0]
    - [50, 4, 0]
traffic:
  - name: crosser
    car_initial: {x: 60.0, y: -128.0, theta: 1.5707963267948966}   # its centre crosses y = 0 at t = 22 s
    motion:
      table:
        - [0, 0, 0]
        - [5, 0, 0]
        - [7, 8, 0]
        - [50, 8, 0]
evaluation:
  settle_s: 2
