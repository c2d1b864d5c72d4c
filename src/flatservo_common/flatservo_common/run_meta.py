"""The description of a run (scenario, controller, camera, target, latency, seed ...) that its evaluation
needs, in one layout for the in-process simulator (SimLog.meta) and the node graph (the bag's
custom_data['flatservo'], written by run_graph). No ROS imports."""
from __future__ import annotations

def run_metadata(scenario, controller: str, duration: float, camera, desired_px, geometry, latency_steps: int, seed: int,
                 **extra) -> dict:
    """The description of a run that its evaluation needs, in one layout for the in-process simulator
    (SimLog.meta) and the graph (the bag's custom_data['flatservo'], written by run_graph): scenario,
    controller, duration, camera (CameraInfo fields), desired image point, hood geometry, latency,
    evaluation window, occluders, camera faults, seed; `extra` adds what only one of them knows."""
    faults = scenario.camera_faults
    meta = {
        "scenario": scenario.name, "controller": controller, "duration_s": duration, "model": scenario.model,
        "latency_steps": latency_steps, "desired_px": [float(a) for a in desired_px],
        "eval_start_s": scenario.eval_start, "motion_start_s": scenario.motion_start,
        "camera": camera.camera_info_fields(), "hood_offset_m": geometry.hood_offset, "hood_height_m": geometry.hood_height,
        "occluders": [o.as_list() + [o.kind] for o in scenario.occluders],
        "camera_faults": {"drop_rate": faults.drop_rate, "drop_bursts": faults.bursts_flat(), "seed": faults.seed},
        "targets": [list(t) for t in scenario.targets], "seed": seed,
        "traffic": [tc.name for tc in scenario.traffic],
    }
    meta.update(extra)
    return meta
