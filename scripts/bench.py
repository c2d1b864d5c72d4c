#!/usr/bin/env python3
"""The one benchmark entry point: prints figures and records them in docs/benchmarks.md.

    python3 scripts/bench.py core [--json FILE] [--no-write]

Suites: core (in-process paper-4.2 real-time factor). Later suites (vision, transport, graph)
register in SUITES below.
"""
import argparse
import datetime
import json
import os
import platform
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

BENCH_DOC = ROOT / "docs" / "benchmarks.md"


def suite_core(args):
    """Real-time factor of the full in-process paper-4.2 run (improved, no wind, 200 s)."""
    from flatservo_sim.evaluation import evaluate
    from flatservo_sim.scenario import load_scenario
    from flatservo_sim.simulator import SimConfig, run

    results = {}
    for label, mode, wind in (("improved", "improved", None), ("paper", "paper", None), ("improved_wind5", "improved", 5.0)):
        sc = load_scenario("paper-4.2")
        if wind:
            sc = sc.with_wind(wind)
        log = run(sc, SimConfig(mode=mode))
        m = evaluate(log.frames, log.ticks, log.meta)
        results[label] = {"wall_s": round(m["wall_s"], 3), "realtime_factor": round(m["realtime_factor"], 1)}
        print(f"  paper-4.2 {label:15s} 200 s simulated in {m['wall_s']:.2f} s wall -> {m['realtime_factor']:.1f}x real time")
    figures = {"realtime_factor": results["improved"]["realtime_factor"], "wall_s": results["improved"]["wall_s"],
               "runs": results, "target_realtime_factor": 50}
    table = ["| run (paper-4.2, 200 s, plant 1 kHz, control 200 Hz, camera 30 Hz) | wall [s] | real-time factor |",
             "|---|---|---|"]
    table += [f"| {k} | {v['wall_s']} | {v['realtime_factor']}x |" for k, v in results.items()]
    return figures, "\n".join(table) + "\n\nTarget: >= 50x for the improved run (JSON key `realtime_factor`).\n"


SUITES = {"core": suite_core}


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def record(suite: str, command: str, body: str) -> None:
    BENCH_DOC.parent.mkdir(parents=True, exist_ok=True)
    text = BENCH_DOC.read_text() if BENCH_DOC.exists() else "# Benchmarks\n\nEach section is written by `scripts/bench.py SUITE`; rerun the command shown to reproduce.\n"
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    section = (f"<!-- bench:{suite} -->\n## {suite}\n\nCommand: `{command}`  \nMeasured: {stamp} on {machine()}\n\n"
               f"{body}<!-- /bench:{suite} -->")
    pat = re.compile(rf"<!-- bench:{suite} -->.*?<!-- /bench:{suite} -->", re.S)
    text = pat.sub(lambda _: section, text) if pat.search(text) else text.rstrip() + "\n\n" + section + "\n"
    BENCH_DOC.write_text(text)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suite", choices=sorted(SUITES), help="benchmark suite")
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the figures as JSON")
    p.add_argument("--no-write", action="store_true", help="do not update docs/benchmarks.md")
    args = p.parse_args(argv)
    print(f"bench {args.suite} on {machine()}")
    figures, body = SUITES[args.suite](args)
    print(json.dumps(figures, indent=2))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    if not args.no_write:
        record(args.suite, f"python3 scripts/bench.py {args.suite}", body)
        print(f"recorded in {BENCH_DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
