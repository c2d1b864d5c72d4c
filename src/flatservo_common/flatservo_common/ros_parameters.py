"""Declared ROS parameters with validation: a bad value is refused with a ParameterError naming the
parameter, what it must be and what was given (run_nodes prints it and the process exits 2).

Set while the node runs (`ros2 param set`, a parameter client), a parameter behaves as it says:
- declared with `live=apply` (gains, limits that are safe to change in flight): the new value is checked by
  the same rules as at start (type, `check`, and whatever `apply` refuses with a ParameterError) and then
  applied, or refused with the reason; an integer given for a double is taken as the double;
- declared without (the default): read-only -- its descriptor says so (`ros2 param describe`) and a set is
  refused with the reason ("read-only: taken at start ..."), never accepted and ignored.
use_sim_time and the parameters rclpy declares itself are left to rclpy."""
from __future__ import annotations

import math

from . import ros_process


class ParameterError(ValueError):
    pass


ROS_TYPE_NAMES = {bool: "bool", int: "integer", float: "double", str: "string"}


def declare(node, name: str, default, description: str = "", check=None, why: str = "", live=None):
    """Declare a parameter and validate its value; a bad value raises ParameterError naming it. live: None
    (read-only while the node runs) or apply(value), called for a set while it runs once the value passed
    the type and `check` (it applies the value, or raises ParameterError / ValueError with the reason).

    A double parameter takes an integer too (`k1:=20` on the command line, `k1: 20` in a params
    file: YAML and rcl type a number without a decimal point as an integer, which rclpy alone refuses
    with InvalidParameterTypeException); it is declared with dynamic typing and converted. Any other
    wrong type is a ParameterError naming the parameter, the expected type and the value given."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    is_float = isinstance(default, float)
    is_floats = isinstance(default, list) and bool(default) and all(isinstance(v, float) for v in default)
    kind = "double array" if is_floats else ROS_TYPE_NAMES.get(type(default), type(default).__name__)
    try:
        value = node.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                          dynamic_typing=is_float or is_floats)).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}: {exc}") from None
    number = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
    if is_floats:
        items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else None
        if items is None or not all(number(v) for v in items):
            raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}, got {value!r}")
        value = [float(v) for v in items]
    elif is_float and number(value) and not isinstance(value, float):
        value = float(value)  # served (ros2 param get/dump) as a double: _Registry.add re-declares it with this value
    if type(value) is not type(default) and not (isinstance(default, list)):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}, got {value!r}")
    if check is not None and not check(value):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' = {value!r} is refused: {why or 'invalid value'}")
    _registry(node).add(name, _Spec(default, kind, check, why, live), value, description)
    return value


class _Spec:
    def __init__(self, default, kind: str, check, why: str, live):
        self.default, self.kind, self.check, self.why, self.live = default, kind, check, why, live


class _Registry:
    """A node's declared parameters and the callbacks that hold live sets to their rules (module docstring)."""

    def __init__(self, node):
        self.node, self.specs, self.declaring = node, {}, None
        node.add_pre_set_parameters_callback(self.pre_set)
        node.add_on_set_parameters_callback(self.on_set)

    def add(self, name: str, spec: _Spec, value, description: str) -> None:
        """Record the spec and re-declare the parameter with its final descriptor: typed, read-only unless live."""
        from rcl_interfaces.msg import ParameterDescriptor

        node = self.node
        typed = not (isinstance(value, list) and not value)  # an empty array cannot be typed by rclpy
        if typed:
            self.declaring = name
            try:
                node.undeclare_parameter(name)
                node.declare_parameter(name, value, ParameterDescriptor(
                    description=description + ("" if spec.live else " (read-only while the node runs)"),
                    read_only=spec.live is None), ignore_override=True)
            finally:
                self.declaring = None
        self.specs[name] = spec

    def pre_set(self, params):
        """An integer given for a double parameter (`ros2 param set /ibvs k1 5`) becomes that double."""
        from rclpy.parameter import Parameter

        out = []
        for p in params:
            spec = self.specs.get(p.name)
            if (spec is not None and isinstance(spec.default, float) and p.type_ == Parameter.Type.INTEGER):
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            elif (spec is not None and isinstance(spec.default, list) and p.type_ == Parameter.Type.INTEGER_ARRAY):
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])
            out.append(p)
        return out

    def on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult

        for p in params:
            spec = self.specs.get(p.name)
            if spec is None or p.name == self.declaring:
                continue
            why = self.refusal(p.name, spec, p.value)
            if why:
                self.node.get_logger().warn(f"parameter set refused: {why}")
                return SetParametersResult(successful=False, reason=why)
        return SetParametersResult(successful=True)

    def refusal(self, name: str, spec: _Spec, value) -> str | None:
        """Why a live set of `name` to `value` is refused (None: it was applied)."""
        node = self.node.get_name()
        if spec.live is None:
            return (f"{node}: parameter '{name}' is read-only: it is taken at start (restart the node with "
                    f"-p {name}:=VALUE or a params file)")
        if isinstance(value, list) or hasattr(value, "tolist"):
            value = [float(v) for v in value]
        ok_type = (isinstance(value, list) if isinstance(spec.default, list)
                   else type(value) is type(spec.default))
        if not ok_type:
            return f"{node}: parameter '{name}' must be of type {spec.kind}, got {value!r}"
        if spec.check is not None and not spec.check(value):
            return f"{node}: parameter '{name}' = {value!r} is refused: {spec.why or 'invalid value'}"
        try:
            spec.live(value)
        except (ParameterError, ValueError) as exc:
            return f"{node}: parameter '{name}' = {value!r} is refused: {exc}"
        self.node.get_logger().info(f"parameter '{name}' set to {value!r} (applied)")
        return None


