"""A nonholonomic target model for P: the coordinated-turn (constant turn rate and velocity) EKF.
No ROS imports. Compared with ibvs.TargetEstimator (constant acceleration) by
scripts/compare_target_models.py; the choice and its figures are in docs/results.md.

State (x, y, vx, vy, omega) of P in the world: P moves on a circle of constant speed and turn rate
omega (a car: omega = its yaw rate), perturbed by white acceleration (spectral density q_a
[m^2/s^3] per axis) and a white turn-rate acceleration (q_w [rad^2/s^3]). Cartesian velocity keeps
the model regular at standstill (no heading to lose when the car stops). Exact discretisation for a
given omega (s = sin(omega T), c = cos(omega T)):

    x' = x + (s / omega) vx - ((1 - c) / omega) vy        vx' = c vx - s vy
    y' = y + ((1 - c) / omega) vx + (s / omega) vy        vy' = s vx + c vy,   omega' = omega

with the Jacobian's omega column by central differences. P's acceleration is omega x v
(centripetal): a car's speed changes are left to the process noise.
"""
from __future__ import annotations

import math

import numpy as np


def _ct(state, T: float):
    x, y, vx, vy, w = state
    if abs(w) < 1e-6:
        s_w, c_w = T - w * w * T ** 3 / 6, w * T * T / 2
        s, c = math.sin(w * T), math.cos(w * T)
    else:
        s, c = math.sin(w * T), math.cos(w * T)
        s_w, c_w = s / w, (1 - c) / w
    return (x + s_w * vx - c_w * vy, y + c_w * vx + s_w * vy, c * vx - s * vy, s * vx + c * vy, w)


class TurnRateEstimator:
    """Same interface as ibvs.TargetEstimator: update(t, xy), at(t), position_var(t), r2, ready."""

    def __init__(self, accel_psd: float, turn_psd: float, meas_sigma_m: float, omega_max: float = 2.0):
        self.qa, self.qw, self.r2 = accel_psd, turn_psd, meas_sigma_m ** 2
        self.omega_max = omega_max
        self.t = None
        self.x = (0.0,) * 5
        self.P = None

    @property
    def ready(self) -> bool:
        return self.t is not None

    def continue_noise(self, prev) -> None:
        """As IMMTargetEstimator.continue_noise; this model's measurement noise is fixed: nothing to carry."""

    def _F(self, T: float) -> np.ndarray:
        x = self.x
        w = x[4]
        s, c = math.sin(w * T), math.cos(w * T)
        if abs(w) < 1e-6:
            s_w, c_w = T, w * T * T / 2
        else:
            s_w, c_w = s / w, (1 - c) / w
        F = np.array([[1, 0, s_w, -c_w, 0], [0, 1, c_w, s_w, 0], [0, 0, c, -s, 0], [0, 0, s, c, 0], [0, 0, 0, 0, 1]], float)
        h = 1e-5
        a = np.array(_ct((*x[:4], w + h), T))
        b = np.array(_ct((*x[:4], w - h), T))
        F[:, 4] = (a - b) / (2 * h)
        F[4, 4] = 1.0
        return F

    def _Q(self, T: float) -> np.ndarray:
        Q = np.zeros((5, 5))
        qa = self.qa
        for i in range(2):
            Q[i, i] = qa * T ** 3 / 3
            Q[i, i + 2] = Q[i + 2, i] = qa * T ** 2 / 2
            Q[i + 2, i + 2] = qa * T
        Q[4, 4] = self.qw * T
        return Q

    def update(self, t: float, xy) -> None:
        if self.t is None:
            self.t = t
            self.x = (float(xy[0]), float(xy[1]), 0.0, 0.0, 0.0)
            self.P = np.diag([self.r2, self.r2, 25.0, 25.0, 0.25])
            return
        if t > self.t:
            T = t - self.t
            F = self._F(T)
            self.x = _ct(self.x, T)
            self.P = F @ self.P @ F.T + self._Q(T)
            self.t = t
        P = self.P
        S = P[:2, :2] + self.r2 * np.eye(2)
        K = P[:, :2] @ np.linalg.inv(S)
        innov = np.array([xy[0] - self.x[0], xy[1] - self.x[1]])
        x = np.asarray(self.x) + K @ innov
        x[4] = max(-self.omega_max, min(self.omega_max, x[4]))
        self.x = tuple(float(a) for a in x)
        self.P = (np.eye(5) - K[:, :2] @ np.eye(2, 5)) @ P
        self.P = 0.5 * (self.P + self.P.T)

    def position_var(self, t: float) -> tuple:
        T = max(0.0, t - self.t)
        if T == 0.0:
            return float(self.P[0, 0]), float(self.P[1, 1])
        F = self._F(T)
        P = F @ self.P @ F.T + self._Q(T)
        return float(P[0, 0]), float(P[1, 1])

    def at(self, t: float):
        """Predicted position, velocity and acceleration (omega x v) of P at time t."""
        x, y, vx, vy, w = _ct(self.x, t - self.t) if t != self.t else self.x
        return (x, y), (vx, vy), (-w * vy, w * vx)


