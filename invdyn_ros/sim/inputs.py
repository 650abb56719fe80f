# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim's inputs read without rclpy: the feed-forward as CDR bytes, a trajectory's fields.

Each reader answers what the simulation uses, or a refusal that names the field at fault and
quotes nothing of the message.
"""
from __future__ import annotations

import struct
from typing import List, NamedTuple, Optional, Sequence, Tuple, Union

from invdyn_ros.live import cdr
from invdyn_ros.live.trajectory import NS
import numpy as np


def joint_vector(values, n: int) -> Union[np.ndarray, str]:
    """Return ``values`` as a copy of ``n`` finite floats (a torque per joint), or why not."""
    vec = np.array(values, dtype=float)
    if vec.shape != (n,):
        return f'{vec.size} values for {n} joints'
    if not np.all(np.isfinite(vec)):
        return 'a value is NaN or infinite'
    return vec


class FeedforwardReader:
    """Stamp and effort of sensor_msgs/JointState bytes, the layout walked once per layout."""

    def __init__(self, joints: Sequence[str]) -> None:
        """Accept only messages naming ``joints``, in that order."""
        self._joints = tuple(joints)
        self._layout: Optional[cdr.Layout] = None
        self._effort = 0

    def _known(self, buf: bytes) -> Union[cdr.Layout, str]:
        known = self._layout
        if known is not None and known.matches(buf):
            return known
        try:
            walked = cdr.joint_state(buf)
        except cdr.CdrError as err:
            return f'malformed: {err}'
        if walked.names != self._joints:
            return 'joint names are not `joints` in order'
        effort = walked.arrays['effort']
        if effort.count != len(self._joints):
            return f'{effort.count} efforts for {len(self._joints)} joints'
        self._layout, self._effort = walked.layout, effort.offset
        return walked.layout

    def read(self, buf: bytes) -> Union[Tuple[int, np.ndarray], str]:
        """Return (stamp [ns], effort (n,) [N m | N]) of ``buf``, or why it is refused."""
        layout = self._known(buf)
        if isinstance(layout, str):
            return layout
        effort = joint_vector(np.frombuffer(buf, dtype=layout.dtype, count=len(self._joints),
                                            offset=self._effort), len(self._joints))
        if isinstance(effort, str):
            return effort
        sec, nsec = struct.unpack_from(layout.order + 'iI', buf, 4)
        return sec * NS + nsec, effort


class TrajectoryFields(NamedTuple):
    """A JointTrajectory's stamp [ns], names, point times [s] and (points, joints) arrays."""

    stamp_ns: int
    names: List[str]
    times: List[float]
    positions: Optional[np.ndarray]
    velocities: Optional[np.ndarray]
    accelerations: Optional[np.ndarray]


def trajectory_fields(msg) -> Union[TrajectoryFields, str]:
    """Return the fields of a trajectory_msgs/JointTrajectory, or why they are refused."""
    n, pts = len(msg.joint_names), msg.points
    fields: List[Optional[np.ndarray]] = []
    for name in ('positions', 'velocities', 'accelerations'):
        given = [len(getattr(p, name)) for p in pts]
        if not any(given):
            fields.append(None)
        elif any(g != n for g in given):
            return f'{name}: not one value per joint in every point'
        else:
            fields.append(np.array([getattr(p, name) for p in pts], dtype=float))
    times = [p.time_from_start.sec + p.time_from_start.nanosec / NS for p in pts]
    return TrajectoryFields(msg.header.stamp.sec * NS + msg.header.stamp.nanosec,
                            list(msg.joint_names), times, *fields)
