import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Let the suite run from a plain checkout too (the bootstrap installs the packages editable).
for pkg in ("flatservo_sim", "flatservo_vision", "flatservo_control"):
    p = str(ROOT / "src" / pkg)
    if p not in sys.path:
        sys.path.insert(0, p)
