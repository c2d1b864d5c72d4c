"""The machine-speed probe (scripts/machine_probe.py) is a yardstick that never moves: the file byte for byte,
its workload's result, and nothing of the project imported (a probe that ran our code would read a slower
controller as a slower machine)."""
import ast
import hashlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBE = ROOT / "scripts" / "machine_probe.py"
PINNED_SHA256 = "cec2ea075daaf078a746a7487f0bea217ec64c331df81a1fe5166acc018b35b3"
"""Change the probe only under a new file name (the old records were divided by this one)."""


def test_the_probe_file_is_byte_for_byte_the_pinned_one():
    assert hashlib.sha256(PROBE.read_bytes()).hexdigest() == PINNED_SHA256, (
        "scripts/machine_probe.py changed: the machine-speed yardstick must not move; write a new probe file instead")


def test_the_probe_imports_nothing_of_the_project_and_nothing_outside_the_standard_library():
    mods = set()
    for node in ast.walk(ast.parse(PROBE.read_text())):
        if isinstance(node, ast.Import):
            mods |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            mods.add((node.module or "").split(".")[0])
    assert mods and mods <= set(sys.stdlib_module_names), mods


def test_the_workload_computes_the_same_checksum_on_every_machine():
    sys.path.insert(0, str(PROBE.parent))
    try:
        import machine_probe
    finally:
        sys.path.pop(0)
    assert machine_probe.workload(2000) == 199.9738622307357
    p = machine_probe.probe(repeats=1)
    assert p["checksum"] == 1999.7514021823768 and p["probe_s"] > 0 and p["sha256"] == PINNED_SHA256[:12]
