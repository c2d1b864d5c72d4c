"""Each ament_python package declares exactly what its code imports (package.xml <exec_depend>), and
the flatservo packages depend on each other one way only: common <- vision <- control <- sim <- bags <- experiments
<- bringup (fast)."""
import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ORDER = ("flatservo_common", "flatservo_vision", "flatservo_control", "flatservo_sim", "flatservo_bags", "flatservo_experiments",
         "flatservo_bringup")
ROSDEP = {"numpy": "python3-numpy", "yaml": "python3-yaml", "cv2": "python3-opencv", "rosbags": "python3-rosbags-pip",
          "mcap": "python3-mcap-pip", "matplotlib": "python3-matplotlib", "lz4": "python3-lz4-pip",
          "PIL": "python3-pil",
          "numba": "python3-numba-pip", "backports": "python3-backports-zstd-pip", "stonesoup": "python3-stonesoup-pip",
          "compression": None}  # compression.zstd: the standard library from Python 3.14 on, no key
UPSTREAM = {  # rosdep keys of ros/rosdistro's rosdep/python.yaml (checked 2026-08-22) -> the PyPI distributions they stand for
    "python3-numpy": {"numpy"}, "python3-yaml": {"PyYAML"}, "python3-opencv": {"opencv-python", "opencv-python-headless"},
    "python3-matplotlib": {"matplotlib"}, "python3-pil": {"pillow", "Pillow"}, "python3-rosbags-pip": {"rosbags"},
    "python3-pytest": {"pytest"},
}
NOT_DEPS = {"setuptools"}  # setup.py's own


def imports(package: str) -> set[str]:
    """Top-level names of every module the package's code imports, lazily inside functions included."""
    out = set()
    for f in (ROOT / "src" / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split(".")[0])
    stdlib = set(sys.stdlib_module_names) - {"compression"}
    return {m for m in out if m not in stdlib and m != package and m not in NOT_DEPS}


def declared(package: str) -> set[str]:
    xml = (ROOT / "src" / package / "package.xml").read_text()
    return set(re.findall(r"<(?:exec_)?depend>([\w-]+)</(?:exec_)?depend>", xml))


