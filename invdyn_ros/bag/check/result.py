# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The result of one offline check: its statistics, and on request the per-sample torques."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from invdyn_ros.bag.check.stats import Summary
import numpy as np


@dataclass(frozen=True)
class CheckResult:
    """
    What one check found; torques in N m (revolute joints) or N (prismatic ones).

    `summary` always holds the statistics of the compared samples. The per-sample arrays
    (`time` [s], `computed`, `reference` on the compared samples; the `all_*` arrays and
    `inputs` on every joint state) are None unless the check was run with keep_samples=True:
    a long bag is summarised chunk by chunk and its samples are not kept.
    """

    bag: str
    joint_names: tuple
    time: Optional[np.ndarray]
    computed: Optional[np.ndarray]
    reference: Optional[np.ndarray]
    reference_source: str
    acceleration_source: str
    robot: str
    problem: Optional[str] = None
    notes: tuple = ()
    warnings: tuple = ()
    """What the loader ignored or replaced in the robot description (URDFWarning texts)."""
    all_stamps: Optional[np.ndarray] = None
    all_log: Optional[np.ndarray] = None
    all_computed: Optional[np.ndarray] = None
    inputs: dict[str, Any] = field(default_factory=dict)
    """Per joint state (all of them): model, q, v, a, wrench (or None), compared (mask)."""
    summary: Optional[Summary] = None
    start_ns: int = 0
    """Log (receive) time of the bag's first message [ns since the epoch]."""
    shown: Optional[dict[str, np.ndarray]] = None
    """Every k-th compared sample for plots: time (M,) [s], computed, reference (M, n)."""
    model_parameters: Optional[str] = None
    """The model-parameters file applied (--model-params), or None."""
    window: Optional[tuple] = None
    """(first, last) compared sample time [s from the first joint state]: what was checked."""
    extra: dict[str, Any] = field(default_factory=dict)
    """JSON report keys of the optional parts of the check (feedforward state, trajectories)."""

    @property
    def samples(self) -> int:
        """Return the number of compared samples."""
        if self.summary is not None:
            return self.summary.count
        return int(self.computed.shape[0])
