# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Per-joint error statistics gathered chunk by chunk, in memory that does not grow with the bag.

Computed c and reference r torques [N m | N] arrive in chunks of samples. Each chunk's means,
centred sums of squares and co-moment are computed in two passes over the chunk and merged into
the running totals with the pairwise update of Chan, Golub and LeVeque (1979), which stays
accurate when the means are large against the spread (a gravity torque that hardly varies);
sums of squared errors and references are plain sums. Chunked and whole-record statistics then
differ by round-off only (relative 1e-15, far inside the 1e-12 the check promises).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Summary:
    """Running statistics of compared samples: count, times [s], and per-joint moments."""

    count: int
    mean_c: np.ndarray
    mean_r: np.ndarray
    m2_c: np.ndarray
    m2_r: np.ndarray
    co_cr: np.ndarray
    sq_err: np.ndarray
    sq_ref: np.ndarray
    max_abs_err: np.ndarray
    span_c: np.ndarray
    span_r: np.ndarray
    t_min: float = np.inf
    t_max: float = -np.inf

    @classmethod
    def empty(cls, joints: int) -> 'Summary':
        """Return the statistics of no samples for `joints` joints."""
        zero = np.zeros(joints)
        lo_hi = np.tile([[np.inf], [-np.inf]], (1, joints))
        return cls(0, zero.copy(), zero.copy(), zero.copy(), zero.copy(), zero.copy(),
                   zero.copy(), zero.copy(), zero.copy(), lo_hi.copy(), lo_hi.copy())

    @classmethod
    def of(cls, time: np.ndarray, computed: np.ndarray, reference: np.ndarray) -> 'Summary':
        """Return the statistics of one chunk: times (N,) [s], torques (N, n)."""
        count = int(computed.shape[0])
        if not count:
            return cls.empty(computed.shape[1])
        mean_c, mean_r = computed.mean(axis=0), reference.mean(axis=0)
        dc, dr = computed - mean_c, reference - mean_r
        err = computed - reference
        return cls(count, mean_c, mean_r, np.sum(dc * dc, axis=0), np.sum(dr * dr, axis=0),
                   np.sum(dc * dr, axis=0), np.sum(err * err, axis=0),
                   np.sum(reference * reference, axis=0), np.max(np.abs(err), axis=0),
                   np.stack([computed.min(axis=0), computed.max(axis=0)]),
                   np.stack([reference.min(axis=0), reference.max(axis=0)]),
                   float(time.min()), float(time.max()))

    def merge(self, other: 'Summary') -> 'Summary':
        """Return the statistics of both sample sets (neither is changed)."""
        if not other.count:
            return self
        if not self.count:
            return other
        n_a, n_b = self.count, other.count
        n = n_a + n_b
        d_c, d_r = other.mean_c - self.mean_c, other.mean_r - self.mean_r
        w = n_a * n_b / n
        return Summary(
            n, self.mean_c + d_c * (n_b / n), self.mean_r + d_r * (n_b / n),
            self.m2_c + other.m2_c + d_c * d_c * w, self.m2_r + other.m2_r + d_r * d_r * w,
            self.co_cr + other.co_cr + d_c * d_r * w, self.sq_err + other.sq_err,
            self.sq_ref + other.sq_ref, np.maximum(self.max_abs_err, other.max_abs_err),
            _spans(self.span_c, other.span_c), _spans(self.span_r, other.span_r),
            min(self.t_min, other.t_min), max(self.t_max, other.t_max))

    @property
    def duration(self) -> float:
        """Return the time span [s] of the samples (0 without samples)."""
        return self.t_max - self.t_min if self.count else 0.0

    def statistics(self) -> dict[str, np.ndarray]:
        """Per-joint RMS and max abs error, correlation and reference RMS, in joint order."""
        n = max(self.count, 1)
        # Pearson r needs both signals to vary; a constant one (max == min, exactly) has none.
        varies = (self.span_c[1] > self.span_c[0]) & (self.span_r[1] > self.span_r[0])
        corr = np.full(self.mean_c.shape, np.nan)
        if self.count > 1:
            ok = varies & (self.m2_c > 0) & (self.m2_r > 0)
            corr[ok] = np.clip(self.co_cr[ok] / np.sqrt(self.m2_c[ok] * self.m2_r[ok]), -1, 1)
        return {'rms_error': np.sqrt(self.sq_err / n), 'max_abs_error': self.max_abs_err.copy(),
                'correlation': corr, 'reference_rms': np.sqrt(self.sq_ref / n)}


def _spans(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the (min, max) rows (2, n) covering both."""
    return np.stack([np.minimum(a[0], b[0]), np.maximum(a[1], b[1])])
