"""Altitude loop (eq. 3-5) and flatness-based tracking control (eq. 28-35). No ROS imports.

Notation (paper's symbols): flat outputs F1 = z, F2 = x, F3 = y, F4 = psi; theta pitch,
phi roll (ZYX Euler). With u1 from the altitude loop the horizontal dynamics are eq. 28:

    [x_dd, y_dd] = G * M(psi) @ w,   G = Nu_z + g,   w = (tan(theta), tan(phi)/cos(theta)),
    M(psi) = [[cos psi, sin psi], [sin psi, -cos psi]]      (M is symmetric and M @ M = I)

so eq. 29 is w = M(psi) [x_dd, y_dd] / G. Differentiating twice makes (x^(4), y^(4)) affine in
(theta_dd, phi_dd) = (u2, u3) (and in psi_dd = u4): that is the exact flat map used both by
the open-loop inputs of eq. 31 and by the exact feedback-linearising controller.

Errata handled here (documented in docs/conventions.md):
* eq. 31 prints cos(psi_d) y_dd_d inside arctan; eq. 29 (and the derivation) give sin(psi_d).
* eq. 33-35 are small-angle with psi ~ 0: theta_dd ~ x^(4)/g but phi_dd ~ -y^(4)/g (roll tilts
  the thrust towards -y, first line of eq. 28). Our `paper` controller keeps eq. 35's
  structure but maps the correction through M(psi) (which is the psi ~ 0 sign fix for roll
  and restores psi), and divides it by g as eq. 34 does, so Table 1's binomial gains place
  the error poles where they were designed, (s+1)^4.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from flatservo_common.jit import kernel
from flatservo_common.world.vehicle import thrusts

from .gains import AltitudeGains, FlatnessGains, TABLE1

G0 = 9.81
COS_TILT_MIN = 0.25  # eq. 3 guard: cos(theta)cos(phi) is kept >= this (tilt <= 75.5 deg)


# ---------------------------------------------------------------------------------------
# Flat-output reference: what the IBVS trajectory generator hands to the controller
# ---------------------------------------------------------------------------------------
@dataclass
class FlatReference:
    """Desired flat outputs and derivatives at one instant.

    x[i], y[i] = i-th time derivative (i = 0..4) of x_d, y_d; z[i] of z_d (i = 0..4);
    psi[i] (i = 0..2) of psi_d.
    """

    x: tuple = (0.0,) * 5
    y: tuple = (0.0,) * 5
    z: tuple = (0.0,) * 5
    psi: tuple = (0.0,) * 3


@kernel
def wrap_angle(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# ---------------------------------------------------------------------------------------
# eq. 3 and eq. 5: altitude loop
# ---------------------------------------------------------------------------------------
def altitude_new_input(zd, z: float, z_dot: float, gains: AltitudeGains) -> float:
    """eq. 5: Nu_z = z_dd_d + k11 (z_dot_d - z_dot) + k12 (z_d - z); zd = (z_d, z_dot_d, z_dd_d, ...)."""
    return _nu_z(float(zd[0]), float(zd[1]), float(zd[2]), float(z), float(z_dot), float(gains.k11), float(gains.k12))


@kernel
def _nu_z(zd0, zd1, zd2, z, z_dot, k11, k12):
    return zd2 + k11 * (zd1 - z_dot) + k12 * (zd0 - z)  # eq. 5


@kernel
def altitude_thrust(nu_z, theta, phi, g=G0, disturbance_z=0.0):
    """eq. 3: u1 = (Nu_z + g) / (cos theta cos phi), guarded so cos theta cos phi != 0.

    disturbance_z is an estimated external vertical acceleration to cancel (0 in the paper).
    """
    c = math.cos(theta) * math.cos(phi)
    if COS_TILT_MIN > c:  # max(c, COS_TILT_MIN), as Python's max
        c = COS_TILT_MIN
    return (nu_z + g - disturbance_z) / c


# ---------------------------------------------------------------------------------------
# The exact flat map of the x/y chain
# ---------------------------------------------------------------------------------------
@kernel
def _Mv(c, s, v0, v1):
    return c * v0 + s * v1, s * v0 - c * v1  # M = [[c, s], [s, -c]]


@kernel
def _Mpv(c, s, v0, v1):
    return -s * v0 + c * v1, c * v0 + s * v1  # M'(psi) = dM/dpsi = [[-s, c], [c, s]]


@kernel
def w_and_rate(theta, phi, theta_d, phi_d):
    """w = (tan theta, tan phi / cos theta) and its time derivative from angles and rates."""
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    sec_t, sec2_p = 1.0 / ct, 1.0 / (cp * cp)
    w = (tt, tp * sec_t)
    wd = (sec_t * sec_t * theta_d, sec2_p * sec_t * phi_d + tp * sec_t * tt * theta_d)
    return w, wd


@kernel
def translational_chain(theta, phi, psi, theta_d, phi_d, psi_d, G, G_d):
    """Model (x_dd, y_dd) and (x_ddd, y_ddd) from attitude, rates and G = Nu_z + g (eq. 28)."""
    c, s = math.cos(psi), math.sin(psi)
    w, wd = w_and_rate(theta, phi, theta_d, phi_d)
    Mw = _Mv(c, s, w[0], w[1])
    Mpw = _Mpv(c, s, w[0], w[1])
    Mwd = _Mv(c, s, wd[0], wd[1])
    acc = (G * Mw[0], G * Mw[1])
    jerk = (G_d * Mw[0] + G * (psi_d * Mpw[0] + Mwd[0]), G_d * Mw[1] + G * (psi_d * Mpw[1] + Mwd[1]))
    return acc, jerk


@kernel
def angle_accels_for_snap(theta, phi, psi, theta_d, phi_d, psi_d, psi_dd, G, G_d, G_dd, snap):
    """Exact inverse: (theta_dd, phi_dd) that give (x^(4), y^(4)) = snap.

    From a = G M w:  a_dd = G_dd M w + 2 G_d (psi_d M' w + M w_d)
                          + G (psi_dd M' w - psi_d^2 M w + 2 psi_d M' w_d + M w_dd),
    solved for w_dd (M^-1 = M), then w_dd = J (theta_dd, phi_dd) + h solved for the angles.
    """
    c, s = math.cos(psi), math.sin(psi)
    w, wd = w_and_rate(theta, phi, theta_d, phi_d)
    Mw, Mpw = _Mv(c, s, w[0], w[1]), _Mpv(c, s, w[0], w[1])
    Mwd, Mpwd = _Mv(c, s, wd[0], wd[1]), _Mpv(c, s, wd[0], wd[1])
    r0 = (snap[0] - G_dd * Mw[0] - 2 * G_d * (psi_d * Mpw[0] + Mwd[0])
          - G * (psi_dd * Mpw[0] - psi_d * psi_d * Mw[0] + 2 * psi_d * Mpwd[0]))
    r1 = (snap[1] - G_dd * Mw[1] - 2 * G_d * (psi_d * Mpw[1] + Mwd[1])
          - G * (psi_dd * Mpw[1] - psi_d * psi_d * Mw[1] + 2 * psi_d * Mpwd[1]))
    wdd = _Mv(c, s, r0 / G, r1 / G)
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    sec_t, sec2_p = 1.0 / ct, 1.0 / (cp * cp)
    # alpha = tan(theta): alpha_dd = sec^2(theta) theta_dd + 2 sec^2(theta) tan(theta) theta_d^2
    theta_dd = wdd[0] * ct * ct - 2.0 * tt * theta_d * theta_d
    # beta = tan(phi) sec(theta)
    h_beta = (2 * sec2_p * tp * sec_t * phi_d * phi_d + 2 * sec2_p * sec_t * tt * theta_d * phi_d
              + tp * (sec_t * tt * tt + math.pow(sec_t, 3.0)) * theta_d * theta_d)
    phi_dd = (wdd[1] - tp * sec_t * tt * theta_dd - h_beta) / (sec2_p * sec_t)
    return theta_dd, phi_dd


def flat_map(ref: FlatReference, g: float = G0):
    """Flat outputs and derivatives -> full state and inputs (eq. 20-23 for this system).

    Returns (state12, (u1, u2, u3, u4)): eq. 29 for theta, phi; their rates; eq. 30/31 for
    u2, u3 (computed exactly, not by numeric differentiation); u4 = psi_dd; u1 from eq. 3.
    """
    state, u = _flat_map(_floats(ref.x, 5), _floats(ref.y, 5), _floats(ref.z, 5), _floats(ref.psi, 3), float(g))
    return list(state), u


def _floats(v, n: int) -> tuple:
    return tuple(float(a) for a in v[:n])


@kernel
def _flat_map(rx, ry, rz, rpsi, g):
    G, G_d, G_dd = rz[2] + g, rz[3], rz[4]
    psi, psi_d, psi_dd = rpsi
    a0, a1, j0, j1 = rx[2], ry[2], rx[3], ry[3]
    c, s = math.cos(psi), math.sin(psi)
    w = _Mv(c, s, a0 / G, a1 / G)                                # eq. 29
    Mpa = _Mpv(c, s, a0, a1)
    Mj = _Mv(c, s, j0, j1)
    Ma = _Mv(c, s, a0, a1)
    wd0 = psi_d * Mpa[0] / G + Mj[0] / G - Ma[0] * G_d / (G * G)
    wd1 = psi_d * Mpa[1] / G + Mj[1] / G - Ma[1] * G_d / (G * G)
    theta = math.atan(w[0])
    phi = math.atan(w[1] * math.cos(theta))
    ct, tt = math.cos(theta), math.tan(theta)
    cp, tp = math.cos(phi), math.tan(phi)
    theta_d = wd0 * ct * ct
    phi_d = (wd1 - tp / ct * tt * theta_d) / (1.0 / (cp * cp) / ct)
    theta_dd, phi_dd = angle_accels_for_snap(theta, phi, psi, theta_d, phi_d, psi_d, psi_dd,
                                             G, G_d, G_dd, (rx[4], ry[4]))
    u1 = G / (ct * cp)
    state = (rx[0], ry[0], rz[0], theta, phi, psi, rx[1], ry[1], rz[1], theta_d, phi_d, psi_d)
    return state, (u1, theta_dd, phi_dd, psi_dd)


# ---------------------------------------------------------------------------------------
# Disturbance observer (improved mode)
# ---------------------------------------------------------------------------------------
@dataclass
class DisturbanceObserver:
    """Estimates the unmodelled acceleration d (wind, drag, rotor saturation) from the measured
    velocity:  v_hat' = a_model + d_hat + l1 (v - v_hat),  d_hat' = l2 (v - v_hat),
    l1 = 2 w_o, l2 = w_o^2 (double pole at -w_o). a_model = u1 R e3 - g e3 (eq. 1, no drag).
    Its state only: the update is the kernel _observe, run inside FlatnessController.compute's kernel."""

    omega: float = 20.0
    v_hat: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    d_hat: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    initialised: bool = False

    @property
    def poles(self) -> tuple[float, float]:
        """(l1, l2) = (2 w_o, w_o^2)."""
        return 2 * self.omega, self.omega ** 2


@kernel
def _observe(dt, v, a, l1, l2, v_hat, d_hat, initialised):
    """One observer step: returns (v_hat, d_hat, initialised); the first step only takes the velocity."""
    if not initialised:
        return v, d_hat, True
    e0, e1, e2 = v[0] - v_hat[0], v[1] - v_hat[1], v[2] - v_hat[2]
    v_new = (v_hat[0] + dt * (a[0] + d_hat[0] + l1 * e0), v_hat[1] + dt * (a[1] + d_hat[1] + l1 * e1),
             v_hat[2] + dt * (a[2] + d_hat[2] + l1 * e2))
    d_new = (d_hat[0] + dt * l2 * e0, d_hat[1] + dt * l2 * e1, d_hat[2] + dt * l2 * e2)
    return v_new, d_new, True


@kernel
def model_acceleration(state, u1, g=G0):
    th, ph, ps = state[3], state[4], state[5]
    cth, sth, cph, sph, cps, sps = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph), math.cos(ps), math.sin(ps)
    return (u1 * (cps * sth * cph + sps * sph), u1 * (sps * sth * cph - cps * sph), u1 * cth * cph - g)


