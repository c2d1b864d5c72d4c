#!/usr/bin/env python3
"""Write generated worlds out as scenario files (flatservo_common.world.generate; docs/conventions.md
"Generated worlds"). Each file is reproducible from its seed: `--scenario generated:DIFFICULTY:SEED` anywhere
a scenario is taken (simulate.py, run_graph.py, sweep.py) is the same world without the file.

    python3 scripts/generate_worlds.py --count 20 --seed 1000 --out worlds/          # worlds/world-default-01000.yaml ...
    python3 scripts/generate_worlds.py --count 5 --difficulty hard --out worlds/ --check   # and read each back
    python3 scripts/generate_worlds.py --count 6 --seed 1000 --out worlds/ --map docs/figures/worlds.png   # and draw them
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ensure_venv  # noqa: E402

ensure_venv()

import yaml  # noqa: E402

from flatservo_common.world.generate import DIFFICULTIES, WorldError, generate_world  # noqa: E402
from flatservo_common.world.plausibility import world_problems  # noqa: E402
from flatservo_common.world.scenario import ScenarioError, load_scenario  # noqa: E402


class _Flow(yaml.SafeDumper):
    """Table rows ([t, v, omega]) on one line each: a file a person can read."""


def _row(dumper, data):
    flow = len(data) <= 3 and all(isinstance(x, (int, float)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Flow.add_representer(list, _row)


def file_name(difficulty: str, seed: int) -> str:
    return f"world-{difficulty}-{seed:05d}.yaml"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--count", type=int, required=True, help="how many worlds")
    p.add_argument("--seed", type=int, default=0, help="the first world's seed (the next ones: seed + 1, ...; default: %(default)s)")
    p.add_argument("--difficulty", choices=list(DIFFICULTIES), default="default",
                   help="the distributions (docs/conventions.md 'Generated worlds'; default: %(default)s)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="where the scenario files go (world-DIFFICULTY-SEED.yaml)")
    p.add_argument("--check", action="store_true", help="read every file back and check it again (plausibility.py)")
    p.add_argument("--map", type=Path, default=None, metavar="PNG", help="also draw the worlds from above (at most 9)")
    args = p.parse_args(argv)
    if args.count < 1 or args.seed < 0:
        print("generate_worlds.py: error: --count must be >= 1 and --seed >= 0", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for seed in range(args.seed, args.seed + args.count):
        try:
            world = generate_world(seed, args.difficulty)
        except WorldError as exc:
            print(f"generate_worlds.py: error: {exc}", file=sys.stderr)
            return 1
        path = args.out / file_name(args.difficulty, seed)
        tmp = path.with_suffix(".yaml.tmp")
        tmp.write_text(f"# {world['name']}: python3 scripts/generate_worlds.py --count 1 --seed {seed} "
                       f"--difficulty {args.difficulty} --out DIR\n" + yaml.dump(world, Dumper=_Flow, sort_keys=False, width=120))
        tmp.replace(path)
        if args.check:
            try:
                problems = world_problems(load_scenario(str(path)))
            except ScenarioError as exc:
                problems = [str(exc)]
            if problems:
                print(f"generate_worlds.py: error: {path}: {'; '.join(problems)}", file=sys.stderr)
                return 1
        print(f"{path}: {world['description']}")
    print(f"{args.count} world(s) in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    if args.map:
        from flatservo_experiments.plots import world_map

        seeds = range(args.seed, args.seed + min(args.count, 9))
        print(f"map: {world_map([load_scenario(str(args.out / file_name(args.difficulty, s))) for s in seeds], args.map)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
