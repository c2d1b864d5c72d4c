"""Target loss as a designed mode of loop 2 (beyond the paper). No ROS imports.

The paper assumes P is always in the image. A real car leaves it: sharp turns, bridges, trees,
dropped frames, a slow detector. `TargetTracker` owns the target estimator of the improved mode
(ibvs.TargetEstimator) and decides, at every control step, what the Dynamic IBVS law (eq. 16-17)
is fed with:

* TRACKING   -- accepted detections are recent: P and its velocity/acceleration are the filter's
               prediction at t (what the improved mode always did).
* PREDICTING -- no accepted detection for more than `track_timeout_s` (measured on the frames'
               stamps, pipeline latency allowed for): the estimate coasts for at most
               `predict_horizon_s` (its acceleration decaying, no jerk: `_coast`), the filter's
               covariance growing; `confirm_frames` consistent
               detections inside the gate of that prediction resume TRACKING (the track is updated
               with them; a single one is not trusted: at low altitude a random pixel falls inside
               a 2 m gate often).
* SEARCHING  -- past the horizon: a safe reference. The point P moves on from where the prediction
               ended along the road a car that kept going would take: the last velocity turning at the
               turn rate seen last (a curve, a U-turn, a figure-eight go on under a bridge; bounded by a
               5 m radius and target_accel_max sideways) and decaying exponentially (time constant
               `drift_tau_s`: the path is bounded by |v| tau, never an unbounded extrapolation); the
               altitude loop climbs towards `search_ceiling_m` to widen the
               field of view (paper Sec. 4.1: the altitude can be controlled independently). A
               detection within the search radius (grows with the time lost at the car's maximum
               speed) starts a tentative track; `confirm_frames` mutually consistent detections in
               a row re-acquire it (M-of-M confirmation: random pixels are never followed) and the
               quadrotor descends back to z_d(t) along the same smooth chain.

The run starts in SEARCHING with no track (nothing seen yet). A detection far outside the gate
(a jump of hundreds of pixels, a NaN, a pixel off the sensor) is rejected and counted, never
blindly followed; if such detections persist the track times out and the consistent new point is
confirmed through SEARCHING like any re-acquisition.

Gate: per axis, innovation^2 / (predicted position variance + measurement variance + floor^2),
summed, <= chi2 (2 dof; 13.8 = 99.9 %). The floor (default 0.5 m, ~50 px at the nominal 4.1 m
depth) covers what the filter does not model (a partly occluded hood biases the centroid by up to
half its length). With it, 300 px (about 3 m) is far outside the gate.

paper mode (`enabled=False`) is the paper as published: every detection is taken, the last one is
held forever, no climb; the state is still classified (TRACKING/PREDICTING by the same timeout) so
the same metrics can be reported for both modes.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from .reference import chain_step

TRACKING, PREDICTING, SEARCHING = 0, 1, 2
STATE_NAMES = {TRACKING: "tracking", PREDICTING: "predicting", SEARCHING: "searching"}


class LossPolicyError(ValueError):
    pass


@dataclass(frozen=True)
class LossPolicy:
    """Parameters of the target-loss mode (see the module docstring); all validated.

    track_timeout_s: age of the newest accepted detection (beyond the pipeline latency) after which
        the track is PREDICTING; 0.15 s is 4.5 frames at 30 Hz, so a single dropped or
        undetected frame does not count as a loss.
    predict_horizon_s: how long the motion model may coast without a measurement.
    coast_accel_tau_s / target_accel_max_mps2: how it coasts. The estimate at the newest accepted
        detection is carried on with its acceleration clamped to target_accel_max_mps2 (above every
        car's: a hard brake 7.5 m/s^2, 0.5 g sideways; world/plausibility.py) and decaying with the
        time constant coast_accel_tau_s (the mean of Singer's manoeuvre model: the acceleration a
        first-order Markov process), its jerk dropped. The filter's own extrapolation carries the
        last jerk on as a cubic: a single biased detection as the hood slides under a bridge (a
        3.5 px step, read as -9 m/s^2 and -40 m/s^3) reversed the predicted car within 0.3 s.
    search_ceiling_m: altitude the search climbs to (z_d(t) is never lowered by the search): 20 m, a
        footprint of 32 x 24 m (at 9.1 m it is 14.6 x 11 m; the car a generated world hides under a bridge
        or a tree row for 2-10 s can be 5-20 m from where a car that kept going would be); the hood is
        still 22 x 16 px there.
    guard_ceiling_m: altitude the field-of-view guard climbs to (below).
    climb_rate_mps / descend_rate_mps: limits of the altitude offset's rate.
    drift_tau_s: time constant of the decaying velocity while SEARCHING.
    drift_min_track_s: a track confirmed less than this before it was lost does not drift (its
        velocity, from a few points, is not trusted): the search holds its last position.
    gate_floor_m, gate_chi2: the gate described above.
    confirm_frames: consistent detections in a row that (re-)acquire a track.
    target_speed_max_mps: the fastest the car is assumed to move (search radius growth, tentative
        track consistency, clamp of the drifting velocity).
    fov_guard_on / fov_guard_off / fov_guard_hold_s / fov_guard_lookahead_s: the field-of-view guard.
        While TRACKING, when the newest detection, extrapolated fov_guard_lookahead_s ahead with its
        image velocity, is more than fov_guard_on of the way from the principal point to the image
        border (r = max(|u - c_u| / (W/2), |v - c_v| / (H/2))), the altitude loop climbs towards the
        guard ceiling -- the paper's own remedy (Sec. 1, 4.1: the altitude is controlled
        independently, and a higher camera sees more) -- and descends again once the detections
        have stayed within fov_guard_off for fov_guard_hold_s. The desired point is at 0.34.
    """

    enabled: bool = True
    track_timeout_s: float = 0.15
    predict_horizon_s: float = 1.0
    coast_accel_tau_s: float = 0.5
    target_accel_max_mps2: float = 8.0
    search_ceiling_m: float = 20.0
    guard_ceiling_m: float = 10.0
    climb_rate_mps: float = 3.0
    descend_rate_mps: float = 1.0
    drift_tau_s: float = 10.0
    drift_min_track_s: float = 1.0
    gate_floor_m: float = 0.3
    gate_chi2: float = 13.8
    confirm_frames: int = 4
    target_speed_max_mps: float = 12.0
    fov_guard_on: float = 0.75
    fov_guard_off: float = 0.5
    fov_guard_hold_s: float = 2.0
    fov_guard_lookahead_s: float = 0.3

    def __post_init__(self):
        for name in ("track_timeout_s", "predict_horizon_s", "search_ceiling_m", "climb_rate_mps",
                     "descend_rate_mps", "drift_tau_s", "gate_floor_m", "gate_chi2", "target_speed_max_mps",
                     "fov_guard_on", "fov_guard_off", "fov_guard_hold_s", "fov_guard_lookahead_s", "drift_min_track_s",
                     "guard_ceiling_m",
                     "coast_accel_tau_s", "target_accel_max_mps2"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise LossPolicyError(f"target-loss parameter {name} must be a positive finite number, got {v!r}")
        if not self.fov_guard_off < self.fov_guard_on:
            raise LossPolicyError(f"target-loss parameters: fov_guard_off ({self.fov_guard_off}) must be < "
                                  f"fov_guard_on ({self.fov_guard_on})")
        if isinstance(self.confirm_frames, bool) or not isinstance(self.confirm_frames, int) or self.confirm_frames < 1:
            raise LossPolicyError(f"target-loss parameter confirm_frames must be an integer >= 1, got {self.confirm_frames!r}")


class AltitudeOffset:
    """The search climb: an offset dz >= 0 added to z_d(t), with 4 consistent derivatives (the
    flatness controller uses z_d up to the 4th, eq. 28-31). A critically damped chain like
    reference.ReferenceSmoother: rate command sat(k_p (target - dz), -descend, climb), acceleration
    sat(k_v (rate - dz_dot), -a_down, a_up), snap = w^2 (a_tgt - dz_dd) - 2 w dz_ddd; integrated exactly
    per step (piecewise-constant snap).

    The acceleration limits are asymmetric on purpose: a vertical deceleration lowers
    G = Nu_z + g (eq. 28), so the same horizontal acceleration needs more tilt; with a_down =
    1.2 m/s^2 the reference's 30-degree feasibility limit costs at most atan(5.66 / 8.6) = 33 degrees.
    k_p = a_down / climb keeps the braking of a climb within a_down (no overshoot of the ceiling).
    Linear part Hurwitz for the defaults (checked in the tests)."""

    def __init__(self, climb_rate: float, descend_rate: float, omega: float = 10.0, k_v: float = 3.0,
                 a_up: float = 4.0, a_down: float = 1.2):
        self.climb, self.descend = climb_rate, descend_rate
        self.w, self.k_v, self.a_up, self.a_down = omega, k_v, a_up, a_down
        self.k_p = a_down / max(climb_rate, descend_rate)
        self.s = [0.0, 0.0, 0.0, 0.0]

    @property
    def active(self) -> bool:
        return any(abs(a) > 0.0 for a in self.s)

    def step(self, dt: float, target: float) -> tuple:
        """Offset and its 4 derivatives at the current instant, then advance by dt."""
        o, v, a, j = self.s
        if target == 0.0 and not self.active:
            return (0.0, 0.0, 0.0, 0.0, 0.0)
        rate = min(max(self.k_p * (target - o), -self.descend), self.climb)
        a_t = min(max(self.k_v * (rate - v), -self.a_down), self.a_up)
        w = self.w
        s = w * w * (a_t - a) - 2 * w * j
        out = (o, v, a, j, s)
        self.s = chain_step(o, v, a, j, s, dt)
        if target == 0.0 and abs(self.s[0]) < 1e-3 and abs(self.s[1]) < 1e-3 and abs(self.s[2]) < 1e-2:
            self.s = [0.0, 0.0, 0.0, 0.0]  # within 1 mm of z_d(t): exactly the nominal reference again
        return out


class TargetTracker:
    """Estimator + state machine (module docstring). `estimator_factory()` makes a fresh
    ibvs.TargetEstimator (used for the main track and for re-acquisition).

    measure(t, xy) with the back-projected detection of the frame stamped t -> 'accepted',
    'gated' or 'candidate'; step(t) -> (state, (P, v_P, a_P) or None, sigma_m) at control time t.
    """

    def __init__(self, policy: LossPolicy, estimator_factory, latency_s: float = 0.0):
        self.p = policy
        self.factory = estimator_factory
        self.latency = float(latency_s)
        self.est = None             # main track (None: nothing acquired yet)
        self.t_last = None          # stamp of the newest accepted detection
        self.state = SEARCHING
        self.tentative = []         # [(t, xy)] consistent candidates in a row
        self.hold = None            # SEARCHING: (t_s, P_s, v_s) where the coasting ended
        self.t_acquired = None      # when the current track was confirmed
        self.t_start = self.t_now = None  # first and latest control step
        self.transitions = []       # (t, from, to)
        self.guard = False          # field-of-view guard climbing
        self.guard_since = None     # stamp since which the detections are back within fov_guard_off
        self.guard_events = 0
        self._last_uv = None        # (t, u_n, v_n) of the previous accepted detection, normalised
        self.counts = {"accepted": 0, "gated": 0, "candidates": 0, "acquisitions": 0}

    # ---- measurements ---------------------------------------------------------------------------
    def _gate(self, t: float, xy) -> bool:
        p = self._coast(t)[0] if self.state == PREDICTING else self.est.at(t)[0]
        var = self.est.position_var(t)
        f2 = self.p.gate_floor_m ** 2
        d2 = sum((xy[i] - p[i]) ** 2 / (var[i] + self.est.r2 + f2) for i in range(2))
        return d2 <= self.p.gate_chi2

    def measure(self, t: float, xy) -> str:
        if not self.p.enabled:  # paper: every detection is taken
            if self.est is None:
                self.est, self.t_acquired = self.factory(), t
            self.est.update(t, xy)
            self.t_last = t
            self.counts["accepted"] += 1
            return "accepted"
        if self.est is not None and self.state == TRACKING:
            if self._gate(t, xy):
                self.est.update(t, xy)
                self.t_last = max(self.t_last, t)
                self.counts["accepted"] += 1
                return "accepted"
            self.counts["gated"] += 1
            return "gated"
        # PREDICTING: inside the gate of the coasting prediction; SEARCHING: inside the search radius
        # (nothing acquired yet: anywhere). Either way only a confirmed run of candidates is taken.
        if self.est is not None and self.state == PREDICTING:
            admitted = self._gate(t, xy)
        elif self.hold is not None:
            t_s, p_s, *_ = self.hold
            radius = self.p.gate_floor_m * math.sqrt(self.p.gate_chi2) + self.p.target_speed_max_mps * max(0.0, t - self.t_last)
            admitted = math.hypot(xy[0] - p_s[0], xy[1] - p_s[1]) <= radius
        else:
            admitted = True
        if not admitted:
            self.counts["gated"] += 1
            return "gated"
        if self.tentative and not self._consistent(t, xy):
            self.tentative = []
        self.tentative.append((t, (float(xy[0]), float(xy[1]))))
        self.counts["candidates"] += 1
        if len(self.tentative) < self.p.confirm_frames:
            return "candidate"
        if self.est is not None and self.state == PREDICTING:  # the coasting track resumes with them
            for tc, xyc in self.tentative:
                self.est.update(tc, xyc)
        else:  # a new track, of the same detector: it starts from the noise the last track learnt
            est = self.factory()
            if self.est is not None:
                est.continue_noise(self.est)
            self.est = est
            for tc, xyc in self.tentative:
                self.est.update(tc, xyc)
            self.t_acquired = t
        self.t_last, self.tentative, self.hold = t, [], None
        self._set(t, TRACKING)  # at once: the next detection of the same batch is gated as tracking
        self.counts["acquisitions"] += 1
        self.counts["accepted"] += 1
        return "accepted"

    def _consistent(self, t: float, xy) -> bool:
        """Does the candidate continue the tentative track? The second point must lie within
        gate_floor + target_speed_max * dt of the first; later ones within gate_floor of the
        constant-velocity extrapolation of the last two (random pixels almost never do: at 10 m
        the footprint is ~165 m^2, so each step passes with probability ~0.5 %)."""
        t1, p1 = self.tentative[-1]
        if len(self.tentative) == 1 or t1 - self.tentative[-2][0] <= 0:
            return math.hypot(xy[0] - p1[0], xy[1] - p1[1]) <= self.p.gate_floor_m + self.p.target_speed_max_mps * abs(t - t1)
        t0, p0 = self.tentative[-2]
        k = (t - t1) / (t1 - t0)
        pred = (p1[0] + k * (p1[0] - p0[0]), p1[1] + k * (p1[1] - p0[1]))
        return math.hypot(xy[0] - pred[0], xy[1] - pred[1]) <= self.p.gate_floor_m

    # ---- per control step ---------------------------------------------------------------------
    def _set(self, t: float, state: int) -> None:
        if state != self.state:
            self.transitions.append((t, self.state, state))
            self.state = state

    def step(self, t: float):
        """(state, (P, v_P, a_P) or None, sigma [m]) for the law at control time t."""
        if self.t_start is None:
            self.t_start = t
        self.t_now = t
        if self.est is None:
            self._set(t, SEARCHING)
            return SEARCHING, None, math.inf
        age = t - self.latency - self.t_last
        if not self.p.enabled:  # paper: the estimate (last detection, held) forever
            self._set(t, TRACKING if age <= self.p.track_timeout_s else PREDICTING)
            return self.state, self.est.at(t), 0.0
        horizon = self.p.track_timeout_s + self.p.predict_horizon_s
        if age <= horizon:
            self._set(t, TRACKING if age <= self.p.track_timeout_s else PREDICTING)
            pva = self.est.at(t) if self.state == TRACKING else self._clamped(self._coast(t))
            return self.state, pva, math.sqrt(max(self.est.position_var(t)))
        if self.state != SEARCHING or self.hold is None:
            t_s = self.t_last + self.latency + horizon
            p_s = self._clamped(self._coast(t_s))[0]
            # the velocity seen last (not extrapolated), and only from a track old enough to trust it
            _, v_s, a_s, *_ = self._clamped(self.est.at(self.t_last))
            if self.t_last - self.t_acquired < self.p.drift_min_track_s:
                v_s = (0.0, 0.0)
            w = self._turn_rate(v_s, a_s)
            turn = cmath.exp(complex(0.0, w * (t_s - self.t_last)))  # the heading it has at t_s, had it kept turning
            v_s = ((complex(*v_s) * turn).real, (complex(*v_s) * turn).imag)
            self.hold = (t_s, p_s, v_s, w)
            self._set(t, SEARCHING)
        t_s, p_s, v_s, w = self.hold
        # along the road a car that kept going would take: its velocity turning at the turn rate seen last, its
        # speed decaying (tau): v(s) = v_s e^((-1/tau + i w) s), p(s) = p_s + v_s (e^((-1/tau + i w) s) - 1) / (-1/tau + i w)
        lam = complex(-1.0 / self.p.drift_tau_s, w)
        rot = cmath.exp(lam * max(0.0, t - t_s))
        v0 = complex(*v_s)
        dp, v, a = v0 * (rot - 1.0) / lam, v0 * rot, v0 * rot * lam
        p = (p_s[0] + dp.real, p_s[1] + dp.imag)
        sigma = self.p.gate_floor_m + self.p.target_speed_max_mps * (t - self.latency - self.t_last)
        return SEARCHING, (p, (v.real, v.imag), (a.real, a.imag)), sigma

    def _turn_rate(self, v, a) -> float:
        """The turn rate of the estimate [rad/s]: (v x a) / |v|^2, bounded by a 5 m turning radius (|v| / 5 m, every
        generated car's: world/generate.py) and by target_accel_max_mps2 sideways; 0 below 1 m/s (a turn rate from a
        crawl's noise means nothing)."""
        sp2 = v[0] * v[0] + v[1] * v[1]
        if sp2 < 1.0:
            return 0.0
        sp = math.sqrt(sp2)
        bound = min(sp / 5.0, self.p.target_accel_max_mps2 / sp)
        return min(max((v[0] * a[1] - v[1] * a[0]) / sp2, -bound), bound)

    def image_position(self, t: float, un: float, vn: float) -> None:
        """The field-of-view guard's input: an accepted detection of the frame stamped t, normalised
        (un, vn) = ((u - c_u) / (W/2), (v - c_v) / (H/2)) (+-1 = on the image border)."""
        if not self.p.enabled:
            return
        r = max(abs(un), abs(vn))
        prev, self._last_uv = self._last_uv, (t, un, vn)
        if prev is not None and 0.0 < t - prev[0] <= 0.2:
            k = self.p.fov_guard_lookahead_s / (t - prev[0])
            r = max(r, abs(un + k * (un - prev[1])), abs(vn + k * (vn - prev[2])))
        if r > self.p.fov_guard_on:
            if not self.guard:
                self.guard_events += 1
            self.guard, self.guard_since = True, None
        elif self.guard and r < self.p.fov_guard_off:
            if self.guard_since is None:
                self.guard_since = t
            elif t - self.guard_since >= self.p.fov_guard_hold_s:
                self.guard, self.guard_since = False, None
        else:
            self.guard_since = None

    def _coast(self, t: float):
        """PREDICTING: the estimate at the newest accepted detection carried on to t with Singer's
        mean motion (LossPolicy.coast_accel_tau_s): a(s) = a0 e^(-s/tau), no jerk, so
        v = v0 + a0 tau (1 - e^(-s/tau)) and p = p0 + v0 s + a0 tau (s - tau (1 - e^(-s/tau))),
        |a0| clamped to target_accel_max_mps2."""
        p0, v0, a0, *rest = self.est.at(self.t_last)
        s = max(0.0, t - self.t_last)
        n, amax = math.hypot(*a0), self.p.target_accel_max_mps2
        if n > amax:
            a0 = (a0[0] * amax / n, a0[1] * amax / n)
        tau = self.p.coast_accel_tau_s
        e = math.exp(-s / tau)
        dv, dp = tau * (1 - e), tau * (s - tau * (1 - e))
        out = ((p0[0] + v0[0] * s + a0[0] * dp, p0[1] + v0[1] * s + a0[1] * dp),
               (v0[0] + a0[0] * dv, v0[1] + a0[1] * dv), (a0[0] * e, a0[1] * e))
        return out + tuple((0.0, 0.0) for _ in rest)

    def _clamped(self, pva):
        """A prediction with its speed bounded by target_speed_max_mps (coasting on a noisy
        velocity estimate must not fly the quadrotor away faster than any car)."""
        p, v, *rest = pva
        n = math.hypot(*v)
        vmax = self.p.target_speed_max_mps
        return (p, (v[0] * vmax / n, v[1] * vmax / n), *rest) if n > vmax else pva

    def climb_target(self, z_nominal: float) -> float:
        """Altitude offset asked for at this step: towards the ceiling while SEARCHING or while the
        field-of-view guard is on, else 0 (back to z_d(t))."""
        if not self.p.enabled or not (self.state == SEARCHING or self.guard):
            return 0.0
        if self.est is None and (self.t_now is None
                                 or self.t_now - self.t_start <= self.p.track_timeout_s + self.p.predict_horizon_s):
            return 0.0  # nothing seen yet: the first detections are expected within the same delay as a loss
        ceiling = self.p.search_ceiling_m if self.state == SEARCHING else self.p.guard_ceiling_m
        return max(0.0, ceiling - z_nominal)
