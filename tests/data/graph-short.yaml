# A short paper-4.2-like flight for graph tests: the car starts at 5 s, metrics from 15 s.
name: graph-short
model: dynamic
duration: 30
altitude: {offset: 5.0, terms: [{amp: 0.1, w_pi: 0.04}]}
quad_initial: {x: 0.4, y: 0.3, z: 4.9, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:
  windows:
    - t_start: 5
      t_end: 30
      omega1: {offset: 20, terms: [{amp: 20, w_pi: 0.00026}]}
      omega2: {offset: 20, terms: [{amp: 20, w_pi: 0.0002}]}
evaluation: {settle_s: 10}
