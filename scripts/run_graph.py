#!/usr/bin/env python3
"""Start the flatservo node graph: the command line of the bring-up package (flatservo_bringup.cli, whose
docstring is the --help text). `python3 scripts/run_graph.py --help` lists every option.

    python3 scripts/run_graph.py                                  # paper-4.2, improved, lockstep
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

from flatservo_bringup.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(runs=ROOT / "runs"))
