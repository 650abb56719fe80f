# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Decoded bag messages (rosbags objects) to and from numpy arrays ordered by joint name.

Joint values come out in the order of the model's `joint_names`; wrenches as (m, f) = (torque
[N m], force [N]) in the frame the message names. Times are integer nanoseconds.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

from invdyn_ros.bag.bagio import fastcdr
from invdyn_ros.bag.bagio.bags import ros2_typestore
from invdyn_ros.errors import BagError
from invdyn_ros.live.joint_map import JointMap
import numpy as np

JOINT_STATE = 'sensor_msgs/msg/JointState'
JOINT_FIELDS = fastcdr.JOINT_FIELDS
JOINT_TRAJECTORY = 'trajectory_msgs/msg/JointTrajectory'
ACCEL_TYPES = ('trajectory_msgs/msg/JointTrajectory', 'sensor_msgs/msg/JointState',
               'trajectory_msgs/msg/JointTrajectoryPoint', 'std_msgs/msg/Float64MultiArray')
WRENCH_STAMPED = 'geometry_msgs/msg/WrenchStamped'


def stamp_ns(header) -> int:
    """Return a std_msgs/Header stamp as integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


@dataclass
class JointSeries:
    """Joint vectors from one topic, in model joint order; one row per message."""

    log_ns: np.ndarray
    stamp_ns: np.ndarray
    values: dict[str, Optional[np.ndarray]]
    filled: set = field(default_factory=set)

    def __len__(self) -> int:
        """Return the number of messages."""
        return int(self.log_ns.shape[0])


class _Indexer:
    """Map a message's joint names to model order (a shared JointMap); BagError if one lacks."""

    def __init__(self, joint_names: Sequence[str], where: str) -> None:
        self.map = JointMap(joint_names, cache_size=1 << 16)
        self.where = where

    def __call__(self, names: Sequence[str]) -> np.ndarray:
        plan = self.map(names)
        if plan.take is None:
            joints = list(self.map.joints)
            raise BagError(f'{self.where}: joint names {list(names)} do not match the URDF: '
                           f'missing {list(plan.missing)} (the model has {joints})')
        return plan.take


def _is_raw(payload) -> bool:
    return isinstance(payload, (bytes, bytearray, memoryview))


def joint_series(items: Sequence[tuple[int, object]], joint_names: Sequence[str], where: str,
                 fields: Sequence[str] = JOINT_FIELDS,
                 decode: Optional[Callable[[bytes], object]] = None) -> JointSeries:
    """
    Turn sensor_msgs/JointState messages [(log_ns, msg)] into arrays (N, n) per field.

    Each msg is a decoded message or its CDR bytes; bytes are decoded in bulk (fastcdr) and the
    odd ones by `decode`. A field is None unless every message fills it for all of its names.
    Raises BagError (naming `where`, i.e. bag and topic) when a message lacks one of
    `joint_names`.
    """
    index = _Indexer(joint_names, where)
    count, n = len(items), len(joint_names)
    log = np.fromiter((t for t, _ in items), dtype=np.int64, count=count)
    stamps = np.zeros(count, dtype=np.int64)
    out = {f: np.empty((count, n)) for f in fields}
    complete = dict.fromkeys(fields, True)
    filled = set()
    objects = [(k, m) for k, (_, m) in enumerate(items) if not _is_raw(m)]
    raw_rows = np.array([k for k, (_, m) in enumerate(items) if _is_raw(m)], dtype=np.intp)
    if raw_rows.size:
        st, groups, undecoded = fastcdr.decode_joint_states([items[k][1] for k in raw_rows])
        stamps[raw_rows] = st
        for rows, names, values in groups:
            idx = index(names)
            for f in fields:
                if values[f] is None or not values[f].shape[1]:
                    complete[f] = False
                else:
                    out[f][raw_rows[rows]] = values[f][:, idx]
                    filled.add(f)
        for r in undecoded:
            objects.append((int(raw_rows[r]), decode(items[raw_rows[r]][1])))
    for k, msg in objects:
        stamps[k] = stamp_ns(msg.header)
        idx = index(msg.name)
        for f in fields:
            data = getattr(msg, f)
            if len(data) == len(msg.name) and len(data):
                out[f][k] = np.asarray(data, dtype=float)[idx]
                filled.add(f)
            else:
                complete[f] = False
    values = {f: out[f] if complete[f] and count else None for f in fields}
    return JointSeries(log, stamps, values, filled)


