"""The vehicle's failsafe: what an autopilot does when its offboard commands stop. No ROS imports.

When no authenticated command (flatservo_common.command_auth) has arrived for `after_s` (the controller
died, or a flood drowned its samples), the plant stops applying the last command and flies this law on its
own state, as PX4's offboard-loss failsafe or ArduPilot's GUIDED timeout would:

1. **brake and hold** for `hold_s` from the loss: a = -KV v (|a| <= a_max) until the horizontal speed is
   below STOPPED_MPS, then hold the point where it stopped (yaw and altitude held from the start);
2. **land**: the altitude reference descends at `land_mps` to the ground, the horizontal hold kept;
3. **landed** when z <= LANDED_Z_M and |z_dot| <= LANDED_VZ_MPS: thrust off (disarmed).

It is latched (as an autopilot's failsafe): commands that arrive again later are not applied.

**Before it engages** (a command late by more than HOLD_STEPS control steps, up to `after_s`): eq. 1's inputs u2..u4
are angular *accelerations*, so holding the last command would keep the airframe spinning up -- measured, a controller
killed in a manoeuvre left 0.25 s of its last theta_dd: 116 deg of tilt before the failsafe could act. The plant
holds the last thrust u1 and the attitude it has (`attitude_hold`: u2..u4 damp the angular rates), as an autopilot's
attitude loop keeps its last setpoint when its offboard rate commands go stale.

The law, on the state of eq. 1 (x, y, z, theta, phi, psi, ...): desired accelerations from PD loops,
a = kp (p_h - p) - kd v (|a_xy| <= a_max; while braking a = -KV v), a_z = kpz (z_r - z) + kdz (z_r_dot - z_dot); thrust
u1 = (g + a_z) / (cos theta cos phi) (eq. 1's z row); the small-angle inverse of eq. 1's x and y rows,
theta_d = (a_x cos psi + a_y sin psi) / g, phi_d = (a_x sin psi - a_y cos psi) / g (|.| <= MAX_TILT_RAD);
u2 = theta_dd, u3 = phi_dd, u4 = psi_dd from PD loops on the Euler angles (eq. 1's inputs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

LANDED_Z_M = 0.05
LANDED_VZ_MPS = 0.3
STOPPED_MPS = 0.3
MAX_TILT_RAD = math.radians(15.0)

HOLD, LAND, LANDED = "hold", "land", "landed"


@dataclass(frozen=True)
class FailsafePolicy:
    """after_s: command loss that engages it [s]; hold_s: brake and hold before landing [s];
    land_mps: descent rate [m/s]; a_max: horizontal braking acceleration [m/s^2]."""

    after_s: float = 0.25
    hold_s: float = 5.0
    land_mps: float = 1.0
    a_max: float = 2.5

    def __post_init__(self):
        for name in ("after_s", "hold_s", "land_mps", "a_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"failsafe {name} must be > 0, got {v!r}")


HOLD_STEPS = 2
"""Control steps (10 ms at 200 Hz) for which a late command is held as it is (a deadline miss: the controller's
next sample is on its way); after that, attitude_hold until the command comes or the failsafe engages."""


def attitude_hold(u, s) -> tuple[float, float, float, float]:
    """u = (u1, u2, u3, u4) held stale on state s (eq. 1's order): the last thrust u1; theta_dd, phi_dd, psi_dd
    = -KDA theta_dot, -KDA phi_dot, -KDY psi_dot (Failsafe's gains: the rates decay in ~1/16 s, the attitude stays)."""
    return (u[0], -Failsafe.KDA * s[9], -Failsafe.KDA * s[10], -Failsafe.KDY * s[11])


class Failsafe:
    """Engaged at time t0 on state s0 (eq. 1's order); `command(t, s)` -> u = (u1, u2, u3, u4)."""

    KP, KD = 1.0, 1.8          # horizontal position loop (omega 1 rad/s, damping 0.9)
    KPZ, KDZ = 2.0, 3.0        # altitude loop
    KPA, KDA = 100.0, 16.0     # attitude loops (omega 10 rad/s, damping 0.8)
    KPY, KDY = 16.0, 8.0       # yaw
    KV = 2.0                   # braking

    def __init__(self, policy: FailsafePolicy, t0: float, s0, g: float, u1_max: float, reason: str):
        self.policy, self.t0, self.g, self.u1_max, self.reason = policy, t0, g, u1_max, reason
        self.hold = (None, None, s0[2], s0[5])  # (x, y) once it has stopped
        self.phase = HOLD
        self.land_t0 = None
        self.landed_t = None
        self.touchdown_vz = None

    def z_ref(self, t: float) -> tuple[float, float]:
        """(z_r, z_r_dot): the hold altitude, then the descent to the ground (and a little below: it lands)."""
        if self.land_t0 is None:
            return self.hold[2], 0.0
        z = self.hold[2] - self.policy.land_mps * (t - self.land_t0)
        return (z, -self.policy.land_mps) if z > -0.5 else (-0.5, 0.0)

    def command(self, t: float, s) -> tuple[float, float, float, float]:
        x, y, z, th, ph, psi, vx, vy, vz, wth, wph, wps = s
        if self.hold[0] is None and math.hypot(vx, vy) <= STOPPED_MPS:
            self.hold = (x, y, self.hold[2], self.hold[3])
        if self.phase == HOLD and t - self.t0 >= self.policy.hold_s and self.hold[0] is not None:
            self.phase, self.land_t0 = LAND, t
        if self.phase == LAND and z <= LANDED_Z_M and abs(vz) <= LANDED_VZ_MPS:
            self.phase, self.landed_t = LANDED, t
        if self.phase == LANDED:
            return 0.0, 0.0, 0.0, 0.0
        if self.phase == LAND and z <= LANDED_Z_M and self.touchdown_vz is None:
            self.touchdown_vz = vz
        hx, hy, _, hpsi = self.hold
        if hx is None:
            ax, ay = -self.KV * vx, -self.KV * vy
        else:
            ax, ay = self.KP * (hx - x) - self.KD * vx, self.KP * (hy - y) - self.KD * vy
        n = math.hypot(ax, ay)
        if n > self.policy.a_max:
            ax, ay = ax * self.policy.a_max / n, ay * self.policy.a_max / n
        zr, zr_dot = self.z_ref(t)
        az = self.KPZ * (zr - z) + self.KDZ * (zr_dot - vz)
        c = max(math.cos(th) * math.cos(ph), 0.5)
        u1 = min(max((self.g + az) / c, 0.0), self.u1_max)
        cps, sps = math.cos(psi), math.sin(psi)
        lim = lambda a: max(-MAX_TILT_RAD, min(MAX_TILT_RAD, a))  # noqa: E731
        th_d = lim((ax * cps + ay * sps) / self.g)
        ph_d = lim((ax * sps - ay * cps) / self.g)
        e_psi = math.atan2(math.sin(hpsi - psi), math.cos(hpsi - psi))
        return (u1, self.KPA * (th_d - th) - self.KDA * wth, self.KPA * (ph_d - ph) - self.KDA * wph,
                self.KPY * e_psi - self.KDY * wps)

    def report(self) -> dict:
        return {"reason": self.reason, "engaged_t_s": round(self.t0, 3), "phase": self.phase,
                "hold_point": None if self.hold[0] is None else [round(a, 3) for a in self.hold[:3]], "policy": self.policy.__dict__,
                "landed_t_s": None if self.landed_t is None else round(self.landed_t, 3)}