# ---------------------------------------------------------------------------------------
# The two controllers
# ---------------------------------------------------------------------------------------
@dataclass
class FlatnessController:
    """Altitude loop + flatness tracking control.

    variant = "paper": u1 by eq. 3/5; (u2, u3, u4) = eq. 31 open loop (exact flat map of the
        reference, errata fixed) + eq. 35 correction computed on the flat outputs' derivatives
        and mapped to (theta_dd, phi_dd) by the small-angle eq. 33-34 (divided by g, through
        M(psi)).
    variant = "exact": same altitude loop; (u2, u3) from exact feedback linearisation of the
        4th-order x/y chain using the full state (no small angle, no psi ~ 0), so that
        e^(4) + k21 e^(3) + k22 e'' + k23 e' + k24 e = 0 holds exactly in the model.
    disturbance_observer: optional DisturbanceObserver whose estimate is cancelled (improved).

    The error derivatives e'' and e''' use the model's (x_dd, x_ddd) from the measured
    attitude and rates (eq. 28), since accelerations are not measured.
    """

    variant: str = "exact"
    gains: FlatnessGains = TABLE1
    altitude_gains: AltitudeGains = field(default_factory=AltitudeGains)
    g: float = G0
    u1_max: float = math.inf
    observer: DisturbanceObserver | None = None
    vehicle: object = None  # a flatservo_common.world.vehicle.QuadrotorParams: with it, commands are desaturated
    tilt_cap_deg: float = math.inf  # improved: the tilt the tracking never asks beyond (_tilt_barrier)
    barrier_rate: float = 12.0      # [1/s] of the tilt barrier
    tilt_guard_deg: float = math.inf  # improved: from this tilt on the barrier accounts for G's motion (_tilt_barrier)
    guard_rate: float = 12.0          # [1/s] of the tilt barrier above tilt_guard_deg

    def __post_init__(self):
        if self.variant not in ("paper", "exact"):
            raise ValueError(f"controller variant must be 'paper' or 'exact', got {self.variant!r}")
        self._last_u1 = self.g
        self._static = None  # compute's converted constants
        self.u1_clipped = 0
        self.desaturated = 0
        self.tilt_limited = 0
        self.tilt_bound_active = 0  # steps in which the tilt barrier was the tighter (_tilt_barrier)
        self._tan_cap = math.tan(math.radians(self.tilt_cap_deg)) if self.tilt_cap_deg < 90 else math.inf
        self._tan_guard = math.tan(math.radians(self.tilt_guard_deg)) if self.tilt_guard_deg < 90 else math.inf
        self._desat = RotorBudget(self.vehicle) if self.vehicle is not None else None

    def compute(self, state, ref: FlatReference, dt: float):
        """Inputs (u1, u2, u3, u4) for the measured 12-state `state` and the reference: one call of the compiled
        step (_control_step) with this controller's gains, limits and memory (observer, counters)."""
        obs, desat = self.observer, self._desat
        st = self._static
        if (st is None or st[0] is not self.gains or st[1] is not self.altitude_gains or st[2] != self.u1_max
                or st[3] != self.variant):  # the constants, converted once (again when one is replaced)
            kg, gains = self.altitude_gains, self.gains
            consts = (float(self.g), float(kg.k11), float(kg.k12), tuple(map(float, gains.kpsi)), tuple(map(float, gains.kx)),
                      tuple(map(float, gains.ky)), self.variant == "exact", float(self.u1_max))
            self._static = (gains, kg, self.u1_max, self.variant, consts)
        g, k11, k12, kpsi, kx, ky, exact, u1_max = self._static[4]
        if obs is not None:
            l1, l2 = obs.poles
            v_hat, d_hat, initialised = tuple(obs.v_hat), tuple(obs.d_hat), obs.initialised
        else:
            l1 = l2 = 0.0
            v_hat = d_hat = _ZERO3
            initialised = False
        out = _control_step(
            tuple(map(float, state)), tuple(map(float, ref.x)), tuple(map(float, ref.y)), tuple(map(float, ref.z)),
            tuple(map(float, ref.psi)), float(dt), g, k11, k12, kpsi, kx, ky, exact, u1_max, float(self._last_u1),
            obs is not None, l1, l2, v_hat, d_hat, initialised, self._tan_cap, self._tan_guard, float(self.barrier_rate),
            float(self.guard_rate), desat is not None, desat.rows if desat else _ZERO44, desat.lo if desat else 0.0,
            desat.hi if desat else 0.0)
        u, v_hat, d_hat, initialised, clipped, limited, bound_active, scaled = out
        if obs is not None:
            obs.v_hat, obs.d_hat, obs.initialised = list(v_hat), list(d_hat), initialised
        self.u1_clipped += clipped
        self.tilt_limited += limited
        self.tilt_bound_active += bound_active
        if desat is not None:
            desat.last_scaled = scaled
            self.desaturated += scaled
        self._last_u1 = u[0]
        return u


