# paper-4.2's car (eq. 38 from t = 20 s) in a strong, gusty wind (beyond the paper): 8 m/s mean from
# 30 deg with Gauss-Markov gusts of 2.4 m/s horizontal / 1.2 m/s vertical std (tau 2 s).
name: gusty
description: "paper-4.2's car in 8 m/s mean wind with 2.4 m/s gusts"
model: dynamic
duration: 200
altitude:
  offset: 5.0
  terms: [{amp: 0.1, w_pi: 0.04}]
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:
  windows:
    - t_start: 20
      t_end: 200
      omega1: {offset: 20, terms: [{amp: 20, w_pi: 0.00026}]}
      omega2: {offset: 20, terms: [{amp: 20, w_pi: 0.0002}]}
wind: {speed: 8.0, direction_deg: 30, gusts: true, sigma_h: 2.4, sigma_w: 1.2, tau: 2.0}
evaluation:
  settle_s: 5
