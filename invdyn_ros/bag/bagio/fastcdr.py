# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Vectorised decoding of many CDR (little-endian) JointState and WrenchStamped messages at once.

A topic's messages nearly always share one layout (same joint names and frame id, same array
lengths), so after walking one message (:mod:`invdyn_ros.live.cdr`, which invdyn_node uses per
message) the numbers of all messages with equal length and equal structural bytes are read with
numpy in one go. Messages that differ are walked on their own; anything unusual (big-endian CDR,
a truncated buffer) returns None so that the caller decodes it with rosbags instead. Stamps are
integer nanoseconds.
"""
from __future__ import annotations

from typing import Callable, Iterator, Optional, Sequence

from invdyn_ros.live import cdr
import numpy as np

JOINT_FIELDS = cdr.JOINT_FIELDS


def _little_endian(walk: Callable, buf: bytes):
    try:
        found = walk(buf)
    except cdr.CdrError:
        return None
    return found if found.layout.order == '<' else None


def joint_state_layout(buf: bytes) -> Optional[cdr.JointStateLayout]:
    """Return the layout of one little-endian CDR JointState, or None (rosbags decodes it)."""
    return _little_endian(cdr.joint_state, buf)


def _spans(found) -> list:
    return [(start, end) for start, end, _ in found.layout.spans]


def _stamps(block: np.ndarray) -> np.ndarray:
    sec = block[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
    nsec = block[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
    return sec * 1_000_000_000 + nsec


def _groups(raws: Sequence[bytes], layout_of: Callable, spans_of: Callable,
            undecoded: list) -> Iterator[tuple]:
    """
    Yield (rows, block, layout) for messages that share one byte layout.

    Messages of one length whose encapsulation header and the byte spans ``spans_of(layout)``
    (string lengths, array counts) agree have their numbers at the same offsets, so a group is
    decoded with numpy in one go; rows whose layout cannot be read go to ``undecoded``.
    """
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=len(raws))
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        block = np.frombuffer(b''.join(raws[i] for i in rows), dtype=np.uint8)
        block = block.reshape(rows.size, int(length))
        while rows.size:
            layout = layout_of(raws[rows[0]])
            if layout is None:
                undecoded.append(int(rows[0]))
                rows, block = rows[1:], block[1:]
                continue
            same = np.ones(rows.size, dtype=bool)
            for start, end in spans_of(layout):
                same &= np.all(block[:, start:end] == block[0, start:end], axis=1)
            yield rows[same], block[same], layout
            rows, block = rows[~same], block[~same]


def decode_joint_states(raws: Sequence[bytes]) -> tuple[np.ndarray, list, np.ndarray]:
    """
    Decode JointState CDR messages.

    Returns (stamp_ns (N,), groups, undecoded): each group is (rows, names, {field: (M, k) or
    None}), rows being indices into `raws`; `undecoded` lists the rows left to rosbags.
    """
    stamps = np.zeros(len(raws), dtype=np.int64)
    groups = []
    undecoded = []
    for rows, mine, js in _groups(raws, joint_state_layout, _spans, undecoded):
        n = len(js.names)
        values = {field: (mine[:, a.offset:a.offset + 8 * a.count].copy().view('<f8')
                          if a.count == n else None) for field, a in js.arrays.items()}
        stamps[rows] = _stamps(mine)
        groups.append((rows, js.names, values))
    return stamps, groups, np.array(undecoded, dtype=np.intp)


def wrench_stamped_layout(buf: bytes) -> Optional[cdr.WrenchLayout]:
    """Return the layout of one little-endian CDR WrenchStamped, or None."""
    return _little_endian(cdr.wrench_stamped, buf)


def decode_wrenches(raws: Sequence[bytes]) -> tuple:
    """
    Decode WrenchStamped CDR messages into (stamp_ns (N,), (N, 6) as (m, f), frames, undecoded).

    Rows listed in `undecoded` are left as zeros for the caller to fill.
    """
    count = len(raws)
    stamps = np.zeros(count, dtype=np.int64)
    wrench = np.zeros((count, 6))
    frames = [''] * count
    undecoded = []
    for rows, mine, found in _groups(raws, wrench_stamped_layout, _spans, undecoded):
        fm = mine[:, found.offset:found.offset + 48].copy().view('<f8')
        wrench[rows] = np.concatenate([fm[:, 3:], fm[:, :3]], axis=1)
        stamps[rows] = _stamps(mine)
        for i in rows:
            frames[i] = found.frame_id
    return stamps, wrench, frames, np.array(undecoded, dtype=np.intp)
