"""Every figure of README.md, docs/results.md and docs/benchmarks.md is rendered from a measurement
record (scripts/records.py, scripts/docs_blocks.py): the check is green on the tree, red on a copy
with one doctored figure or a missing record, and the deterministic records still reproduce (fast)."""
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import docs_blocks  # noqa: E402
import records  # noqa: E402


def copy_tree(tmp: Path) -> Path:
    """The documents, the records and what the renderers read (golden bag sizes) in a scratch tree."""
    for doc in records.DOCUMENTS:
        (tmp / doc).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / doc, tmp / doc)
    shutil.copytree(ROOT / "docs" / "data", tmp / "docs" / "data")
    shutil.copytree(ROOT / "tests" / "data" / "golden", tmp / "tests" / "data" / "golden")
    return tmp


def test_make_results_check_is_green_on_the_tree():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "make_results.py"), "--check"], capture_output=True, text=True,
                       env={"FLATSERVO_NO_BOOTSTRAP": "1", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stdout + r.stderr


def test_every_registered_block_appears_and_every_record_is_used():
    problems = records.check(ROOT)
    assert problems == []
    used = records.Records(ROOT)
    for doc, names in docs_blocks.PLACEMENT.items():
        for name in names:
            docs_blocks.BLOCKS[name](used)
    on_disk = {p.stem for p in (ROOT / "docs" / "data").glob("*.json")}
    assert on_disk - used.used == set(), "records no block renders (delete them or show them)"


def _first_figure_line(doc: Path, block: str):
    """(line number, line) of the first line inside `block` that holds a decimal figure."""
    lines = doc.read_text().splitlines()
    start = lines.index(f"<!-- generated:{block} -->")
    for i in range(start + 1, len(lines)):
        if re.search(r"\d+\.\d+", lines[i]):
            return i + 1, lines[i]
    raise AssertionError(f"no figure in {block}")


@pytest.mark.parametrize("doc, block", [("docs/benchmarks.md", "bench-core"), ("docs/results.md", "results-main"),
                                        ("README.md", "readme-tests")])
def test_a_figure_typed_in_by_hand_fails_the_check_naming_file_and_line(tmp_path, doc, block):
    root = copy_tree(tmp_path)
    assert records.check(root) == []
    path = root / doc
    line_no, line = _first_figure_line(path, block)
    m = re.search(r"\d+\.\d+", line)
    doctored = line[:m.start()] + str(round(float(m.group(0)) * 1.5 + 0.1, 3)) + line[m.end():]
    lines = path.read_text().splitlines()
    lines[line_no - 1] = doctored
    path.write_text("\n".join(lines) + "\n")
    problems = records.check(root)
    assert len(problems) == 1 and problems[0].startswith(f"{doc}:{line_no}: block '{block}' differs"), problems
    # make_results.py --check says the same and exits 1
    r = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv[1]); import records; "
                        "p = records.check(__import__('pathlib').Path(sys.argv[2])); print('\\n'.join(p)); sys.exit(1 if p else 0)",
                        str(ROOT / "scripts"), str(root)], capture_output=True, text=True)
    assert r.returncode == 1 and f"{doc}:{line_no}:" in r.stdout


def test_a_missing_record_or_a_lost_block_fails_the_check(tmp_path):
    root = copy_tree(tmp_path)
    (root / "docs" / "data" / "bench-core.json").unlink()
    problems = records.check(root)
    assert any("docs/benchmarks.md:" in p and "bench-core.json, which is missing" in p for p in problems), problems
    root = copy_tree(tmp_path / "b")
    text = (root / "docs" / "results.md").read_text()
    cut = re.sub(r"<!-- generated:results-hoods -->.*?<!-- /generated:results-hoods -->\n", "", text, flags=re.S)
    (root / "docs" / "results.md").write_text(cut)
    assert any("'results-hoods' is missing" in p for p in records.check(root))


def test_render_restores_a_doctored_block(tmp_path):
    root = copy_tree(tmp_path)
    path = root / "docs" / "benchmarks.md"
    line_no, line = _first_figure_line(path, "bench-core")
    lines = path.read_text().splitlines()
    lines[line_no - 1] = line.replace(".", ".9", 1)
    path.write_text("\n".join(lines) + "\n")
    assert records.check(root)
    assert records.render_all(root) == []
    assert records.check(root) == []
    assert path.read_text() == (ROOT / "docs" / "benchmarks.md").read_text()


def test_records_name_their_command_time_commit_and_machine_speed_for_timings():
    for p in sorted((ROOT / "docs" / "data").glob("*.json")):
        rec = json.loads(p.read_text())
        assert rec["name"] == p.stem
        assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", rec["utc"]), p
        assert re.fullmatch(r"[0-9a-f]{40}", rec["commit"]), p
        assert rec["command"].startswith("python3 scripts/"), p
        timed = p.stem.startswith("bench-") or p.stem in ("results-main", "results-library", "results-graph", "results-default-run")
        if timed and not rec.get("history"):
            assert rec.get("machine_speed"), f"{p.name}: a timing record without the machine's speed beside it"


def test_the_deterministic_figures_of_the_records_still_reproduce():
    """The paper-4.2 improved run of docs/results.md's first table, rerun now: the code that made the
    record is the code in the tree (a behaviour change that did not regenerate the records fails here)."""
    from flatservo_common.world.scenario import load_scenario
    from flatservo_experiments.evaluation import evaluate
    from flatservo_sim.simulator import SimConfig, run

    rec = records.Records(ROOT)["results-main"]
    want = next(r for r in rec["figures"]["rows"] if r["label"] == "paper-4.2 improved, no wind")["metrics"]
    log = run(load_scenario("paper-4.2"), SimConfig(mode="improved", seed=0))
    got = evaluate(log.frames, log.ticks, log.meta)
    for key in ("fov_fraction", "pixel_rms_px", "pixel_max_px", "position_rms_m", "max_tilt_deg", "generated_vs_car_rms_m"):
        assert math.isclose(got[key], want[key], rel_tol=1e-9, abs_tol=1e-12), (key, got[key], want[key])


def test_a_record_older_than_the_code_it_depends_on_renders_as_stale():
    """records.stale_files: a record taken at the commit before the last change under src/ has that change
    as stale files, and its provenance line says **Stale**; one taken at HEAD is current and says nothing."""
    last = subprocess.run(["git", "log", "-1", "--format=%H", "--", *records.depends("results-main")], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip()
    changed = subprocess.run(["git", "diff", "--name-only", f"{last}~1", last, "--", *records.depends("results-main")],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()  # what it depends on
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    old = {"name": "results-main", "commit": f"{last}~1"}
    now = {"name": "results-main", "commit": head}
    files = records.stale_files(old)
    assert changed and set(changed) <= set(files)
    assert records.stale_files(now) == []
    assert records.stale_files({"name": "history-x", "commit": f"{last}~1"}) == []      # history on purpose
    assert records.stale_files({"name": "results-main", "commit": "0" * 40}) is None  # not in this history
    assert "**Stale**" in docs_blocks.stale_text({**old, "_stale": files})
    assert docs_blocks.stale_text({**now, "_stale": []}) == ""
