"""`ros2 topic`-like inspection for the pip-only install (ros2cli is not available): message
formatting shaped like `ros2 topic echo` (YAML-like, `---` between messages) and type lookup."""
from __future__ import annotations

import array
import importlib
import math

TRUNCATE = 128  # like ros2 topic echo's default --truncate-length


def message_class(type_name: str):
    """'pkg/msg/Name' -> the Python message class (ValueError if unknown)."""
    parts = type_name.split("/")
    if len(parts) != 3:
        raise ValueError(f"bad message type {type_name!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f"message type {type_name!r} is not installed") from None


def _scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return ".nan" if math.isnan(v) else repr(v)
    if isinstance(v, str):
        return "''" if v == "" else (repr(v) if any(c in v for c in ":#{}[]'\"") else v)
    return str(v)


def to_yaml(msg, indent: int = 0) -> str:
    pad = "  " * indent
    lines = []
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if hasattr(v, "get_fields_and_field_types"):
            lines.append(f"{pad}{name}:")
            lines.append(to_yaml(v, indent + 1))
        elif isinstance(v, (list, tuple, array.array)) or type(v).__name__ == "ndarray":
            seq = list(v)
            if seq and hasattr(seq[0], "get_fields_and_field_types"):
                lines.append(f"{pad}{name}:")
                for item in seq:
                    sub = to_yaml(item, indent + 2).splitlines()
                    lines.append(f"{pad}- " + sub[0].lstrip())
                    lines += [f"{pad}  " + s[len(pad) + 2:] if s.startswith(pad + "  ") else s for s in sub[1:]]
            elif not seq:
                lines.append(f"{pad}{name}: []")
            else:
                lines.append(f"{pad}{name}:")
                lines += [f"{pad}- {_scalar(x)}" for x in seq[:TRUNCATE]]
                if len(seq) > TRUNCATE:
                    lines.append(f"{pad}- '...'")
        else:
            lines.append(f"{pad}{name}: {_scalar(v)}")
    return "\n".join(x for x in lines if x != "")


def field(msg, path: str):
    """msg.a.b.c for path 'a.b.c' (ValueError naming the missing part)."""
    v = msg
    for part in path.split("."):
        if not hasattr(v, part):
            raise ValueError(f"message has no field '{part}' (in '{path}')")
        v = getattr(v, part)
    return v
