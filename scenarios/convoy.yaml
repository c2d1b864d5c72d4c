# Look-alike cars (issue 24): three identical cars in a line, 6 m apart (1.8 m gaps), the middle one the
# target, at 5 m/s; the convoy changes lane (3.5 m to the left), one car after the other on the same path
# (the followers 1.2 s later), and back. The car behind is in view all the time (its hood ~330 px behind the
# target's); the one ahead shows its rear. At 8 m altitude; a run succeeds only with wrong_target_frames = 0.
name: convoy
description: "three identical cars 6 m apart at 5 m/s, the middle one the target; lane changes"
model: dynamic
duration: 60
altitude: 8.0
quad_initial: {x: 0.4, y: 0.3, z: 7.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]: the middle car (lane changes at 21.2 s and 36.2 s)
    - [0, 0, 0]
    - [5, 0, 0]
    - [9, 5, 0]
    - [21.2, 5, 0]
    - [21.45, 5, 0.31]
    - [22.45, 5, 0.31]
    - [22.95, 5, -0.31]
    - [23.95, 5, -0.31]
    - [24.2, 5, 0]
    - [36.2, 5, 0]
    - [36.45, 5, -0.31]
    - [37.45, 5, -0.31]
    - [37.95, 5, 0.31]
    - [38.95, 5, 0.31]
    - [39.2, 5, 0]
    - [60, 5, 0]
traffic:
  - name: lead
    car_initial: {x: 6.0, y: 0.0, theta: 0.0}
    motion:
      table:           # the same path 1.2 s earlier
        - [0, 0, 0]
        - [5, 0, 0]
        - [9, 5, 0]
        - [20.0, 5, 0]
        - [20.25, 5, 0.31]
        - [21.25, 5, 0.31]
        - [21.75, 5, -0.31]
        - [22.75, 5, -0.31]
        - [23.0, 5, 0]
        - [35.0, 5, 0]
        - [35.25, 5, -0.31]
        - [36.25, 5, -0.31]
        - [36.75, 5, 0.31]
        - [37.75, 5, 0.31]
        - [38.0, 5, 0]
        - [60, 5, 0]
  - name: rear
    car_initial: {x: -6.0, y: 0.0, theta: 0.0}
    motion:
      table:           # the same path 1.2 s later
        - [0, 0, 0]
        - [5, 0, 0]
        - [9, 5, 0]
        - [22.4, 5, 0]
        - [22.65, 5, 0.31]
        - [23.65, 5, 0.31]
        - [24.15, 5, -0.31]
        - [25.15, 5, -0.31]
        - [25.4, 5, 0]
        - [37.4, 5, 0]
        - [37.65, 5, -0.31]
        - [38.65, 5, -0.31]
        - [39.15, 5, 0.31]
        - [40.15, 5, 0.31]
        - [40.4, 5, 0]
        - [60, 5, 0]
evaluation:
  settle_s: 2
