"""Keep the identity of the target among look-alike candidates (docs/decisions.md, *Look-alike cars*). No ROS imports.

A look-alike car of the same colour and size makes a second hood blob; the largest blob is then no
answer. `TargetLock` keeps the one it locked onto, frame after frame, from the detector's candidates
(every blob: image point, area, length and width):

* motion: a constant-velocity Kalman track of the image point (`CVTrack`: u and v each a white-acceleration
  constant-velocity model, a position measurement, the Mahalanobis distance of each candidate), gate chi^2(2 dof)
  at `gate_sigma`;
* appearance: a candidate whose size, fill or length/width ratio is not within `size_tolerance` of the track's
  (running means) fails the gate too (a car seen whole vs a merged blob of two, a different vehicle). Size is
  sqrt(length x width) of the blob's rectangle and fill its area over length x width: the camera's altitude
  changes the size only, an occluder's edge or the border over the hood the fill or the shape -- so a climb is
  not taken for a partial hood (with the raw area, a climb from 5.2 to 6.7 m shrank the blob by 40 %: the
  shrinking blobs read as partial, taught nothing, and the lock refused its own target after 0.4 s: tuning
  world 133, lost for good);
* ambiguity: when more than one candidate passes the gate and the second is not clearly worse (its
  Mahalanobis distance within `ambiguity_margin` of the best) -- two cars side by side, a crossing -- the
  lock does not guess: it predicts, reports no selection and holds until only one remains plausible;
* continuity: no candidate in the gate, but one that continues the blob selected in the last frame (the only blob
  within the coasting gate's radius of it, none other within twice that, hood-shaped): the track restarts on it with
  the velocity between the two blobs (`_continued`) -- an image velocity that jumps (eq. 38's step start: 10 px a
  frame at once, 9,000 px/s^2) leaves any motion gate but not its own last position (rendered paper-4.2 with the
  lock forced on: fov 0.35 before this rule);
* loss: no candidate in the gate -- the track coasts on its prediction (its gate widens with the motion
  model's uncertainty, capped at `max_gate_px`) and re-locks on a candidate that passes the gate;
* long loss: after `relock_after_s` without an update the image-space prediction means nothing (the camera
  has flown the flight's own prediction and search, which keeps the predicted P at the expected image point
  `near`): the lock re-acquires around `near`, in a zone that starts at the coasting gate (gate_sigma *
  max_gate_px) and grows at `relock_rate_px` per second of loss (the flight's position uncertainty grows with
  the time lost too) up to the first lock's `acquire_px` (unbounded, it covered the whole image after 9 s
  and took a lone look-alike in a corner: tuning world 78), taking only a candidate that is the one in the
  zone, clearly the nearest to `near` (acquire_margin_px), shaped like the track's hood (aspect within
  reacquire_tolerance; not the area: the search climbs) and steady: `relock_frames` such frames in a row,
  each blob within reacquire_tolerance of the previous one's area and within the coasting gate of its point
  (a hood emerging from under a bridge grows by 3x a frame: its sliver is not taken, and is not learnt as
  the hood's area). Before the generated worlds: the lock never re-locked outside its 42 px gate; on the tuning
  worlds 88 of the 91 failures never re-acquired P (world 10: the car back in the image for 0.6 s,
  refused). Only a blob that may be the target's is taken: one whose lineage (`_lineages`: each blob continues
  the last frame's nearest within the coasting gate) was the target's, or was born after the last update -- a
  look-alike in view beside the target while it was locked is another car's however near it is (bridge-swap:
  the twin 170 px away, inside the zone 1 s into the loss). The zone closes `relock_until_s` after the last
  update: later, a lone hood near the expected point is no evidence of identity (only the gate re-locks).

The first lock: `acquire(t, candidates, near)` takes the one candidate within `acquire_px` of `near`
(the image point where the target is expected: the desired image point at the start), refusing while
two or more are there.

Why a Kalman track of our own and not Stone Soup's: this lock ran on Stone Soup's `KalmanPredictor` (two
`ConstantVelocity` models), `KalmanUpdater` and `DistanceHypothesiser` (Mahalanobis) until issue 34; per frame those
cost ~2.5 ms (scipy's block_diag, the library's typed states) and importing them ~2.8 s per process -- a third of an
in-process paper-4.2 run, for one four-state filter whose two axes never couple. `CVTrack` is the same filter in
scalar arithmetic; tests/test_identity.py holds it to Stone Soup's predictor, updater and Mahalanobis measure
(1e-9 relative) on random sequences, so the library stays the reference. Why one track's gate and not GNN / PDA /
JPDA association: there is one track; GNN with one track is "the best hypothesis in the gate", which is exactly what
makes a look-alike steal the lock in a crossing, and PDA/JPDA blend the candidates' points into one estimate (the
midpoint of two cars is neither). The ambiguity hold needs the ranked distances themselves.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass


LOCKED, AMBIGUOUS, COASTING, UNLOCKED = "locked", "ambiguous", "coasting", "unlocked"
STATUS_CODES = {None: 0, LOCKED: 1, AMBIGUOUS: 2, COASTING: 3, UNLOCKED: 4}
"""A frame's lock status as a number (the simulator's frames["lock"], the detector's /vision/status `lock_code`):
0 = no lock in use (a single car: the largest blob)."""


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

    @functools.cached_property
    def features(self) -> tuple:
        """(size, fill, aspect): sqrt(length x width) [px], area / (length x width), length / width; without a
        rectangle (NaN length or width): (sqrt(area), NaN, NaN) -- the area alone, as a size. Computed once per
        candidate (the gate, the partial test and the running means all ask for it)."""
        if math.isfinite(self.length) and math.isfinite(self.width) and self.length > 0 and self.width > 0:
            lw = self.length * self.width
            return math.sqrt(lw), (self.area / lw if math.isfinite(self.area) else math.nan), self.length / self.width
        return (math.sqrt(self.area) if math.isfinite(self.area) and self.area > 0 else math.nan), math.nan, math.nan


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
    accel_px: float = 50000.0     # white-acceleration spectral density of the image point [px^2/s^3]: at 30 Hz an
    #                               acceleration sigma sqrt(q * rate) ~ 1,225 px/s^2, above the largest true image
    #                               acceleration of P on the tuning worlds (tests/test_lookalikes.py checks it; 1,500
    #                               lagged a braking or weaving car's point out of its own gate and lost it for good)
    meas_sigma_px: float = 0.5    # the detector's point noise [px]
    gate_sigma: float = 3.5       # Mahalanobis gate [sigma] (chi^2, 2 dof: 3.5 sigma ~ 99.8 %)
    ambiguity_margin: float = 2.0  # a second candidate within this many sigma of the best: ambiguous
    size_tolerance: float = 0.35  # relative area / aspect change accepted from one frame to the next
    reacquire_tolerance: float = 0.12  # after a coast or a hold: only a whole blob (area and aspect within 12 %
    #                                    of the track's) re-locks -- not a hood half out from under a bridge
    reacquire_after: int = 3      # frames without an update after which a re-lock restarts the track's velocity
    max_gate_px: float = 12.0     # the coasting track's position sigma never beyond this [px]: the gate stays within
    #                               ~42 px of the prediction, a fraction of the ~250 px between cars in adjacent
    #                               lanes at 5 m (a hood is ~100 x 140 px there)
    acquire_px: float = 200.0     # the first lock: the nearest candidate within this of the expected point (the
    #                               library starts with P 50-140 px from the desired point) ...
    acquire_margin_px: float = 60.0  # ... and clearly the nearest: the second at least this much farther (a car
    #                                  in the next lane, 3 m aside, is ~170 px away at 8 m altitude, ~290 px at 5 m)
    partial_tolerance: float = 0.12  # a selected blob smaller than the track's whole-hood area by more than this share
    #                                  is partial (an occluder's edge or the border over the hood): it is the target's
    #                                  point but its centroid slides, so it updates the track only with partial_sigma_px
    #                                  and teaches it no area (a shrinking blob must not become the new normal)
    partial_sigma_px: float = 25.0   # the partial blob's measurement sigma [px]: about a quarter of a hood at 5 m
    relock_after_s: float = 0.15     # a loss this long re-acquires around the expected point (module docstring):
    #                                  the flight's track timeout (1 s, the flight's prediction horizon, let a car out
    #                                  of a 0.5 s occlusion drift out of reach as the flight coasted: tuning world 149)
    relock_rate_px: float = 150.0    # ... in a zone growing this fast [px/s]: 3 m/s of the car's velocity unknown at
    #                                  8 m (50 px/s, 1 m/s, lagged the car out of a turn under a bridge: world 149)
    relock_frames: int = 3           # ... on this many steady frames in a row
    relock_until_s: float = 6.0      # ... and no longer than this after the last update: by then a car at 6 m/s is
    #                                  36 m from where it was lost (the footprint at 10 m is 15 x 11 m), and a lone hood
    #                                  near the expected point says nothing of whose it is (tuning worlds 11 and 78: a
    #                                  look-alike taken 9.6 s into a loss)

    def __post_init__(self):
        for name in ("accel_px", "meas_sigma_px", "gate_sigma", "ambiguity_margin", "size_tolerance", "max_gate_px",
                     "acquire_px", "acquire_margin_px", "reacquire_tolerance", "reacquire_after", "partial_tolerance",
                     "partial_sigma_px", "relock_after_s", "relock_rate_px", "relock_frames",
                     "relock_until_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"TargetLock parameter {name} must be > 0, got {v!r}")


class CVTrack:
    """The image point's constant-velocity Kalman state at stamp t: x = (u, du/dt, v, dv/dt) [px, px/s] and, per
    axis (they never couple: independent models, a diagonal measurement noise), the 2x2 covariance (p_pp, p_pv,
    p_vv) -- `pu` for u, `pv` for v. The model of each axis is white acceleration of spectral density q [px^2/s^3]:
    F = [[1, dt], [0, 1]], Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]] (Stone Soup's ConstantVelocity); the measurement
    is the position with variance r [px^2]. Immutable: predict, capped and update return new states."""

    __slots__ = ("t", "x", "pu", "pv")

    def __init__(self, t: float, x: tuple, pu: tuple, pv: tuple):
        self.t, self.x, self.pu, self.pv = t, x, pu, pv

    @classmethod
    def fresh(cls, t: float, u: float, v: float, velocity, pos_var: float, velocity_var: float) -> "CVTrack":
        """A state at (u, v) with `velocity` (du/dt, dv/dt), position variance pos_var and velocity variance
        velocity_var, uncorrelated."""
        return cls(t, (u, velocity[0], v, velocity[1]), (pos_var, 0.0, velocity_var), (pos_var, 0.0, velocity_var))

    @property
    def point(self) -> tuple:
        return self.x[0], self.x[2]

    def predict(self, t: float, q: float) -> "CVTrack":
        """x' = F x, P' = F P F^T + Q over dt = t - self.t."""
        dt = t - self.t
        qa, qb, qc = q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt

        def axis(p, d, cov):
            a, b, c = cov
            return p + dt * d, d, (a + 2.0 * dt * b + dt * dt * c + qa, b + dt * c + qb, c + qc)

        u, du, pu = axis(self.x[0], self.x[1], self.pu)
        v, dv, pv = axis(self.x[2], self.x[3], self.pv)
        return CVTrack(t, (u, du, v, dv), pu, pv)

    def capped(self, cap: float) -> "CVTrack":
        """The position variance of each axis capped at `cap` [px^2]: the axis' row and column scaled by
        sqrt(cap / p_pp) (its correlation with the velocity kept)."""
        def axis(cov):
            a, b, c = cov
            if a <= cap:
                return cov
            k = math.sqrt(cap / a)
            return a * k * k, b * k, c

        return CVTrack(self.t, self.x, axis(self.pu), axis(self.pv))

    def distance(self, u: float, v: float, r: float) -> float:
        """Mahalanobis distance of the measurement (u, v) from the predicted position: innovation covariance
        diag(p_pp(u) + r, p_pp(v) + r)."""
        nu, nv = u - self.x[0], v - self.x[2]
        return math.sqrt(nu * nu / (self.pu[0] + r) + nv * nv / (self.pv[0] + r))

    def update(self, u: float, v: float, r: float) -> "CVTrack":
        """The Kalman update on the position measurement (u, v) of variance r: S = p_pp + r, K = (p_pp, p_pv) / S,
        x += K nu, P -= K S K^T (per axis)."""
        def axis(p, d, cov, z):
            a, b, c = cov
            s = a + r
            ka, kb = a / s, b / s
            nu = z - p
            return p + ka * nu, d + kb * nu, (a - ka * s * ka, b - ka * s * kb, c - kb * s * kb)

        u1, du1, pu = axis(self.x[0], self.x[1], self.pu, u)
        v1, dv1, pv = axis(self.x[2], self.x[3], self.pv, v)
        return CVTrack(self.t, (u1, du1, v1, dv1), pu, pv)


class TargetLock:
    def __init__(self, params: LockParams | None = None):
        self.p = params or LockParams()
        self.track = None  # the CVTrack of the target's image point (None: not locked)
        self.missed = 0  # frames since the last update (coasting, holding)
        self.t_update = math.nan  # stamp of the last update (or lock)
        self._run = []  # the long-loss re-acquisition's steady candidates in a row: [(u, v, area)]
        self._prev = []  # the last frame's candidates' lineages: [(u, v, born_s, was_target, born_in_zone)] (_lineages)
        self._lines = []  # this frame's, one per candidate
        self._prev_sel = None  # (t, u, v) of the last frame's selected blob (None: no selection in it)
        self.continued = 0  # frames taken by blob continuity outside the motion gate (_continued)
        self.area = self.size = self.fill = self.aspect = math.nan
        self.status = UNLOCKED
        self.counts = {LOCKED: 0, AMBIGUOUS: 0, COASTING: 0, UNLOCKED: 0}
        self.relocks = 0  # long-loss re-acquisitions

    def _looks_alike(self, c: Candidate) -> bool:
        """The candidate's size, fill and shape against the track's (unknown values pass); after reacquire_after
        frames without an update, within the tighter reacquire_tolerance."""
        tol = 1.0 + (self.p.reacquire_tolerance if self.missed >= self.p.reacquire_after else self.p.size_tolerance)
        for mine, theirs in zip((self.size, self.fill, self.aspect), c.features):
            if math.isfinite(mine) and math.isfinite(theirs) and mine > 0 and theirs > 0:
                if not 1.0 / tol <= theirs / mine <= tol:
                    return False
        return True

    def _partial(self, c: Candidate) -> bool:
        """Is the candidate's blob part of a hood: its fill below the track's whole hood's by more than
        partial_tolerance, or its shape off by more than that? (Without a rectangle: its area below the track's.)
        Its size is not asked: a climb shrinks a whole hood."""
        _, fill, aspect = c.features
        if math.isfinite(fill) and math.isfinite(self.fill) and self.fill > 0:
            tol = 1.0 + self.p.partial_tolerance
            return fill < self.fill / tol or (math.isfinite(self.aspect) and not 1.0 / tol <= aspect / self.aspect <= tol)
        return (math.isfinite(self.area) and math.isfinite(c.area) and self.area > 0
                and c.area < self.area / (1.0 + self.p.partial_tolerance))

    def _learn(self, c: Candidate, k: float = 0.2):
        """Running means (weight k) of the whole hood's area, size, fill and aspect."""
        for name, value in zip(("area", "size", "fill", "aspect"), (c.area, *c.features)):
            if math.isfinite(value):
                mine = getattr(self, name)
                setattr(self, name, value if not math.isfinite(mine) else (1 - k) * mine + k * value)

    def _zone(self, lost_s: float) -> float:
        """The long-loss re-acquisition zone's radius [px] around the expected point after lost_s without an update:
        the coasting gate (gate_sigma x max_gate_px), growing at relock_rate_px from relock_after_s, capped at
        acquire_px."""
        return min(self.p.acquire_px, self.p.gate_sigma * self.p.max_gate_px
                   + self.p.relock_rate_px * max(0.0, lost_s - self.p.relock_after_s))

    def _lineages(self, t: float, cands, near=None) -> None:
        """Each candidate continues a blob of the last frame within the coasting gate (gate_sigma x max_gate_px), one
        to one, nearest pairs first -- its lineage keeps that blob's birth and whether it was ever the target's -- or
        is new (born now). The long-loss re-acquisition takes only a lineage that was the target's or was born after the last
        update: a look-alike that was in view, beside the target, while the target was locked is not the target
        when the target hides (bridge-swap: the twin 170 px away stays in view while the target is under the
        bridge), whatever the zone has grown to. A blob born during a loss is the target's only if it was born inside
        the zone of its time grown by a hood length (born_in_zone: any part of the hood may show first, a sliver out
        of the trees 70 px from P -- tuning world 107, lost for good without that margin): where the target could
        have come back into view, not a car that drove into the image far from the expected point while the target
        was hidden and reached the grown zone later (tuning world 23: 9 frames on the look-alike before this rule,
        0 after). A look-alike that also hides and comes out again inside the zone is a new blob, and may still be
        taken (tuning world 64)."""
        r = self.p.gate_sigma * self.p.max_gate_px
        zone = self._zone(t - self.t_update) if near is not None and self.track is not None else math.inf
        if math.isfinite(self.size):  # any part of the hood may show first (a sliver out of the trees): P's zone
            zone += self.size * math.sqrt(self.aspect if math.isfinite(self.aspect) else 1.0)  # plus a hood length
        else:
            zone = math.inf
        lines = [(c.u, c.v, t, False, near is None or math.hypot(c.u - near[0], c.v - near[1]) <= zone) for c in cands]
        pairs = sorted((math.hypot(q[0] - c.u, q[1] - c.v), i, j) for i, c in enumerate(cands) for j, q in enumerate(self._prev))
        taken_c, taken_q = set(), set()
        for dist, i, j in pairs:  # one to one, nearest pairs first: a blob appearing beside the target's is a new one
            if dist > r:
                break
            if i not in taken_c and j not in taken_q:
                taken_c.add(i)
                taken_q.add(j)
                lines[i] = (cands[i].u, cands[i].v, *self._prev[j][2:])
        self._lines = lines

    def _may_be_mine(self, i: int) -> bool:
        """May candidate i be the target's after a frame without it: its lineage was the target's or began after the
        last update inside the zone of its time (_lineages) -- not a blob that was in view, another car's, while the
        target was locked, nor one that drove in far from where the target could come back."""
        _, _, born, was_target, in_zone = self._lines[i]
        return was_target or (born > self.t_update and in_zone)

    def _end_frame(self, t: float, sel: Selection) -> Selection:
        self._prev_sel = None
        if sel.index is not None:
            line = self._lines[sel.index]
            self._lines[sel.index] = line[:3] + (True,) + line[4:]
            u, v = line[0], line[1]
            self._prev_sel = (t, u, v)
        self._prev, self._lines = self._lines, []
        return sel

    def _continued(self, t: float, cands):
        """The candidate that continues the blob selected in the last frame, when nothing else can: the only one
        within the coasting gate's radius (gate_sigma x max_gate_px) of it, with no other candidate within twice that,
        whose nearest blob of the last frame is that one, and hood-shaped like the track (_looks_alike). A hood whose
        image velocity jumps (eq. 38's step start: 10 px a frame at once) leaves the motion gate but not its own
        last position; a look-alike next to a hiding target is refused by the second rule, a look-alike crossing it
        by the third. -> its index, or None."""
        if self._prev_sel is None:
            return None
        t0, u0, v0 = self._prev_sel
        r = self.p.gate_sigma * self.p.max_gate_px
        d = [(math.hypot(c.u - u0, c.v - v0), i) for i, c in enumerate(cands)]
        near = [(di, i) for di, i in d if di <= 2 * r]
        if len(near) != 1 or near[0][0] > r:
            return None
        own, i = near[0]
        c = cands[i]
        if any(math.hypot(q[0] - c.u, q[1] - c.v) < own for q in self._prev if (q[0], q[1]) != (u0, v0)):
            return None
        return i if self._looks_alike(c) else None

    def acquire(self, t: float, candidates, near) -> Selection:
        """The first lock (see _acquire)."""
        candidates = list(candidates)
        self._lineages(t, candidates)
        return self._end_frame(t, self._acquire(t, candidates, near))

    def update(self, t: float, candidates, near=None) -> Selection:
        """The selected candidate of the frame at t (after acquire); near: the expected image point (the
        long-loss re-acquisition's centre; None: no re-acquisition outside the gate). See _update."""
        if self.track is None:
            raise RuntimeError("TargetLock.update before a successful acquire")
        candidates = list(candidates)
        self._lineages(t, candidates, near)
        return self._end_frame(t, self._update(t, candidates, near))

    def _acquire(self, t: float, candidates, near) -> Selection:
        """The first lock: the candidate nearest `near` (u, v), within acquire_px of it and the second-nearest at
        least acquire_margin_px farther; none in reach: UNLOCKED, no clear nearest: AMBIGUOUS (no lock)."""
        d = sorted((math.hypot(c.u - near[0], c.v - near[1]), i) for i, c in enumerate(candidates))
        close = tuple(i for di, i in d if di <= self.p.acquire_px)
        if not close or (len(d) > 1 and d[1][0] - d[0][0] < self.p.acquire_margin_px):
            self._count(AMBIGUOUS if close else UNLOCKED)
            return Selection(None, self.status, tuple(near), close)
        close = close[:1]
        c = candidates[close[0]]
        self.track = self._fresh(t, c)
        self.missed = 0
        self.t_update = t
        self.area = self.size = self.fill = self.aspect = math.nan
        self._learn(c, 1.0)
        self._count(LOCKED)
        return Selection(close[0], LOCKED, (c.u, c.v), tuple(close))

    def _relock(self, t: float, cands, near, lost_s: float):
        """The long-loss re-acquisition (module docstring): the index of the one candidate shaped like the
        track's hood within the grown zone around `near` and clearly the nearest, or None."""
        zone = self._zone(lost_s)
        tol = 1.0 + self.p.reacquire_tolerance
        d = sorted((math.hypot(c.u - near[0], c.v - near[1]), i) for i, c in enumerate(cands)
                   if not (math.isfinite(self.aspect) and math.isfinite(c.aspect))
                   or 1.0 / tol <= c.aspect / self.aspect <= tol)
        # the nearest that may be the target's (_lineages), clearly nearer than every other hood-shaped blob
        mine = [(di, i) for di, i in d if self._may_be_mine(i)]
        if (not mine or mine[0][0] > zone
                or any(i != mine[0][1] and di - mine[0][0] < self.p.acquire_margin_px for di, i in d)):
            self._run = []
            return None
        d = mine
        c = cands[d[0][1]]
        if self._run:
            u0, v0, a0 = self._run[-1]
            steady = (math.hypot(c.u - u0, c.v - v0) <= self.p.gate_sigma * self.p.max_gate_px
                      and (not (math.isfinite(a0) and math.isfinite(c.area) and a0 > 0)
                           or 1.0 / tol <= c.area / a0 <= tol))
            if not steady:
                self._run = []
        self._run.append((c.u, c.v, c.area))
        if len(self._run) < self.p.relock_frames:
            return None
        self._run = []
        return d[0][1]

    def _fresh(self, t, c: Candidate, velocity=(0.0, 0.0), velocity_var: float = 400.0):
        """A track state at the candidate with `velocity` (du/dt, dv/dt [px/s]) of variance velocity_var; by
        default its velocity unknown (0 +- 20 px/s)."""
        return CVTrack.fresh(t, c.u, c.v, velocity, self.p.meas_sigma_px ** 2, velocity_var)

    def _update(self, t: float, cands, near) -> Selection:
        """update's frame: the gate, the ambiguity hold, the coast and the long-loss re-acquisition."""
        prediction = self.track.predict(t, self.p.accel_px)
        pu, pv = prediction.point
        capped = prediction.capped(self.p.max_gate_px ** 2)
        r = self.p.meas_sigma_px ** 2
        # the gate on the capped prediction's distance: uncapped, the velocity's growing variance enters the predicted
        # position's at every coasting step, and the gate would grow past the cap (~94 px after 4 s instead of 42)
        dist = [capped.distance(c.u, c.v, r) for c in cands]
        gated = sorted((dist[i], i) for i, c in enumerate(cands) if dist[i] <= self.p.gate_sigma
                       and self._looks_alike(c) and (self.missed == 0 or self._may_be_mine(i)))
        idx = tuple(i for _, i in gated)
        if not gated and (k := self._continued(t, cands)) is not None:
            # out of the motion gate, but its own blob of the last frame: the track restarts on it, with the image
            # velocity the blob showed between the two frames
            c = cands[k]
            t0, u0, v0 = self._prev_sel
            dt = max(t - t0, 1e-3)
            sv = (self.p.gate_sigma * self.p.max_gate_px / dt) ** 2 / 4  # the blob's displacement, half the radius, a frame
            self.track = self._fresh(t, c, ((c.u - u0) / dt, (c.v - v0) / dt), sv)
            self.missed, self.t_update = 0, t
            if not self._partial(c):
                self._learn(c)
            self.continued += 1
            self._count(LOCKED)
            return Selection(k, LOCKED, (pu, pv), (k,))
        if not gated:
            lost_s = t - self.t_update
            if near is not None and self.p.relock_after_s <= lost_s <= self.p.relock_until_s:
                i = self._relock(t, cands, near, lost_s)
                if i is not None:
                    c = cands[i]
                    self.track = self._fresh(t, c)
                    self.missed, self.t_update = 0, t
                    self.area = self.size = math.nan  # the altitude may have changed: learnt again from this blob
                    self._learn(c, 1.0)
                    self.relocks += 1
                    self._count(LOCKED)
                    return Selection(i, LOCKED, (pu, pv), (i,))
            self.track = capped
            self.missed += 1
            self._count(COASTING)
            return Selection(None, COASTING, (pu, pv), ())
        if len(gated) > 1 and gated[1][0] - gated[0][0] < self.p.ambiguity_margin:
            self.track = capped  # hold: predict until only one is plausible
            self.missed += 1
            self._count(AMBIGUOUS)
            return Selection(None, AMBIGUOUS, (pu, pv), idx)
        c = cands[idx[0]]
        partial = self._partial(c)
        if self.missed >= self.p.reacquire_after:
            # re-locked after a coast or a hold: the velocity the prediction carried is stale (the camera kept
            # moving on the flight's own estimate); restart it at the candidate, as a first lock
            self.track = self._fresh(t, c)
        else:  # a partial blob is the target's, but its centroid slides with the occluder's edge: it barely moves the
            # track (partial_sigma_px); the update is of the uncapped prediction
            sigma = self.p.partial_sigma_px if partial else self.p.meas_sigma_px
            self.track = prediction.update(c.u, c.v, sigma ** 2)
        self.missed, self.t_update = 0, t
        if not partial:
            self._learn(c)
        self._count(LOCKED)
        return Selection(idx[0], LOCKED, (pu, pv), idx)

    def select(self, t: float, candidates, near) -> Selection:
        """One frame: acquire (the candidate near `near`, the expected image point) until locked, then update.
        Time going backwards (a bag looping, a restart) starts over."""
        if self.track is not None and t < self._t_last:
            self.track, self._prev = None, []
        self._t_last = t
        if self.track is None:
            return self.acquire(t, candidates, near)
        return self.update(t, candidates, near)

    _t_last = -math.inf

    def _count(self, status: str):
        self.status = status
        self.counts[status] += 1


IDENTITY_MODES = ("lock", "nearest", "largest")
"""How a frame's point is chosen among look-alike candidates: `lock` (TargetLock), or, as rivals to measure it
against, `nearest` (the candidate nearest the last selected point: nearest-neighbour without a gate) and
`largest` (the largest blob, what the single-car detector does)."""
SINGLE = "single"
DETECTOR_MODES = (SINGLE,) + IDENTITY_MODES
"""What the hood detector answers: `single` (the one-car detector: the largest blob, PARTIAL at the image edge; no
identity) or a selector of IDENTITY_MODES over every hood blob. The default everywhere is `lock`, traffic or not:
a real detector cannot know whether a look-alike will drive into view (issue 33)."""


class NearestNeighbour:
    """The rival without a gate or an identity: the candidate nearest the last selected point (the first: nearest
    `near`). Same select() as TargetLock."""

    def __init__(self):
        self.last = None
        self.counts = {LOCKED: 0, UNLOCKED: 0}

    def select(self, t: float, candidates, near) -> Selection:
        ref = self.last or tuple(near)
        if not candidates:
            self.counts[UNLOCKED] += 1
            return Selection(None, UNLOCKED, ref)
        i = min(range(len(candidates)), key=lambda k: math.hypot(candidates[k].u - ref[0], candidates[k].v - ref[1]))
        self.last = (candidates[i].u, candidates[i].v)
        self.counts[LOCKED] += 1
        return Selection(i, LOCKED, ref, (i,))


class Largest:
    """The rival of the single-car detector: the largest candidate."""

    def __init__(self):
        self.counts = {LOCKED: 0, UNLOCKED: 0}

    def select(self, t: float, candidates, near) -> Selection:
        if not candidates:
            self.counts[UNLOCKED] += 1
            return Selection(None, UNLOCKED, tuple(near))
        i = max(range(len(candidates)), key=lambda k: candidates[k].area)
        self.counts[LOCKED] += 1
        return Selection(i, LOCKED, tuple(near), (i,))


def make_selector(mode: str = "lock", params: LockParams | None = None):
    """The selector of `mode` (IDENTITY_MODES)."""
    if mode == "lock":
        return TargetLock(params)
    if mode == "nearest":
        return NearestNeighbour()
    if mode == "largest":
        return Largest()
    raise ValueError(f"identity mode must be one of {', '.join(IDENTITY_MODES)}, got {mode!r}")
