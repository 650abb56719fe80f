# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What a RobotModel does not keep from its URDF: each link's own inertial, and the joint limits.

Read from the same text the model was built from (so the file has passed the loader's checks):
the identification needs the links lumped into one body separately, and the excitation
trajectory the position, velocity and effort limits.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple, Union

from invdyn_ros.core.spatial import rpy_to_matrix
from invdyn_ros.description.xmlsafe import parse_xml
import numpy as np


def _floats(text: Optional[str], default: str) -> np.ndarray:
    return np.array([float(x) for x in (text if text is not None else default).split()])


def link_inertials(xml: Union[str, bytes]) -> Dict[str, Tuple[float, np.ndarray, np.ndarray]]:
    """
    Return {link: (mass [kg], com [m], I_com [kg m²])} in each link's own frame.

    The inertia is about the CoM with the link frame's axes (the ``<inertial><origin rpy>``
    rotation applied). Links without ``<inertial>`` are absent.
    """
    out = {}
    for link in parse_xml(xml).findall('link'):
        inertial = link.find('inertial')
        if inertial is None:
            continue
        origin = inertial.find('origin')
        xyz = _floats(None if origin is None else origin.get('xyz'), '0 0 0')
        R = rpy_to_matrix(_floats(None if origin is None else origin.get('rpy'), '0 0 0'))
        mass = float(inertial.find('mass').get('value'))
        el = inertial.find('inertia')
        ixx, ixy, ixz, iyy, iyz, izz = (float(el.get(k)) for k in
                                        ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz'))
        I_inertial = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        out[link.get('name')] = (mass, xyz, R @ I_inertial @ R.T)
    return out


@dataclass(frozen=True)
class JointLimits:
    """Per actuated joint (model order): position lower/upper [rad | m], velocity, effort."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    missing: Tuple[str, ...]
    """Joints whose URDF states no usable limit of some kind (defaults used, see below)."""


def joint_limits(xml: Union[str, bytes], joint_names: Sequence[str],
                 default_range: float = np.pi, default_velocity: float = 1.0,
                 default_effort: float = np.inf) -> JointLimits:
    """
    Return the URDF ``<limit>`` of each joint in ``joint_names``.

    A continuous joint gets ±``default_range``; a position range that is empty (lower ≥
    upper), or a velocity or effort limit that is absent or 0, gets the default, and the joint
    is named in ``missing``.
    """
    joints = {j.get('name'): j for j in parse_xml(xml).findall('joint')}
    n = len(joint_names)
    lower, upper = np.full(n, -default_range), np.full(n, default_range)
    velocity, effort = np.full(n, default_velocity), np.full(n, default_effort)
    missing = []
    for i, name in enumerate(joint_names):
        limit = joints[name].find('limit')
        kind = joints[name].get('type')
        ok = True
        if limit is None:
            ok = kind == 'continuous'
        elif kind != 'continuous':
            lo, hi = float(limit.get('lower', '0')), float(limit.get('upper', '0'))
            if lo < hi:
                lower[i], upper[i] = lo, hi
            else:
                ok = False
        for attr, arr in (('velocity', velocity), ('effort', effort)):
            value = float(limit.get(attr, '0')) if limit is not None else 0.0
            if value > 0:
                arr[i] = value
            else:
                ok = False
        if not ok:
            missing.append(name)
    return JointLimits(lower, upper, velocity, effort, tuple(missing))
