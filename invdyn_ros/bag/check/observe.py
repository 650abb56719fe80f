# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check --observer: the node's momentum observer run over a bag's joint states.

The observer is :class:`invdyn_ros.live.observer.MomentumObserver` (what invdyn_node runs), fed
every joint state in bag order — the order a subscriber receives them — with its measured
position, velocity and effort (τ_m), on the check's clock: the header stamp, or the log time
when the topic's stamps are unset. Its rules are the node's: the first sample, a stamp going
back or a gap longer than ``reset_after`` starts it over (that sample has no r). One observer
lives for the whole pass, so chunks continue where the last one stopped: the answer is that of
one pass over the bag, whatever ``--chunk``. A joint state whose measured values are not finite
is skipped (counted) and leaves the observer as it was, as the node refuses it for the observer
only. Collisions are :class:`~invdyn_ros.live.observer.CollisionMonitor`'s onsets (|r| above
the threshold, released below 0.8 of it).

r [N m | N] estimates the external joint torque τ_ext filtered by K/(s + K); gain K [1/s].
"""
from __future__ import annotations

from typing import Any, Optional, Sequence

from invdyn_ros.bag.bagio import msgs
from invdyn_ros.errors import BagError, StateError
from invdyn_ros.live.observer import CollisionMonitor, MomentumObserver, RESET_AFTER
import numpy as np

TOPIC = '/external_torques'
"""The output bag's topic of r (sensor_msgs/JointState, effort = r), the node's topic name."""
DEFAULT_GAIN = 40.0
"""K [1/s] without --observer-gain: settles in about 3/K = 75 ms, through 1 kHz noise."""


def values(text: str) -> tuple:
    """Parse a command-line value: one number, or comma-separated numbers (one per joint)."""
    try:
        parts = tuple(float(x) for x in text.split(','))
    except ValueError:
        raise ValueError(f'{text!r} is not a number or comma-separated numbers') from None
    return parts[0] if len(parts) == 1 else parts


class Observation:
    """The observer, the collision monitor and r's statistics over one pass."""

    def __init__(self, model: Any, gain: Any, thresholds: Any,
                 reset_after: float = RESET_AFTER, keep: bool = False) -> None:
        """Set up for ``model``; raise BagError naming a bad gain or threshold."""
        self.names = tuple(model.joint_names)
        n = len(self.names)
        try:
            self.observer = MomentumObserver(model, gain, reset_after)
        except StateError as err:
            raise BagError(f'--observer-gain: {err}') from None
        try:
            self.monitor = CollisionMonitor(self.names, thresholds)
        except StateError as err:
            raise BagError(f'--collision-threshold: {err}') from None
        self.count = 0
        self.skipped = 0
        self.squares = np.zeros(n)
        self.peak = np.zeros(n)
        self.peak_time = np.full(n, np.nan)
        self.crossings: list = []
        self.shown: list = []
        self.kept: Optional[list] = [] if keep else None

    def chunk(self, clock: np.ndarray, time: np.ndarray, q: np.ndarray, v: np.ndarray,
              effort: np.ndarray, first: int, stride: int) -> np.ndarray:
        """
        Observe joint states (clock [ns], time [s] of the report's axis, measured q, v, effort).

        Return r (N, n), NaN rows where the observer (re)starts or skipped a sample. ``first``
        is the chunk's first joint-state index and ``stride`` the plot's decimation.
        """
        count, n = q.shape
        r = np.full((count, n), np.nan)
        update, onset = self.observer.update, self.monitor.update
        good = np.isfinite(q).all(axis=1) & np.isfinite(v).all(axis=1) \
            & np.isfinite(effort).all(axis=1)
        for k in range(count):
            if not good[k]:
                self.skipped += 1
                continue
            row = update(int(clock[k]), q[k], v[k], effort[k])
            for c in onset(int(clock[k]), row):
                self.crossings.append((float(time[k]), int(clock[k]), c.joint, c.value))
            if row is not None:
                r[k] = row
        ok = ~np.isnan(r[:, 0])
        if ok.any():
            mag = np.abs(r[ok])
            self.count += int(ok.sum())
            self.squares += np.sum(mag * mag, axis=0)
            top = np.argmax(mag, axis=0)
            better = mag[top, np.arange(n)] > self.peak
            self.peak = np.where(better, mag[top, np.arange(n)], self.peak)
            self.peak_time = np.where(better, time[ok][top], self.peak_time)
        show = np.flatnonzero((first + np.arange(count)) % stride == 0)
        self.shown.append((time[show], r[show]))
        if self.kept is not None:
            self.kept.append(r)
        return r

    def output(self, out: Any, stamp: np.ndarray, log: np.ndarray, r: np.ndarray) -> None:
        """Queue /external_torques (effort = r, the joint states' stamps) on the output bag."""
        ok = np.flatnonzero(~np.isnan(r).any(axis=1))
        out.external(log[ok], msgs.joint_state_cdrs(stamp[ok], self.names, r[ok]))

    # -- the answer ----------------------------------------------------------------------------
    def report(self) -> dict:
        """Return the JSON ``observer`` object (per-joint lists in model joint order)."""
        def clean(x: Sequence[float]) -> list:
            return [float(v) if np.isfinite(v) else None for v in x]
        n = len(self.names)
        rms = np.sqrt(self.squares / self.count) if self.count else np.full(n, np.nan)
        return {
            'gain': self.observer.gain.tolist(),
            'collision_threshold': self.monitor.thresholds.tolist(),
            'reset_after': self.observer.reset_after,
            'samples': self.count, 'restarts': self.observer.restarts, 'skipped': self.skipped,
            'rms': clean(rms), 'peak': clean(self.peak if self.count else rms),
            'peak_time': clean(self.peak_time),
            'crossings': [{'time': t, 'stamp_ns': s, 'joint': self.names[j], 'value': val}
                          for t, s, j, val in self.crossings],
        }

    def plotted(self) -> dict:
        """Return the decimated r for --plot: observer_time (M,) [s], observer_r (M, n)."""
        t, r = (np.concatenate(x) for x in zip(*self.shown))
        return {'observer_time': t, 'observer_r': r}


