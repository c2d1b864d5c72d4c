"""ROS 2 parameter files (the YAML of `--params-file` and of `ros2 param dump`) for the graph's nodes.
No ROS imports.

    /ibvs:                       # a node's fully qualified name (or its bare name); /** = every node
      ros__parameters:
        k1: 28.0
        qos_overrides:           # nested mappings are dotted names: qos_overrides./parameter_events...
          /parameter_events: {publisher: {depth: 1000}}

run_graph writes every node's parameters of a run into one such file (RUN_DIR/params.yaml) and starts
every process with `--params-file` on it; `run_graph.py --params FILE` merges a user's file over them
(a `ros2 param dump /ibvs` of an earlier run is accepted as it is).
"""
from __future__ import annotations

import math

import yaml

ROS_PARAMETERS = "ros__parameters"
WILDCARD = "/**"


class ParamsFileError(ValueError):
    pass


def typed(value):
    """A parameter value as `-p NAME:=VALUE` would type it: a string is read as YAML ('true' -> True,
    '[1.0, 2.0]' -> a list, '20' -> 20, '1e-3' -> 0.001); anything else is kept."""
    if not isinstance(value, str):
        return value
    if value == "":
        return ""
    try:
        v = yaml.safe_load(value)
    except yaml.YAMLError:
        return value
    if isinstance(v, str):
        try:  # YAML 1.1 reads 1e-3 as a string; ROS (YAML 1.2) as a number
            f = float(v)
            return f if math.isfinite(f) and v.strip().lower() not in ("nan", "inf", "-inf", "infinity") else v
        except ValueError:
            return v
    if v is None or isinstance(v, (bool, int, float, list)):
        return value if v is None else v
    return value  # a mapping or another YAML type: the text itself


def _flatten(prefix: str, d: dict, out: dict) -> None:
    for k, v in d.items():
        name = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            _flatten(name, v, out)
        else:
            out[name] = v


def fqn(node: str, namespace: str = "") -> str:
    ns = namespace.strip("/")
    return f"/{ns}/{node}" if ns else f"/{node}"


def dump_params(params: dict, namespace: str = "") -> str:
    """{node: {name: value}} -> the YAML text (values typed like -p would type them)."""
    doc = {fqn(n, namespace): {ROS_PARAMETERS: {k: typed(v) for k, v in p.items() if v is not None}} for n, p in params.items()}
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False, width=1000)


def write_params_file(path, params: dict, namespace: str = "") -> None:
    with open(path, "w") as f:
        f.write(dump_params(params, namespace))


def read_params(text: str, nodes, namespace: str = "", source: str = "<params>", known=()) -> dict:
    """A params file's text -> {node: {name: value}} for the nodes named (by bare name, by fully qualified
    name in `namespace`, or /** for all); an entry for a node of `known` that is not in `nodes` (the
    recorder of a run without a bag) is skipped; ParamsFileError naming the file and the entry otherwise."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"{source}: not valid YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise ParamsFileError(f"{source}: expected a mapping of node names to {{{ROS_PARAMETERS}: ...}}")
    nodes = list(nodes)
    absent = set()
    for n in known:
        if n not in nodes:
            absent |= {n, fqn(n, namespace), fqn(n, namespace).lstrip("/")}
    by_name = {}
    for n in nodes:
        by_name[n] = n
        by_name[fqn(n, namespace)] = n
        by_name[fqn(n, namespace).lstrip("/")] = n
    out = {}
    for key, body in doc.items():
        key = str(key)
        if key in (WILDCARD, "**"):
            targets = nodes
        elif key in by_name:
            targets = [by_name[key]]
        elif key in absent:
            continue
        else:
            raise ParamsFileError(f"{source}: '{key}' is not a node of this graph ({', '.join(fqn(n, namespace) for n in nodes)}, "
                                  f"{WILDCARD})")
        if not isinstance(body, dict) or ROS_PARAMETERS not in body or not isinstance(body[ROS_PARAMETERS], dict):
            raise ParamsFileError(f"{source}: '{key}': expected {{{ROS_PARAMETERS}: {{name: value, ...}}}}")
        flat = {}
        _flatten("", body[ROS_PARAMETERS], flat)
        flat = {k: v for k, v in flat.items() if v is not None}  # null: a parameter not set (ros2 param dump of one) stays unset
        for t in targets:
            out.setdefault(t, {}).update(flat)
    return out