def _registry(node) -> _Registry:
    reg = getattr(node, "_flatservo_parameters", None)
    if reg is None:
        reg = _Registry(node)
        node._flatservo_parameters = reg
    return reg


def declare_image_streams(node):
    """The graph's image streams (graph_table.ImageStreams) from the parameters `image_transport` (raw |
    compressed: what the detector takes) and `record_raw` (the recorder records the raw images too),
    which run_graph sets on every node that handles images (camera, detector, recorder)."""
    from flatservo_common.graph_table import IMAGE_TRANSPORTS, ImageStreams

    transport = declare(node, "image_transport", "raw", "the images the detector takes: raw (sensor_msgs/Image, shared "
                        "memory) or compressed (sensor_msgs/CompressedImage JPEG on <image>/compressed)",
                        lambda v: v in IMAGE_TRANSPORTS, " or ".join(IMAGE_TRANSPORTS))
    record_raw = declare(node, "record_raw", False, "the recorder records the raw image stream as well as the compressed one")
    return ImageStreams(transport, record_raw)


def declare_double_array(node, name: str, description: str = "") -> list:
    """A double-array parameter that may be left unset (-> []). rclpy cannot type an empty default
    (it becomes a byte array and refuses `-p name:=[1.0, 2.0]`), so it is declared without one. Integers
    in it (`[1, 2.5]` is a double array for YAML, `[1, 2]` an integer array) are taken as doubles;
    anything else is a ParameterError naming the parameter."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    try:  # no default, any type: what was given is checked here
        value = node.declare_parameter(name, None, ParameterDescriptor(description=description, dynamic_typing=True)).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be an array of numbers: {exc}") from None
    if value is None:
        _registry(node).add(name, _Spec([], "double array", None, "", None), [], description)
        return []
    items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else None
    if items is None or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be an array of numbers, got {value!r}")
    value = [float(v) for v in items]
    _registry(node).add(name, _Spec([], "double array", None, "", None), value, description)
    return value


def declare_nice(node, default: int) -> int:
    """A `nice` parameter (-20..19) added to the process's CPU niceness. The image pipeline and the
    recorder run nicer than the control loop (plant, ibvs, controller: 0; --realtime:
    ros_process.CONTROL_NICE) so that on a machine with few cores the 200 Hz loop is scheduled first;
    they have queues (reliable, keep-all). A negative one without the permission to raise priority: a
    warning, and the process runs on at its niceness (ros_process.renice)."""
    nice = declare(node, "nice", default, "added CPU niceness of this process (0: none; negative: higher priority, "
                   "needs root or CAP_SYS_NICE; ignored in a container)", lambda v: -20 <= v <= 19, "-20..19")
    if nice and not ros_process.COMPOSED:
        why = ros_process.renice(nice)
        if why:
            node.get_logger().warn(why)
    return nice


def positive(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v > 0


def nonneg(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v >= 0
