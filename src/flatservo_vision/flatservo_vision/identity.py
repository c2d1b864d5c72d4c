"""Keep the identity of the target among look-alike candidates (issue 24, part 3). No ROS imports.

A look-alike car of the same colour and size makes a second hood blob; the largest blob is then no
answer. `TargetLock` keeps the one it locked onto, frame after frame, from the detector's candidates
(every blob: image point, area, length and width):

* motion: a constant-velocity Kalman track of the image point (Stone Soup: `KalmanPredictor` over two
  `ConstantVelocity` models, `KalmanUpdater`, `DistanceHypothesiser` with the Mahalanobis measure -- the
  library's gating and hypotheses for one track), gate chi^2(2 dof) at `gate_sigma`;
* appearance: a candidate whose area or length/width ratio is not within `size_tolerance` of the track's
  (a running mean) fails the gate too (a car seen whole vs a merged blob of two, a different vehicle);
* ambiguity: when more than one candidate passes the gate and the second is not clearly worse (its
  Mahalanobis distance within `ambiguity_margin` of the best) -- two cars side by side, a crossing -- the
  lock does not guess: it predicts, reports no selection and holds until only one remains plausible;
* loss: no candidate in the gate -- the track coasts on its prediction (its gate widens with the motion
  model's uncertainty, capped at `max_gate_px`) and re-locks only on a candidate that passes the gate; it
  never jumps to a car that fails it, however long the loss.

The first lock: `acquire(t, candidates, near)` takes the one candidate within `acquire_px` of `near`
(the image point where the target is expected: the desired image point at the start), refusing while
two or more are there.

Why Stone Soup's hypothesiser and not its GNN / PDA / JPDA data associators: there is one track; GNN with
one track is "the best hypothesis in the gate", which is exactly what makes a look-alike steal the lock in
a crossing, and PDA/JPDA blend the candidates' points into one estimate (the midpoint of two cars is
neither). The ambiguity hold needs the ranked hypotheses themselves, which the hypothesiser gives.
"""
from __future__ import annotations

import datetime
import math
from dataclasses import dataclass

import numpy as np

LOCKED, AMBIGUOUS, COASTING, UNLOCKED = "locked", "ambiguous", "coasting", "unlocked"
_EPOCH = datetime.datetime(2000, 1, 1)


@dataclass(frozen=True)
class Candidate:
    """One blob of a frame: image point (u, v) [px], area [px^2], the length and width [px] of its
    minimum-area rectangle (length >= width)."""

    u: float
    v: float
    area: float
    length: float = math.nan
    width: float = math.nan

    @property
    def aspect(self) -> float:
        return self.length / self.width if self.width > 0 else math.nan


@dataclass(frozen=True)
class Selection:
    """The lock's answer for a frame: `index` of the selected candidate (None: no selection), `status`
    (LOCKED, AMBIGUOUS, COASTING, UNLOCKED), the predicted image point and the candidates that passed the gate."""

    index: int | None
    status: str
    predicted: tuple
    gated: tuple = ()


@dataclass
class LockParams:
    accel_px: float = 1500.0      # white-acceleration spectral density of the image point [px^2/s^3]
    meas_sigma_px: float = 0.5    # the detector's point noise [px]
    gate_sigma: float = 3.5       # Mahalanobis gate [sigma] (chi^2, 2 dof: 3.5 sigma ~ 99.8 %)
    ambiguity_margin: float = 2.0  # a second candidate within this many sigma of the best: ambiguous
    size_tolerance: float = 0.35  # relative area / aspect change accepted from one frame to the next
    max_gate_px: float = 12.0     # the coasting track's position sigma never beyond this [px]: the gate stays within
    #                               ~42 px of the prediction, a fraction of the ~250 px between cars in adjacent
    #                               lanes at 5 m (a hood is ~100 x 140 px there)
    acquire_px: float = 60.0      # the first lock: the one candidate within this of the expected point

    def __post_init__(self):
        for name in ("accel_px", "meas_sigma_px", "gate_sigma", "ambiguity_margin", "size_tolerance", "max_gate_px",
                     "acquire_px"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"TargetLock parameter {name} must be > 0, got {v!r}")