def table_topics_used(package: str) -> set[str]:
    """The topic constants of graph_table (QUAD_ODOM, ...) the package's code names: a node that
    subscribes one via ros_endpoints.publisher/subscription needs its message package at run time."""
    from flatservo_common import graph_table

    consts = {name: getattr(graph_table, name) for name in dir(graph_table)
              if name.isupper() and isinstance(getattr(graph_table, name), str) and getattr(graph_table, name).startswith("/")}
    used = set()
    for f in (ROOT / "src" / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "flatservo_common.graph_table":
                used |= {consts[a.name] for a in node.names if a.name in consts}
    return used


def needed(package: str) -> set[str]:
    from flatservo_common.graph_table import GRAPH_TOPICS

    out = {ROSDEP.get(m, m) for m in imports(package)} - {None}
    used = table_topics_used(package)
    if package == "flatservo_bags":  # the recorder imports every type of the topic table by name (ros.introspect)
        used = {topic for topic, *_ in GRAPH_TOPICS}
    out |= {msgtype.split("/")[0] for topic, msgtype, _, _, _ in GRAPH_TOPICS if topic in used}
    if package == "flatservo_bringup":  # it starts every node (`python -m MODULE`): their packages at run time
        from flatservo_bringup.layouts import NODES

        out |= {module.split(".")[0] for _, module in NODES}
    return out


@pytest.mark.parametrize("package", ORDER)
def test_package_xml_declares_exactly_what_the_code_imports(package):
    assert declared(package) == needed(package), {"undeclared": needed(package) - declared(package),
                                                  "declared, not imported": declared(package) - needed(package)}


def local_keys() -> dict:
    """Our own rosdep keys (ros2_ws/rosdep.yaml) -> the pip distributions they install."""
    import yaml

    data = yaml.safe_load((ROOT / "ros2_ws" / "rosdep.yaml").read_text())
    out = {}
    for key, platforms in data.items():
        pkgs = {tuple(v["pip"]["packages"]) for v in platforms.values()}
        assert len(pkgs) == 1, f"{key}: the same pip packages on every platform"
        out[key] = set(pkgs.pop())
    return out


def test_every_rosdep_key_exists_and_installs_what_the_code_imports():
    """A key in a package.xml is either rosdistro's (UPSTREAM) or ours (ros2_ws/rosdep.yaml), never a guess;
    and the distribution it stands for provides the module the code imports (importlib.metadata)."""
    import importlib.metadata as md

    keys = {**UPSTREAM, **local_keys()}
    provided = md.packages_distributions()
    for package in ORDER:
        for key in declared(package):
            if key.startswith("flatservo_") or not key.startswith("python3-"):
                continue  # a ROS package (rclpy, nav_msgs, ...) or ours
            assert key in keys, f"{package}: rosdep key {key} is neither rosdistro's nor in ros2_ws/rosdep.yaml"
    for module, key in ROSDEP.items():
        if key is None:
            continue
        assert key in keys, f"{module}: {key} is not a known rosdep key"
        dists = {d.lower().replace("_", "-") for d in provided.get(module, [])}
        want = {d.lower().replace("_", "-") for d in keys[key]}
        assert dists & want, f"import {module} is provided by {sorted(dists)}, but rosdep key {key} installs {sorted(want)}"


def test_flatservo_packages_depend_one_way_only():
    for i, package in enumerate(ORDER):
        own = {m for m in imports(package) if m.startswith("flatservo_")}
        assert own <= set(ORDER[:i]), f"{package} imports {own - set(ORDER[:i])}, which come after it in {ORDER}"


def test_bootstrap_installs_every_package_in_order():
    sys.path.insert(0, str(ROOT / "scripts"))
    import bootstrap

    assert tuple(bootstrap.PACKAGES) == ORDER


SIMULATED_WORLD = ("flatservo_common.world.scenario", "flatservo_common.world.occlusion", "flatservo_common.world.wind", "flatservo_sim",
                   "flatservo_vision.scene")
"""Modules that describe the simulated world (scenarios, camera faults and occluders, wind, the rendered
scene): what a real camera or vehicle does not have."""


def module_imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            base = node.module if node.level == 0 else f"{path.parent.name}.{node.module}"
            out |= {base} | {f"{base}.{a.name}" for a in node.names}
    return out


def test_the_control_side_imports_nothing_of_the_simulated_world():
    """flatservo_control (every module) and the detector (node and core) must run behind a real camera
    and vehicle: no scenario, camera fault, occluder, wind or scene module, directly or through a
    flatservo module they import (followed transitively)."""
    start = [*sorted((ROOT / "src" / "flatservo_control" / "flatservo_control").glob("*.py")),
             ROOT / "src" / "flatservo_vision" / "flatservo_vision" / "detector_node.py",
             ROOT / "src" / "flatservo_vision" / "flatservo_vision" / "detector.py"]

    def path_of(module: str):
        parts = module.split(".")
        if not parts[0].startswith("flatservo_"):
            return None
        for n in (len(parts), len(parts) - 1):  # a module, or a name imported from one
            if n < 2:
                continue
            f = ROOT / "src" / parts[0] / Path(*parts[:n]).with_suffix(".py")
            if f.exists():
                return f
        return None

    seen, todo, bad = set(), [(f, f.name) for f in start], []
    while todo:
        f, via = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        for m in module_imports(f):
            if any(m == w or m.startswith(w + ".") for w in SIMULATED_WORLD):
                bad.append(f"{via} imports {m}")
            g = path_of(m)
            if g is not None and g not in seen:
                todo.append((g, f"{via} -> {g.name}"))
    assert not bad, bad
    assert len(seen) > 15  # the walk followed the imports (not an empty pass)