def table(report: dict) -> list:
    """Return the text report's lines of a JSON ``observer`` object (``names`` from the report)."""
    obs = report['observer']
    names = report['joint_names']
    width = max(8, *(len(n) for n in names))
    gains = set(obs['gain'])
    gain = f'{obs["gain"][0]:g}' if len(gains) == 1 else 'per joint ' + ', '.join(
        f'{g:g}' for g in obs['gain'])
    lines = [f'observer: external torque r (momentum observer, K = {gain} 1/s) over '
             f'{obs["samples"]} joint states, {obs["restarts"]} restarts, {obs["skipped"]} '
             'skipped (not finite)',
             f'{"joint":<{width}}  {"rms_r":>11}  {"peak_r":>11}  {"peak_time":>10}  '
             f'{"threshold":>9}  {"crossings":>9}']
    counts = dict.fromkeys(names, 0)
    for c in obs['crossings']:
        counts[c['joint']] += 1

    def num(x: Optional[float], fmt: str, w: int) -> str:
        return f'{x:{w}{fmt}}' if x is not None else f'{"n/a":>{w}}'
    for j, name in enumerate(names):
        thr = obs['collision_threshold'][j]
        lines.append(f'{name:<{width}}  {num(obs["rms"][j], ".3e", 11)}  '
                     f'{num(obs["peak"][j], ".3e", 11)}  {num(obs["peak_time"][j], ".4f", 10)}  '
                     f'{(f"{thr:9.3g}" if thr else "      off")}  {counts[name]:>9}')
    for c in obs['crossings']:
        lines.append(f'  collision: {c["joint"]} at t = {c["time"]:.4f} s, r = '
                     f'{c["value"]:.4g} (stamp {c["stamp_ns"]} ns)')
    return lines
