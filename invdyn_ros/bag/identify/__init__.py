# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_identify's and invdyn_excite's library: parameters from measured effort, and the motion.

:func:`identify` fits friction, armature, inertial or payload parameters (``TERMS``) to the
measured efforts of bags (:class:`IdentifyOptions` in, :class:`IdentifyResult` out, with the
before and after on held-out data); ``to_json`` and ``table`` are what the executable prints.
:func:`read_samples` reads a bag's joint states with effort into :class:`Samples`.
:func:`excite` designs an excitation trajectory inside the URDF's joint limits
(:func:`joint_limits`); :func:`write_bag` and :func:`write_yaml` write it out.
"""
from invdyn_ros.bag.identify.data import read_samples, Samples
from invdyn_ros.bag.identify.excitation import (
    excite, ExciteOptions, ExciteResult, write_bag, write_yaml,
)
from invdyn_ros.bag.identify.fit import (
    DEFAULT_TERMS, identify, IdentifyOptions, IdentifyResult, SetStats, TERMS,
)
from invdyn_ros.bag.identify.report import json_text, plot, table, to_json
from invdyn_ros.bag.identify.urdf_info import joint_limits, JointLimits

__all__ = [
    'DEFAULT_TERMS', 'ExciteOptions', 'ExciteResult', 'IdentifyOptions', 'IdentifyResult',
    'JointLimits', 'Samples', 'SetStats', 'TERMS', 'excite', 'identify', 'joint_limits',
    'json_text', 'plot', 'read_samples', 'table', 'to_json', 'write_bag', 'write_yaml',
]
