# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The result of one offline check: computed and reference torques, and the inputs used."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np


@dataclass(frozen=True)
class CheckResult:
    """Computed and reference torques [N m | N] on the samples that have both."""

    bag: str
    joint_names: tuple
    time: np.ndarray
    computed: np.ndarray
    reference: np.ndarray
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

    @property
    def samples(self) -> int:
        """Return the number of compared samples."""
        return int(self.computed.shape[0])
