# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Desired trajectories sampled as ros2_controllers' JointTrajectoryController samples them.

A trajectory is a JointTrajectory's points for m joints: times t_k [s] from its start (the
header stamp), and positions [rad | m], velocities [rad/s | m/s] and accelerations
[rad/s² | m/s²], each given in every point or in none. Between two points the spline follows
what is given: positions only → linear (velocity Δp/T, acceleration 0); positions and
velocities → cubic Hermite; all three → quintic; without positions, velocities and
accelerations are each interpolated linearly (accelerations only: linear accelerations;
velocities only: the slope of the linear velocity). Before the first point the first point
holds (its missing derivatives zero); after the last point the last position holds with zero
velocity and acceleration; from ``timeout`` past the last point the trajectory is stale.

Coefficients are computed once per trajectory, so sampling is a search and a Horner sum. The
node samples one stamp at a time, the bag check whole arrays of stamps; both use this module.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

MAX_POINTS = 10_000
"""Longest trajectory accepted [points]: more is a planner bug or a flood, not a motion."""
NS = 1_000_000_000


class Rejection(NamedTuple):
    """Why points do not form a trajectory: a refusal ``key`` and a human ``detail``."""

    key: str
    detail: str


class Sample(NamedTuple):
    """The desired state at one or more stamps: arrays (m,) or (N, m); None where not given."""

    q: Optional[np.ndarray]
    v: Optional[np.ndarray]
    a: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Points of one JointTrajectory, with per-segment polynomial coefficients."""

    start_ns: int
    """When time_from_start = 0 [ns, the joint states' clock]."""
    t: np.ndarray
    """(K,) time of each point from the start [s], strictly increasing."""
    positions: Optional[np.ndarray]
    velocities: Optional[np.ndarray]
    accelerations: Optional[np.ndarray]
    rule: str
    """'linear', 'cubic', 'quintic' (from positions) or 'derivatives' (no positions)."""
    coeffs: np.ndarray
    """(K-1, 6, m): position polynomial in the time since the segment's start, lowest first; for
    'derivatives' rows 0-1 are the velocity's line and rows 2-3 the acceleration's."""

    @property
    def end_ns(self) -> int:
        """Return the stamp [ns] of the last point."""
        return self.start_ns + int(round(float(self.t[-1]) * NS))

    @property
    def has_state(self) -> bool:
        """Whether positions and velocities can be sampled (feedforward_state 'desired')."""
        return self.positions is not None and (self.velocities is not None
                                               or self.rule == 'linear')

    def stale(self, stamp_ns: Union[int, np.ndarray], timeout: float) -> Union[bool, np.ndarray]:
        """Whether the trajectory is stale at ``stamp_ns``: ``timeout`` [s] past its last point."""
        return np.asarray(stamp_ns) > self.end_ns + int(round(timeout * NS))

    def sample(self, stamp_ns: Union[int, np.ndarray]) -> Sample:
        """Return the desired state at ``stamp_ns`` (an int, or an (N,) array of stamps) [ns]."""
        tau = (np.asarray(stamp_ns, dtype=np.int64) - self.start_ns) / NS
        return _evaluate(self, tau)


def build(start_ns: int, times: Sequence[float], positions: Optional[np.ndarray],
          velocities: Optional[np.ndarray],
          accelerations: Optional[np.ndarray]) -> Union[Trajectory, Rejection]:
    """
    Return the trajectory of K points (times [s] from ``start_ns``), or why it is refused.

    Each of ``positions``, ``velocities`` and ``accelerations`` is None (given in no point) or a
    (K, m) array. Refused: no point or more than :data:`MAX_POINTS`, times that do not
    increase, arrays of different shapes, and NaN or inf anywhere.
    """
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    k = t.size
    if k == 0:
        return Rejection('malformed', 'no points')
    if k > MAX_POINTS:
        return Rejection('too_many_points', f'{k} points, more than {MAX_POINTS}')
    given = [(n, x) for n, x in (('positions', positions), ('velocities', velocities),
                                 ('accelerations', accelerations)) if x is not None]
    if not given:
        return Rejection('malformed', 'points carry no positions, velocities or accelerations')
    shape = np.shape(given[0][1])
    for name, x in given:
        if np.shape(x) != shape or len(shape) != 2 or shape[0] != k:
            return Rejection('ragged', f'{name} has shape {np.shape(x)}, expected ({k}, m) '
                                       'like the other fields of every point')
    if not np.all(np.isfinite(t)) or not all(np.all(np.isfinite(x)) for _, x in given):
        return Rejection('nonfinite', 'a time, position, velocity or acceleration is NaN or inf')
    if k > 1 and not np.all(np.diff(t) > 0.0):
        first = int(np.flatnonzero(np.diff(t) <= 0.0)[0]) + 1
        return Rejection('not_increasing', f'points[{first}].time_from_start {t[first]:g} s '
                                           f'does not follow {t[first - 1]:g} s')
    p, v, a = (None if x is None else np.ascontiguousarray(x, dtype=np.float64)
               for x in (positions, velocities, accelerations))
    rule, coeffs = _coefficients(t, p, v, a, shape[1])
    return Trajectory(start_ns=int(start_ns), t=t, positions=p, velocities=v, accelerations=a,
                      rule=rule, coeffs=coeffs)


def _coefficients(t: np.ndarray, p: Optional[np.ndarray], v: Optional[np.ndarray],
                  a: Optional[np.ndarray], m: int) -> tuple[str, np.ndarray]:
    c = np.zeros((max(t.size - 1, 0), 6, m))
    if t.size < 2:
        return ('linear' if p is not None and v is None else
                'cubic' if p is not None and a is None else
                'quintic' if p is not None else 'derivatives'), c
    T = np.diff(t)[:, None]
    if p is None:
        if v is not None:
            c[:, 0], c[:, 1] = v[:-1], np.diff(v, axis=0) / T
        if a is not None:
            c[:, 2], c[:, 3] = a[:-1], np.diff(a, axis=0) / T
        elif v is not None:
            c[:, 2] = c[:, 1]
        return 'derivatives', c
    dp = np.diff(p, axis=0)
    c[:, 0] = p[:-1]
    if v is None:
        c[:, 1] = dp / T
        return 'linear', c
    v0, v1 = v[:-1], v[1:]
    c[:, 1] = v0
    if a is None:
        c[:, 2] = (3.0 * dp - (2.0 * v0 + v1) * T) / T ** 2
        c[:, 3] = (-2.0 * dp + (v0 + v1) * T) / T ** 3
        return 'cubic', c
    a0, a1 = a[:-1], a[1:]
    # The quintic matching p, v, a at both ends of the segment (solved for c3..c5).
    c[:, 2] = 0.5 * a0
    c[:, 3] = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T ** 2) / (2 * T ** 3)
    c[:, 4] = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T ** 2) \
        / (2 * T ** 4)
    c[:, 5] = (12.0 * dp - 6.0 * (v1 + v0) * T - (a0 - a1) * T ** 2) / (2 * T ** 5)
    return 'quintic', c


