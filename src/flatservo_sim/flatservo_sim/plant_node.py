"""plant node: quadrotor (eq. 1-2) + car (eq. 36-38) + wind; owns time. Thin wrapper over the core.

Lockstep protocol (deterministic): at control step k (t_k = k / control_rate) it publishes
/clock, /quad/odom, /car/odom and /traffic/poses (the look-alike cars; empty without) stamped t_k,
waits for /controller/command stamped t_k, applies
it for one control period (plant_rate / control_rate RK4 steps, wind included) and moves to k+1.
It starts when the expected subscribers are matched, exits 0 after `duration`, and exits 3 with
an error naming what it waited for if no command arrives within step_timeout_s of wall time.

pacing = realtime: step k is integrated and published at wall time t0 + k / control_rate (a
steady-clock timer; if the plant itself falls behind it catches up and counts an overrun). It
applies the newest command it has; a step whose own command (stamped t_(k-1)) had not arrived in
time is a deadline miss (the previous command is held; hover before the first). Steps integrated
to catch up after the plant itself was late count as overruns, not misses. When no authenticated command
has arrived for failsafe_after_s (after the first live one: stamped within failsafe_after_s of the plant's
time, not a start-up backlog), the vehicle flies its failsafe (flatservo_sim.failsafe:
brake, hold failsafe_hold_s, land at failsafe_land_mps), latched; the run ends when it has landed (ERROR on
/diagnostics, the reason in the summary: run_graph exits 5). In lockstep the plant's time stops with its
controller (nothing to fail safe from): a silent controller is a stall (exit 3).

Commands (command_guard.py): with the run's key (flatservo_common.command_auth, handed over by the bring-up)
only samples tagged by this run's controller are applied; forged, replayed and duplicated ones are refused
and counted, and every writer of the command topic that is not the vehicle's controller is reported by name. It records when
it published each step and when each command arrived (steady clock, shared by all processes of the
machine) to `timing_file` (JSON) at the end, for the end-to-end latency (flatservo_experiments.timing).
"""
from __future__ import annotations

import json
import math
import time

from flatservo_common import frames
from flatservo_common.graph_table import CAR_ODOM, CLOCK, COMMAND, QUAD_ODOM, TRAFFIC
from flatservo_common.cdr import CdrError
from flatservo_common.kinematics import state_to_odometry
from flatservo_common.command_auth import ACCEPTED, FORGED, CommandKeyError, load_key
from flatservo_common.msg_cdr import OdometryCodec, PoseArrayCodec, decode_accel_stamped_frame, encode_clock
from flatservo_common.ros_exits import EXIT_STALL
from flatservo_common.ros_endpoints import publisher, subscription
from flatservo_common.ros_parameters import declare, declare_nice, nonneg, ParameterError, positive
from flatservo_common.ros_qos import qos
from flatservo_common.ros_readiness import GraphReadiness
from flatservo_common.ros_run import run_node
from flatservo_common.frames import quaternion_from_euler
from flatservo_common.world.scenario import ScenarioError, load_scenario
from flatservo_common.timegrid import step_stamp_ns
from flatservo_common.world.wind import Wind
from flatservo_common.wire import command_from_vectors
from flatservo_common.world.vehicle import QuadrotorParams
from rclpy.node import Node

from .car import Car
from .command_guard import CommandGuard
from .failsafe import HOLD_STEPS, LANDED, Failsafe, FailsafePolicy, attitude_hold
from .quadrotor import Quadrotor

CLOCK_EVERY_STEPS = 4
"""/clock every N control steps. Every node with use_sim_time subscribes /clock (rclpy's TimeSource),
so each /clock is six deliveries and six callbacks; nothing of ours runs on ROS time (timers are on the
steady clock, logic on message stamps), so a coarser /clock only coarsens ROS time in logs and tools.
Measured (60 s paper-4.2 lockstep graph): every 20 steps instead of every step saved 7.2 of 58.9 CPU-s
and 10 % of the flight's wall time; 4 (a 50 Hz /clock, 20 ms of ROS-time resolution) keeps most of it."""


