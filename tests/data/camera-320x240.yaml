# paper-4.2 seen by a smaller camera: 320x240 px, fx = fy = 250 px (principal point at the centre), 30 Hz.
# tests/test_graph.py and tests/test_summary.py: the scenario's camera block reaches the camera, ibvs and evaluation.
name: paper-4.2-320x240
description: 'paper-4.2 with a 320x240, fx = fy = 250 px camera (tests: the camera
  block reaches every node)'
model: dynamic
duration: 45
altitude:
  offset: 5.0
  terms:
  - amp: 0.1
    w_pi: 0.04
quad_initial:
  x: 0.4
  y: 0.3
  z: 4.6
  psi: 0.05
car_initial:
  x: 0.0
  y: 0.0
  theta: 0.0
wheels:
  windows:
  - t_start: 20
    t_end: 200
    omega1:
      offset: 20
      terms:
      - amp: 20
        w_pi: 0.00026
    omega2:
      offset: 20
      terms:
      - amp: 20
        w_pi: 0.0002
wind:
  speed: 0.0
  direction_deg: 30
  gusts: true
  tau: 2.0
evaluation:
  settle_s: 20
  targets:
    fov_fraction: '>= 1.0'
    pixel_rms_px: <= 2
    position_rms_m: <= 0.05
    max_tilt_deg: <= 35
camera:
  width: 320
  height: 240
  fx: 250
  fy: 250
  rate: 30
