"""flatservo_sim.failsafe: brake, hold, land -- on the plant's own model (eq. 1-2), in milliseconds of CPU."""
import math

import pytest

from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_sim.failsafe import HOLD, LAND, LANDED, Failsafe, FailsafePolicy
from flatservo_sim.quadrotor import Quadrotor


def fly(s0, policy=None, t_end=30.0, rate=200):
    policy = policy or FailsafePolicy()
    p = QuadrotorParams()
    q = Quadrotor(p)
    q.state = list(s0)
    fs = Failsafe(policy, 0.0, s0, p.g, p.u1_max, "test")
    trace = []
    for k in range(int(t_end * rate)):
        t = k / rate
        u = fs.command(t, q.state)
        trace.append((t, fs.phase, list(q.state)))
        if fs.phase == LANDED:
            break
        q.step(u, 1.0 / (5 * rate), steps=5)
    return fs, q, trace


@pytest.mark.parametrize("speed,tilt_deg,yaw", [(0.0, 0.0, 0.0), (6.0, 20.0, 0.7), (10.0, -28.0, -2.5)])
def test_it_brakes_holds_and_lands_gently_inside_the_tilt_envelope(speed, tilt_deg, yaw):
    z0 = 6.0
    s0 = [3.0, -2.0, z0, math.radians(tilt_deg), 0.0, yaw, speed * math.cos(yaw), speed * math.sin(yaw), 0.4, 0.5, -0.3, 0.2]
    fs, q, trace = fly(s0)
    assert fs.phase == LANDED, trace[-1]
    pol = fs.policy
    # lands after the hold, at the stated rate: no earlier than the hold time + the descent, not much later
    assert pol.hold_s + (z0 - 1.0) / pol.land_mps <= fs.landed_t <= pol.hold_s + z0 / pol.land_mps + 5.0, fs.landed_t
    tilts = [math.degrees(math.acos(math.cos(s[3]) * math.cos(s[4]))) for _, _, s in trace]
    held = [s for t, ph, s in trace if ph == HOLD and t > 4.0]
    assert max(tilts[50:]) <= 20.0, max(tilts[50:])  # after the first 0.25 s (the entry's own tilt decays)
    assert all(math.hypot(s[0] - fs.hold[0], s[1] - fs.hold[1]) < 0.5 for s in held)  # it holds where it braked to
    assert all(abs(s[2] - z0) < 1.0 for s in held)
    assert abs(fs.touchdown_vz) <= 1.3 * pol.land_mps, fs.touchdown_vz
    assert q.sat.fraction < 0.01
    assert math.hypot(q.state[0] - fs.hold[0], q.state[1] - fs.hold[1]) < 0.5  # lands under the hold point


def test_the_phases_follow_the_policy_and_bad_policies_are_refused():
    s0 = [0.0, 0.0, 4.0] + [0.0] * 9
    fs, _, trace = fly(s0, FailsafePolicy(hold_s=2.0, land_mps=2.0))
    phases = [ph for _, ph, _ in trace]
    first_land = phases.index(LAND)
    assert set(phases[:first_land]) == {HOLD} and math.isclose(trace[first_land][0], 2.0, abs_tol=0.01)
    assert phases[-1] == LANDED and fs.report()["landed_t_s"] <= 2.0 + 4.0 / 2.0 + 2.0
    for bad in ({"after_s": 0.0}, {"hold_s": -1.0}, {"land_mps": float("nan")}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            FailsafePolicy(**bad)
