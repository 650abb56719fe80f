# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The answers in bags/arm7_trajectory (tools/trajectory_bag.py makes it), judged by stamp.

Every answer must equal the bag's /reference_torques of its own stamp (Pinocchio at the
closed-form state there): the node samples the trajectory it holds at each joint state's stamp.
"""
from dataclasses import dataclass
import math

from invdyn_ros.bag.bagio import match_equal
from invdyn_ros.bag.check import efforts
import numpy as np

NAME = 'arm7_trajectory'
"""The bag's folder under bags/."""
NODE_ARGS = ['--ros-args', '-p', 'feedforward_state:=desired']
"""invdyn_node's arguments, when the bag was recorded and when it is replayed."""


@dataclass(frozen=True)
class StampVerdict:
    """Answers paired with the reference of their own stamp: right, or not (mispaired)."""

    states: int
    answered: int
    right: int
    mispaired: int
    worst: float

    def line(self) -> str:
        """Return a one-line summary."""
        return (f'{self.answered} of {self.states} joint states answered: {self.right} right, '
                f'{self.mispaired} mispaired (not the reference of their own stamp; worst '
                f'{self.worst:.3e})')


def stamp_verdict(bag, answers_bag=None, tol: float = 1e-9) -> StampVerdict:
    """Compare /feedforward_torques (of ``answers_bag`` or ``bag``) with /reference_torques."""
    ref = efforts(bag, '/reference_torques')
    ans = efforts(answers_bag or bag, '/feedforward_torques', ref.joint_names)
    idx = match_equal(ans.stamp_ns, ref.stamp_ns)
    rows = np.flatnonzero(idx >= 0)
    diff = np.abs(ans.effort[idx[rows]] - ref.effort[rows])
    scale = max(1.0, float(np.max(np.abs(ref.effort)))) if rows.size else 1.0
    bad = np.max(diff, axis=1) > tol * scale if rows.size else np.zeros(0, bool)
    return StampVerdict(states=int(ref.stamp_ns.size), answered=int(rows.size),
                        right=int(np.sum(~bad)), mispaired=int(np.sum(bad)),
                        worst=float(diff.max()) if rows.size else math.nan)
