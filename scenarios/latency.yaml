# Image latency (beyond the paper): paper-4.2's car with 100 ms between a frame's exposure and its
# detection reaching the trajectory generator (20 control steps at 200 Hz; the paper assumes none).
name: latency
description: "paper-4.2's car with 100 ms image latency"
model: dynamic
duration: 100
altitude:
  offset: 5.0
  terms: [{amp: 0.1, w_pi: 0.04}]
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:
  windows:
    - t_start: 20
      t_end: 100
      omega1: {offset: 20, terms: [{amp: 20, w_pi: 0.00026}]}
      omega2: {offset: 20, terms: [{amp: 20, w_pi: 0.0002}]}
camera:
  latency_s: 0.1
evaluation:
  settle_s: 5
