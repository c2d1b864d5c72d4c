"""controller node: loop 1 (altitude, eq. 3-5) + loop 3 (flatness tracking, eq. 28-35), mode
paper or improved. For every step it pairs /quad/odom and /ibvs/reference by stamp and publishes
/controller/command (geometry_msgs/AccelStamped, docs/topics.md) with the same stamp -- signed with the
run's command key when the bring-up handed it one (flatservo_common.command_auth: header.frame_id
`base_link;auth=v1:SEQ:TAG`), so that the plant applies its samples and no one else's.
"""
from __future__ import annotations

import dataclasses
import math

from flatservo_common import frames
from flatservo_common.graph_table import COMMAND, QUAD_ODOM, REFERENCE
from flatservo_common.cdr import CdrError
from flatservo_common.kinematics import odometry_to_state
from flatservo_common.command_auth import CommandKeyError, CommandSigner, load_key
from flatservo_common.msg_cdr import AccelStampedCodec, JointTrajectoryCodec, Vector6Codec, decode_odometry
from flatservo_common.ros_endpoints import publisher, subscription
from flatservo_common.ros_parameters import declare, declare_nice, ParameterError, positive
from flatservo_common.ros_run import run_node
from flatservo_common.ros_conv import stamp_to_ns
from flatservo_common.timegrid import UNMATCHED_RETENTION_NS
from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_common.wire import command_vectors
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from .gains import AltitudeGains, FlatnessGains, GainError
from .flatness import FlatReference
from .generator import REFERENCE_NAMES, unpack_reference
from .modes import MODES, mode_config


