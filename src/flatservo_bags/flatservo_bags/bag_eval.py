"""A recorded graph run (rosbag2 + MCAP) -> the same time series as the in-process SimLog, so the
metrics and figures come from flatservo_experiments.evaluation / plots. Reads with `rosbags` (no rclpy).

Ticks: the control steps that have odometry, reference and command with the same stamp.
Frames: one per /vision/target; the ground-truth image point and its visibility (the scenario's
occluders, from the run metadata) are recomputed from the recorded /quad/odom and /car/odom at the
frame's stamp with the same camera model, and so are the look-alike cars' (/traffic/poses); the identity lock's
status of each frame comes from /vision/status. Ticks carry the target state (target_loss) of each reference.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flatservo_control.generator import REFERENCE_NAMES, unpack_reference
from flatservo_vision.camera import PinholeCamera
from flatservo_common.world.car_model import CarGeometry
from flatservo_common.graph_table import CAR_ODOM, COMMAND, QUAD_ODOM, REFERENCE, TARGET, TRAFFIC, VISION_STATUS, canonical, namespace_of
from flatservo_common.world.occlusion import Occluder
from flatservo_common.ros_conv import planar_poses
from flatservo_common.frames import euler_from_quaternion

from flatservo_common.kinematics import odometry_to_state
from flatservo_common.wire import command_from_accel
from flatservo_common.world.vehicle import QuadrotorParams
from flatservo_sim.quadrotor import Quadrotor
from flatservo_sim.simulator import frame_visibility


class BagError(ValueError):
    pass


def camera_of(meta: dict) -> PinholeCamera:
    """The run's camera from the bag's metadata (run_graph stores the CameraInfo fields it gave the
    camera node; the same as every recorded /camera/camera_info); the defaults for older bags."""
    c = meta.get("camera")
    if not c:
        return PinholeCamera()
    k = c["k"]
    return PinholeCamera(width=int(c["width"]), height=int(c["height"]), fx=float(k[0]), fy=float(k[4]), cx=float(k[2]), cy=float(k[5]))


def _collect(reader, bag, namespace=None):
    """The topics the evaluation needs, by stamp (in `namespace`; None: the bag's own, found)."""
    quad, car, ref, cmd, target, traffic, lock = {}, {}, {}, {}, {}, {}, {}
    counts = {}
    psi_prev = None
    ns = namespace_of(c.topic for c in reader.connections) if namespace is None else namespace  # /NS/quad/odom ...
    for conn, t, raw in reader.messages():
        counts[conn.topic] = counts.get(conn.topic, 0) + 1
        topic = canonical(conn.topic, ns)
        if topic not in (QUAD_ODOM, CAR_ODOM, REFERENCE, COMMAND, TARGET, TRAFFIC, VISION_STATUS):
            continue
        m = reader.deserialize(raw, conn.msgtype)
        stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        if topic == QUAD_ODOM:
            p, o, v, w = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear, m.twist.twist.angular
            s = odometry_to_state((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), (v.x, v.y, v.z), (w.x, w.y, w.z), psi_prev)
            psi_prev = s.psi
            quad[stamp] = s
        elif topic == CAR_ODOM:
            o = m.pose.pose.orientation
            car[stamp] = (m.pose.pose.position.x, m.pose.pose.position.y, euler_from_quaternion(o.x, o.y, o.z, o.w)[2])
        elif topic == REFERENCE:
            if list(m.joint_names) != list(REFERENCE_NAMES):
                raise BagError(f"{bag}: {REFERENCE} has unexpected joint_names")
            ref[stamp] = unpack_reference(m.points[0].positions)
        elif topic == COMMAND:
            a = m.accel
            cmd[stamp] = command_from_accel(a)
        elif topic == TRAFFIC:
            traffic[stamp] = planar_poses(m)
        elif topic == VISION_STATUS:
            for st in m.status:
                for kv in st.values:
                    if kv.key == "lock_code":
                        lock[stamp] = int(kv.value)
        else:
            target[stamp] = (m.point.x, m.point.y, m.point.z)
    return quad, car, ref, cmd, target, traffic, lock, counts


def read_run(bag: Path, namespace: str | None = None):
    """-> (frames, ticks, meta) for evaluation.evaluate, plus per-topic counts in meta['topic_counts'].
    namespace: the vehicle of a multi-vehicle bag (its topics under /NAME, its run metadata)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    bag = Path(bag)
    try:
        reader = AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except Exception as exc:  # rosbags raises several types for unreadable bags
        raise BagError(f"{bag}: cannot open the bag: {exc} (if its recorder was killed: `bag.py reindex {bag}`)") from None
    try:
        try:
            quad, car, ref, cmd, target, traffic, lock, counts = _collect(reader, bag, namespace)
        except BagError:
            raise
        except Exception as exc:  # truncated or corrupted data: a clear error, not a traceback
            raise BagError(f"{bag}: cannot read the messages ({exc.__class__.__name__}: {exc}); "
                           f"if its recorder was killed: `bag.py reindex {bag}`") from None
    finally:
        reader.close()
    import yaml

    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        meta = json.loads((info.get("custom_data") or {}).get("flatservo", "{}"))
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError) as exc:
        raise BagError(f"{bag}: unreadable metadata.yaml: {exc}") from None
    if not meta:
        raise BagError(f"{bag}: no flatservo run metadata (custom_data) in metadata.yaml")
    if "vehicles" in meta:  # a multi-vehicle run: each vehicle's own
        if namespace not in meta["vehicles"]:
            raise BagError(f"{bag}: a bag of vehicles {', '.join(meta['vehicles'])}: name one (namespace), got {namespace!r}")
        meta = meta["vehicles"][namespace]
    stamps = sorted(set(quad) & set(ref) & set(cmd) & set(car))
    if not stamps:
        raise BagError(f"{bag}: no control step with odometry, reference and command")
    # unwrap the car heading for plots and heading errors
    car_th = np.unwrap([car[s][2] for s in stamps])
    plant = Quadrotor(QuadrotorParams())
    ticks = {
        "t": np.array(stamps, float) / 1e9,
        "state": np.array([quad[s] for s in stamps]),
        "ref_x": np.array([ref[s].flat.x for s in stamps]), "ref_y": np.array([ref[s].flat.y for s in stamps]),
        "ref_z": np.array([ref[s].flat.z for s in stamps]), "ref_psi": np.array([ref[s].flat.psi for s in stamps]),
        "gen": np.array([ref[s].gen for s in stamps]),
        "t_meas": np.array([ref[s].t_meas for s in stamps]),
        "target_state": np.array([ref[s].target_state for s in stamps], float),
        "target_sigma": np.array([ref[s].target_sigma for s in stamps]),
        "u_cmd": np.array([cmd[s] for s in stamps]),
        # what the rotors produced: the command clipped to the thrust limits (eq. 2), as the plant applies it
        "u_applied": np.array([plant.realisable(cmd[s])[0] for s in stamps]),
        "car": np.column_stack([[car[s][0] for s in stamps], [car[s][1] for s in stamps], car_th]),
    }
    cam = camera_of(meta)
    geom = CarGeometry()
    occluders = tuple(Occluder(*o[:6], kind=o[6]) for o in meta.get("occluders", []))
    fr = {k: [] for k in ("t", "u", "v", "depth", "in_view", "visible", "u_meas", "v_meas", "area", "car_x", "car_y",
                          "car_theta", "lock", "traffic_u", "traffic_v")}
    n_traffic = len(meta.get("traffic") or [])
    for s in sorted(target):
        if s not in quad or s not in car:
            continue
        q, c = quad[s], car[s]
        u, v, depth, seen, vis = frame_visibility(cam, geom, occluders, (q[0], q[1], q[2], q[5]), c)
        fr["t"].append(s / 1e9); fr["u"].append(u); fr["v"].append(v)
        fr["depth"].append(depth); fr["in_view"].append(1.0 if seen else 0.0); fr["visible"].append(1.0 if vis else 0.0)
        fr["u_meas"].append(target[s][0]); fr["v_meas"].append(target[s][1]); fr["area"].append(target[s][2])
        fr["car_x"].append(c[0]); fr["car_y"].append(c[1]); fr["car_theta"].append(c[2])
        fr["lock"].append(lock.get(s, 0))
        others = [frame_visibility(cam, geom, occluders, (q[0], q[1], q[2], q[5]), p) for p in traffic.get(s, [])][:n_traffic]
        others += [(np.nan, np.nan)] * (n_traffic - len(others))  # (no /traffic/poses at this stamp: unknown)
        fr["traffic_u"].append([o[0] for o in others])
        fr["traffic_v"].append([o[1] for o in others])
    frames = {k: np.asarray(v, float) for k, v in fr.items()}
    meta["topic_counts"] = counts
    meta.setdefault("camera", cam.camera_info_fields())
    meta.setdefault("hood_offset_m", geom.hood_offset)
    meta.setdefault("hood_height_m", geom.hood_height)
    return frames, ticks, meta
