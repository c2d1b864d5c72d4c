# U-turns and tight turns, left and right (beyond the paper). The car is given by its speed v [m/s]
# and yaw rate omega [rad/s] (`motion.table`, linearly interpolated: every change is a ramp).
# Physically plausible: longitudinal accelerations <= 2 m/s^2, yaw accelerations <= 2 rad/s^2 (the
# steering takes 0.5-0.6 s to reach full lock), lateral accelerations v * omega <= 5 m/s^2. The first U-turn is entered from a faster straight
# (6 m/s, braking to 4 m/s): the case that used to take P out of the image and fly the quadrotor away.
name: u-turns
description: "U-turns (1.0 and 1.2 rad/s at 3.5-5 m/s) and 90-degree turns, left and right"
model: dynamic
duration: 75
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [10, 0, 0]
    - [13, 6, 0]        # 2 m/s^2 to a fast straight
    - [20, 6, 0]
    - [21, 4, 0]        # brake to 4 m/s
    - [21.5, 4, 1.0]    # left U-turn: 1.0 rad/s at 4 m/s (4 m/s^2 lateral), ~190 deg
    - [24.3, 4, 1.0]
    - [24.8, 4, 0]
    - [27, 5, 0]
    - [32, 5, 0]
    - [33, 3.5, 0]
    - [33.6, 3.5, -1.2] # right U-turn: 1.2 rad/s at 3.5 m/s (4.2 m/s^2 lateral), ~190 deg
    - [35.8, 3.5, -1.2]
    - [36.4, 3.5, 0]
    - [37, 3, 0]
    - [42, 3, 0]
    - [42.6, 3, 1.2]    # tight left 90-degree turn at 3 m/s
    - [43.2, 3, 1.2]
    - [43.8, 3, 0]
    - [45, 5, 0]
    - [50, 5, 0]
    - [50.5, 5, -1.0]   # tight right 90-degree turn at 5 m/s (5 m/s^2 lateral)
    - [51.3, 5, -1.0]
    - [51.8, 5, 0]
    - [58, 5, 0]
    - [58.5, 5, 1.0]    # left U-turn at 5 m/s
    - [61.2, 5, 1.0]
    - [61.7, 5, 0]
    - [66, 5, 0]
    - [68.5, 0, 0]      # stop
    - [75, 0, 0]
evaluation:
  settle_s: 2