_ZERO3 = (0.0, 0.0, 0.0)
_ZERO44 = ((0.0,) * 4,) * 4


@kernel
def _control_step(state, rx, ry, rz, rpsi, dt, g, k11, k12, kpsi, kx, ky, exact, u1_max, last_u1, has_obs, l1, l2,
                  v_hat, d_hat, obs_init, tan_cap, tan_guard, barrier_rate, guard_rate, has_desat, rows, lo, hi):
    """FlatnessController.compute, compiled: returns ((u1, u2, u3, u4), v_hat, d_hat, observer initialised,
    u1 clipped, tilt limited, tilt bound active, desaturated) -- the last four 0 or 1, the controller's counters."""
    x, y, z, th, ph, ps, vx, vy, vz, wth, wph, wps = state
    d0 = d1 = d2 = 0.0
    if has_obs:
        v_hat, d_hat, obs_init = _observe(dt, (vx, vy, vz), model_acceleration(state, last_u1, g), l1, l2, v_hat, d_hat,
                                          obs_init)
        d0, d1, d2 = d_hat
    # --- loop 1: eq. 5, eq. 3 ---------------------------------------------------------
    nu_z = _nu_z(rz[0], rz[1], rz[2], z, vz, k11, k12)
    u1 = altitude_thrust(nu_z, th, ph, g, d2)
    clipped = 0
    if u1 > u1_max:
        u1 = u1_max
        clipped = 1
    # G = u1 cos(theta)cos(phi) and its derivatives along the closed altitude loop
    # (z_dd = Nu_z once the estimated vertical disturbance is cancelled):
    G = nu_z + g - d2
    nu_z_d = rz[3] + k11 * (rz[2] - nu_z) + k12 * (rz[1] - vz)
    nu_z_dd = rz[4] + k11 * (rz[3] - nu_z_d) + k12 * (rz[2] - nu_z)
    # --- yaw: eq. 35 third line -------------------------------------------------------
    u4 = rpsi[2] + kpsi[0] * (rpsi[1] - wps) + kpsi[1] * wrap_angle(rpsi[0] - ps)
    # --- x/y chain --------------------------------------------------------------------
    acc_thrust, jerk = translational_chain(th, ph, ps, wth, wph, wps, G, nu_z_d)
    acc0, acc1 = acc_thrust[0] + d0, acc_thrust[1] + d1
    corr0 = kx[0] * (rx[3] - jerk[0]) + kx[1] * (rx[2] - acc0) + kx[2] * (rx[1] - vx) + kx[3] * (rx[0] - x)
    corr1 = ky[0] * (ry[3] - jerk[1]) + ky[1] * (ry[2] - acc1) + ky[2] * (ry[1] - vy) + ky[3] * (ry[0] - y)
    limited = bound_active = 0
    if exact:
        s0, s1 = rx[4] + corr0, ry[4] + corr1
        if tan_cap < math.inf:
            s0, s1, limited, bound_active = _tilt_barrier(acc_thrust[0], acc_thrust[1], jerk[0], jerk[1], s0, s1, G, nu_z_d,
                                                          nu_z_dd, tan_cap, tan_guard, barrier_rate, guard_rate)
        u2, u3 = angle_accels_for_snap(th, ph, ps, wth, wph, wps, u4, G, nu_z_d, nu_z_dd, (s0, s1))
    else:
        u2d, u3d = _flat_map(rx, ry, rz, rpsi, g)[1][1:3]              # eq. 31 (sin fixed)
        c, s = math.cos(ps), math.sin(ps)
        u2 = u2d + (c * corr0 + s * corr1) / g                         # eq. 34-35, psi restored
        u3 = u3d + (s * corr0 - c * corr1) / g                         # roll sign fixed
    scaled = 0
    if has_desat:
        u1, u2, u3, u4, scaled = _fit(rows, lo, hi, u1, u2, u3, u4)
    return (u1, u2, u3, u4), v_hat, d_hat, obs_init, clipped, limited, bound_active, scaled


