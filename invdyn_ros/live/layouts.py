# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What a message's layout means for invdyn_node's configuration, decided once per layout (no rclpy).

Each input topic's message layout is walked once (:mod:`invdyn_ros.live.cdr`, every length
checked) and cached per configuration (``Config.js_layouts``, ``acc_layouts``,
``wrench_layouts``) together with what follows from it: the joint-name plan, or the refusal the
layout earns (a repeated or missing name, arrays of the wrong length, an unknown frame), with
the keys of doc/node.md's refusal table; malformed bytes are refused as ``malformed``. The torque
path (:mod:`invdyn_ros.live.torque_path`) then reads a message of a known layout without walking
it again. :class:`JointStateEntry` also locates the measured ``effort`` (the observer's input).
"""
from __future__ import annotations

from typing import Callable, cast, final, NamedTuple, Optional, Sequence, Tuple, TypeVar, Union

from invdyn_ros.live import cdr, inputs
from invdyn_ros.live.feedforward import Config
from invdyn_ros.live.joint_map import listed
import numpy as np

_L = TypeVar('_L')


@final  # never subclassed: ``type(entry) is Refusal`` tells mypy the other branch's type
class Refusal(NamedTuple):
    """Why a message is refused: a counter ``key`` and a human ``detail``."""

    key: str
    detail: str


class JointStateEntry(NamedTuple):
    """A JointState layout and what the configuration makes of it."""

    layout: cdr.Layout
    names: Tuple[str, ...]
    refusal: Optional[Refusal]
    take: Optional[np.ndarray]
    """For each model joint, its index in ``names``."""
    position: cdr.Array
    velocity: cdr.Array
    effort: cdr.Array
    # Partial messages: a message lacking model joints outside ``joints`` (take None).
    dst: np.ndarray = np.zeros(0, np.intp)
    src: np.ndarray = np.zeros(0, np.intp)
    """Model indices of the joints the message names, and their indices in ``names``."""
    fill: np.ndarray = np.zeros(0, np.intp)
    """Model joints it lacks, taken from the values held (joint_state_hold)."""
    record: np.ndarray = np.zeros(0, np.intp)
    record_src: np.ndarray = np.zeros(0, np.intp)
    """Model joints outside ``joints`` it names (held for later messages), their indices."""
    answer: bool = True
    """False: it names no output joint, so it only updates the held values."""


class AccelEntry(NamedTuple):
    """A JointTrajectory layout: its model joints and where points[0].accelerations are."""

    layout: cdr.Layout
    names: Tuple[str, ...]
    refusal: Optional[Refusal]
    dst: np.ndarray
    src: np.ndarray
    values: Optional[cdr.Array]
    scratch: np.ndarray
    trajectory: Optional[cdr.TrajectoryLayout] = None
    """Several points: the layout of each point's numbers (a trajectory)."""


class WrenchEntry(NamedTuple):
    """A WrenchStamped layout: its frame (None: the tip) or the frame's refusal."""

    layout: cdr.Layout
    frame: Optional[str]
    refusal: Optional[Refusal]
    offset: int


def _walked(buf: bytes, walk: Callable[[bytes], _L]) -> Union[_L, Refusal]:
    """Return ``walk(buf)`` (a cdr layout walk), or the Refusal of malformed bytes."""
    try:
        return walk(buf)
    except cdr.CdrError as err:
        return Refusal('malformed', str(err))


def joint_state_entry(cfg: Config, buf: bytes) -> Union[JointStateEntry, Refusal]:
    """Return the (cached) entry of a JointState's layout, or the Refusal of malformed bytes."""
    entry: Optional[JointStateEntry] = cfg.js_layouts.find(buf)
    if entry is not None:
        return entry
    js = _walked(buf, cdr.joint_state)
    if isinstance(js, Refusal):
        return js
    plan = cfg.names(js.names)
    pos, vel, eff = (js.arrays[f] for f in cdr.JOINT_FIELDS)
    n = len(js.names)
    refusal = None
    # Model joints outside `joints` may be missing (held from other messages); outputs not.
    outputs = set(cfg.joints)
    lacking = [j for j in plan.missing if j in outputs]
    answer = not inputs.held_only(plan.missing, cfg.joints) or not plan.src.size
    if plan.duplicate is not None:
        refusal = Refusal('duplicate_name', f"name '{plan.duplicate[:100]}' repeats")
    elif lacking and answer:
        refusal = Refusal('missing_joint',
                          f'model joint(s) {listed(lacking)} missing from name')
    elif pos.count != n or vel.count not in (0, n):
        refusal = Refusal('length_mismatch', f'{n} names, {pos.count} positions, '
                                             f'{vel.count} velocities')
    index = cfg.index
    fill = np.array([index[j] for j in plan.missing], dtype=np.intp)
    extra = np.array([k not in cfg.out_index for k in plan.dst], dtype=bool)
    return cast(JointStateEntry, cfg.js_layouts.add(JointStateEntry(
        js.layout, js.names, refusal, plan.take, pos, vel, eff, plan.dst, plan.src, fill,
        plan.dst[extra], plan.src[extra], answer)))


def accel_entry(cfg: Config, buf: bytes) -> Union[AccelEntry, Refusal]:
    """Return the (cached) entry of a JointTrajectory's layout, or the Refusal of bad bytes."""
    entry: Optional[AccelEntry] = cfg.acc_layouts.find(buf)
    if entry is not None:
        return entry
    tr = _walked(buf, cdr.joint_trajectory)
    if isinstance(tr, Refusal):
        return tr
    names, values = tr.names, tr.accelerations
    plan = cfg.names(names)
    refusal: Optional[Refusal] = None
    # A trajectory has checks of its own first; the name checks below are shared.
    rejected = inputs.layout_refusal(tr) if tr.points > 1 else None
    if rejected is not None:
        refusal = Refusal(*rejected)
    elif values is None:
        refusal = Refusal('malformed', 'no points')
    elif values.count != len(names) and tr.points == 1:
        refusal = Refusal('malformed', f'points[0].accelerations has {values.count} values '
                                       f'for {len(names)} joint_names')
    elif plan.duplicate is not None:
        refusal = Refusal('malformed', f"joint_names: '{plan.duplicate[:100]}' repeats")
    elif not plan.dst.size:
        refusal = Refusal('malformed', f'joint_names [{listed(names)}] name no model joint')
    return cast(AccelEntry, cfg.acc_layouts.add(AccelEntry(
        tr.layout, names, refusal, plan.dst, plan.src, values, np.zeros(plan.src.size),
        tr if tr.points > 1 else None)))


def wrench_entry(cfg: Config, buf: bytes) -> Union[WrenchEntry, Refusal]:
    """Return the (cached) entry of a WrenchStamped's layout, or the Refusal of bad bytes."""
    entry: Optional[WrenchEntry] = cfg.wrench_layouts.find(buf)
    if entry is not None:
        return entry
    wl = _walked(buf, cdr.wrench_stamped)
    if isinstance(wl, Refusal):
        return wl
    frame: Optional[str] = wl.frame_id
    refusal = None
    if frame in ('', cfg.model.tip_link):
        frame = None
    elif frame not in cfg.frames:
        refusal = Refusal('unknown_frame', f"frame_id '{frame}' is not a link of the model")
    return cast(WrenchEntry, cfg.wrench_layouts.add(WrenchEntry(wl.layout, frame, refusal,
                                                                wl.offset)))


def nonfinite_joints(names: Sequence[str], take: np.ndarray, q: np.ndarray, v: np.ndarray) -> str:
    """Name the model joints whose position or velocity is NaN/inf (for the warning)."""
    bad = [names[take[k]] for k in range(len(take))
           if not (np.isfinite(q[k]) and np.isfinite(v[k]))]
    if not bad:
        return 'positions and velocities are finite, a value computed from them is not'
    return f'position/velocity of {listed(bad)} are NaN or inf'
