"""Every option of every script has a help string, and every option with a default value says it
(argparse %(default)s), walking the real parsers (fast)."""
import argparse
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p for p in (ROOT / "scripts").glob("*.py")
                 if ("argparse" in p.read_text() or "flatservo_bringup.cli" in p.read_text()) and not p.name.startswith("_"))


class Captured(Exception):
    def __init__(self, parser):
        self.parser = parser


def parser_of(script: Path, monkeypatch) -> argparse.ArgumentParser:
    """The script's parser: its first parse_args call raises it back instead of parsing."""
    def capture(self, *a, **k):
        raise Captured(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", capture)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", capture)
    monkeypatch.setattr(sys, "argv", [str(script)])
    try:
        runpy.run_path(str(script), run_name="__main__")
    except Captured as c:
        return c.parser
    except SystemExit:
        pass
    raise AssertionError(f"{script.name}: no parse_args call")


def problems(parser, prefix=""):
    out = []
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                out += problems(sub, f"{prefix}{name} ")
            continue
        name = prefix + ("/".join(a.option_strings) or a.dest)
        if not a.help or a.help == argparse.SUPPRESS:
            out.append(f"{name}: no help")
            continue
        has_default = a.default not in (None, False, argparse.SUPPRESS, (), []) and not isinstance(a, argparse._StoreTrueAction)
        if has_default and a.option_strings and "%(default)" not in a.help:
            out.append(f"{name}: default {a.default!r} not shown (%(default)s)")
    return out


def test_there_are_scripts_to_check():
    names = {p.name for p in SCRIPTS}
    assert {"simulate.py", "run_graph.py", "bag.py", "bench.py"} <= names, names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_every_option_has_help_with_its_default(script, monkeypatch):
    assert problems(parser_of(script, monkeypatch)) == []