@kernel
def _tilt_barrier(r0, r1, rd0, rd1, s0, s1, G, G_d, G_dd, tan_cap, tan_guard, lam, lq):
    """The tilt never beyond the cap (tan_cap = tan(tilt_cap_deg)), whatever the reference or the wind asks
    (improved mode); returns (snap, limited, bound_active).
    r = G M w is the thrust's horizontal acceleration (eq. 28 without the disturbance), rd its
    derivative, snap = (s0, s1) its second derivative as commanded, G = u1 cos(theta) cos(phi) with its
    derivatives G_d, G_dd along the closed altitude loop (eq. 5); tan(tilt) = |r| / G. Two
    second-order control barrier functions (h'' + 2 l h' + l^2 h >= 0, l = barrier_rate), both met by
    cutting the snap's component along r (they bound the same scalar r . s; the tighter one acts):
    * horizontal acceleration, h = A^2 - |r|^2 with A = G tan(cap) at the present G (held constant):
      r . s <= l^2 h / 2 - |rd|^2 - 2 l r . rd. While G rises (a climb) it also keeps |r| from
      following G up at once.
    * from tilt_guard_deg on (tan_guard), the tilt itself, h = T^2 - |q|^2 with q = r / G, |q| = tan(tilt),
      T = tan(cap), at the rate lq = guard_rate:
      q' = (r' - q G') / G, q'' = (s - 2 q' G' - q G'') / G, hence
      q . s <= G (l^2 h / 2 - |q'|^2 - 2 l q . q') + 2 (q . q') G' + |q|^2 G''.
      Without it the tilt passed the cap whenever G fell near it -- thrust easing off after a climb
      in strong wind: 39.5 deg in the wind Monte Carlo (wind 9.7 m/s, seed 1715426881). Only near the
      cap: lower down, in a fast altitude transient (G' = -24 m/s^3 at start-up), it cut the
      horizontal acceleration at 7 deg of tilt, for no safety the first barrier did not already give.
    What is cut is tracking: the quadrotor gives up position (and pixels) before tilt."""
    rr = r0 * r0 + r1 * r1
    if rr <= 1e-12 or G <= 1e-6:
        return s0, s1, 0, 0
    A = G * tan_cap
    bound = lam * lam * (A * A - rr) / 2 - (rd0 * rd0 + rd1 * rd1) - 2 * lam * (r0 * rd0 + r1 * rd1)
    qq = rr / (G * G)
    bound_active = 0
    if qq >= tan_guard * tan_guard:
        q0, q1 = r0 / G, r1 / G
        qd0, qd1 = (rd0 - q0 * G_d) / G, (rd1 - q1 * G_d) / G
        q_qd = q0 * qd0 + q1 * qd1
        h = tan_cap * tan_cap - qq
        bound_q = G * (G * (lq * lq * h / 2 - (qd0 * qd0 + qd1 * qd1) - 2 * lq * q_qd) + 2 * q_qd * G_d + qq * G_dd)
        if bound_q < bound:
            bound = bound_q
            bound_active = 1
    rs = r0 * s0 + r1 * s1
    if rs <= bound:
        return s0, s1, 0, bound_active
    k = (rs - bound) / rr
    return s0 - k * r0, s1 - k * r1, 1, bound_active


