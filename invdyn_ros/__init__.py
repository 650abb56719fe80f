# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_ros: RNEA inverse dynamics from a URDF, for ROS 2 nodes and offline bag checks.

The layers are subpackages, each importing only from those above it in this list: ``core``
(numpy and numba), ``description`` (URDF and parameter files into a core model), ``live`` (the
rclpy-free logic the node and the bag tools share), then ``node`` (rclpy), ``bag`` (rosbags,
mcap) and ``cli``. ``RobotModel`` and ``ModelParameters`` are loaded on first use, so that
importing the errors or the description layer does not load numba.
"""
from typing import Any

from invdyn_ros.errors import (
    BagError, DynamicsError, InertiaError, InvdynError, InvdynWarning, ParametersError,
    StateError, URDFError, URDFWarning,
)

__all__ = [
    'BagError', 'DynamicsError', 'InertiaError', 'InvdynError', 'InvdynWarning',
    'ModelParameters', 'ParametersError', 'RobotModel', 'StateError', 'URDFError', 'URDFWarning',
]
__version__ = '0.1.0'


def __getattr__(name: str) -> Any:
    """Load ``RobotModel`` (with the kernels) or ``ModelParameters`` when first asked for."""
    if name == 'RobotModel':
        from invdyn_ros.core.model import RobotModel
        return RobotModel
    if name == 'ModelParameters':
        from invdyn_ros.description.parameters import ModelParameters
        return ModelParameters
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
