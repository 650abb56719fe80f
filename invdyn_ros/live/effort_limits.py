# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The published τ against each joint's URDF ``<limit effort>``: counted per joint, or saturated.

``effort_limits: warn`` counts, per joint, the answers whose |τ_j| exceeds the joint's limit
(the node reports the counts in /diagnostics and warns at most once a second); ``clamp`` also
saturates the published τ_j at ±limit; ``off`` does neither. Joints without a limit (none or 0
in the URDF) are never counted. The compiled joint-state path counts into the same array.
"""
from __future__ import annotations

from typing import Optional, Tuple, TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from invdyn_ros.core.model import RobotModel

MODES = ('off', 'warn', 'clamp')
"""effort_limits' values."""


class EffortLimits:
    """One configuration's limits [N m | N] (model joint order) and its per-joint counts."""

    def __init__(self, limit: np.ndarray, clamp: bool) -> None:
        self.limit = np.ascontiguousarray(limit, dtype=float)
        self.clamp = clamp
        self.exceeded = np.zeros(self.limit.size, np.int64)
        """Answers whose |τ_j| exceeded limit_j, per joint (written by either path)."""

    @classmethod
    def of(cls, model: RobotModel, mode: str) -> Optional[EffortLimits]:
        """Return the limits ``mode`` asks for on ``model``, or None (off, or no limits)."""
        if mode == 'off' or not np.isfinite(model.effort_limits).any():
            return None
        return cls(model.effort_limits, mode == 'clamp')

    def apply(self, tau: np.ndarray) -> None:
        """Count the joints of ``tau`` (model order) over their limit; clamp: saturate them."""
        over = np.abs(tau) > self.limit
        if over.any():
            self.exceeded += over
            if self.clamp:
                np.clip(tau, -self.limit, self.limit, out=tau)

    def counts(self, names: Tuple[str, ...]) -> Tuple[Tuple[str, int], ...]:
        """Return (joint, count) of the joints that exceeded their limit, in model order."""
        return tuple((name, int(c)) for name, c in zip(names, self.exceeded) if c)


__all__ = ['EffortLimits', 'MODES']
