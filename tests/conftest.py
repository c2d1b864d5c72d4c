import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Let the suite run from a plain checkout too (the bootstrap installs the packages editable).
_spec = importlib.util.spec_from_file_location("_flatservo_bootstrap", ROOT / "scripts" / "bootstrap.py")
_bootstrap = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_bootstrap)

for pkg in _bootstrap.PACKAGES:
    p = str(ROOT / "src" / pkg)
    if p not in sys.path:
        sys.path.insert(0, p)
