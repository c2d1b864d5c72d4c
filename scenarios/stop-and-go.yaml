# Stop-and-go traffic (beyond the paper): the speed goes up and down between 0 and 5 m/s with ramps
# of at most 3 m/s^2, stops of several seconds, a slight curve, and at t = 55 s one unphysical step
# from standstill to 3 m/s, like eq. 38's at the start of paper-4.2 (a 0 -> 6 m/s step is beyond what a
# 30-degree tilt can follow at 5 m: docs/results.md shows it lost and re-acquired).
name: stop-and-go
description: "speed 0-5 m/s ramped (<= 3 m/s^2), stops, one unphysical 0 -> 3 m/s step at 55 s"
model: dynamic
duration: 75
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
motion:
  table:               # [t s, v m/s, omega rad/s]
    - [0, 0, 0]
    - [10, 0, 0]
    - [12, 5, 0]        # 2.5 m/s^2
    - [20, 5, 0]
    - [21.667, 0, 0]    # brake at 3 m/s^2
    - [25, 0, 0]
    - [26, 3, 0]        # 3 m/s^2
    - [32, 3, 0]
    - [33, 1, 0]        # crawl
    - [38, 1, 0.05]
    - [39.333, 5, 0.1]  # 3 m/s^2 into a slight curve
    - [45, 5, 0.1]
    - [46.667, 0, 0]    # brake at 3 m/s^2
    - [55, 0, 0]
    - [55.001, 3, 0]    # the unphysical step: 0 -> 3 m/s in 1 ms (eq. 38's)
    - [62, 3, 0]
    - [63, 0, 0]
    - [75, 0, 0]
evaluation:
  settle_s: 2
