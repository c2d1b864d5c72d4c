"""docs/architecture.md is what the code gives (scripts/architecture.py): packages and their declared
dependencies, every module's docstring line, the nodes and the topics between them (fast)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_architecture_page_is_current():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "architecture.py"), "--check"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_every_module_says_what_it_holds():
    """Every module of every package has a docstring (the page's 'what it holds' column is never empty)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from architecture import PACKAGES, modules

    empty = [m for p in PACKAGES for m, doc in modules(p) if not doc]
    assert not empty, f"modules without a docstring: {empty}"


def test_the_graph_diagram_has_every_node_and_every_pair_of_the_table():
    sys.path.insert(0, str(ROOT / "scripts"))
    from architecture import graph_diagram

    from flatservo_bringup.layouts import NODES
    from flatservo_common.graph_table import ANY_NODE, GRAPH_TOPICS

    text = graph_diagram()
    for name, _ in NODES:
        assert f"{name}([{name}])" in text
    for topic, _, _, pub, subs in GRAPH_TOPICS:
        for s in subs if pub != ANY_NODE else ():
            assert f'{pub} -- "{topic}" --> {s}' in text
