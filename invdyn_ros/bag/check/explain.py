# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Sort a live node's answers into right ones and ones computed with another sample's inputs.

invdyn_node pairs a joint state with the latest acceleration and tip wrench it received. When
it falls behind, rclpy hands it a waiting joint state before a waiting acceleration (the
subscription made first goes first), and DDS may deliver two topics out of order, so some
answers are computed with the acceleration or wrench of a neighbouring sample: "mispaired",
right for the inputs of samples up to MAX_LAG earlier or later (a reliable topic repairs a lost
packet a few milliseconds late; a node starved of CPU falls tens of milliseconds behind on one
topic; a player starved of CPU catches up in a burst, in which one topic can run ahead of
another by more than the node's timeouts, since those count from arrival), or with a zero
acceleration or wrench (the node drops inputs older than its timeouts, 0.1 s). Anything else
that disagrees is "wrong": an exact match (1e-9) with the dynamics of some other sample's
inputs does not happen by chance.

τ is affine in the acceleration and in the wrench (τ(a, w) = τ(a, 0) + τ(0, w) − τ(0, 0)), so
every pairing of the window's accelerations with its wrenches is checked from one batch of
each, not from their product.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import os

from typing import Optional

from invdyn_ros.bag.bagio.align import match_equal
from invdyn_ros.bag.check.checker import check, CheckOptions
from invdyn_ros.bag.check.comparison import efforts
import numpy as np

MAX_LAG = 250
"""Samples an acceleration or wrench may be away from its joint state to count as mispaired."""


@dataclass
class Verdict:
    """Counts (and indices into the answered joint states) of right, mispaired, wrong answers."""

    answered: int
    states: int
    right: int
    mispaired: np.ndarray
    wrong: np.ndarray
    worst_wrong: float
    right_stamps: np.ndarray
    """Header stamps [ns] of the joint states answered right."""

    def line(self) -> str:
        """Return a one-line summary."""
        text = (f'{self.answered} of {self.states} joint states answered: {self.right} right, '
                f'{self.mispaired.size} mispaired (with the acceleration or wrench of another '
                f'sample, or a timed-out zero)')
        if self.wrong.size:
            text += f', {self.wrong.size} WRONG (worst {self.worst_wrong:.3e})'
        return text

    def failures(self, max_mispaired: float = 0.0) -> list[str]:
        """
        Return what makes this replay a failure (empty: it passes).

        A replay passes when every joint state was answered, none wrong, and at most the share
        ``max_mispaired`` (of the joint states) mispaired.
        """
        failures = []
        if self.answered < self.states:
            failures.append(f'{self.states - self.answered} joint states unanswered')
        if self.wrong.size:
            failures.append(f'{self.wrong.size} answered wrong')
        if self.mispaired.size > max_mispaired * self.states:
            failures.append(f'{self.mispaired.size} mispaired, more than '
                            f'{max_mispaired:.1%} of {self.states}')
        return failures


def _options(values: np.ndarray, k: int) -> np.ndarray:
    """Distinct rows of `values` within MAX_LAG of row k, and a zero row (a timed-out input)."""
    near = values[max(0, k - MAX_LAG):k + MAX_LAG + 1]
    return np.unique(np.vstack([near, np.zeros((1, values.shape[1]))]), axis=0)


def judge(bag: str | os.PathLike, answers_topic: str = '/feedforward_torques',
          answers_bag: Optional[str | os.PathLike] = None, tol: float = 1e-9) -> Verdict:
    """
    Judge the answers on `answers_topic` against the inputs in `bag` (paired by stamp).

    The answers are read from `answers_bag` when given (a recording of a replay of `bag`),
    else from `bag` itself. `tol` is relative to ``max(1, largest |torque|)``; N m | N.
    """
    if answers_bag is None:
        result = check(CheckOptions(str(bag), reference_topic=answers_topic, keep_samples=True))
        rows = np.flatnonzero(result.inputs['compared'])
        answers = result.reference
    else:
        result = check(CheckOptions(str(bag), compare=False, keep_samples=True))
        names = result.joint_names
        given = efforts(answers_bag, answers_topic, names)
        idx = match_equal(given.stamp_ns, result.all_stamps)
        rows = np.flatnonzero(idx >= 0)
        answers = given.effort[idx[rows]]
        result = replace(result, computed=result.all_computed[rows])
    inputs = result.inputs
    model, q, v, a, w = (inputs[k] for k in ('model', 'q', 'v', 'a', 'wrench'))
    scale = max(1.0, float(np.max(np.abs(answers)))) if answers.size else 1.0
    ok = np.max(np.abs(result.computed - answers), axis=1) <= tol * scale
    mispaired = np.zeros(rows.size, dtype=bool)
    limit = tol * scale
    for r in np.flatnonzero(~ok):
        k = rows[r]
        acc = _options(a, k)
        qk, vk = np.repeat(q[k][None], len(acc), axis=0), np.repeat(v[k][None], len(acc), axis=0)
        by_acc = model.inverse_dynamics(qk, vk, acc)                    # τ(a_i, 0)
        if w is None:
            err = np.abs(by_acc - answers[r])
        else:
            wrench = _options(w, k)
            zero = np.zeros_like(acc[:1])
            n_w = len(wrench)
            # τ(0, w_j) − τ(0, 0) − answer, then every (i, j) at once.
            by_w = model.inverse_dynamics(np.repeat(q[k][None], n_w, axis=0),
                                          np.repeat(v[k][None], n_w, axis=0),
                                          np.repeat(zero, n_w, axis=0), wrench)
            base = model.inverse_dynamics(q[k], v[k], zero[0])
            err = np.abs(by_acc[:, None, :] + (by_w - base - answers[r])[None, :, :])
        mispaired[r] = bool(np.any(np.max(err, axis=-1) <= limit))
    wrong = ~ok & ~mispaired
    worst = float(np.max(np.abs(result.computed - answers)[wrong])) if np.any(wrong) else 0.0
    return Verdict(answered=int(rows.size), states=int(len(result.all_stamps)),
                   right=int(np.sum(ok)), mispaired=np.flatnonzero(mispaired),
                   wrong=np.flatnonzero(wrong), worst_wrong=worst,
                   right_stamps=result.all_stamps[rows[ok]])
