# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
How well the data pin the unknowns: base parameters, condition number, what stays at the prior.

* The base parameters are the unknowns whose regressor columns are independent on random
  states within the joint limits (what joint torques can reveal at all, whatever the motion).
* The condition number is that of the fit data's base columns, each scaled to unit norm (so that
  units do not matter): above the limit some combination of base parameters is determined
  that many times worse than the best one, and the prior decides it.
* The data share of an estimate is the diagonal of the resolution matrix (∇²F)⁻¹ H at the
  solution: 1 when the data alone fix it, 0 when it sits at the prior.
"""
from __future__ import annotations

from typing import List, Optional, Tuple

from invdyn_ros.bag.identify.data import Samples
from invdyn_ros.core import identification as ident
import numpy as np

RANDOM_STATES = 50
"""At least this many random states for the base-parameter analysis, and 4 rows per unknown."""


def random_samples(limits, count: int, seed: int = 0) -> Samples:
    """Return ``count`` states: q uniform within the limits, v ~ N(0, 1), a ~ N(0, 3) (SI)."""
    rng = np.random.default_rng(seed)
    n = len(limits.lower)
    q = limits.lower + (limits.upper - limits.lower) * rng.random((count, n))
    v, a = rng.normal(0.0, 1.0, (count, n)), rng.normal(0.0, 3.0, (count, n))
    return Samples('random states', np.arange(count, dtype=float), q, v, a, np.zeros((count, n)))


def regressor_base(model, limits) -> List[int]:
    """Return the base columns of ``model.regressor`` (a fixed choice: the same every call)."""
    s = random_samples(limits, max(RANDOM_STATES, -(-40 * len(model.body_joints) // model.nq)))
    Y = model.regressor(s.q, s.v, s.a)
    return ident.independent_columns(Y.reshape(-1, Y.shape[-1]))


def structural_base(design, limits) -> List[int]:
    """Return the indices of the base unknowns (independent columns on random states)."""
    count = max(RANDOM_STATES, -(-4 * design.size // design.model.nq))
    A = design.rows(random_samples(limits, count))[0]
    return ident.independent_columns(A.reshape(-1, design.size))


def excitation_report(design, prob: ident.Problem, total: ident.Normal, x: np.ndarray,
                      gamma: Optional[float], base: List[int], limit: float,
                      left: float) -> Tuple[float, List[str], List[str]]:
    """Return (condition number, warnings, notes) on how well the fit data pin the unknowns."""
    warnings: List[str] = []
    notes: List[str] = []
    labels = design.labels
    unseen = design.size - len(base)
    if unseen:
        notes.append(f'{unseen} of the {design.size} unknowns are combinations of the others '
                     'in every joint torque (structurally unidentifiable): the prior decides '
                     'them, the torques do not depend on them')
    H = total.H[np.ix_(base, base)]
    cond = ident.condition_number(H)
    if not np.isfinite(cond) or cond > limit:
        weak = ident.weak_directions(H, limit) if np.isfinite(cond) else []
        names: List[str] = []
        for vec in weak:
            for k in np.argsort(-np.abs(vec))[:3]:
                if labels[base[k]] not in names:
                    names.append(labels[base[k]])
        zero = [labels[base[k]] for k in range(len(base)) if H[k, k] <= 0]
        warnings.append(
            f'condition number {cond:.4g} of the base regressor is above {limit:g}: the data do '
            f'not excite {len(weak) or "some"} combination(s) of parameters, which stay near '
            f'the prior; most involved: {", ".join((names + zero)[:12]) or "n/a"}')
    if gamma is not None and len(prob.blocks):
        share = ident.data_share(total, prob, x, gamma)
        at_prior = []
        for _, link, _, idx in design.blocks:
            if float(np.max(share[idx])) < left:
                at_prior.append(link)
        if at_prior:
            warnings.append('the data do not determine the inertial parameters of '
                            + ', '.join(at_prior) + ': left at the prior')
        inertial = np.concatenate(prob.blocks.tolist())
        low = int(np.sum(share[inertial] < left))
        notes.append(f'{low} of {inertial.size} inertial parameters are left at the prior '
                     f'(data share < {left:g}), structurally or for lack of excitation')
    return cond, warnings, notes