def _first(traj: Trajectory, shape: Tuple[int, ...]) -> Sample:
    """Return the first point, held (before the start, or a one-point trajectory)."""
    zero = np.zeros(shape)
    q = None if traj.positions is None else np.broadcast_to(traj.positions[0], shape).copy()
    v: Optional[np.ndarray] = zero.copy() if traj.velocities is None else np.broadcast_to(
        traj.velocities[0], shape).copy()
    if traj.positions is None and traj.velocities is None:
        v = None
    a = zero.copy() if traj.accelerations is None else np.broadcast_to(traj.accelerations[0],
                                                                       shape).copy()
    return Sample(q, v, a)


def _evaluate(traj: Trajectory, tau: np.ndarray) -> Sample:
    m = traj.coeffs.shape[2] if traj.t.size > 1 else _width(traj)
    shape = tau.shape + (m,)
    out = _first(traj, shape)
    if traj.t.size < 2:
        return out
    q, v, a = out
    inside = (tau >= traj.t[0]) & (tau < traj.t[-1])
    after = tau >= traj.t[-1]
    seg = np.clip(np.searchsorted(traj.t, tau, side='right') - 1, 0, traj.t.size - 2)
    dt = (tau - traj.t[seg])[..., None]
    c = traj.coeffs[seg]  # (..., 6, m)
    if traj.rule == 'derivatives':
        lin_v = c[..., 0, :] + c[..., 1, :] * dt
        lin_a = c[..., 2, :] + c[..., 3, :] * dt
        if v is not None:
            v = np.where(inside[..., None], lin_v, np.where(after[..., None], 0.0, v))
        a = np.where(inside[..., None], lin_a, np.where(after[..., None], 0.0, a))
        return Sample(None, v, a)
    pos = ((((c[..., 5, :] * dt + c[..., 4, :]) * dt + c[..., 3, :]) * dt + c[..., 2, :]) * dt
           + c[..., 1, :]) * dt + c[..., 0, :]
    vel = (((5.0 * c[..., 5, :] * dt + 4.0 * c[..., 4, :]) * dt + 3.0 * c[..., 3, :]) * dt
           + 2.0 * c[..., 2, :]) * dt + c[..., 1, :]
    acc = ((20.0 * c[..., 5, :] * dt + 12.0 * c[..., 4, :]) * dt + 6.0 * c[..., 3, :]) * dt \
        + 2.0 * c[..., 2, :]
    # A rule from positions: positions, hence q and v of the held first point, are given.
    assert traj.positions is not None and q is not None and v is not None
    last = np.broadcast_to(traj.positions[-1], shape)
    ins, aft = inside[..., None], after[..., None]
    q = np.where(ins, pos, np.where(aft, last, q))
    v = np.where(ins, vel, np.where(aft, 0.0, v))
    a = np.where(ins, acc, np.where(aft, 0.0, a))
    return Sample(q, v, a)


def _width(traj: Trajectory) -> int:
    for x in (traj.positions, traj.velocities, traj.accelerations):
        if x is not None:
            return int(x.shape[1])
    return 0
