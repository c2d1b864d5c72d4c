"""Each ament_python package declares exactly what its code imports (package.xml <exec_depend>), and
the flatservo packages depend on each other one way only: common <- vision <- control <- sim (fast)."""
import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ORDER = ("flatservo_common", "flatservo_vision", "flatservo_control", "flatservo_sim")
ROSDEP = {"numpy": "python3-numpy", "yaml": "python3-yaml", "cv2": "python3-opencv", "rosbags": "python3-rosbags",
          "mcap": "python3-mcap", "matplotlib": "python3-matplotlib", "lz4": "python3-lz4",
          "PIL": "python3-pil", "backports": "python3-zstd", "compression": "python3-zstd"}  # (compression.zstd: Python >= 3.14)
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
    subscribes one via ros_common.publisher/subscription needs its message package at run time."""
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

    out = {ROSDEP.get(m, m) for m in imports(package)}
    used = table_topics_used(package)
    if package == "flatservo_sim":  # the recorder imports every type of the topic table by name (ros_introspect)
        used = {topic for topic, *_ in GRAPH_TOPICS}
    out |= {msgtype.split("/")[0] for topic, msgtype, _, _, _ in GRAPH_TOPICS if topic in used}
    return out


@pytest.mark.parametrize("package", ORDER)
def test_package_xml_declares_exactly_what_the_code_imports(package):
    assert declared(package) == needed(package), {"undeclared": needed(package) - declared(package),
                                                  "declared, not imported": declared(package) - needed(package)}


def test_flatservo_packages_depend_one_way_only():
    for i, package in enumerate(ORDER):
        own = {m for m in imports(package) if m.startswith("flatservo_")}
        assert own <= set(ORDER[:i]), f"{package} imports {own - set(ORDER[:i])}, which come after it in {ORDER}"


def test_bootstrap_installs_every_package_in_order():
    sys.path.insert(0, str(ROOT / "scripts"))
    import bootstrap

    assert tuple(bootstrap.PACKAGES) == ORDER
