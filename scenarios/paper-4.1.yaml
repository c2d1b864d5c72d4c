# Paper Sec. 4.1: performance of the trajectory generator alone (FOV constraint).
# Kinematic: the camera moves exactly along the generated trajectory (no quadrotor dynamics),
# at the constant altitude z_d = 5 m. The car starts just below the quadrotor and moves at once.
name: paper-4.1
description: "Sec. 4.1 - Dynamic IBVS generator alone, car driven by eq. 37 for 120 s"
model: kinematic
duration: 120
altitude:                 # z_d(t) = 5 m
  offset: 5.0
quad_initial: {x: 0.3, y: -0.2, z: 5.0, psi: 0.1}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:                   # eq. 37: w1 = 20 sin(0.2 pi t), w2 = 20 sin(0.22 pi t), t in [0, 120]
  windows:
    - t_start: 0
      t_end: 120
      omega1: {terms: [{amp: 20, w_pi: 0.2}]}
      omega2: {terms: [{amp: 20, w_pi: 0.22}]}
evaluation:
  settle_s: 20            # metrics from 20 s after the car starts
