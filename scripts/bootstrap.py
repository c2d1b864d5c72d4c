#!/usr/bin/env python3
"""Create or refresh the project's virtual environment (.venv) from requirements.txt.

Idempotent and quick when nothing changed: a stamp file in .venv records a hash of
requirements.txt and of every package's setup.py/package.xml; only a mismatch triggers pip.
Every entry script calls ``ensure_venv()`` first, which re-executes the script under
.venv's interpreter, so a newcomer needs nothing but Python 3.11.

    python3 scripts/bootstrap.py          # set up (or check) .venv and exit
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
STAMP = VENV / ".flatservo-stamp"
PACKAGES = ("flatservo_common", "flatservo_vision", "flatservo_control", "flatservo_sim", "flatservo_bags",  # dependency order
            "flatservo_experiments", "flatservo_bringup")


def _python() -> Path:
    return VENV / "bin" / "python"


def _digest() -> str:
    h = hashlib.sha256()
    h.update(sys.version.encode())
    for rel in ["requirements.txt"] + [f"src/{p}/{f}" for p in PACKAGES for f in ("setup.py", "package.xml")]:
        h.update(rel.encode())
        h.update((ROOT / rel).read_bytes())
    return h.hexdigest()


def _inside_venv() -> bool:
    return Path(sys.prefix).resolve() == VENV.resolve()


def setup_venv(quiet: bool = False) -> None:
    digest = _digest()
    if _python().exists() and STAMP.exists() and STAMP.read_text().strip() == digest:
        return
    say = (lambda *a: None) if quiet else (lambda *a: print("[bootstrap]", *a, file=sys.stderr, flush=True))
    if not _python().exists():
        say(f"creating {VENV}")
        venv.EnvBuilder(with_pip=True, clear=False).create(VENV)
    say("installing pinned requirements (requirements.txt) ...")
    pip = [str(_python()), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(pip + ["install", "-r", str(ROOT / "requirements.txt")], check=True)
    say("installing flatservo packages (editable) ...")
    editable = []
    for p in PACKAGES:
        editable += ["-e", str(ROOT / "src" / p)]
    subprocess.run(pip + ["install", "--no-deps", "--no-build-isolation"] + editable, check=True)
    STAMP.write_text(digest + "\n")
    say("ready")


def ensure_venv() -> None:
    """Make sure .venv is current, then re-exec the calling script under it (no-op inside it)."""
    if os.environ.get("FLATSERVO_NO_BOOTSTRAP") == "1":
        return
    if _inside_venv():
        # Still refresh if requirements changed while we were already inside.
        setup_venv(quiet=True)
        return
    try:
        setup_venv()
    except subprocess.CalledProcessError as exc:
        sys.exit(f"[bootstrap] failed: {exc}")
    os.execv(str(_python()), [str(_python())] + sys.argv)


if __name__ == "__main__":
    setup_venv()
    print(f"[bootstrap] {VENV} is up to date")