# ---------------------------------------------------------------------------------------------------
# Interacting multiple models: constant velocity / acceleration / jerk (the improved mode's estimator)
# ---------------------------------------------------------------------------------------------------
def _kinematic(order: int, T: float, q: float, dim: int = 4):
    """F, Q of one axis for a nested kinematic model in a `dim`-state (p, v, a, j): the derivatives up
    to `order` follow the chain driven by white noise of the next one (spectral density q); the higher
    ones are reset to zero (with a small variance so that the mixed covariance stays regular)."""
    F = np.zeros((dim, dim))
    for i in range(order + 1):
        for k in range(i, order + 1):
            F[i, k] = T ** (k - i) / math.factorial(k - i)
    Q = np.zeros((dim, dim))
    n = order + 1  # the noise enters the derivative `order` (white q): Q_ik = q T^(2n-1-i-k) / ((n-1-i)! (n-1-k)! (2n-1-i-k))
    for i in range(n):
        for k in range(n):
            e = 2 * n - 1 - i - k
            Q[i, k] = q * T ** e / (math.factorial(n - 1 - i) * math.factorial(n - 1 - k) * e)
    for i in range(n, dim):
        Q[i, i] = 1e-6
    return F, Q


class IMMTargetEstimator:
    """P's world (x, y) by an interacting-multiple-model filter (Blom & Bar-Shalom 1988; Bar-Shalom, Li &
    Kirubarajan 2001, Sec. 11.6) over three nested kinematic models of the hood point: constant velocity
    (white acceleration q_cv), constant acceleration (white jerk q_ca) and constant jerk (white snap
    q_cj), each in the per-axis state (p, v, a, j), with a Markov switching matrix (p_stay on the
    diagonal). On a straight road the CV model wins and the estimate is smooth however noisy the
    detections; in a manoeuvre the CA / CJ models take over within a few frames and give the
    derivatives up to the jerk that the reference's feed-forward needs (taylor.trailer). Same
    interface as ibvs.TargetEstimator: update(t, xy), at(t) -> (p, v, a, j), position_var(t), r2,
    ready; and mode_probabilities.

    Written out (numpy, all models and both axes in one array) rather than with filterpy's
    IMMEstimator: the same algorithm there made a 200 s paper-4.2 run 3.7x slower (57.7 s against
    15.4 s, measured side by side while developing this), a per-frame cost the 200 Hz graph cannot
    carry. The axes are kept apart: the cross-axis terms that the mixing spread adds to filterpy's joint
    covariance are dropped, so one axis' innovation does not correct the other's derivatives. On a
    manoeuvring stream positions and velocities stay within 3 % of filterpy's and the model
    probabilities within 0.03; accelerations and jerks differ more in the transient
    (tests/test_flagship.py).

    Measurement noise: the nominal sigma, raised to what the innovations of the constant-jerk model
    show (innovation covariance matching: a running mean of nu^2 - H P H', floored at the nominal; that
    model follows a manoeuvre, so its innovations are the noise), so that a detector noisier than
    assumed is averaged rather than followed and does not look like a manoeuvre."""

    MODELS = ("cv", "ca", "cj")
    R_ALPHA = 0.02      # weight of one frame in the running measurement-noise estimate
    R_SCALE_MAX = 1e6   # at most 1000x the nominal measurement std
    MU_MIN = 1e-6       # floor of a model's probability
    R_CLIP = 9.0        # one frame raises the estimate by at most R_ALPHA * (R_CLIP - 1): 3 sigma

    def __init__(self, meas_sigma_m: float, q_cv: float = 0.5, q_ca: float = 30.0, q_cj: float = 400.0,
                 p_stay: float = 0.97, adapt_noise: bool = True):
        self.q = (q_cv, q_ca, q_cj)
        self.orders = (1, 2, 3)  # the derivative each model's white noise drives
        self.r2_nominal = meas_sigma_m ** 2
        self.r2 = self.r2_nominal
        self.adapt = adapt_noise
        n = len(self.MODELS)
        self.Pi = np.full((n, n), (1 - p_stay) / (n - 1))   # Pi[i, j]: P(model j at k | model i at k-1)
        np.fill_diagonal(self.Pi, p_stay)
        self.mu = np.full(n, 1.0 / n)
        self.t = None
        self.X = np.zeros((n, 2, 4))       # per model, per axis: (p, v, a, j)
        self.P = np.zeros((n, 2, 4, 4))
        self._fq = {}
        self._x = self._Pc = None          # the combined estimate at self.t (cached after each update)

    @property
    def ready(self) -> bool:
        return self.t is not None

    @property
    def mode_probabilities(self) -> dict:
        return {m: float(p) for m, p in zip(self.MODELS, self.mu)}

    def _models(self, T: float):
        key = round(T, 9)
        if key not in self._fq:
            if len(self._fq) > 64:
                self._fq.clear()
            FQ = [_kinematic(order, T, q) for order, q in zip(self.orders, self.q)]
            self._fq[key] = (np.array([f for f, _ in FQ])[:, None], np.array([q for _, q in FQ])[:, None])
        return self._fq[key]

    def combined(self):
        """The IMM's output at self.t: the probability-weighted state (2, 4) and covariance (2, 4, 4)."""
        if self._x is None:
            mu = self.mu[:, None, None]
            x = (mu * self.X).sum(axis=0)
            d = self.X - x
            self._x = x
            self._Pc = (mu[..., None] * (self.P + d[..., :, None] * d[..., None, :])).sum(axis=0)
            self._xl = x.tolist()
        return self._x, self._Pc

    def update(self, t: float, xy) -> None:
        z = np.array([float(xy[0]), float(xy[1])])
        self._x = None
        if self.t is None:
            self.X[:] = 0.0
            self.X[:, :, 0] = z
            self.P[:] = np.diag([self.r2, 25.0, 25.0, 25.0])
            self.t = t
            return
        T = t - self.t
        if T > 0:  # interaction (mixing), then each model's prediction
            cbar = self.mu @ self.Pi
            w = (self.Pi * self.mu[:, None] / cbar[None, :])[:, :, None, None]  # w[i, j]: model i's weight in j's start
            X0 = (w * self.X[:, None]).sum(axis=0)                   # (j, axis, 4)
            d = self.X[:, None] - X0[None]                           # (i, j, axis, 4)
            P0 = (w[..., None] * (self.P[:, None] + d[..., :, None] * d[..., None, :])).sum(axis=0)
            F, Q = self._models(T)
            self.X = (F @ X0[..., None])[..., 0]
            self.P = F @ P0 @ np.swapaxes(F, -1, -2) + Q
            self.mu = cbar
            self.t = t
        # update: a scalar measurement of p per axis and model
        nu = z[None, :] - self.X[:, :, 0]                            # (m, axis)
        hph = self.P[:, :, 0, 0]
        S = hph + self.r2
        K = self.P[:, :, :, 0] / S[..., None]                        # (m, axis, 4)
        self.X = self.X + K * nu[..., None]
        self.P = self.P - K[..., :, None] * self.P[:, :, None, 0, :]
        loglik = -0.5 * np.sum(nu * nu / S + np.log(2 * math.pi * S), axis=1)
        lik = np.exp(loglik - loglik.max())
        mu = np.maximum(self.mu * lik, 0.0)
        mu = np.maximum(mu / mu.sum(), self.MU_MIN)  # no model's probability dies out (it could never come back)
        self.mu = mu / mu.sum()
        if self.adapt:  # innovation covariance matching on the constant-jerk model (it fits a manoeuvre, so
            # its innovations are the noise), each frame's share clipped at R_CLIP times the current estimate:
            # a step's few large innovations barely move it, persistent noise does
            est = min(float(np.mean(nu[-1] ** 2 - hph[-1])), self.R_CLIP * self.r2)
            r2 = self.r2 + self.R_ALPHA * (est - self.r2)
            self.r2 = min(max(r2, self.r2_nominal), self.r2_nominal * self.R_SCALE_MAX)

    def continue_noise(self, prev) -> None:
        """A new track of the same detector (target_loss.TargetTracker after a loss) starts from the
        measurement noise its predecessor learnt, not from the nominal one: the noise is the detector's, not
        the track's. Restarting at the nominal made a re-acquired track read 1.2 px detections as clean
        ones (0.02 px) for the ~100 frames the running estimate needs, so the noise schedule gave the
        reference its fast gains and full feed-forward on noise (generated world hard:1171: a chattering
        reference, then a tumble)."""
        if self.adapt and isinstance(prev, IMMTargetEstimator):
            self.r2 = min(max(prev.r2, self.r2_nominal), self.r2_nominal * self.R_SCALE_MAX)

    def at(self, t: float):
        """Predicted position, velocity, acceleration and jerk of P at time t (no state change)."""
        self.combined()
        T = t - self.t
        out = []
        for p, v, a, j in self._xl:
            out.append((p + v * T + a * T * T / 2 + j * T ** 3 / 6, v + a * T + j * T * T / 2, a + j * T, j))
        (px, vx, ax, jx), (py, vy, ay, jy) = out
        return (px, py), (vx, vy), (ax, ay), (jx, jy)

    def position_var(self, t: float) -> tuple:
        """Predicted variance [m^2] of P's x and y at t: the combined covariance carried by the
        constant-jerk chain plus the probability-weighted process noise of the models (their position
        entries: q T^(2n-1) / ((n-1)!^2 (2n-1)) for a model driven in its n-th derivative)."""
        _, P = self.combined()
        T = max(0.0, t - self.t)
        if T == 0.0:
            return float(P[0, 0, 0]), float(P[1, 0, 0])
        f = np.array([1.0, T, T * T / 2, T ** 3 / 6])
        q = sum(m * qi * T ** (2 * n - 1) / (math.factorial(n - 1) ** 2 * (2 * n - 1))
                for n, m, qi in zip((o + 1 for o in self.orders), self.mu, self.q))
        return float(f @ P[0] @ f) + q, float(f @ P[1] @ f) + q