class _Vehicle:
    """One quadrotor, the car it follows and the wind on it, with their topics: in the plant's own
    namespace (ns None: a single vehicle, relative names) or in /ns (one of a scenario's vehicles)."""

    def __init__(self, node, ns, sc, seed: int, on_command, key, controller: str):
        x0, y0, z0, psi0 = sc.quad_initial
        self.ns = ns
        Quadrotor.warm_up()  # the compiled kernels loaded now, not in the first step
        self.quad = Quadrotor(QuadrotorParams())
        self.quad.state = [x0, y0, z0, 0.0, 0.0, psi0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        self.car = Car(sc.wheels, pose=sc.car_initial)
        self.wind = Wind(sc.wind, seed=seed)
        self.pub_quad = publisher(node, QUAD_ODOM, ns)
        self.pub_car = publisher(node, CAR_ODOM, ns)
        self.traffic = [Car(tc.wheels, pose=tc.initial) for tc in sc.traffic]  # the look-alikes (scenario.TrafficCar)
        self.pub_traffic = publisher(node, TRAFFIC, ns)
        self._traffic_cdr = PoseArrayCodec(frames.WORLD)
        # hand-encoded CDR both ways (msg_cdr): rclpy's generic conversion cost more than the physics
        self.sub_cmd = subscription(node, COMMAND, lambda data, info: on_command(self, data, info), raw=True, namespace=ns)
        prefix = node.get_namespace() if ns is None else ns
        # who may command this vehicle (command_guard.py): the controller of its namespace, with the run's key
        self.guard = CommandGuard(key, self.sub_cmd.topic_name, f"{('/' + prefix.strip('/')).rstrip('/')}/{controller}")
        self.last_auth_k = None  # the step at which the last live command arrived
        self.live_wall = None    # realtime: steady s of that arrival (or of the end of the plant's own stall, if later)
        self.failsafe = None
        self.first_forged_k = None
        self.envelope = FlightEnvelope()
        self._quad_cdr = OdometryCodec(frames.WORLD, frames.named(frames.QUAD_BASE, prefix))
        self._car_cdr = OdometryCodec(frames.WORLD, frames.named(frames.CAR_BASE, prefix))
        self.latest_u = (self.quad.params.g, 0.0, 0.0, 0.0)  # hover until the first command
        self.latest_t = -1
        self.cmd = None  # lockstep: this step's command, once it is in

    def publish(self, t_ns: int):
        """Odometry of the quad first (it is on the critical path: controller), then the car (camera)."""
        self.envelope.add(self.quad.state)
        pos, q, vb, wb = state_to_odometry(self.quad.state)
        self.pub_quad.publish(self._quad_cdr.encode(t_ns, pos, q, vb, wb))
        t = t_ns / 1e9
        self.car.advance_to(t)
        v, w = self.car.velocities(t)
        x, y, yaw = self.car.pose
        self.pub_car.publish(self._car_cdr.encode(t_ns, (x, y, 0.0), quaternion_from_euler(0.0, 0.0, yaw), (v, 0.0, 0.0),
                                                  (0.0, 0.0, w)))
        poses = []
        for c in self.traffic:
            cx, cy, cyaw = c.advance_to(t)
            poses.append((cx, cy, 0.0, *quaternion_from_euler(0.0, 0.0, cyaw)))
        self.pub_traffic.publish(self._traffic_cdr.encode(t_ns, poses))

    def step(self, u, dt: float, sub_steps: int):
        if self.wind.active:
            self.quad.step_wind(u, dt, self.wind, steps=sub_steps)
        else:
            self.quad.step(u, dt, steps=sub_steps)


class FlightEnvelope:
    """The safety envelope's figures of the flight, from the plant's own state at every published step (the
    same samples as the bag's /quad/odom; evaluation.SAFETY_ENVELOPE): a run without a bag still has them."""

    def __init__(self):
        self.max_tilt_deg, self.min_altitude_m, self.max_altitude_m, self.max_speed_mps = 0.0, math.inf, -math.inf, 0.0
        self._cos_max = 2.0  # the smallest cos(theta) cos(phi) so far (acos only when it changes)

    def add(self, s) -> None:
        c = math.cos(s[3]) * math.cos(s[4])
        if c < self._cos_max:
            self._cos_max = c
            self.max_tilt_deg = math.degrees(math.acos(max(-1.0, min(1.0, c))))
        z = s[2]
        if z < self.min_altitude_m:
            self.min_altitude_m = z
        if z > self.max_altitude_m:
            self.max_altitude_m = z
        sp = math.hypot(s[6], s[7])
        if sp > self.max_speed_mps:
            self.max_speed_mps = sp

    def report(self) -> dict:
        return {"max_tilt_deg": self.max_tilt_deg, "min_altitude_m": self.min_altitude_m,
                "max_altitude_m": self.max_altitude_m, "max_speed_mps": self.max_speed_mps}


class PlantNode(Node):
    def __init__(self):
        super().__init__("plant")
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        name = d("scenario", "paper-4.2", "scenario name or YAML path")
        declare_nice(self, 0)  # (--realtime: ros_process.CONTROL_NICE, above the rest of the machine)
        self.seed = d("seed", 0, "gust seed", lambda v: v >= 0, ">= 0")
        wind = d("wind", -1.0, "mean wind [m/s] (-1: the scenario's)", lambda v: v == -1.0 or nonneg(v), ">= 0 or -1")
        dur = d("duration", -1.0, "simulated seconds (-1: the scenario's)", lambda v: v == -1.0 or positive(v), "> 0 or -1")
        self.plant_rate = d("plant_rate", 1000, "RK4 rate [Hz]", lambda v: v > 0, "> 0")
        self.control_rate = d("control_rate", 200, "control/odometry rate [Hz]",
                              lambda v: 200 <= v <= self.plant_rate and self.plant_rate % v == 0,
                              ">= 200 and a divisor of plant_rate")
        self.expected = d("expected_subscribers", 3, "subscribers of /quad/odom to wait for", lambda v: v >= 0, ">= 0")
        self.expected_car = d("expected_car_subscribers", 1, "subscribers of /car/odom to wait for", lambda v: v >= 0, ">= 0")
        self.grace = d("start_grace_s", 1.0, "standalone (no graph_nodes): wall seconds to wait after matching", nonneg, ">= 0")
        self.start_timeout = d("start_timeout_s", 60.0, "wall seconds for the whole graph to connect", positive, "> 0")
        self.step_timeout = d("step_timeout_s", 20.0, "wall seconds to wait for a command", positive, "> 0")
        self.pacing = d("pacing", "lockstep", "lockstep: wait for each command; realtime: paced to the wall clock",
                        lambda v: v in ("lockstep", "realtime"), "'lockstep' or 'realtime'")
        self.keep_alive = d("keep_alive", False, "stay up (idle) after the scenario ends, for inspection")
        self.clock_every = d("clock_every_steps", CLOCK_EVERY_STEPS, "publish /clock every N control steps (1: every step)",
                             lambda v: v >= 1, ">= 1")
        self.finished = False
        self.timing_file = d("timing_file", "", "realtime: JSON file for publish/command wall times ('' = none)")
        controller = d("controller_node", "controller", "the node name of the vehicle's controller (in its namespace): "
                       "any other writer of its /controller/command is an intrusion", lambda v: bool(v) and "/" not in v,
                       "a node name")
        try:
            self.failsafe_policy = FailsafePolicy(
                d("failsafe_after_s", 0.25, "realtime: command loss [s] that engages the failsafe", positive, "> 0"),
                d("failsafe_hold_s", 5.0, "failsafe: brake and hold [s] before landing", positive, "> 0"),
                d("failsafe_land_mps", 1.0, "failsafe: descent rate [m/s]", positive, "> 0"))
        except ValueError as exc:
            raise ParameterError(f"{exc}") from None
        self.failsafe_ns = int(self.failsafe_policy.after_s * 1e9)
        try:
            key = load_key()  # the run's command key (command_auth): from the bring-up's pipe, never a parameter
        except CommandKeyError as exc:
            raise ParameterError(f"command key: {exc}") from None
        try:
            sc = load_scenario(name)
        except ScenarioError as exc:
            raise ParameterError(f"parameter 'scenario': {exc}") from None
        if sc.model != "dynamic":
            raise ParameterError(f"parameter 'scenario': {sc.name} is kinematic; the graph runs dynamic scenarios")
        if wind >= 0:
            sc = sc.with_wind(wind)
        self.sc = sc
        self.duration = sc.duration if dur == -1.0 else dur
        self.k = 0
        self.n_steps = int(round(self.duration * self.control_rate))
        self.sub_steps = self.plant_rate // self.control_rate
        self.started = False
        self.matched_at = None
        self.last_progress = time.monotonic()
        self.round_trips = []      # wall seconds from publishing step k to its command (lockstep)
        self.published_at, self.command_at = [], {}   # realtime: steady ns per step / per command stamp
        self.misses = self.overruns = 0
        self.t0 = None
        self.pub_clock = publisher(self, CLOCK)
        # the vehicles: one in the node's namespace, or each of the scenario's in its own (/uav1, /uav2, ...;
        # the gusts of vehicle i seeded seed + i, as simulate.py)
        if sc.vehicles:
            self.vehicles = [_Vehicle(self, name, vsc, self.seed + i, self.on_command, key, controller)
                             for i, (name, vsc, _) in enumerate(sc.vehicles)]
        else:
            self.vehicles = [_Vehicle(self, None, sc, self.seed, self.on_command, key, controller)]
        if key is None:
            self.get_logger().warn("no command key (FLATSERVO_COMMAND_KEY_FD / _FILE): commands are NOT authenticated; "
                                   "any writer of /controller/command drives the vehicle (docs/topics.md)")
        self.namespaces = [v.ns for v in self.vehicles] if sc.vehicles else None
        v0 = self.vehicles[0]
        self.quad, self.car, self.wind = v0.quad, v0.car, v0.wind  # (the single vehicle's, as before)
        self.pub_quad, self.pub_car, self.sub_cmd = v0.pub_quad, v0.pub_car, v0.sub_cmd
        self.rejected = 0
        self._refusal_logged = -1e9
        self._last_tick = None  # realtime: steady s of the last tick (check_command_loss)
        self.plant_host = None  # the host id of this plant's participant (command_guard.host_id)
        # wall-clock (steady) watchdog: with use_sim_time a ROS-time timer would wait for /clock,
        # which only advances once the run has started
        from rclpy.clock import Clock as RosClock
        from rclpy.clock import ClockType
        self.create_timer(0.05, self.watchdog, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        from flatservo_common.graph_table import READY_TOPIC, relative
        from std_msgs.msg import String
        self.readiness = GraphReadiness(self, self.namespaces)
        self.status = self.readiness.status  # StatusFile: run_graph reads phase, t and the summary from it
        self.statuses = {}  # node -> its last start-up status (graph_table.READY_TOPIC)
        self.created_at = time.monotonic()
        if self.readiness.nodes:
            # every node's last status (transient local), so not keep-last 1: statuses of several nodes that
            # arrive together (seen with nodes sharing a process) would overwrite each other in the queue
            from rclpy.qos import HistoryPolicy

            ready_qos = qos("latched")
            ready_qos.history, ready_qos.depth = HistoryPolicy.KEEP_LAST, 100
            for ns in (self.namespaces or []) + [None]:  # each vehicle's stack reports in its namespace; the recorder in ours
                name = relative(READY_TOPIC) if ns is None else f"/{ns}{READY_TOPIC}"
                self.create_subscription(String, name, lambda m, ns=ns: self.on_ready(m, ns), ready_qos)
        self.get_logger().info(f"{sc.name}: {self.duration:g} s, plant {self.plant_rate} Hz, control {self.control_rate} Hz, "
                               f"{self.pacing}")

    def on_ready(self, msg, ns=None):
        name = msg.data.split(" ", 1)[0]
        self.statuses[name if ns is None else f"{ns}/{name}"] = msg.data.replace(name, f"{ns}/{name}", 1) if ns else msg.data

    def graph_connected(self) -> bool:
        """Every pair of the graph matched: this node's (checked here) and every other node's
        (their READY_TOPIC status). After start_timeout_s: exit 3 naming what is missing."""
        own = self.readiness.missing()
        others = [n for n in self.readiness.nodes if n != self.get_name()]
        if self.namespaces:  # every vehicle's stack (NS/camera, ...) and the recorder
            others = [f"{ns}/{n}" for ns in self.namespaces for n in others if n != "recorder"] + [n for n in others if n == "recorder"]
        waiting = [n for n in others if self.statuses.get(n, "") != f"{n} ready"]
        if not own and not waiting:
            return True
        if time.monotonic() - self.created_at > self.start_timeout:
            why = own + [self.statuses.get(n, f"{n}: no status (not started, or not discovered)") for n in waiting]
            self.get_logger().error(f"the graph did not connect within {self.start_timeout:g} s: " + " | ".join(why))
            self.status.update("failed", reason="not_connected", missing=why)
            raise SystemExit(EXIT_STALL)
        return False

    def command_writers(self, vehicle):
        """(gid, node, namespace) of every writer of the vehicle's /controller/command (the graph's publisher list)."""
        topic = vehicle.sub_cmd.topic_name
        return [(".".join(f"{b:02x}" for b in p.endpoint_gid), p.node_name, p.node_namespace)
                for p in self.get_publishers_info_by_topic(topic)]

    def watch_commands(self, final: bool = False):
        """Every writer of each vehicle's /controller/command that is not its controller: an intrusion (logged,
        counted, reported once, by name once the graph knows it: command_guard.py)."""
        now = time.monotonic()
        if self.plant_host is None:  # this plant's own host id, from its own writer's GID
            from .command_guard import host_id

            own = [p for p in self.get_publishers_info_by_topic(self.pub_quad.topic_name) if p.node_name == self.get_name()]
            if own:
                self.plant_host = host_id(".".join(f"{b:02x}" for b in own[0].endpoint_gid))
        for v in self.vehicles:
            v.guard.plant_host = self.plant_host
            if final:  # the run is over: writers still unnamed are reported with the time they were waited for
                v.guard.name_wait_s = 0.0
            for intr in v.guard.watch(self.command_writers(v), self.k, now):
                host = ("this host" if intr["same_host_as_plant"] else "another host" if intr["same_host_as_plant"] is not None
                        else "host unknown")
                self.get_logger().error(f"INTRUSION: an unexpected publisher of {v.sub_cmd.topic_name}: node "
                                        f"'{intr['namespace'].rstrip('/')}/{intr['node']}' (GID {intr['gid']}, host id "
                                        f"{intr['host_id']}: {host}){'; ' + intr['note'] if 'note' in intr else ''}; "
                                        + ("its samples fail the run's key and are refused" if v.guard.authenticated
                                           else "commands are NOT authenticated (no key): it may drive the vehicle"))
        intrusions, refused = self.guard_report()
        if intrusions or refused:
            self.status.update(intrusions=intrusions, refused_commands=refused)

    def guard_report(self) -> tuple[list, int]:
        """Every vehicle's command guard: (the intrusions, the commands refused as not the controller's)."""
        return [i for v in self.vehicles for i in v.guard.intrusions.values()], sum(v.guard.refused for v in self.vehicles)

    def command_report(self) -> dict:
        """The summary's account of the command path: per vehicle (or the one) the guard's counts, the
        intrusions, the failsafe."""
        def one(v):
            return {**v.guard.counts(), "first_forged_step": v.first_forged_k,
                    "failsafe": v.failsafe.report() if v.failsafe else None}

        if self.namespaces:
            return {v.ns: one(v) for v in self.vehicles}
        return one(self.vehicles[0])

    def t_ns(self, k):
        return step_stamp_ns(k, self.control_rate)

    def publish_step(self):
        """Every vehicle's odometry (quad first, then its car), then /clock."""
        t_ns = self.t_ns(self.k)
        for v in self.vehicles:
            v.publish(t_ns)
        if self.k % self.clock_every == 0 or self.k >= self.n_steps:
            self.pub_clock.publish(encode_clock(t_ns))
        self.last_progress = time.monotonic()
        if self.pacing == "realtime":
            self.published_at.append(time.monotonic_ns())

    def diagnostics_time_ns(self):
        """/diagnostics stamps: the simulation's time (the plant is the clock's source, not on /clock)."""
        return step_stamp_ns(self.k, self.control_rate)

    def diagnostic_sources(self):
        """/diagnostics: sim time and steps; realtime: deadline misses and overruns (WARN for a period after one)."""
        from flatservo_common.ros_diagnostics import ERROR, OK, WARN, Growth

        late = Growth()

        def stepping():
            intrusions, refused = self.guard_report()
            vals = {"step": self.k, "t_s": self.k / self.control_rate, "pacing": self.pacing, "deadline_misses": self.misses,
                    "overruns": self.overruns, "rejected_commands": self.rejected,
                    "refused_commands": refused, "command_intrusions": len(intrusions)}
            for v in self.vehicles:  # the fraction of steps a rotor was at its limit (eq. 2)
                vals["rotor_saturation" + (f" {v.ns}" if v.ns else "")] = v.quad.sat.fraction
            failing = [v for v in self.vehicles if v.failsafe]
            if failing:
                fs = failing[0].failsafe
                return ERROR, f"FAILSAFE ({fs.phase}): {fs.reason}", vals
            if vals["command_intrusions"] or refused:
                return ERROR, "command intrusion: samples or a writer of /controller/command not from its controller", vals
            if late(self.misses + self.overruns, self.readiness.diagnostics.period_due()):
                return WARN, "missing control deadlines", vals
            return OK, f"{self.pacing}, t = {self.k / self.control_rate:.2f} s", vals

        return [("simulation", stepping)]

    def watchdog(self):
        if not self.started:
            if self.readiness.nodes:  # the graph's start-up check (graph_table.py): no grace sleep
                matched = go = self.graph_connected()
            else:  # standalone plant (tests, a real vehicle's graph): its own pairs, then a grace
                matched = (self.pub_quad.get_subscription_count() >= self.expected
                           and self.pub_car.get_subscription_count() >= self.expected_car
                           and self.sub_cmd.get_publisher_count() >= 1)
                go = self.matched_at is not None and time.monotonic() - self.matched_at >= self.grace
            if not matched:
                self.matched_at = None
            elif self.matched_at is None and not go:
                self.matched_at = time.monotonic()
            elif go:
                from rclpy.clock import Clock as RosClock
                from rclpy.clock import ClockType

                self.watch_commands()  # a writer present before the start is reported as any other
                self.create_timer(0.5, self.watch_commands, clock=RosClock(clock_type=ClockType.STEADY_TIME))
                self.started = True
                self.started_at = time.monotonic()
                self.get_logger().info("subscribers matched: starting")
                self.status.update("running", t=0.0, steps=self.n_steps)
                if self.pacing == "realtime":
                    self.t0 = time.monotonic()
                    self.create_timer(1.0 / self.control_rate, self.tick, clock=RosClock(clock_type=ClockType.STEADY_TIME))
                self.publish_step()
            return
        if not self.finished and time.monotonic() - self.last_progress > self.step_timeout:
            why = (f"stalled: no /controller/command stamped t = {self.t_ns(self.k) / 1e9:.3f} s "
                   f"within {self.step_timeout:g} s (controller, ibvs, camera or detector not answering)")
            self.get_logger().error(why)
            self.status.update("failed", reason="stalled", detail=why)
            raise SystemExit(EXIT_STALL)

    def on_command(self, vehicle, data, info=None):
        if self.finished:
            return
        try:
            t, frame_id, doubles = decode_accel_stamped_frame(data)
        except CdrError as exc:  # not an AccelStamped: counted, logged, ignored
            self.rejected += 1
            self.get_logger().warn(f"command rejected: {exc}", throttle_duration_sec=2.0)
            return
        verdict = vehicle.guard.check(t, frame_id, doubles)  # the run's key: this run's controller, newer than the last
        if verdict != ACCEPTED:
            if verdict == FORGED and vehicle.first_forged_k is None:
                vehicle.first_forged_k = self.k
                self.get_logger().error(f"INTRUSION: a command sample on {vehicle.sub_cmd.topic_name} that this run's "
                                        f"controller did not sign (t = {t / 1e9:.3f} s): refused, as every such sample")
            now = time.monotonic()
            if now - self._refusal_logged >= 2.0:  # (rclpy's throttled logging costs ~0.1 ms a call: a flood pays it)
                self._refusal_logged = now
                self.get_logger().error(f"command refused ({verdict}): not from this vehicle's controller "
                                        f"({vehicle.guard.refused} so far)")
            return
        if vehicle.failsafe is not None:
            return  # latched: the failsafe flies the vehicle to the ground
        if t >= self.t_ns(self.k) - self.failsafe_ns:  # a live command (not a start-up backlog): arms / feeds the failsafe
            vehicle.last_auth_k, vehicle.live_wall = self.k, time.monotonic()
        u = command_from_vectors(doubles[:3], doubles[3:])  # (u1, u2 = theta_dd, u3 = phi_dd, u4), wire.py
        if self.pacing == "realtime":
            if self.started and vehicle is self.vehicles[0] and t not in self.command_at:
                self.command_at[t] = time.monotonic_ns()
            if t > vehicle.latest_t:
                vehicle.latest_t, vehicle.latest_u = t, u
            return
        if not self.started or t != self.t_ns(self.k):
            if self.started:
                vehicle.guard.stale += 1  # the controller's own, for a step the plant is not at
            return
        vehicle.cmd = u
        if any(v.cmd is None for v in self.vehicles):
            return  # lockstep: the step goes when every vehicle's command is in
        self.round_trips.append(time.monotonic() - self.last_progress)
        us = [v.cmd for v in self.vehicles]
        for v in self.vehicles:
            v.cmd = None
        self.advance(us)

    def tick(self):
        """realtime: integrate and publish every step that is due by the wall clock."""
        now = time.monotonic()
        due = int((now - self.t0) * self.control_rate)
        self.check_command_loss(now)
        first = True
        while self.k < due and not self.finished:
            if not first:
                self.overruns += 1  # the plant itself is late: catching up (no command could exist yet)
            elif any(v.latest_t != self.t_ns(self.k) for v in self.vehicles if v.failsafe is None):
                self.misses += 1  # the command for the step published on time is not in: hold the newest
            first = False
            self.advance([self.held_command(v) if v.failsafe is None else v.failsafe.command(self.k / self.control_rate, v.quad.state)
                          for v in self.vehicles])

    def held_command(self, v):
        """realtime: the newest command; late by more than HOLD_STEPS steps, its thrust with the attitude held
        (failsafe.attitude_hold: its angular accelerations would spin the airframe up)."""
        if v.latest_t >= 0 and self.t_ns(self.k) - v.latest_t > HOLD_STEPS * 1_000_000_000 // self.control_rate:
            return attitude_hold(v.latest_u, v.quad.state)
        return v.latest_u

    def check_command_loss(self, now: float):
        """realtime: a vehicle whose live authenticated commands stopped for failsafe_after_s of wall time (after
        its first one) flies its failsafe (latched): logged as an ERROR, on /diagnostics, in the summary. A stall of
        the plant's own process (its ticks more than failsafe_after_s / 2 apart: its callbacks, and the controller's
        in the same process, could not run) is not the controller's silence: the count restarts after it."""
        after = self.failsafe_policy.after_s
        stalled = self._last_tick is not None and now - self._last_tick > after / 2
        self._last_tick = now
        for v in self.vehicles:
            if v.live_wall is not None and stalled:
                v.live_wall = max(v.live_wall, now)
            if v.failsafe is None and v.live_wall is not None and now - v.live_wall > after:
                why = (f"no authenticated command for {self.failsafe_policy.after_s:g} s (last at t = "
                       f"{v.last_auth_k / self.control_rate:.3f} s; refused since: {v.guard.refused})")
                p = v.quad.params
                v.failsafe = Failsafe(self.failsafe_policy, self.k / self.control_rate, v.quad.state, p.g, p.u1_max, why)
                self.get_logger().error(f"FAILSAFE{' ' + v.ns if v.ns else ''}: {why}: braking, holding "
                                        f"{self.failsafe_policy.hold_s:g} s, then landing at {self.failsafe_policy.land_mps:g} m/s")
                self.status.update(failsafe=v.failsafe.report())

    def advance(self, us):
        """Apply each vehicle's command for one control period, move to the next step, publish it (or finish)."""
        dt = 1.0 / self.plant_rate
        for v, u in zip(self.vehicles, us):
            v.step(u, dt, self.sub_steps)
        self.k += 1
        if self.k % 20 == 0:
            self.status.update(t=self.k / self.control_rate)  # (written at most every 0.5 s)
            if self.k % (10 * self.control_rate) == 0:
                self.get_logger().info(f"sim t = {self.k / self.control_rate:.1f} s")
        failing = [v for v in self.vehicles if v.failsafe is not None]
        if failing and all(v.failsafe.phase == LANDED for v in failing) and len(failing) == len(self.vehicles):
            self.get_logger().error(f"FAILSAFE: landed at t = {self.k / self.control_rate:.3f} s; the run ends")
            self.n_steps = self.k - 1  # (the steps flown: the summary and the timing file say so)
        if self.k > self.n_steps:  # (run_node delivers the last steps before the process exits)
            wall = time.monotonic() - self.started_at
            summary = {"sim_s": self.duration, "flight_wall_s": round(wall, 3), "cpu_s": round(time.process_time(), 3),
                       "rotor_saturation": max(v.quad.sat.fraction for v in self.vehicles), "steps": self.n_steps,
                       "flown_s": self.n_steps / self.control_rate}
            self.watch_commands(final=True)
            intrusions, refused = self.guard_report()
            summary.update(command_intrusions=intrusions, refused_commands=refused, commands=self.command_report())
            summary["failsafe"] = next((v.failsafe.report() for v in self.vehicles if v.failsafe), None)
            summary["envelope"] = self.vehicles[0].envelope.report()
            if self.namespaces:
                summary["rotor_saturation_per_vehicle"] = {v.ns: v.quad.sat.fraction for v in self.vehicles}
                summary["envelope_per_vehicle"] = {v.ns: v.envelope.report() for v in self.vehicles}
            if self.pacing == "realtime":
                summary.update(deadline_misses=self.misses, overruns=self.overruns)
                timing = f"deadline misses {self.misses} of {self.n_steps}, plant overruns {self.overruns}"
                if self.timing_file:
                    with open(self.timing_file, "w") as f:
                        json.dump({"control_rate": self.control_rate, "published_ns": self.published_at,
                                   "command_ns": {str(k): v for k, v in self.command_at.items()},
                                   "deadline_misses": self.misses, "overruns": self.overruns, "steps": self.n_steps}, f)
            else:
                rt = sorted(self.round_trips)
                timing = (f"step round trip median {rt[len(rt) // 2] * 1e3:.2f} ms, p90 {rt[int(0.9 * len(rt))] * 1e3:.2f} ms, "
                          f"max {rt[-1] * 1e3:.2f} ms")
                summary.update(round_trip_ms={"median": rt[len(rt) // 2] * 1e3, "p90": rt[int(0.9 * len(rt))] * 1e3,
                                              "max": rt[-1] * 1e3})
            self.get_logger().info(f"done: {self.duration:g} s simulated in {wall:.2f} s wall; "
                                   f"rotor saturation {self.quad.sat.fraction:.4%}; cpu {time.process_time():.2f} s; {timing}")
            self.status.update("done" if not self.keep_alive else "idle", t=self.duration, summary=summary)
            self.finished = True  # (commands that still arrive are ignored)
            if not self.keep_alive:
                raise SystemExit(0)
            self.get_logger().info("keep_alive: idle until SIGINT/SIGTERM")
            return
        self.publish_step()


NODE = PlantNode  # for flatservo_common.ros_container


def main(argv=None) -> int:
    return run_node(PlantNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
