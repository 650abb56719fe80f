# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The parameters of invdyn_node on rclpy: descriptors made from the settings table, declared once.

:func:`declare` puts them on a node and :func:`read` collects their values; validating a set of
values is the rclpy-free :func:`invdyn_ros.live.settings.validate`.
"""
import os
import time
from typing import AbstractSet, Any, Dict, Mapping

from invdyn_ros.live.settings import DEVELOPER_DEFAULTS, PARAMETERS, RUNTIME, Spec
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

_TYPES = {
    'string': ParameterType.PARAMETER_STRING,
    'double': ParameterType.PARAMETER_DOUBLE,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
    'bool': ParameterType.PARAMETER_BOOL,
}


def descriptor(name: str, spec: Spec,
               runtime: AbstractSet[str] = RUNTIME) -> ParameterDescriptor:
    """Return the descriptor of parameter ``name``: type, meaning, range, read-only flag."""
    desc = ParameterDescriptor(description=spec.description, type=_TYPES[spec.kind],
                               additional_constraints=spec.rules(),
                               read_only=name not in runtime)
    if spec.fp_range is not None:
        desc.floating_point_range = [FloatingPointRange(
            from_value=spec.fp_range[0], to_value=spec.fp_range[1], step=0.0)]
    return desc


DESCRIPTORS: Dict[str, ParameterDescriptor] = {
    name: descriptor(name, spec) for name, spec in PARAMETERS.items()}


def declare(node: Node, table: Mapping[str, Spec] = PARAMETERS,
            runtime: AbstractSet[str] = RUNTIME) -> None:
    """Declare every parameter of a settings table on ``node`` (overrides apply)."""
    for name, spec in table.items():
        desc = DESCRIPTORS[name] if table is PARAMETERS else descriptor(name, spec, runtime)
        default = spec.default
        if table is PARAMETERS and name in DEVELOPER_DEFAULTS:
            default = os.environ.get(DEVELOPER_DEFAULTS[name], '') or default
        if default is None:
            node.declare_parameter(name, Parameter.Type(desc.type), desc)
        else:
            node.declare_parameter(name, default, desc)


def read(node: Node, table: Mapping[str, Spec] = PARAMETERS) -> Dict[str, Any]:
    """Return the current value of each parameter of ``table`` (None for an unset one)."""
    values = {}
    for name in table:
        try:
            values[name] = node.get_parameter(name).value
        except ParameterUninitializedException:
            values[name] = None
    return values


PARAMETER_SETS = 50
"""Parameter sets the node checks per second, in a burst of as many: beyond, a set is refused
unchecked. Each check reads and validates on the node's one interpreter, beside the joint
states; a participant that sets parameters back to back must not starve them."""


class SetBudget:
    """A token bucket of PARAMETER_SETS parameter sets a second, full at first."""

    def __init__(self) -> None:
        self._left, self._then = float(PARAMETER_SETS), time.monotonic()

    def take(self) -> bool:
        """Take one set from the budget; False when it is spent (the set is refused)."""
        now = time.monotonic()
        left = min(float(PARAMETER_SETS), self._left + (now - self._then) * PARAMETER_SETS)
        self._then = now
        if left < 1.0:
            self._left = left
            return False
        self._left = left - 1.0
        return True
