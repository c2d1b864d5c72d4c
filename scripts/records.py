"""Measurement records and the documents' generated blocks.

Every figure README.md, docs/results.md and docs/benchmarks.md state as measured comes from a
*record*: a JSON file under docs/data/ that holds the figures, the command that produced them, the
UTC time, the commit (and whether the tree had uncommitted changes), the machine, and, where timing
is involved, the machine-speed figure taken beside it (this machine's speed varies by tens of per
cent within an hour, so a timing without it cannot be compared). History worth keeping -- the
measurement an earlier change started from -- is a record of its own (``"history": true``, its own
date and command), and is rendered as history, never as today's figure.

In a document, a generated block is

    <!-- generated:NAME -->
    ...text rendered from the records...
    <!-- /generated:NAME -->

rendered by ``docs_blocks.BLOCKS[NAME]`` from the records it names. ``make_results.py --render``
rewrites every block; ``make_results.py --check`` re-renders them and reports, by file and line,
every block whose text differs from what its records give (a figure typed in by hand), every block
whose record is missing, and every registered block that a document lost.
"""
from __future__ import annotations

import datetime
import json
import math
import os
import platform
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
DOCUMENTS = ("README.md", "docs/results.md", "docs/benchmarks.md", "docs/conventions.md")
BLOCK = re.compile(r"^<!-- generated:([\w.-]+) -->\n(.*?)^<!-- /generated:\1 -->$", re.S | re.M)
MARKER = re.compile(r"^<!-- (/?)generated:([\w.-]+) -->$", re.M)


class MissingRecord(LookupError):
    """A block needs a record that docs/data/ does not have."""

    def __init__(self, name: str):
        super().__init__(name)
        self.name = name


class RecordError(ValueError):
    """A record that is not what its block needs (a missing figure, a bad layout)."""


def record_path(name: str, root: Path = ROOT) -> Path:
    return root / "docs" / "data" / f"{name}.json"


def git_commit(root: Path = ROOT) -> tuple[str, bool]:
    """(HEAD's sha, whether the tracked tree outside docs/ and README.md differs from it); ('unknown', True) outside a checkout."""
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        # the documents and records themselves do not change a measurement: only code, configs and data count
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":!docs", ":!README.md"],
                               cwd=root, capture_output=True, text=True, check=True).stdout.strip() != ""
        return sha, dirty
    except (OSError, subprocess.CalledProcessError):
        return "unknown", True


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def machine_speed() -> dict:
    """This machine's speed right now: the frozen probe (scripts/machine_probe.py, which imports nothing of
    the project), taken beside every timing measurement. Until the frozen probe (docs/decisions.md, *A yardstick that
    does not move with the code*) this ran the project's own core
    (paper-4.2, improved), so a slower controller read as a slower machine; records taken then keep that
    yardstick's figure (`core_realtime_factor`) and say so when rendered."""
    import machine_probe

    return machine_probe.probe()


def make_record(name: str, command: str, figures: dict, *, speed: dict | list | None = None, note: str = "",
                history: bool = False, root: Path = ROOT) -> dict:
    """A record stamped now, at the current commit, on this machine."""
    sha, dirty = git_commit(root)
    rec = {"name": name, "command": command,
           "utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
           "commit": sha, "dirty": dirty, "machine": machine(), "history": history, "figures": figures}
    if speed is not None:
        rec["machine_speed"] = speed
    if note:
        rec["note"] = note
    return rec


