# A fast weave ending in a U-turn (beyond the paper; the case a user tried by hand): the car weaves at
# 6 m/s with a yaw rate swinging +-0.8 rad/s (0.25 Hz: lateral acceleration up to 4.8 m/s^2), speeds
# up to 7 m/s for a second weave, brakes to 4 m/s and U-turns at 1.1 rad/s (4.4 m/s^2 lateral), in
# 3 m/s of wind with gusts, the quadrotor at 6 m. Ramps <= 2 m/s^2, yaw accelerations <= 2.5 rad/s^2.
name: fast-weave
description: "6-7 m/s weave (yaw rate +-0.8 rad/s), a U-turn at the end, 3 m/s gusty wind, 6 m altitude"
model: dynamic
duration: 75
altitude: 6.0
quad_initial: {x: 0.4, y: 0.3, z: 5.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wind: {speed: 3.0, direction_deg: 120, gusts: true}
motion:
  windows:
    - {t_start: 10, t_end: 13, v: {offset: -20, slope: 2}}                 # 0 -> 6 m/s at 2 m/s^2
    - t_start: 13
      t_end: 37
      v: 6
      omega: {terms: [{amp: 0.8, w_pi: 0.5, phase: -20.420352248333657}]}  # phase = -0.5 pi * 13
    - {t_start: 37, t_end: 37.5, v: {offset: -68, slope: 2}}               # 6 -> 7 m/s
    - t_start: 37.5
      t_end: 53.5
      v: 7
      omega: {terms: [{amp: 0.8, w_pi: 0.5, phase: -58.90486225480862}]}   # phase = -0.5 pi * 37.5
    - {t_start: 53.5, t_end: 55, v: {offset: 113.0, slope: -2}}            # 7 -> 4 m/s
    - {t_start: 55, t_end: 58.3, v: 4, omega: 1.1}                         # left U-turn, ~208 deg
    - {t_start: 58.3, t_end: 62, v: 4}
    - {t_start: 62, t_end: 64, v: {offset: 128, slope: -2}}                # 4 -> 0 m/s
evaluation:
  settle_s: 2
