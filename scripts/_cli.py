"""argparse value checks shared by the entry scripts (a bad value exits 2 with a clear message)."""
import argparse
import math


def nonneg(kind=float):
    def parse(s):
        try:
            v = kind(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {s!r}") from None
        if not math.isfinite(v) or v < 0:
            raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {s}")
        return v
    return parse


def positive(s):
    v = nonneg(float)(s)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {s}")
    return v


def add_progress_options(p: argparse.ArgumentParser, stream: str) -> None:
    """--quiet and --progress-every, the same in every script that runs a flight."""
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--progress-every", type=positive, default=10.0, metavar="S",
                   help=f"when {stream} is not a terminal (CI logs, | tee): one progress line every S simulated "
                        "seconds (default: %(default)s)")