def accel_series(items: Sequence[tuple[int, object]], msgtype: str, joint_names: Sequence[str],
                 where: str, field_name: str = 'auto',
                 decode: Optional[Callable[[bytes], object]] = None) -> JointSeries:
    """
    Desired accelerations [rad/s^2 or m/s^2] from one of ACCEL_TYPES, in model joint order.

    JointState carries them in `field_name` (auto: the one field its messages fill); a
    JointTrajectory in its first point's accelerations; a JointTrajectoryPoint or
    Float64MultiArray, which name no joints, in model order.
    """
    n = len(joint_names)
    if msgtype == JOINT_STATE:
        fields = JOINT_FIELDS if field_name == 'auto' else (field_name,)
        series = joint_series(items, joint_names, where, fields, decode)
        if field_name == 'auto':
            if len(series.filled) != 1:
                raise BagError(f'{where}: accelerations in JointState fields '
                               f'{sorted(series.filled)}: pass --accel-field')
            field_name = next(iter(series.filled))
        if series.values[field_name] is None:
            raise BagError(f'{where}: not every JointState fills {field_name} for all joints')
        return JointSeries(series.log_ns, series.stamp_ns,
                           {'acceleration': series.values[field_name]}, {field_name})
    if msgtype == JOINT_TRAJECTORY:
        return _trajectory_accels(items, joint_names, where)
    if msgtype in ('trajectory_msgs/msg/JointTrajectoryPoint', 'std_msgs/msg/Float64MultiArray'):
        attr = 'accelerations' if msgtype.endswith('Point') else 'data'
        out = np.empty((len(items), n))
        for k, (_, msg) in enumerate(items):
            data = getattr(msg, attr)
            if len(data) != n:
                raise BagError(f'{where}: {len(data)} accelerations for the {n} model joints')
            out[k] = data
        log = np.array([t for t, _ in items], dtype=np.int64)
        return JointSeries(log, np.zeros_like(log), {'acceleration': out})
    raise BagError(f'{where}: accelerations of type {msgtype} are not understood '
                   f'(use one of {", ".join(ACCEL_TYPES)})')


def _trajectory_accels(items, joint_names, where) -> JointSeries:
    """
    Take points[0].accelerations by joint name, as invdyn_node does.

    Model joints a message does not name get zero; names that are not model joints are
    ignored; a message naming no model joint at all is an error.
    """
    plans = JointMap(joint_names, cache_size=1 << 16)
    out = np.zeros((len(items), len(joint_names)))
    for k, (_, msg) in enumerate(items):
        if not msg.points:
            raise BagError(f'{where}: a JointTrajectory without points')
        names, data = msg.joint_names, msg.points[0].accelerations
        if len(data) != len(names):
            raise BagError(f'{where}: {len(data)} accelerations for {len(names)} joint names')
        plan = plans(names)
        if not plan.dst.size:
            raise BagError(f'{where}: joint names {list(names)} name no joint of the URDF '
                           f'(it has {list(joint_names)})')
        out[k, plan.dst] = np.asarray(data, dtype=float)[plan.src]
    log = np.fromiter((t for t, _ in items), dtype=np.int64, count=len(items))
    stamps = np.fromiter((stamp_ns(m.header) for _, m in items), dtype=np.int64,
                         count=len(items))
    return JointSeries(log, stamps, {'acceleration': out})


@dataclass
class WrenchSeries:
    """geometry_msgs/WrenchStamped messages as (N, 6) wrenches (m, f) and their frame names."""

    log_ns: np.ndarray
    stamp_ns: np.ndarray
    wrench: np.ndarray
    frames: list[str]