class TargetLock:
    def __init__(self, params: LockParams | None = None):
        from stonesoup.hypothesiser.distance import DistanceHypothesiser
        from stonesoup.measures import Mahalanobis
        from stonesoup.models.measurement.linear import LinearGaussian
        from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel, ConstantVelocity
        from stonesoup.predictor.kalman import KalmanPredictor
        from stonesoup.updater.kalman import KalmanUpdater

        self.p = params or LockParams()
        q = self.p.accel_px
        self._meas = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(2) * self.p.meas_sigma_px ** 2)
        self._pred = KalmanPredictor(CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)]))
        self._upd = KalmanUpdater(self._meas)
        self._hyp = DistanceHypothesiser(self._pred, self._upd, measure=Mahalanobis(), missed_distance=self.p.gate_sigma)
        self.track = None
        self.area = self.aspect = math.nan
        self.status = UNLOCKED
        self.counts = {LOCKED: 0, AMBIGUOUS: 0, COASTING: 0, UNLOCKED: 0}

    @staticmethod
    def _stamp(t: float):
        return _EPOCH + datetime.timedelta(seconds=float(t))

    def _detections(self, t, candidates):
        from stonesoup.types.array import StateVector
        from stonesoup.types.detection import Detection

        ts = self._stamp(t)
        return [Detection(StateVector([c.u, c.v]), timestamp=ts, measurement_model=self._meas, metadata={"i": i})
                for i, c in enumerate(candidates)]

    def _looks_alike(self, c: Candidate) -> bool:
        """The candidate's area and shape against the track's (unknown values pass)."""
        tol = 1.0 + self.p.size_tolerance
        for mine, theirs in ((self.area, c.area), (self.aspect, c.aspect)):
            if math.isfinite(mine) and math.isfinite(theirs) and mine > 0 and theirs > 0:
                if not 1.0 / tol <= theirs / mine <= tol:
                    return False
        return True

    def _learn(self, c: Candidate, k: float = 0.2):
        if math.isfinite(c.area):
            self.area = c.area if not math.isfinite(self.area) else (1 - k) * self.area + k * c.area
        if math.isfinite(c.aspect):
            self.aspect = c.aspect if not math.isfinite(self.aspect) else (1 - k) * self.aspect + k * c.aspect

    def acquire(self, t: float, candidates, near) -> Selection:
        """The first lock: the one candidate within acquire_px of `near` (u, v); none or several: no lock."""
        from stonesoup.types.array import StateVector
        from stonesoup.types.state import GaussianState
        from stonesoup.types.track import Track

        close = [i for i, c in enumerate(candidates) if math.hypot(c.u - near[0], c.v - near[1]) <= self.p.acquire_px]
        if len(close) != 1:
            self._count(AMBIGUOUS if close else UNLOCKED)
            return Selection(None, self.status, tuple(near), tuple(close))
        c = candidates[close[0]]
        s2 = self.p.meas_sigma_px ** 2
        self.track = Track([GaussianState(StateVector([c.u, 0.0, c.v, 0.0]), np.diag([s2, 400.0, s2, 400.0]),
                                          timestamp=self._stamp(t))])
        self.area = self.aspect = math.nan
        self._learn(c, 1.0)
        self._count(LOCKED)
        return Selection(close[0], LOCKED, (c.u, c.v), tuple(close))

    def update(self, t: float, candidates) -> Selection:
        """The selected candidate of the frame at t (after acquire)."""
        if self.track is None:
            raise RuntimeError("TargetLock.update before a successful acquire")
        cands = list(candidates)
        hyps = self._hyp.hypothesise(self.track, self._detections(t, cands), self._stamp(t))
        prediction = hyps[0].prediction
        pu, pv = float(prediction.state_vector[0, 0]), float(prediction.state_vector[2, 0])
        gated = [h for h in hyps if h.measurement and float(h.distance) <= self.p.gate_sigma
                 and self._looks_alike(cands[h.measurement.metadata["i"]])]
        gated.sort(key=lambda h: float(h.distance))
        idx = tuple(h.measurement.metadata["i"] for h in gated)
        if not gated:
            self.track.append(self._capped(prediction))
            self._count(COASTING)
            return Selection(None, COASTING, (pu, pv), ())
        if len(gated) > 1 and float(gated[1].distance) - float(gated[0].distance) < self.p.ambiguity_margin:
            self.track.append(self._capped(prediction))  # hold: predict until only one is plausible
            self._count(AMBIGUOUS)
            return Selection(None, AMBIGUOUS, (pu, pv), idx)
        best = gated[0]
        self.track.append(self._upd.update(best))
        self._learn(cands[idx[0]])
        self._count(LOCKED)
        return Selection(idx[0], LOCKED, (pu, pv), idx)

    def _capped(self, state):
        """A coasting prediction whose position uncertainty is capped at max_gate_px (1 sigma)."""
        cap = self.p.max_gate_px ** 2
        P = np.array(state.covar, dtype=float)
        for i in (0, 2):
            if P[i, i] > cap:
                k = math.sqrt(cap / P[i, i])
                P[i, :] *= k
                P[:, i] *= k
        from stonesoup.types.state import GaussianState

        return GaussianState(state.state_vector, P, timestamp=state.timestamp)

    def _count(self, status: str):
        self.status = status
        self.counts[status] += 1
