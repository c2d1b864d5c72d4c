"""argparse value checks shared by the command lines (scripts/*.py, flatservo_bringup.cli): a bad value exits 2
with a clear message. The numeric rules are the ROS parameters' own (flatservo_common.ros_parameters)."""
import argparse
import re

from flatservo_common.ros_domain import MAX_DOMAIN_ID
from flatservo_common.ros_parameters import nonneg as is_nonneg, positive as is_positive


def nonneg(kind=float):
    def parse(s):
        try:
            v = kind(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {s!r}") from None
        if not is_nonneg(v):
            raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {s}")
        return v
    return parse


def positive(s):
    v = nonneg(float)(s)
    if not is_positive(v):
        raise argparse.ArgumentTypeError(f"must be > 0, got {s}")
    return v


def add_progress_options(p: argparse.ArgumentParser, stream: str) -> None:
    """--quiet and --progress-every, the same in every script that runs a flight."""
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--progress-every", type=positive, default=10.0, metavar="S",
                   help=f"when {stream} is not a terminal (CI logs, | tee): one progress line every S simulated "
                        "seconds (default: %(default)s)")


def domain_id(text: str) -> int:
    """A ROS domain id, checked before anything starts: 0..232 (Fast DDS on Linux: the ports of higher ids
    pass 65535)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"a ROS domain id is 0..{MAX_DOMAIN_ID}, got {v}")
    return v


def ros_namespace(text: str) -> str:
    """A ROS namespace: segments of letters, digits and underscores, each starting with a letter (uav1, fleet/uav1)."""
    ns = text.strip("/")
    if ns and not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*", ns):
        raise argparse.ArgumentTypeError(f"not a ROS namespace: {text!r} (segments of letters, digits, _, starting with a letter)")
    return ns
