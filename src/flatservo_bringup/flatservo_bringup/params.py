"""Every node's ROS parameters for a run, from the scenario and the command line (what RUN_DIR/params.yaml
holds), and the run description the recorder stores in the bag."""
from __future__ import annotations

import json
from pathlib import Path

from flatservo_common.params_file import ParamsFileError, read_params
from flatservo_common.ros_process import CONTROL_NICE
from flatservo_common.run_meta import run_metadata
from flatservo_common.timegrid import LATENCY_STEPS
from flatservo_common.world.car_model import CarGeometry
from flatservo_control.ibvs import desired_px
from flatservo_vision.camera import PinholeCamera

from .graph import PUBLISH_TIMEOUT_S, START_TIMEOUT_S
from .layouts import NODES, status_path
from .scenario_params import camera_scenario_params, detector_target_params, ibvs_altitude_params, ibvs_target_params


def image_streams(args):
    """The run's image streams (graph_table.ImageStreams) from --image-transport and --record-raw."""
    from flatservo_common.graph_table import ImageStreams

    return ImageStreams(args.image_transport, args.record_raw)


class UsageError(ValueError):
    pass


RUN_OWNED = ("graph_nodes", "status_file", "timing_file", "bag", "run_metadata", "image_transport", "record_raw")
"""Parameters run_graph sets for each run (its files, its graph -- the image streams with --image-transport
and --record-raw, the same on every node that handles images): a params file cannot override them (a
`ros2 param dump` of an earlier run carries that run's paths)."""


