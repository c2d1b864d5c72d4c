# Camera faults (beyond the paper): paper-4.2's car, and the camera drops 30 % of its frames at
# random plus every frame of a 1 s burst at t = 60 s. A dropped frame is never published (nor seen
# in-process); which frames drop depends only on (seed, stamp), so every run is the same.
name: frame-drops
description: "paper-4.2's car; 30 % of frames dropped at random plus a 1 s burst"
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
  faults: {drop_rate: 0.3, drop_bursts: [[60, 61]], seed: 7}
evaluation:
  settle_s: 5
