#!/usr/bin/env python3
"""Run the test suite (bootstraps .venv first). Extra arguments go to pytest.

    python3 scripts/test.py                 # everything
    python3 scripts/test.py -m "not slow"   # the fast tier only
    python3 scripts/test.py tests/test_sweep.py   # those files only
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bootstrap import ROOT, ensure_venv  # noqa: E402

ensure_venv()

import pytest  # noqa: E402

args = sys.argv[1:]
paths = [a for a in args if not a.startswith("-") and Path(a.split("::")[0]).exists()]
sys.exit(pytest.main(["-c", str(ROOT / "pytest.ini")] + ([] if paths else [str(ROOT / "tests")]) + args))