class ControllerNode(Node):
    def __init__(self):
        super().__init__("controller")
        mode = declare(self, "mode", "improved", "controller mode", lambda v: v in MODES, f"one of {MODES}")
        declare_nice(self, 0)  # (--realtime: ros_process.CONTROL_NICE, above the rest of the machine)
        self.rate = declare(self, "control_rate", 200, "control rate [Hz]", lambda v: v >= 200, ">= 200")
        self.mode = mode
        cfg = mode_config(mode)
        fg, ag = cfg.flatness_gains, cfg.altitude_gains
        four = lambda v: len(v) == 4 and all(math.isfinite(a) for a in v)  # noqa: E731
        live = lambda name: (lambda v: self.set_gain(name, v))  # noqa: E731
        kx = declare(self, "kx", [float(a) for a in fg.kx], "eq. 35 x gains k21..k24 (default: the mode's; live)", four,
                     "four numbers", live=live("kx"))
        ky = declare(self, "ky", [float(a) for a in fg.ky], "eq. 35 y gains k31..k34 (default: the mode's; live)", four,
                     "four numbers", live=live("ky"))
        kpsi = declare(self, "kpsi", [float(a) for a in fg.kpsi], "eq. 35 yaw gains k41, k42 (default: the mode's; live)",
                       lambda v: len(v) == 2, "two numbers", live=live("kpsi"))
        k11 = declare(self, "k11", float(ag.k11), "eq. 5 altitude gain k11 (live)", positive, "must be > 0 (eq. 5)",
                      live=live("k11"))
        k12 = declare(self, "k12", float(ag.k12), "eq. 5 altitude gain k12 (live)", positive, "must be > 0 (eq. 5)",
                      live=live("k12"))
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
        self.ctrl = cfg.controller(u1_max=p.u1_max, g=p.g, vehicle=p)
        # the compiled kernels (flatservo_common.jit) loaded now, by a scratch controller, not in the first step
        cfg.controller(u1_max=p.u1_max, g=p.g, vehicle=p).compute([0.0, 0.0, 5.0] + [0.0] * 9, FlatReference(), 0.005)
        self.odom, self.refs = {}, {}
        self.psi = None
        self.rejected = 0
        self.pub = publisher(self, COMMAND)
        # raw both ways, CDR by hand (flatservo_common.msg_cdr): no generic conversion per step
        subscription(self, QUAD_ODOM, self.on_odom, raw=True)
        subscription(self, REFERENCE, self.on_ref, raw=True)
        self._ref_cdr = JointTrajectoryCodec(frames.WORLD, REFERENCE_NAMES)
        frame = frames.named(frames.QUAD_BASE, self.get_namespace())
        self._cmd_cdr = Vector6Codec(frame)
        try:
            key = load_key()  # the run's command key (command_auth): from the bring-up's pipe, never a parameter
        except CommandKeyError as exc:
            raise ParameterError(f"command key: {exc}") from None
        self.signer = CommandSigner(key, self.pub.topic_name, frame) if key else None
        self._signed_cdr = AccelStampedCodec()
        if key is None:
            self.get_logger().warn("no command key (FLATSERVO_COMMAND_KEY_FD / _FILE): commands go out unsigned; a plant "
                                   "with a key refuses them (docs/topics.md, 'Authenticated commands')")

    def set_gain(self, name: str, value) -> None:
        """A live set of a tracking (kx, ky, kpsi: eq. 35) or altitude (k11, k12: eq. 5) gain: the gains are rebuilt
        (refused, GainError, when the error dynamics would not be Hurwitz) and the controller takes them from the next
        step on. classic mode has no eq. 35 chain: its kx, ky, kpsi are refused."""
        ctrl = self.ctrl
        if name in ("k11", "k12"):  # every mode's controller has eq. 5's gains (contract.Controller)
            ctrl.altitude_gains = dataclasses.replace(ctrl.altitude_gains, **{name: float(value)})
            return
        if not isinstance(getattr(ctrl, "gains", None), FlatnessGains):
            raise ParameterError(f"mode {self.mode!r} has no eq. 35 gains ({type(ctrl).__name__})")
        ctrl.gains = dataclasses.replace(ctrl.gains, **{name: tuple(float(a) for a in value)})

    def reject(self, what: str, why) -> None:
        self.rejected += 1
        self.get_logger().warn(f"{what} rejected: {why}", throttle_duration_sec=2.0)

    def on_odom(self, data):
        try:
            t, p, o, v, w = decode_odometry(data)
        except CdrError as exc:
            return self.reject("odometry", exc)
        s = odometry_to_state(p, o, v, w, self.psi)
        self.psi = s.psi
        self.odom[t] = s
        self.try_step()

    def on_ref(self, data):
        try:
            t, positions = self._ref_cdr.decode(data)
        except CdrError:  # not our exact layout (another frame id, padding ...): the generic path and its checks
            try:
                msg = deserialize_message(data, JointTrajectory)
            except Exception as exc:  # malformed CDR: rclpy raises several types
                return self.reject("reference", exc)
            if list(msg.joint_names) != list(REFERENCE_NAMES) or len(msg.points) != 1:
                return self.reject("reference", "unexpected joint_names or points")
            t, positions = stamp_to_ns(msg.header.stamp), msg.points[0].positions
        self.refs[t] = unpack_reference(positions)[0]
        self.try_step()

    def try_step(self):
        for t in sorted(set(self.odom) & set(self.refs)):
            u = self.ctrl.compute(self.odom.pop(t), self.refs.pop(t), 1.0 / self.rate)
            lin, ang = command_vectors(u)
            if self.signer is None:
                self.pub.publish(self._cmd_cdr.encode(t, lin, ang))
            else:
                self.pub.publish(self._signed_cdr.encode(t, self.signer.frame_id(t, (*lin, *ang)), lin, ang))
        for store in (self.odom, self.refs):  # drop unmatched entries (timegrid.UNMATCHED_RETENTION_NS)
            if store:
                newest = max(store)
                for old in [s for s in store if s < newest - UNMATCHED_RETENTION_NS]:
                    del store[old]


NODE = ControllerNode  # for flatservo_common.ros_container


def main(argv=None) -> int:
    return run_node(ControllerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
