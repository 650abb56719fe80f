# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Joint accelerations from sampled joint velocities on uneven time stamps.

Filter: a local quadratic least-squares fit of v(t) on the samples within +-h seconds of each
sample (a Savitzky-Golay filter that works in time instead of sample counts), whose slope at the
sample is the acceleration. At the ends of the record the window is cut to the data on one side
(it shrinks one-sided), so no sample is dropped and no value is extrapolated; where a gap leaves
fewer than `min_points` samples inside the window it grows to the nearest samples.

Error bound (noise-free v, every window inside +-h, h small against the signal's time scale, at
least 5 samples per h seconds, stamps jittered by up to +-20 % of their spacing):
    |a_est - a| <= 0.13 h^2 max|d3v/dt3| + 0.05 h^3 max|d4v/dt4|
for every sample, centred or cut at an edge. In the dense limit 0.13 becomes 0.1 (= 0.6/3!, the
factor of both the centred window and the worst cut one, [t, t + h]); sparse, uneven samples
raise it. Velocity noise of standard deviation s becomes ~1.2 s / (h sqrt(n_h)) in the middle
and ~12 s / (h sqrt(n_h)) at the very ends, n_h = samples per h seconds.
"""
from __future__ import annotations

import numpy as np

DEFAULT_HALF_WINDOW = 0.025
"""Half width h [s] of the fit window: 51 samples at 1 kHz, 26 at 500 Hz."""


def estimate_acceleration(t: np.ndarray, v: np.ndarray, half_window: float = DEFAULT_HALF_WINDOW,
                          min_points: int = 5) -> np.ndarray:
    """
    Return accelerations (N, n) [unit of v per second] from velocities `v` (N, n) at times t.

    `t` (N,) [s] must be non-decreasing (repeated stamps are allowed) with at least three
    distinct values; `half_window` h [s] > 0. Raises ValueError otherwise.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    squeeze = v.ndim == 1
    if squeeze:
        v = v[:, None]
    count = t.shape[0]
    if t.ndim != 1 or v.shape[0] != count:
        raise ValueError(f't {t.shape} and v {v.shape} must have the same number of samples')
    check_window(half_window)
    if count and np.any(np.diff(t) < 0.0):
        raise ValueError('time stamps must be non-decreasing')
    if np.unique(t).size < 3:
        raise ValueError(f'need samples at three distinct times at least, got {np.unique(t).size}')
    accel = local_fit(t, v, half_window, min_points)
    return accel[:, 0] if squeeze else accel


def check_window(half_window: float) -> None:
    """Raise ValueError unless the half window h [s] is > 0."""
    if not half_window > 0.0:
        raise ValueError(f'half_window must be > 0 s, got {half_window}')


def local_fit(t: np.ndarray, v: np.ndarray, half_window: float,
              min_points: int = 5) -> np.ndarray:
    """
    Return the fit's slopes (N, n) for sorted times t (N,) [s] and velocities v (N, n).

    The unchecked core of `estimate_acceleration` (the caller validates). Each sample's value
    depends only on the samples in its window, summed in the same order wherever the window
    sits, so a run over a slice of the record that holds a sample's window (plus `min_points`
    samples either side, room to grow) gives that sample bit for bit the whole record's value.
    """
    count = t.shape[0]
    lo, hi = _windows(t, half_window, max(3, min_points))
    # Offsets are scaled by h so that the 3x3 normal equations stay well conditioned.
    sums = np.zeros((5, count))
    rhs = np.zeros((3, count, v.shape[1]))
    for offset in range(int(np.max(hi - lo))):
        j = lo + offset
        inside = j < hi
        j = np.minimum(j, count - 1)
        w = inside.astype(float)
        u = np.where(inside, (t[j] - t) / half_window, 0.0)  # zero outside, like w
        u2 = u * u
        v_j = v[j]
        sums[0] += w
        sums[1] += u
        sums[2] += u2
        sums[3] += u2 * u
        sums[4] += u2 * u2
        rhs[0] += w[:, None] * v_j
        rhs[1] += u[:, None] * v_j
        rhs[2] += u2[:, None] * v_j
    normal = np.stack([np.stack([sums[r + c] for c in range(3)], axis=-1) for r in range(3)],
                      axis=-2)
    rhs = np.moveaxis(rhs, 0, 1)
    # Repeated stamps can leave a window with fewer than three distinct times: least squares
    # (minimum norm) then keeps those samples finite instead of failing the whole record.
    singular = np.abs(np.linalg.det(normal)) < 1e-12 * np.max(np.abs(normal), axis=(1, 2)) ** 3
    coeffs = np.empty((count, 3, v.shape[1]))
    coeffs[~singular] = np.linalg.solve(normal[~singular], rhs[~singular])
    if np.any(singular):
        coeffs[singular] = np.linalg.pinv(normal[singular]) @ rhs[singular]
    return coeffs[:, 1, :] / half_window


def _windows(t: np.ndarray, h: float, min_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Index ranges [lo, hi) of the samples within +-h of each sample, grown to min_points."""
    count = t.shape[0]
    lo = np.searchsorted(t, t - h, side='left')
    hi = np.searchsorted(t, t + h, side='right')
    min_points = min(min_points, count)
    for _ in range(min_points):
        short = (hi - lo) < min_points
        if not np.any(short):
            break
        # Grow towards the nearer of the two neighbours, so the window stays as tight as it can.
        left_gap = np.where(lo > 0, t - t[np.maximum(lo - 1, 0)], np.inf)
        right_gap = np.where(hi < count, t[np.minimum(hi, count - 1)] - t, np.inf)
        grow_left = short & (left_gap <= right_gap)
        grow_right = short & ~grow_left
        lo = np.where(grow_left, lo - 1, lo)
        hi = np.where(grow_right, hi + 1, hi)
    return lo, hi
