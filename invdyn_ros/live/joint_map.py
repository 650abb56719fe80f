# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Name→index plans: where each model joint sits in a message's name list, cached per list.

The node (joint states, desired accelerations) and the bag readers (joint series, trajectory
accelerations) match messages to the model by joint name through one :class:`JointMap`; each
caller decides what a missing or repeated name means (a refusal, a BagError).
"""
from __future__ import annotations

from typing import Dict, NamedTuple, Optional, Sequence, Tuple

import numpy as np

CACHE_SIZE = 32
"""Distinct name lists remembered per map; beyond it the cache starts over (bounds memory)."""
LISTED = 10
"""Names of an untrusted list quoted in a message at most (a message may carry thousands)."""


class Plan(NamedTuple):
    """How one name list maps onto the model's joints."""

    take: Optional[np.ndarray]
    """For each model joint, its index in the list; None when a model joint is missing."""
    missing: Tuple[str, ...]
    """Model joints the list does not name, in model order."""
    duplicate: Optional[str]
    """The first name the list repeats, or None."""
    dst: np.ndarray
    """Model indices of the model joints the list names (a partial list's targets) ..."""
    src: np.ndarray
    """... and their indices in the list."""


def listed(names: Sequence[str]) -> str:
    """Return the first LISTED names of an untrusted list, comma-separated ('…' if more)."""
    shown = ', '.join(str(n) for n in names[:LISTED])
    return shown + ', …' if len(names) > LISTED else shown


def plan(joints: Sequence[str], names: Sequence[str]) -> Plan:
    """Return the plan of ``names`` (a message's list) onto ``joints`` (the model's, in order)."""
    where: Dict[str, int] = {}
    duplicate = None
    for i, name in enumerate(names):
        if name in where and duplicate is None:
            duplicate = name
        where[name] = i  # a repeated name: its last position, as a dict built from it would
    missing = tuple(j for j in joints if j not in where)
    named = [(k, where[j]) for k, j in enumerate(joints) if j in where]
    dst = np.array([k for k, _ in named], dtype=np.intp)
    src = np.array([i for _, i in named], dtype=np.intp)
    return Plan(None if missing else src, missing, duplicate, dst, src)


class JointMap:
    """Plans onto one joint list, cached per distinct name list (bounded by CACHE_SIZE)."""

    def __init__(self, joints: Sequence[str], cache_size: int = CACHE_SIZE) -> None:
        self.joints = tuple(joints)
        self.index = {name: k for k, name in enumerate(self.joints)}
        self._cache: Dict[Tuple[str, ...], Plan] = {}
        self._size = cache_size

    def __call__(self, names: Sequence[str]) -> Plan:
        """Return the (cached) plan of ``names``."""
        key = tuple(names)
        found = self._cache.get(key)
        if found is None:
            if len(self._cache) >= self._size:
                self._cache.clear()
            found = self._cache[key] = plan(self.joints, key)
        return found
