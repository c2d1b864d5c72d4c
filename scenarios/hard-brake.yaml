# Emergency braking (beyond the paper): the car cruises at 8 m/s and brakes hard to a standstill at
# 7 m/s^2 (a dry-road emergency stop, 1.1 s), waits, drives off at 3 m/s^2 to 8 m/s again and brakes
# hard once more, this time in a gentle curve. The quadrotor's reference may brake at its tilt limit
# (about 6.4 m/s^2 at 33 deg): the car stops faster than the quadrotor can.
name: hard-brake
description: "8 m/s -> 0 at 7 m/s^2, twice (once in a curve)"
model: dynamic
duration: 50
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [10, 0, 0]
    - [14, 8, 0]        # 2 m/s^2 to 8 m/s
    - [20, 8, 0]
    - [21.143, 0, 0]    # emergency stop: 7 m/s^2
    - [27, 0, 0]
    - [29.667, 8, 0]    # 3 m/s^2 back to 8 m/s
    - [32, 8, 0.08]     # a gentle curve (0.64 m/s^2 lateral)
    - [35, 8, 0.08]
    - [36.143, 0, 0.0]  # emergency stop in the curve: 7 m/s^2
    - [50, 0, 0]
evaluation:
  settle_s: 2