def wrench_series(items: Sequence[tuple[int, object]],
                  decode: Optional[Callable[[bytes], object]] = None) -> WrenchSeries:
    """
    Turn WrenchStamped messages into (m, f) rows: torque [N m] first, then force [N].

    Each msg is a decoded message or its CDR bytes (decoded in bulk, odd ones by `decode`).
    """
    count = len(items)
    out = np.empty((count, 6))
    stamps = np.zeros(count, dtype=np.int64)
    frames = [''] * count
    objects = [(k, m) for k, (_, m) in enumerate(items) if not _is_raw(m)]
    raw_rows = np.array([k for k, (_, m) in enumerate(items) if _is_raw(m)], dtype=np.intp)
    if raw_rows.size:
        st, w, fr, undecoded = fastcdr.decode_wrenches([items[k][1] for k in raw_rows])
        stamps[raw_rows], out[raw_rows] = st, w
        for r, k in enumerate(raw_rows):
            frames[k] = fr[r]
        objects += [(int(raw_rows[r]), decode(items[raw_rows[r]][1])) for r in undecoded]
    for k, msg in objects:
        w = msg.wrench
        out[k] = (w.torque.x, w.torque.y, w.torque.z, w.force.x, w.force.y, w.force.z)
        stamps[k] = stamp_ns(msg.header)
        frames[k] = msg.header.frame_id
    log = np.fromiter((t for t, _ in items), dtype=np.int64, count=count)
    return WrenchSeries(log, stamps, out, frames)


def joint_state_cdr(stamp: int, names: Sequence[str], position=(), velocity=(),
                    effort=(), frame_id: str = '') -> bytes:
    """Serialise one sensor_msgs/JointState (stamp [ns]) to ROS 2 CDR bytes."""
    store = ros2_typestore()
    types = store.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=stamp // 1_000_000_000,
                                                   nanosec=stamp % 1_000_000_000),
        frame_id=frame_id)
    msg = types[JOINT_STATE](header=header, name=list(names),
                             position=np.asarray(position, dtype=float),
                             velocity=np.asarray(velocity, dtype=float),
                             effort=np.asarray(effort, dtype=float))
    return bytes(store.serialize_cdr(msg, JOINT_STATE))


def joint_trajectory_cdr(stamp: int, names: Sequence[str], accelerations,
                         positions=(), velocities=()) -> bytes:
    """
    Serialise a one-point trajectory_msgs/JointTrajectory (stamp [ns]) to ROS 2 CDR bytes.

    This is how invdyn_node takes desired accelerations: points[0].accelerations by joint name.
    """
    store = ros2_typestore()
    types = store.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=stamp // 1_000_000_000,
                                                   nanosec=stamp % 1_000_000_000),
        frame_id='')
    point = types['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=np.asarray(positions, dtype=float), velocities=np.asarray(velocities, float),
        accelerations=np.asarray(accelerations, dtype=float), effort=np.zeros(0),
        time_from_start=types['builtin_interfaces/msg/Duration'](sec=0, nanosec=0))
    msg = types[JOINT_TRAJECTORY](header=header, joint_names=list(names), points=[point])
    return bytes(store.serialize_cdr(msg, JOINT_TRAJECTORY))


def joint_state_cdrs(stamps: np.ndarray, names: Sequence[str], effort: np.ndarray) -> list:
    """
    Serialise many sensor_msgs/JointState (stamps [ns] (N,), effort (N, n)) to CDR bytes.

    One message is serialised by rosbags and the others are copies with their stamp and efforts
    written in (the layout depends only on the names and array lengths): the same bytes as
    `joint_state_cdr` per message, at a fraction of the cost.
    """
    count, n = effort.shape
    template = joint_state_cdr(0, names, effort=np.zeros(n))
    data = fastcdr.joint_state_layout(template).arrays['effort'].offset  # its first double
    block = np.tile(np.frombuffer(template, dtype=np.uint8), (count, 1))
    stamps = np.asarray(stamps, dtype=np.int64)
    block[:, 4:8] = (stamps // 1_000_000_000).astype('<i4').view(np.uint8).reshape(count, 4)
    block[:, 8:12] = (stamps % 1_000_000_000).astype('<u4').view(np.uint8).reshape(count, 4)
    block[:, data:data + 8 * n] = np.ascontiguousarray(effort, dtype='<f8').view(
        np.uint8).reshape(count, 8 * n)
    return [row.tobytes() for row in block]
