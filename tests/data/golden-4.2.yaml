# Golden-bag flight (scripts/make_golden_bags.py): paper-4.2-like, short. The car starts at 1 s and
# accelerates under the eq. 38-style wheel profile; 6 s of flight so the replay tests are quick.
name: golden-4.2
model: dynamic
duration: 6
altitude: {offset: 5.0, terms: [{amp: 0.1, w_pi: 0.04}]}
quad_initial: {x: 0.4, y: 0.3, z: 4.9, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: 0.0}
wheels:
  windows:
    - t_start: 1
      t_end: 6
      omega1: {offset: 20, terms: [{amp: 20, w_pi: 0.00026}]}
      omega2: {offset: 20, terms: [{amp: 20, w_pi: 0.0002}]}
evaluation: {settle_s: 0}
