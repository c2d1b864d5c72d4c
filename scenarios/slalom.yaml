# Slalom (beyond the paper): the car weaves at 5 m/s with a sinusoidal yaw rate
# omega(t) = 1.0 sin(0.4 pi (t - 12.5)) rad/s (0.2 Hz): lateral acceleration v * omega up to 5 m/s^2,
# heading swinging +-0.8 rad about the x axis (it starts at -0.8 rad), the path about +-3.2 m.
# `motion.windows` take sums of sinusoids (SUM: {offset, slope, terms}); the ramps are slopes.
name: slalom
description: "sinusoidal weaving at 5 m/s, lateral acceleration up to 5 m/s^2"
model: dynamic
duration: 90
altitude: 5.0
quad_initial: {x: 0.4, y: 0.3, z: 4.6, psi: 0.05}
car_initial: {x: 0.0, y: 0.0, theta: -0.7958}   # -A/w: the heading then swings +-0.8 rad about 0
motion:
  windows:
    - {t_start: 10, t_end: 12.5, v: {offset: -20, slope: 2}}          # 0 -> 5 m/s at 2 m/s^2
    - t_start: 12.5
      t_end: 80
      v: 5
      omega: {terms: [{amp: 1.0, w_pi: 0.4, phase: -15.707963267948966}]}   # phase = -0.4 pi * 12.5
    - {t_start: 80, t_end: 82.5, v: {offset: 165, slope: -2}}        # 5 -> 0 m/s
evaluation:
  settle_s: 2
