# Paper Sec. 4.2: the global tracking strategy on the full quadrotor model (eq. 1-2).
# The quadrotor climbs to z_d(t) = 0.1 sin(0.04 pi t) + 5 above the car, which stays still
# until t = 20 s and then drives with eq. 38 (about 3 m/s, slowly turning).
name: paper-4.2
description: "Sec. 4.2 - altitude loop + Dynamic IBVS + flatness control, car driven by eq. 38"
model: dynamic
duration: 200
altitude:                 # z_d(t) = 0.1 sin(0.04 pi t) + 5
  offset: 5.0
  terms: [{amp: 0.1, w_pi: 0.04}]
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:                   # eq. 38 on t in [20, 200]; still before
  windows:
    - t_start: 20
      t_end: 200
      omega1: {offset: 20, terms: [{amp: 20, w_pi: 0.00026}]}
      omega2: {offset: 20, terms: [{amp: 20, w_pi: 0.0002}]}
wind:                     # none by default; --wind MEAN_MPS sets the mean speed (gusts on)
  speed: 0.0
  direction_deg: 30
  gusts: true
  tau: 2.0
evaluation:
  settle_s: 20
  targets:                # the summary's verdict (docs/results.md: the core issue's targets, no wind)
    fov_fraction: ">= 1.0"
    pixel_rms_px: "<= 2"
    position_rms_m: "<= 0.05"
    max_tilt_deg: "<= 35"
