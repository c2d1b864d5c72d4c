"""Declared ROS parameters with validation: a bad value is refused with a ParameterError naming the
parameter, what it must be and what was given (run_nodes prints it and the process exits 2)."""
from __future__ import annotations

import math

from . import ros_process


class ParameterError(ValueError):
    pass


ROS_TYPE_NAMES = {bool: "bool", int: "integer", float: "double", str: "string"}


def declare(node, name: str, default, description: str = "", check=None, why: str = ""):
    """Declare a parameter and validate its value; a bad value raises ParameterError naming it.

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
        if not all(isinstance(v, float) for v in items):
            from rclpy.parameter import Parameter

            node.set_parameters([Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in items])])
        value = [float(v) for v in items]
    elif is_float and number(value) and not isinstance(value, float):
        from rclpy.parameter import Parameter

        value = float(value)
        node.set_parameters([Parameter(name, Parameter.Type.DOUBLE, value)])  # served (ros2 param get/dump) as the double it is
    if type(value) is not type(default) and not (isinstance(default, list)):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be of type {kind}, got {value!r}")
    if check is not None and not check(value):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' = {value!r} is refused: {why or 'invalid value'}")
    return value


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
        return []
    items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else None
    if items is None or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        raise ParameterError(f"{node.get_name()}: parameter '{name}' must be an array of numbers, got {value!r}")
    return [float(v) for v in items]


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