def _clean(v):
    """JSON-safe: NaN and infinities as null (a record is read back by json, which knows neither)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):  # numpy scalars
        return _clean(v.item())
    return v


def save(rec: dict, root: Path = ROOT) -> Path:
    path = record_path(rec["name"], root)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_clean(rec), indent=1, sort_keys=False) + "\n")
    return path


IN_PROCESS_SRC = ("src", ":(exclude)src/*/*/*_node.py", ":(exclude)src/flatservo_common/flatservo_common/ros_*.py",
                  ":(exclude)src/flatservo_bringup", ":(exclude)src/flatservo_bags")
"""The code an in-process run executes: the packages without the ROS edge (the nodes, the ros_* modules, the
bring-up and the bag tools)."""
GRAPH_RECORDS = ("results-graph", "results-library-graph", "results-default-run", "results-marker",
                 "results-lookalikes-graph")
"""results-* records measured through the node graph (they depend on the whole of src/)."""

DEPENDS = (  # (record-name prefix, what its figures depend on: git pathspecs); the first matching prefix wins
    ("history-", ()),  # a history record describes the past on purpose
    *((name, ("src", "scenarios", "requirements.txt", "scripts/make_results.py", "scripts/run_graph.py"))
      for name in GRAPH_RECORDS),
    ("bench-tests", ("src", "tests", "scenarios", "sweeps", "requirements.txt", "pytest.ini", "scripts/test.py")),
    ("bench-", ("src", "scenarios", "requirements.txt", "scripts/bench.py", "scripts/run_graph.py")),
    ("sweep-", (*IN_PROCESS_SRC, "scenarios", "sweeps", "requirements.txt", "scripts/sweep.py")),
    ("results-", (*IN_PROCESS_SRC, "scenarios", "requirements.txt", "scripts/make_results.py",
                  "scripts/compare_target_models.py")),
)
"""What each record's figures depend on. Conservative: a whole package tree counts, so a change anywhere under
src/ marks every record that ran the code stale until it is rerun (or its block says so)."""


def depends(name: str) -> tuple:
    for prefix, paths in DEPENDS:
        if name.startswith(prefix):
            return paths
    return ("src", "scenarios", "requirements.txt")


def stale_files(rec: dict, root: Path = ROOT) -> list | None:
    """The files its figures depend on (`depends`) that differ between the record's commit and HEAD ([] when
    current; None when that commit is not in this checkout's history). Changes uncommitted when it was
    taken cannot be known: a dirty record counts as measured at its commit."""
    paths = depends(rec["name"])
    if not paths or rec.get("history") or rec.get("commit") in (None, "unknown"):
        return []
    cmd = ["git", "diff", "--name-only", rec["commit"], "HEAD", "--", *paths]
    r = subprocess.run(cmd, cwd=root, capture_output=True, text=True)
    if r.returncode != 0 and Path(root).resolve() != ROOT:  # a copy of the documents outside any checkout (the
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)  # tests' scratch trees): judged by this one
    if r.returncode != 0:
        return None
    return [f for f in r.stdout.splitlines() if f.strip()]


class Records:
    """The records of a tree, loaded on demand: records["bench-core"] -> dict, or MissingRecord."""

    def __init__(self, root: Path = ROOT):
        self.root = Path(root)
        self._cache = {}
        self.used = set()

    def __getitem__(self, name: str) -> dict:
        if name not in self._cache:
            path = record_path(name, self.root)
            if not path.exists():
                raise MissingRecord(name)
            try:
                rec = json.loads(path.read_text())
            except ValueError as exc:
                raise RecordError(f"{path.relative_to(self.root)} is not valid JSON: {exc}") from None
            for key in ("name", "command", "utc", "commit", "figures"):
                if key not in rec:
                    raise RecordError(f"{path.relative_to(self.root)} has no '{key}'")
            rec["_stale"] = stale_files(rec, self.root)  # rendered by docs_blocks.provenance
            self._cache[name] = rec
        self.used.add(name)
        return self._cache[name]

    def get(self, name: str):
        try:
            return self[name]
        except MissingRecord:
            return None


def _blocks(text: str):
    """(name, body, line number of the opening marker) for every generated block of a document."""
    for m in BLOCK.finditer(text):
        yield m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1


def render_document(text: str, records: Records, blocks: dict) -> tuple[str, list[str]]:
    """The document with every generated block re-rendered, and the problems met (marker errors,
    unknown blocks, missing records) -- those blocks are left as they are."""
    problems = []
    out, pos = [], 0
    for m in BLOCK.finditer(text):
        name, line = m.group(1), text.count("\n", 0, m.start()) + 1
        out.append(text[pos:m.start()])
        pos = m.end()
        if name not in blocks:
            problems.append((line, f"unknown generated block '{name}' (docs_blocks.BLOCKS has no renderer for it)"))
            out.append(m.group(0))
            continue
        try:
            body = blocks[name](records)
        except MissingRecord as exc:
            problems.append((line, f"block '{name}' needs the record docs/data/{exc.name}.json, which is missing"))
            out.append(m.group(0))
            continue
        except (RecordError, KeyError, TypeError, ValueError) as exc:
            problems.append((line, f"block '{name}' cannot be rendered from its records: {type(exc).__name__}: {exc}"))
            out.append(m.group(0))
            continue
        body = body if body.endswith("\n") else body + "\n"
        out.append(f"<!-- generated:{name} -->\n{body}<!-- /generated:{name} -->")
    out.append(text[pos:])
    return "".join(out), problems


def _markers_balanced(text: str) -> list[tuple[int, str]]:
    problems, open_ = [], None
    for m in MARKER.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        closing, name = m.group(1) == "/", m.group(2)
        if not closing:
            if open_ is not None:
                problems.append((line, f"generated block '{name}' opens inside '{open_[0]}' (opened on line {open_[1]})"))
            open_ = (name, line)
        elif open_ is None or open_[0] != name:
            problems.append((line, f"closing marker of '{name}' without its opening marker"))
        else:
            open_ = None
    if open_ is not None:
        problems.append((open_[1], f"generated block '{open_[0]}' is never closed"))
    return problems


def check(root: Path = ROOT, blocks: dict | None = None, placement: dict | None = None) -> list[str]:
    """Every problem of the documents of `root` against its records, as 'FILE:LINE: what' lines
    (empty: every generated block is exactly what its records give)."""
    if blocks is None or placement is None:
        import docs_blocks

        blocks = docs_blocks.BLOCKS if blocks is None else blocks
        placement = docs_blocks.PLACEMENT if placement is None else placement
    records = Records(root)
    problems = []
    for doc in DOCUMENTS:
        path = Path(root) / doc
        if not path.exists():
            problems.append(f"{doc}:1: missing")
            continue
        text = path.read_text()
        problems += [f"{doc}:{ln}: {what}" for ln, what in _markers_balanced(text)]
        rendered, found = render_document(text, records, blocks)
        problems += [f"{doc}:{ln}: {what}" for ln, what in found]
        have = {name for name, _, _ in _blocks(text)}
        for name in placement.get(doc, ()):
            if name not in have:
                problems.append(f"{doc}:1: the generated block '{name}' is missing (make_results.py --render puts it back "
                                f"only where its markers are)")
        if rendered != text:
            wanted = {n: b for n, b, _ in _blocks(rendered)}
            for name, body, line in _blocks(text):
                want = wanted.get(name)
                if want is None or want == body:
                    continue
                a, b = body.splitlines(), want.splitlines()
                k = next((i for i in range(max(len(a), len(b))) if i >= len(a) or i >= len(b) or a[i] != b[i]), 0)
                got = a[k] if k < len(a) else "(end of block)"
                exp = b[k] if k < len(b) else "(end of block)"
                problems.append(f"{doc}:{line + 1 + k}: block '{name}' differs from its record(s): the document has "
                                f"{_short(got)!r}, the record gives {_short(exp)!r}")
    return problems


def _short(s: str, n: int = 160) -> str:
    return s if len(s) <= n else s[: n - 3] + "..."


def render_all(root: Path = ROOT, blocks: dict | None = None) -> list[str]:
    """Rewrite every generated block of the documents from the records -> the problems met."""
    if blocks is None:
        import docs_blocks

        blocks = docs_blocks.BLOCKS
    records = Records(root)
    problems = []
    for doc in DOCUMENTS:
        path = Path(root) / doc
        text = path.read_text()
        rendered, found = render_document(text, records, blocks)
        problems += [f"{doc}:{ln}: {what}" for ln, what in found]
        if rendered != text:
            path.write_text(rendered)
    return problems
