# Lane changes at highway speed (beyond the paper): the car accelerates to 10 m/s and changes lane
# (3.5 m sideways) left and right, each a yaw-rate doublet of +-0.35 rad/s over 2 s (lateral
# acceleration up to 3.5 m/s^2, yaw accelerations <= 1.4 rad/s^2), then slows down. The quadrotor
# must hold 10 m/s (its reference is bounded at 12 m/s) while the point swings sideways.
name: lane-change
description: "lane changes (3.5 m) at 10 m/s"
model: dynamic
duration: 45
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [10, 0, 0]
    - [15, 10, 0]       # 2 m/s^2 to 10 m/s
    - [20, 10, 0]
    - [20.25, 10, 0.35] # lane change left: +0.35 rad/s, then -0.35 rad/s
    - [20.75, 10, 0.35]
    - [21.25, 10, -0.35]
    - [21.75, 10, -0.35]
    - [22.0, 10, 0]
    - [27, 10, 0]
    - [27.25, 10, -0.35] # and back right
    - [27.75, 10, -0.35]
    - [28.25, 10, 0.35]
    - [28.75, 10, 0.35]
    - [29.0, 10, 0]
    - [33, 10, 0]
    - [38, 0, 0]         # 2 m/s^2 to a stop
    - [45, 0, 0]
evaluation:
  settle_s: 2
