"""Reference smoothing: turns the generator's (x_r, y_r, psi_r) and rates into a flat-output
reference with mutually consistent derivatives (x_d, y_d up to the 4th, psi_d up to the 2nd).
No ROS imports.

Eq. 6 integrates velocities, so x_r is only C^1, while eq. 31/35 need x_d^(4). A chain of
integrators with piecewise-constant snap is driven towards the generator's state:

    a_tgt = sat_{a_max}( a_ff + k_v (x_dot_r + k_p (x_r - x_d) - x_dot_d) )   (feed-forwards)
    x_d^(4) = w^2 (a_tgt - x_dd_d) - 2 w x_ddd_d                                (critically damped)

Linear part: s^4 + 2w s^3 + w^2 s^2 + w^2 k_v s + w^2 k_v k_p (checked Hurwitz). Ramps are
followed with zero error; a constant acceleration A with error (A - a_ff)/(k_p k_v), where a_ff
is the generator's acceleration feed-forward (the estimated target acceleration in improved
mode, 0 in paper mode). The velocity command in parentheses is bounded by v_max (improved mode;
the feed-forward is dropped while it is), so the reference's speed stays near v_max; jerk and snap
are bounded by j_max, s_max (improved): by the flat map the jerk sets the attitude rate
(theta_dot ~ x_ddd / g) and the snap the attitude acceleration (theta_dd ~ x^(4) / g, which the rotors
must produce, eq. 2), so a noisy or jumping target cannot ask for more than they can give. Because the
critically damped stage has a non-negative impulse response, |x_dd_d| <= a_max whenever the
target is bounded by a_max: the saturation is the feasibility limit (tilt <= atan(a_max/g)).
Within a step the snap is constant and the chain is integrated exactly (a quartic), so each
published derivative is exactly the time derivative of the previous one.

Heading: psi_dd_d = clip(w_psi^2 (psi_r - psi_d) + 2 w_psi (psi_dot_r - psi_dot_d), +-psi_dd_max).
The yaw authority of a quadrotor is small (eq. 2: u4 = C (T1 - T2 + T3 - T4)/I3, about 4 rad/s^2
for the default airframe), so an unlimited heading reference saturates the rotors and costs
thrust; improved mode limits psi_dd_d.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .gains import GainError, check_hurwitz


def chain_step(x: float, v: float, a: float, j: float, s: float, dt: float) -> list:
    """(x, v, a, j) after dt with a constant snap s: the exact quartic, so each derivative stays
    the time derivative of the one before (the reference smoother and target_loss.AltitudeOffset)."""
    return [x + v * dt + a * dt ** 2 / 2 + j * dt ** 3 / 6 + s * dt ** 4 / 24,
            v + a * dt + j * dt ** 2 / 2 + s * dt ** 3 / 6,
            a + j * dt + s * dt ** 2 / 2,
            j + s * dt]


@dataclass
class SmootherParams:
    omega: float = 12.0
    k_v: float = 4.0
    k_p: float = 2.0
    a_max: float = math.inf  # m/s^2, horizontal acceleration bound (inf = no limit)
    v_max: float = math.inf  # m/s, horizontal speed bound of the velocity command (inf = no limit)
    j_max: float = math.inf  # m/s^3, bound on |x_ddd_d| per axis (inf = no limit)
    s_max: float = math.inf  # m/s^4, bound on |x_d^(4)| per axis (inf = no limit)
    omega_psi: float = 8.0
    c_jerk: float | None = None   # jerk-error gain of the snap law (None: 2 omega, critically damped)
    psi_dd_max: float = math.inf  # rad/s^2
    psi_d_max: float = math.inf   # rad/s, bound on |psi_dot_d| (inf = no limit)

    def __post_init__(self):
        for n in ("omega", "k_v", "k_p", "omega_psi"):
            v = getattr(self, n)
            if not (math.isfinite(v) and v > 0):
                raise GainError(f"reference smoother {n} = {v!r} must be a positive number")
        for n in ("a_max", "psi_dd_max", "psi_d_max", "v_max", "j_max", "s_max"):
            if not getattr(self, n) > 0:
                raise GainError(f"reference smoother {n} = {getattr(self, n)!r} must be > 0")
        w = self.omega
        if self.c_jerk is not None and not (math.isfinite(self.c_jerk) and self.c_jerk > 0):
            raise GainError(f"reference smoother c_jerk = {self.c_jerk!r} must be a positive number")
        check_hurwitz("reference smoother (c_jerk, omega, k_v, k_p)",
                      (self.cj, w * w, w * w * self.k_v, w * w * self.k_v * self.k_p))

    @property
    def cj(self) -> float:
        return 2 * self.omega if self.c_jerk is None else self.c_jerk

    @staticmethod
    def poles(p: float, **limits) -> "SmootherParams":
        """All four poles of the chain's linear part at -p: s^4 + c_j s^3 + w^2 s^2 + w^2 k_v s + w^2 k_v k_p
        = (s + p)^4, i.e. c_j = 4p, w = sqrt(6) p, k_v = 2p/3, k_p = p/4."""
        return SmootherParams(omega=math.sqrt(6.0) * p, k_v=2 * p / 3, k_p=p / 4, c_jerk=4 * p, **limits)


@dataclass
class ReferenceSmoother:
    params: SmootherParams = field(default_factory=SmootherParams)

    def __post_init__(self):
        self.chain = [[0.0] * 4, [0.0] * 4]  # per axis: (p, v, a, j)
        self.psi = [0.0, 0.0]
        self.limited_steps = 0

    def reset(self, x: float, y: float, psi: float) -> None:
        self.chain = [[x, 0.0, 0.0, 0.0], [y, 0.0, 0.0, 0.0]]
        self.psi = [psi, 0.0]

    def step(self, dt: float, pos_r, vel_r, psi_r: float, psi_dot_r: float, acc_ff=(0.0, 0.0), jerk_ff=(0.0, 0.0),
             snap_ff=(0.0, 0.0), psi_dd_ff: float = 0.0, a_scale: float = 1.0):
        """Reference at the current instant, then advance by dt. acc_ff, jerk_ff, snap_ff: the
        generated trajectory's own acceleration, jerk and snap (improved mode: taylor.trailer), psi_dd_ff
        its heading's acceleration; with all four the chain follows the generated trajectory without
        lag (zero in paper mode: the published structure). a_scale: this step's acceleration bound is
        a_max * a_scale (improved: (g + z_dd_d) / g, so the bound is on the tilt, atan(a / (g + z_dd)),
        whatever the vertical acceleration).

        Returns (x_derivs[5], y_derivs[5], psi_derivs[3]).
        """
        p = self.params
        w, cj = p.omega, p.cj
        vc = [vel_r[i] + p.k_p * (pos_r[i] - self.chain[i][0]) for i in range(2)]
        vn = math.hypot(vc[0], vc[1])
        if vn > p.v_max:  # speed bound: the command is scaled, the feed-forward dropped
            vc = [c * p.v_max / vn for c in vc]
            acc_ff = jerk_ff = snap_ff = (0.0, 0.0)
            self.limited_steps += 1
        tgt = [acc_ff[i] + p.k_v * (vc[i] - self.chain[i][1]) for i in range(2)]
        n = math.hypot(tgt[0], tgt[1])
        a_max = p.a_max * a_scale
        if n > a_max:
            tgt = [t * a_max / n for t in tgt]
            jerk_ff = snap_ff = (0.0, 0.0)  # the bound, not the trajectory, sets the acceleration now
            self.limited_steps += 1
        out = []
        for i in range(2):
            x, v, a, j = self.chain[i]
            s = w * w * (tgt[i] - a) + cj * (jerk_ff[i] - j) + snap_ff[i]
            if p.s_max < math.inf or p.j_max < math.inf:  # attitude-rate feasibility (improved mode)
                lo, hi = -p.s_max, p.s_max
                if p.j_max < math.inf:  # the jerk at the end of the step stays within +-j_max
                    lo, hi = max(lo, (-p.j_max - j) / dt), min(hi, (p.j_max - j) / dt)
                s_c = min(max(s, lo), hi) if lo <= hi else (lo if s < lo else hi)
                if s_c != s:
                    s = s_c
                    self.limited_steps += 1
            out.append((x, v, a, j, s))
            self.chain[i] = chain_step(x, v, a, j, s, dt)
        wp = p.omega_psi
        ps, psd = self.psi
        psdd = wp * wp * (psi_r - ps) + 2 * wp * (psi_dot_r - psd) + psi_dd_ff
        if abs(psdd) > p.psi_dd_max:
            psdd = math.copysign(p.psi_dd_max, psdd)
            self.limited_steps += 1
        if p.psi_d_max < math.inf:  # the yaw rate at the end of the step stays within +-psi_d_max
            lo, hi = (-p.psi_d_max - psd) / dt, (p.psi_d_max - psd) / dt
            if not lo <= psdd <= hi:
                psdd = min(max(psdd, lo), hi)
                self.limited_steps += 1
        self.psi = [ps + psd * dt + psdd * dt * dt / 2, psd + psdd * dt]
        return out[0], out[1], (ps, psd, psdd)


@dataclass(frozen=True)
class NoiseSchedule:
    """The improved reference's bandwidth, set by the detections' noise (a noise-adaptive model): with
    clean detections the chain's poles are those of `clean` (fast: the estimate's derivatives can be
    followed), with noisy ones those of `noisy` (slow: the noise is averaged, not flown). sigma_px is the
    target estimator's current measurement-noise estimate, in pixels at the nominal depth; between
    sigma_clean_px and sigma_noisy_px the four gains are interpolated in log(sigma), in steps of 5 %
    (a few parameter sets, cached)."""

    clean: SmootherParams   # gains and the jerk / snap bounds with clean detections
    noisy: SmootherParams   # ... with noisy ones
    sigma_clean_px: float = 0.2
    sigma_noisy_px: float = 1.0

    def __post_init__(self):
        if not 0 < self.sigma_clean_px < self.sigma_noisy_px:
            raise GainError(f"noise schedule: need 0 < sigma_clean_px < sigma_noisy_px, got {self.sigma_clean_px}, "
                            f"{self.sigma_noisy_px}")
        object.__setattr__(self, "_cache", {})
        for k in range(21):  # every interpolated set is checked (Hurwitz) once, here
            self._at(k)

    def _at(self, k: int) -> SmootherParams:
        if k not in self._cache:
            lam = k / 20
            c, n = self.clean, self.noisy
            f = lambda a, b: a + lam * (b - a)  # noqa: E731
            self._cache[k] = SmootherParams(omega=f(c.omega, n.omega), k_v=f(c.k_v, n.k_v), k_p=f(c.k_p, n.k_p),
                                            c_jerk=f(c.cj, n.cj), a_max=c.a_max, v_max=c.v_max, j_max=f(c.j_max, n.j_max),
                                            s_max=f(c.s_max, n.s_max), omega_psi=c.omega_psi, psi_dd_max=c.psi_dd_max,
                                            psi_d_max=c.psi_d_max)
        return self._cache[k]

    def level(self, sigma_px: float) -> int:
        """0 (clean) .. 20 (noisy): where sigma_px sits between sigma_clean_px and sigma_noisy_px, in log."""
        lo, hi = math.log(self.sigma_clean_px), math.log(self.sigma_noisy_px)
        lam = (math.log(max(sigma_px, 1e-12)) - lo) / (hi - lo)
        return int(round(20 * min(1.0, max(0.0, lam))))

    def params_for(self, sigma_px: float) -> SmootherParams:
        return self._at(self.level(sigma_px))

    def feedforward_weight(self, sigma_px: float) -> float:
        """The weight of the estimate's highest derivatives in the feed-forward (jerk, snap, heading
        acceleration): 1 with clean detections, 0 with noisy ones, whose third and fourth derivatives
        are noise."""
        return 1.0 - self.level(sigma_px) / 20

    def settings(self, sigma_px: float) -> tuple[SmootherParams, float]:
        """(params_for, feedforward_weight) of sigma_px, its level found once (the per-step call)."""
        k = self.level(sigma_px)
        return self._at(k), 1.0 - k / 20
