#!/usr/bin/env python3
"""Run the test suite (bootstraps .venv first). Extra arguments go to pytest.

    python3 scripts/test.py                 # everything
    python3 scripts/test.py -m "not slow"   # the fast tier only
    python3 scripts/test.py tests/test_sweep.py   # those files only

In two passes: first every test not marked `serial` on one pytest-xdist worker per core (at most
FLATSERVO_TEST_WORKERS, default 2; 1: no workers), then the `serial` ones alone -- realtime flights,
floods measured against the controller's rate: what a second test beside them would change
(pytest.ini). Each test has its own ROS domain, so the parallel ones never see each other. A `-m`
expression applies to both passes; `--junitxml=F` writes one file with both passes' test suites.
The exit status is the first failing pass's (a pass that selects nothing counts as passed, unless
both select nothing).
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

NO_TESTS = 5  # pytest's exit status when a selection is empty


def split_args(args):
    """(the -m expression or None, the --junitxml path or None, the other arguments)."""
    expr, junit, rest = None, None, []
    it = iter(args)
    for a in it:
        if a == "-m":
            expr = next(it)
        elif a.startswith("-m") and len(a) > 2 and not a.startswith("--"):
            expr = a[2:]
        elif a.startswith("--junitxml="):
            junit = a.split("=", 1)[1]
        elif a == "--junitxml":
            junit = next(it)
        else:
            rest.append(a)
    return expr, junit, rest


def workers() -> int:
    n = int(os.environ.get("FLATSERVO_TEST_WORKERS", "2"))
    return max(1, min(n, os.cpu_count() or 1))


def merge_junit(parts, out: Path) -> None:
    root = ET.Element("testsuites")
    for p in parts:
        if p.exists():
            r = ET.parse(p).getroot()
            root.extend(r.findall("testsuite") if r.tag == "testsuites" else [r])
            p.unlink()
    ET.ElementTree(root).write(out, encoding="utf-8", xml_declaration=True)


def main() -> int:
    ensure_venv()
    expr, junit, rest = split_args(sys.argv[1:])
    paths = [a for a in rest if not a.startswith("-") and Path(a.split("::")[0]).exists()]
    base = [sys.executable, "-m", "pytest", "-c", str(ROOT / "pytest.ini")] + ([] if paths else [str(ROOT / "tests")]) + rest
    sel = f"({expr}) and " if expr else ""
    n = workers()
    passes = [("parallel", ["-m", sel + "not serial"] + (["-n", str(n)] if n > 1 else [])),
              ("serial", ["-m", sel + "serial", "-p", "no:xdist"])]
    codes, parts = [], []
    for name, extra in passes:
        part = Path(f"{junit}.{name}") if junit else None
        parts += [part] if part else []
        print(f"scripts/test.py: the {name} pass" + (f" ({n} workers)" if name == "parallel" and n > 1 else ""), flush=True)
        codes.append(subprocess.run(base + extra + ([f"--junitxml={part}"] if part else []), cwd=os.getcwd()).returncode)
    if junit:
        merge_junit(parts, Path(junit))
    failing = [c for c in codes if c not in (0, NO_TESTS)]
    if failing:
        return failing[0]
    return NO_TESTS if all(c == NO_TESTS for c in codes) else 0


if __name__ == "__main__":
    sys.exit(main())
