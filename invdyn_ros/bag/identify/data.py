# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Joint states with measured effort from bags, for invdyn_identify: arrays, windows, hold-outs.

Accelerations are estimated from the velocities exactly as invdyn_check does (the local
quadratic fit of :mod:`invdyn_ros.bag.check.accel` over the whole bag, on header stamps when every
message has one, else on receive times). Times are seconds from the bag's first joint state.
"""
from __future__ import annotations

from dataclasses import dataclass
import gc
from typing import Optional, Sequence

from invdyn_ros.bag.bagio import align, msgs
from invdyn_ros.bag.bagio.bags import BagReader
from invdyn_ros.bag.check.accel import DEFAULT_HALF_WINDOW, estimate_acceleration
from invdyn_ros.errors import BagError
import numpy as np


@dataclass
class Samples:
    """Joint-state samples in model joint order: t (N,) [s], q, v, a, effort (N, n) in SI."""

    bag: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    effort: np.ndarray

    def __len__(self) -> int:
        """Return the number of samples."""
        return int(self.t.shape[0])

    def take(self, mask: np.ndarray) -> 'Samples':
        """Return the samples where ``mask`` (N,) is true."""
        return Samples(self.bag, self.t[mask], self.q[mask], self.v[mask], self.a[mask],
                       self.effort[mask])

    def delayed(self, delay: float) -> 'Samples':
        """
        Return these samples with each effort paired with the state ``delay`` [s] before it.

        The states (q, v, a) are interpolated linearly at t − delay (:func:`delayed_rows`);
        the effort samples, their noise untouched, and the stamps stay.
        """
        return Samples(self.bag, self.t, delayed_rows(self.t, self.q, delay),
                       delayed_rows(self.t, self.v, delay), delayed_rows(self.t, self.a, delay),
                       self.effort)

    @staticmethod
    def stack(parts: Sequence['Samples']) -> 'Samples':
        """Return the samples of several bags one after the other (times kept per bag)."""
        fields = ('t', 'q', 'v', 'a', 'effort')
        cat = [np.concatenate([getattr(p, f) for p in parts]) for f in fields]
        return Samples(', '.join(p.bag for p in parts), *cat)


def delayed_rows(t: np.ndarray, X: np.ndarray, delay: float) -> np.ndarray:
    """
    Return X (..., N, k), rows along axis −2 at times ``t`` (N,) [s], interpolated at t − delay.

    Linear between the neighbouring samples, held at the ends (nothing extrapolated); of
    repeated stamps the later sample is taken.
    """
    n = t.shape[0]
    at = np.clip(t - delay, t[0], t[-1])
    hi = np.clip(np.searchsorted(t, at, side='right'), 1, n - 1)
    span = t[hi] - t[hi - 1]
    w = np.where(span > 0, (at - t[hi - 1]) / np.where(span > 0, span, 1.0), 0.0)
    lo_rows, hi_rows = X[..., hi - 1, :], X[..., hi, :]
    out: np.ndarray = lo_rows + w[:, None] * (hi_rows - lo_rows)
    return out


def read_samples(path: str, joint_names: Sequence[str], topic: str = '/joint_states',
                 accel_window: float = DEFAULT_HALF_WINDOW) -> tuple[Samples, Optional[str]]:
    """
    Return the joint states of one bag, sorted by time, and the bag's damage (None if sound).

    Raise BagError naming the bag and topic when the topic is missing or not JointState, when
    the joint names do not match, or when positions, velocities or efforts are not complete.
    """
    with BagReader(path) as reader:
        where = f'bag {reader.path} {topic}'
        meta = reader.topics.get(topic)
        if meta is None or not meta.count:
            raise BagError(f'bag {reader.path}: no messages on {topic} ({reader.describe()})'
                           + (f'; {reader.problem}' if reader.problem else ''))
        if meta.msgtype != msgs.JOINT_STATE:
            raise BagError(f'{where}: carries {meta.msgtype}, not {msgs.JOINT_STATE}')
        raw = reader.kind != 'rosbag1'
        items = []
        enabled = gc.isenabled()
        gc.disable()  # many small objects without cycles: the collector would only slow this
        try:
            for _, stamp, data in reader.messages([topic]):
                items.append((stamp, data if raw else reader.deserialize(data, topic)))
        finally:
            if enabled:
                gc.enable()
        js = msgs.joint_series(items, joint_names, where,
                               decode=lambda data: reader.deserialize(data, topic))
        problem = reader.problem
    q, v, effort = (js.values[f] for f in ('position', 'velocity', 'effort'))
    if effort is None:
        raise BagError(f'{where}: {len(js)} joint states, but not all carry an effort for every '
                       'joint: identification needs the measured joint torques in effort')
    if q is None or v is None:
        raise BagError(f'{where}: {len(js)} joint states, but not all carry positions and '
                       'velocities for every joint')
    for name, values in (('position', q), ('velocity', v), ('effort', effort)):
        if not np.all(np.isfinite(values)):
            rows = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
            raise BagError(f'{where}: {name} is NaN or inf in {rows.size} joint states (first: '
                           f'message {rows[0]})')
    stamps = js.stamp_ns if align.stamps_usable(js.stamp_ns) else js.log_ns
    order = np.argsort(stamps, kind='stable')
    t = (stamps[order] - stamps[order[0]]) * 1e-9
    try:
        a = estimate_acceleration(t, v[order], accel_window)
    except ValueError as err:
        raise BagError(f'{where}: cannot estimate accelerations from {len(t)} joint states: '
                       f'{err}') from None
    return Samples(str(path), t, q[order], v[order], a, effort[order]), problem


def window(samples: Samples, start: Optional[float], end: Optional[float]) -> Samples:
    """Return the samples with start ≤ t ≤ end [s] (None: open); BagError if none is left."""
    mask = np.ones(len(samples), dtype=bool)
    if start is not None:
        mask &= samples.t >= start
    if end is not None:
        mask &= samples.t <= end
    if np.count_nonzero(mask) < 2:
        span = f'{samples.t[-1]:.3f} s' if len(samples) else 'no samples'
        raise BagError(f'bag {samples.bag}: the window --start {start} --end {end} holds '
                       f'{np.count_nonzero(mask)} joint states (the bag spans {span})')
    return samples.take(mask)


def hold_out(samples: Samples, fraction: float) -> tuple[Samples, Samples]:
    """Split a window into (fit, validation): the validation is its last ``fraction`` in time."""
    t0, t1 = samples.t[0], samples.t[-1]
    cut = t1 - fraction * (t1 - t0)
    late = samples.t > cut
    if np.count_nonzero(late) < 2 or np.count_nonzero(~late) < 2:
        raise BagError(f'bag {samples.bag}: --validate-fraction {fraction} leaves too few joint '
                       'states on one side')
    return samples.take(~late), samples.take(late)