def node_params(args, sc, duration, pacing: str, run_dir: Path, bag) -> tuple[dict, dict]:
    """-> (ROS parameters of every node, the run metadata the recorder stores). The scenario's camera
    goes to every node that needs it; --param NODE.NAME=VALUE last (UsageError if malformed)."""
    cam, geom = PinholeCamera.from_params(sc.camera_params()), CarGeometry()
    cam_rate = float(sc.camera_params().get("rate", 30.0))
    latency = sc.latency_steps(200, LATENCY_STEPS) if args.latency_steps is None else args.latency_steps
    meta = run_metadata(sc, args.controller, duration, cam, desired_px(cam), geom, latency, args.seed,
                        wind_mps=args.wind, pacing=pacing)
    common = {"use_sim_time": "true"}
    streams = {"image_transport": args.image_transport, "record_raw": bool(args.record_raw)}  # graph_table.ImageStreams
    params = {
        # the plant is the clock's source and the recorder records /clock as data: neither runs on it
        "plant": dict(common, use_sim_time="false", scenario=str(sc.source), seed=args.seed, duration=float(duration),
                      wind=float(args.wind if args.wind is not None else -1.0),
                      expected_subscribers=(2 if args.external_camera else 3) + (bag is not None),
                      expected_car_subscribers=(0 if args.external_camera else 1) + (bag is not None),
                      step_timeout_s=args.step_timeout, pacing=pacing, keep_alive=str(args.keep_alive).lower(),
                      timing_file=str(run_dir / "timing.json"), start_timeout_s=START_TIMEOUT_S),
        "camera": dict(common, seed=args.seed, width=cam.width, height=cam.height, fx=cam.fx, fy=cam.fy, cx=cam.cx, cy=cam.cy,
                       rate=cam_rate, **camera_scenario_params(sc), **streams,
                       **({"compressed_every": max(1, int(round(cam_rate / args.ground_image_hz)))} if args.hosts else {})),
        "detector": dict(common, **streams, **detector_target_params(sc, args.identity, desired_px(cam))),
        # the ibvs node knows nothing of the scenario but z_d(t), as parameters (profiles.sinsum_to_params)
        "ibvs": dict(common, mode=args.controller, **ibvs_altitude_params(sc), **ibvs_target_params(sc),
                     detection_timeout_s=args.step_timeout, camera_rate=cam_rate,
                     duration=float(duration), latency_steps=latency, sync="latest" if args.realtime else "stamps"),
        "controller": dict(common, mode=args.controller),
    }
    if args.realtime and not sc.vehicles:  # the control loop above the rest (ros_process.CONTROL_NICE; a process per node)
        for name in ("plant", "ibvs", "controller"):
            params[name]["nice"] = CONTROL_NICE
    if args.external_camera:  # the images come from outside the graph (docs/topics.md)
        del params["camera"]
    if sc.vehicles:  # one plant for every vehicle; per vehicle a stack (camera, detector, ibvs, controller) under /NAME
        stack = {k: params.pop(k) for k in ("camera", "detector", "ibvs", "controller")}
        metas = {}
        for i, (name, vsc, ctrl) in enumerate(sc.vehicles):  # vehicle i: seed + i (its gusts, its camera), as simulate.py
            vcam = PinholeCamera.from_params(vsc.camera_params())
            vrate = float(vsc.camera_params().get("rate", 30.0))
            vlat = vsc.latency_steps(200, LATENCY_STEPS) if args.latency_steps is None else args.latency_steps
            mode = ctrl or args.controller
            metas[name] = run_metadata(vsc, mode, duration, vcam, desired_px(vcam), geom, vlat, args.seed + i,
                                       wind_mps=args.wind, pacing=pacing)
            params[f"{name}/camera"] = dict(stack["camera"], seed=args.seed + i, width=vcam.width, height=vcam.height,
                                            fx=vcam.fx, fy=vcam.fy,
                                            cx=vcam.cx, cy=vcam.cy, rate=vrate, **camera_scenario_params(vsc))
            params[f"{name}/detector"] = dict(stack["detector"])
            params[f"{name}/ibvs"] = dict(stack["ibvs"], mode=mode, **ibvs_altitude_params(vsc), camera_rate=vrate,
                                          latency_steps=vlat)
            params[f"{name}/controller"] = dict(stack["controller"], mode=mode)
        meta = {"vehicles": metas}
    if bag is not None:
        # --realtime: the recorder at nice 19 (not 10): it compresses each image just when the control loop
        # has the step after the frame to do; measured 430 -> 341 deadline misses in 40,000 steps
        params["recorder"] = dict(common, use_sim_time="false", **({"nice": 19} if args.realtime else {}), bag=str(bag), **streams,
                                  **({"link_images": True} if args.hosts else {}),
                                  run_metadata=json.dumps(meta),  # a JSON text (params_file.typed keeps a mapping's text as it is)
                                  **({"namespaces": ",".join(n for n, _, _ in sc.vehicles)} if sc.vehicles else {}))
    bare = sorted({n.split("/")[-1] for n in params}, key=[m for m, _ in NODES].index)
    for name, p in params.items():  # the start-up check: every pair of graph_table.GRAPH_TOPICS among these nodes
        p["graph_nodes"] = ",".join(bare)
        p["status_file"] = str(status_path(run_dir, name))  # phase, progress; at exit what it published
        # lockstep: a reader that falls behind slows the graph down, nothing is dropped; realtime: never block
        p["publish_policy"] = "drop" if args.realtime else "block"
        p["publish_timeout_s"] = PUBLISH_TIMEOUT_S
    for f in args.params:  # ROS 2 parameter files (e.g. a `ros2 param dump` of an earlier run), in order, over the defaults
        try:
            given = read_params(Path(f).read_text(), params, args.namespace, source=str(f), known=[n for n, _ in NODES])
        except OSError as exc:
            raise UsageError(f"--params {f}: {exc.strerror or exc}") from None
        except ParamsFileError as exc:
            raise UsageError(f"--params: {exc}") from None
        for node, values in given.items():
            for k, v in values.items():
                if k in RUN_OWNED or k.startswith("qos_overrides.") or k == "start_type_description_service":
                    continue  # this run's own (its files, its graph) and rclpy's read-only ones: kept
                params[node][k] = v
    for spec in args.param:
        node, _, rest = spec.partition(".")
        key, eq, value = rest.partition("=")
        if node not in params or not key or not eq:
            raise UsageError(f"--param {spec!r}: expected NODE.NAME=VALUE with NODE one of {', '.join(params)}")
        params[node][key] = value
    return params, meta
