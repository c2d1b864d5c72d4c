"""controller node: loop 1 (altitude, eq. 3-5) + loop 3 (flatness tracking, eq. 28-35), mode
paper or improved. For every step it pairs /quad/odom and /ibvs/reference by stamp and publishes
/controller/command (geometry_msgs/AccelStamped, docs/topics.md) with the same stamp.
"""
from __future__ import annotations

import dataclasses
import math

from flatservo_common.graph_table import COMMAND, QUAD_ODOM, REFERENCE
from flatservo_common.kinematics import odometry_to_state
from flatservo_common.ros_common import publisher, subscription, ParameterError, declare, positive, run_node
from flatservo_common.ros_conv import stamp_to_ns
from flatservo_common.timegrid import UNMATCHED_RETENTION_NS
from flatservo_common.vehicle import QuadrotorParams
from flatservo_common.wire import command_to_accel
from geometry_msgs.msg import AccelStamped
from rclpy.node import Node

from .gains import AltitudeGains, FlatnessGains, GainError
from .generator import REFERENCE_NAMES, unpack_reference
from .modes import MODES, mode_config


class ControllerNode(Node):
    def __init__(self):
        super().__init__("controller")
        mode = declare(self, "mode", "improved", "controller mode", lambda v: v in MODES, f"one of {MODES}")
        self.rate = declare(self, "control_rate", 200, "control rate [Hz]", lambda v: v >= 200, ">= 200")
        cfg = mode_config(mode)
        fg, ag = cfg.flatness_gains, cfg.altitude_gains
        four = lambda v: len(v) == 4 and all(math.isfinite(a) for a in v)  # noqa: E731
        kx = declare(self, "kx", [float(a) for a in fg.kx], "eq. 35 x gains k21..k24 (default: the mode's)", four, "four numbers")
        ky = declare(self, "ky", [float(a) for a in fg.ky], "eq. 35 y gains k31..k34 (default: the mode's)", four, "four numbers")
        kpsi = declare(self, "kpsi", [float(a) for a in fg.kpsi], "eq. 35 yaw gains k41, k42 (default: the mode's)",
                       lambda v: len(v) == 2, "two numbers")
        k11 = declare(self, "k11", float(ag.k11), "eq. 5 altitude gain k11", positive, "must be > 0 (eq. 5)")
        k12 = declare(self, "k12", float(ag.k12), "eq. 5 altitude gain k12", positive, "must be > 0 (eq. 5)")
        for names, make in ((("kx", "ky", "kpsi"), lambda: FlatnessGains(tuple(kx), tuple(ky), tuple(kpsi))),
                            (("k11", "k12"), lambda: AltitudeGains(k11, k12))):
            try:
                gains = make()
            except GainError as exc:  # not Hurwitz: named, with the worst root
                msg = str(exc)
                name = next((n for n, key in zip(names, ("x-channel", "y-channel", "yaw")) if msg.startswith(key)), names[0])
                raise ParameterError(f"parameter '{name}': {msg}") from None
            field = "flatness_gains" if isinstance(gains, FlatnessGains) else "altitude_gains"
            cfg = dataclasses.replace(cfg, **{field: gains})
        p = QuadrotorParams()
        self.ctrl = cfg.controller(u1_max=p.u1_max, g=p.g)
        self.odom, self.refs = {}, {}
        self.psi = None
        self.rejected = 0
        self.pub = publisher(self, COMMAND)
        subscription(self, QUAD_ODOM, self.on_odom)
        subscription(self, REFERENCE, self.on_ref)
        self._Accel = AccelStamped

    def on_odom(self, msg):
        p, o, v, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear, msg.twist.twist.angular
        s = odometry_to_state((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), (v.x, v.y, v.z), (w.x, w.y, w.z), self.psi)
        self.psi = s.psi
        self.odom[stamp_to_ns(msg.header.stamp)] = s
        self.try_step()

    def on_ref(self, msg):
        if list(msg.joint_names) != list(REFERENCE_NAMES) or len(msg.points) != 1:
            self.rejected += 1
            self.get_logger().warn("reference rejected: unexpected joint_names or points", throttle_duration_sec=2.0)
            return
        self.refs[stamp_to_ns(msg.header.stamp)] = unpack_reference(msg.points[0].positions)[0]
        self.try_step()

    def try_step(self):
        for t in sorted(set(self.odom) & set(self.refs)):
            u1, u2, u3, u4 = self.ctrl.compute(self.odom.pop(t), self.refs.pop(t), 1.0 / self.rate)
            m = self._Accel()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
            m.header.frame_id = "quad/base_link"
            command_to_accel((u1, u2, u3, u4), m.accel)
            self.pub.publish(m)
        for store in (self.odom, self.refs):  # drop unmatched entries (timegrid.UNMATCHED_RETENTION_NS)
            if store:
                newest = max(store)
                for old in [s for s in store if s < newest - UNMATCHED_RETENTION_NS]:
                    del store[old]


def main(argv=None) -> int:
    return run_node(ControllerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