class RotorBudget:
    """Desaturation (improved mode): a command (u1, u2, u3, u4) whose rotor thrusts (eq. 2 inverted)
    leave [T_min, T_max] is brought back inside by giving up, in this order, yaw acceleration u4, then
    roll and pitch acceleration (u2, u3 scaled together, so the tilt direction is kept), then
    thrust -- instead of letting the rotors clip each thrust independently, which turns an
    over-demand into an arbitrary torque and, held for a few steps, into a loss of attitude. Each
    stage keeps the largest fraction of its input that fits (the thrusts are linear in it). The work is
    the kernel _fit, on the plant's own inverse of eq. 2 (flatservo_common.world.vehicle.thrusts)."""

    MARGIN = 0.005  # of the thrust range, kept free: a command on the limit stays inside it after rounding

    def __init__(self, vehicle):
        span = vehicle.thrust_max - vehicle.thrust_min
        self.lo, self.hi = vehicle.thrust_min + self.MARGIN * span, vehicle.thrust_max - self.MARGIN * span
        self.rows = vehicle.unmixer_rows
        self.last_scaled = 0

    def fit(self, u1, u2, u3, u4):
        *u, self.last_scaled = _fit(self.rows, self.lo, self.hi, float(u1), float(u2), float(u3), float(u4))
        return tuple(u)


