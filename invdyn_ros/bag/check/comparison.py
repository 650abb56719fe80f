# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compare the efforts of two JointState topics (possibly in two bags) message by message.

Messages are paired by equal header stamps; the node copies the joint state's stamp into its
answer, so a replay's answers pair with the recorded ones. Efforts in N m | N.
"""
from __future__ import annotations

from dataclasses import dataclass
import os

from invdyn_ros.bag.bagio import msgs
from invdyn_ros.bag.bagio.align import match_equal
from invdyn_ros.bag.bagio.bags import BagReader
from invdyn_ros.errors import BagError
import numpy as np


@dataclass
class EffortSeries:
    """Header stamps [ns] (N,), joint names, efforts (N, n) of one JointState topic."""

    stamp_ns: np.ndarray
    joint_names: tuple
    effort: np.ndarray


@dataclass
class Comparison:
    """How two effort topics agree on the stamps they share."""

    matched: int
    only_a: int
    only_b: int
    max_abs: np.ndarray
    rms: np.ndarray

    def line(self) -> str:
        """Return a one-line summary."""
        worst = float(np.max(self.max_abs)) if self.max_abs.size else float('nan')
        return (f'{self.matched} paired messages ({self.only_a} / {self.only_b} without a '
                f'partner), max |difference| {worst:.3e}, '
                f'rms {float(np.sqrt(np.mean(self.rms ** 2))) if self.rms.size else 0:.3e}')


def efforts(bag: str | os.PathLike, topic: str, joint_names=None) -> EffortSeries:
    """Read the efforts of `topic` (all messages must name the same joints if none given)."""
    with BagReader(bag) as reader:
        if topic not in reader.topics:
            raise BagError(f'bag {reader.path}: no topic {topic} ({reader.describe()})')
        items = [(t, raw) for _, t, raw in reader.messages([topic])]
        decode = (lambda raw: reader.deserialize(raw, topic))
        if reader.kind == 'rosbag1':
            items = [(t, decode(raw)) for t, raw in items]
        if joint_names is None:
            if not items:
                raise BagError(f'bag {reader.path}: no message on {topic}')
            first = items[0][1]
            first = first if hasattr(first, 'name') else decode(first)
            joint_names = tuple(first.name)
        series = msgs.joint_series(items, joint_names, f'bag {reader.path} {topic}',
                                   fields=('effort',), decode=decode)
    if series.values['effort'] is None:
        raise BagError(f'bag {bag} {topic}: not every message has an effort per joint')
    return EffortSeries(series.stamp_ns, tuple(joint_names), series.values['effort'])


def compare(a: EffortSeries, b: EffortSeries) -> Comparison:
    """Pair `b`'s messages with `a`'s by stamp and measure ``|a - b|`` per joint."""
    if set(a.joint_names) != set(b.joint_names):
        raise BagError(f'joint names differ: {list(a.joint_names)} vs {list(b.joint_names)}')
    order = [b.joint_names.index(n) for n in a.joint_names]
    idx = match_equal(b.stamp_ns, a.stamp_ns)
    hit = idx >= 0
    diff = a.effort[hit] - b.effort[idx[hit]][:, order]
    n = len(a.joint_names)
    return Comparison(
        matched=int(hit.sum()), only_a=int((~hit).sum()), only_b=int(len(b.stamp_ns) - hit.sum()),
        max_abs=np.max(np.abs(diff), axis=0) if diff.size else np.zeros(n),
        rms=np.sqrt(np.mean(diff ** 2, axis=0)) if diff.size else np.zeros(n))
