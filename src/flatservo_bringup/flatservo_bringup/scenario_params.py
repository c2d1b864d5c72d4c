"""What each node of the graph is told of a scenario, as its ROS parameters (strings as
`--ros-args -p NAME:=VALUE` takes them). The simulator's side of the wall: the control and vision
packages never read a scenario; run_graph and the tests hand them these. No ROS imports."""
from __future__ import annotations


def camera_scenario_params(sc) -> dict:
    """What the camera node needs of the scenario: occluders, camera faults and a marker target (its parameters)."""
    out = {"traffic_cars": len(sc.traffic)} if sc.traffic else {}
    if sc.target.kind == "marker":
        out.update(target="marker", marker_id=int(sc.target.marker_id), marker_size_m=float(sc.target.size_m))
        if sc.traffic:
            out["traffic_marker_ids"] = "[" + ", ".join(repr(float(i)) for i in sc.traffic_marker_ids()) + "]"
    if sc.occluders:
        out["occluders"] = "[" + ", ".join(repr(float(v)) for o in sc.occluders for v in o.as_list()) + "]"
        out["occluder_kinds"] = ",".join(o.kind for o in sc.occluders)
    f = sc.camera_faults
    if f.active:
        out["drop_rate"] = float(f.drop_rate)
        out["fault_seed"] = int(f.seed)
        if f.bursts:
            out["drop_bursts"] = "[" + ", ".join(repr(v) for v in f.bursts_flat()) + "]"
    return out


def ibvs_altitude_params(sc) -> dict:
    """The scenario's z_d(t) as the ibvs node's altitude_* parameters (empty arrays left out: a
    command-line `[]` has no type for rclpy)."""
    from flatservo_common.world.profiles import sinsum_to_params

    out = {}
    for k, v in sinsum_to_params(sc.altitude, "altitude").items():
        if isinstance(v, list):
            if v:
                out[k] = "[" + ", ".join(repr(float(a)) for a in v) + "]"
        else:
            out[k] = float(v)
    return out


def detector_target_params(sc, identity: str = "lock", acquire_at=None) -> dict:
    """The detector node's target mode: the hood's colour (default) or the scenario's AprilTag; with look-alike
    traffic or not the identity selector `identity` (flatservo_vision.identity.DETECTOR_MODES; single: the one-car
    detector) acquiring at `acquire_at` (the desired image point) -- as the in-process simulator."""
    if sc.target.kind == "marker":
        return {"target": "marker", "marker_id": int(sc.target.marker_id)}
    out = {"identity": identity}
    if acquire_at is not None:
        out.update(acquire_u=float(acquire_at[0]), acquire_v=float(acquire_at[1]))
    return out


def ibvs_target_params(sc) -> dict:
    """The ibvs node's expected blob area for the partial-view check: the tag's square for a marker target."""
    from flatservo_common.world.car_model import CarGeometry

    return {"target_hood_area": float(sc.target.area_m2(CarGeometry()))} if sc.target.kind == "marker" else {}