@kernel
def _largest(rows, lo, hi, b1, b2, b3, b4, f1, f2, f3, f4):
    """The largest k in [0, 1] with base + k (full - base) inside the limits (0 if none)."""
    k = 1.0
    tb, tf = thrusts(rows, b1, b2, b3, b4), thrusts(rows, f1, f2, f3, f4)
    for i in range(4):
        b, f = tb[i], tf[i]
        d = f - b
        if f > hi and d > 0:
            m = (hi - b) / d
            m = m if m > 0.0 else 0.0  # max(0.0, m), as Python's max (0.0 unless m > 0.0)
            k = m if m < k else k      # min(k, m), as Python's min
        elif f < lo and d < 0:
            m = (lo - b) / d
            m = m if m > 0.0 else 0.0
            k = m if m < k else k
    return k


@kernel
def _inside(rows, lo, hi, u1, u2, u3, u4):
    T = thrusts(rows, u1, u2, u3, u4)
    return min(T[0], T[1], T[2], T[3]) >= lo and max(T[0], T[1], T[2], T[3]) <= hi


@kernel
def _fit(rows, lo, hi, u1, u2, u3, u4):
    """RotorBudget.fit: returns (u1, u2, u3, u4, 1 if anything was given up else 0)."""
    if _inside(rows, lo, hi, u1, u2, u3, u4):
        return u1, u2, u3, u4, 0
    if _inside(rows, lo, hi, u1, u2, u3, 0.0):      # yaw acceleration first
        return u1, u2, u3, _largest(rows, lo, hi, u1, u2, u3, 0.0, u1, u2, u3, u4) * u4, 1
    if _inside(rows, lo, hi, u1, 0.0, 0.0, 0.0):    # then roll and pitch, together
        k = _largest(rows, lo, hi, u1, 0.0, 0.0, 0.0, u1, u2, u3, 0.0)
        return u1, k * u2, k * u3, 0.0, 1
    T0 = thrusts(rows, u1, 0.0, 0.0, 0.0)[0]  # the bare thrust (equal on every rotor) does not fit
    if T0:
        c = lo if lo > T0 else T0  # max(T0, lo)
        c = hi if hi < c else c    # min(., hi)
        return u1 * c / T0, 0.0, 0.0, 0.0, 1
    return u1, 0.0, 0.0, 0.0, 1
