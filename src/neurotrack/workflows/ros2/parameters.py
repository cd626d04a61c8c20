"""The scenario as ROS 2 parameters: read at start (``--ros-args -p controller.gains.K4:=2.0``), then
declared read-only so that ``ros2 param list/get/dump`` shows what the node runs.

A scenario's parameters fix the compiled program and the controller's learned state, so they are set when
the node starts, not while it runs: a later ``ros2 param set`` of a scenario key is refused with that reason.
Values ROS cannot type (nested or empty lists, such as a velocity profile's segments) are set with ``--set``
and are not declared.
"""

from __future__ import annotations

from typing import Any

from neurotrack.description import flatten_table
from neurotrack.scenarios.loader import SECTIONS

READ_ONLY = "the scenario is fixed when the node starts: restart it with --set or --ros-args -p"


def _is_scenario_key(name: str) -> bool:
    return name.split(".", 1)[0] in SECTIONS


def given_overrides(node: Any) -> list[tuple[str, Any]]:
    """The scenario keys the node was started with as ROS parameters, as dotted overrides."""
    out = []
    for name, param in sorted(node.get_parameters_by_prefix("").items()):
        if _is_scenario_key(name):
            value = param.value
            out.append((name, list(value) if not isinstance(value, bool | int | float | str) else value))
    return out


def ros_value(value: Any) -> Any:
    """A scenario value as a ROS parameter value, or None when ROS has no type for it."""
    if isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple) and value:
        if all(isinstance(v, bool) for v in value) or all(isinstance(v, str) for v in value):
            return list(value)
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value] if any(isinstance(v, float) for v in value) else list(value)
    return None


def declare_scenario(node: Any, table: dict[str, Any]) -> list[str]:
    """Declare every ROS-typed key of the resolved scenario ``table`` on ``node``; changes are refused from
    then on. Returns the declared names."""
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

    declared = []
    for name, value in flatten_table({k: v for k, v in table.items() if k in SECTIONS}).items():
        v = ros_value(value)
        if v is None or node.has_parameter(name):  # given at start: declared already, with the value given
            continue
        node.declare_parameter(name, v, ParameterDescriptor(read_only=True, description=READ_ONLY))
        declared.append(name)

    def refuse(params: list[Any]) -> Any:
        fixed = [p.name for p in params if _is_scenario_key(p.name)]
        return SetParametersResult(successful=not fixed, reason=f"{', '.join(fixed)}: {READ_ONLY}" if fixed else "")

    node.add_on_set_parameters_callback(refuse)
    return declared
