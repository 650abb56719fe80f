# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_identify: friction, armature, inertial or payload parameters from bags with measured effort.

The procedure (doc/identification.md): τ_measured = known + A x + noise, linear in the
unknowns x (:mod:`invdyn_ros.bag.identify.design`); rows weighted by 1/σ_j per joint (σ_j from
the start model's residual, then from a first fit); the delay of the measured effort behind the
joint states, and the Coulomb velocity_scale of each joint, by 1-D searches (a grid, refined by
golden section); then the regularised, physically consistent fit of
:mod:`invdyn_ros.core.identification` with its γ chosen by 5-fold cross-validation on contiguous
blocks (with ``skip_slow`` on the rows of each joint where it moves: near a velocity reversal
the Coulomb term switches within milliseconds, which the acceleration fit smears over its
window). Never imports rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Tuple

from invdyn_ros.bag.check.accel import DEFAULT_HALF_WINDOW
from invdyn_ros.bag.identify.checks import excitation_report, structural_base
from invdyn_ros.bag.identify.data import delayed_rows, hold_out, read_samples, Samples, window
from invdyn_ros.bag.identify.design import Design
from invdyn_ros.bag.identify.urdf_info import joint_limits
from invdyn_ros.core import identification as ident, inertial_params as ip
from invdyn_ros.errors import BagError, InvdynError
import numpy as np

TERMS = ('friction', 'armature', 'inertial', 'payload')
DEFAULT_TERMS = ('friction', 'inertial')
COND_LIMIT = 1000.0
"""Largest condition number of the column-normalised base regressor taken as well excited."""
MOVING_SPEED = (0.05, 0.01)
"""Speed [rad/s, m/s] above which a revolute (prismatic) joint counts as moving, or 2 % of its
URDF velocity limit when that is lower (a small gripper)."""
SATURATED = 0.10
"""Share of the samples that must be faster than 2 velocity_scale (tanh ≥ 0.96) for Coulomb and
viscous friction to be told apart."""
MOVING_SHARE = 0.05
"""Share of the fit samples a joint must move in EACH direction for its friction to be fitted."""
LEFT_AT_PRIOR = 0.05
"""Data share (resolution) below which every parameter of a link counts as left at the prior."""
FOLDS = 5
SCALE_GRID = np.geomspace(1e-4, 1.0, 17)
"""Candidate Coulomb velocity scales [rad/s | m/s]."""
SEARCH_GAMMA = 100.0
MAX_EFFORT_DELAY = 0.005
"""Largest |delay| [s] of the measured effort behind the joint states that the search tries.
An effort sample is the torque over the control period before its stamp (a ZOH drive), or a
filtered current: it lags the state it is stamped with by a fraction of a period or more."""
DELAY_GRID = 21
DELAY_GAMMA = min(ident.GAMMAS)
"""Prior weight of the delay search: the weakest cross-validation tries. A strong prior's misfit
(the scale search's SEARCH_GAMMA) would outweigh the few per cent a misaligned effort costs."""


@dataclass(frozen=True)
class IdentifyOptions:
    """What to identify, from which bags, and where to write the parameters file."""

    bags: Tuple[str, ...]
    urdf: str
    output: str
    base_link: Optional[str] = None
    tip_link: Optional[str] = None
    start: Optional[float] = None
    end: Optional[float] = None
    identify: Tuple[str, ...] = DEFAULT_TERMS
    validate: Tuple[str, ...] = ()
    validate_fraction: Optional[float] = None
    model_params: Optional[str] = None
    joint_states_topic: str = '/joint_states'
    accel_window: float = DEFAULT_HALF_WINDOW
    effort_delay: Optional[float] = 0.0
    """Delay [s] of the effort behind the joint states; None: estimated (MAX_EFFORT_DELAY)."""
    skip_slow: bool = False
    """Leave out each joint's rows near its slow samples (see ``_fitted_rows``)."""


@dataclass
class SetStats:
    """Per-joint RMS [N m | N] and correlation of model vs measured, before and after."""

    samples: int
    rms_before: np.ndarray
    rms_after: np.ndarray
    corr_before: np.ndarray
    corr_after: np.ndarray
    time: np.ndarray = field(repr=False)
    measured: np.ndarray = field(repr=False)
    before: np.ndarray = field(repr=False)
    after: np.ndarray = field(repr=False)


@dataclass
class IdentifyResult:
    """What invdyn_identify found; ``parameters`` has been written to ``output``."""

    joint_names: Tuple[str, ...]
    identified: Tuple[str, ...]
    parameters: object
    fit: SetStats
    validation: Optional[SetStats]
    condition_number: float
    output: str
    warnings: List[str]
    notes: List[str]
    gamma: Optional[float] = None
    payload: Optional[Tuple[float, np.ndarray, np.ndarray]] = None
    problems: List[str] = field(default_factory=list)
    effort_delay: float = 0.0


def _check(opts: IdentifyOptions) -> Tuple[str, ...]:
    terms = tuple(dict.fromkeys(opts.identify))
    unknown = [t for t in terms if t not in TERMS]
    if unknown or not terms:
        raise BagError(f'--identify {",".join(opts.identify)}: unknown {unknown or "(empty)"}; '
                       f'choose from {",".join(TERMS)}')
    if 'inertial' in terms and 'payload' in terms:
        raise BagError('--identify inertial,payload: a load on tip_link cannot be told apart from '
                       "the inertial of the tip link's body; identify one of them")
    if 'payload' in terms and not opts.tip_link:
        raise BagError('--identify payload needs --tip-link (the link the load is fixed to)')
    frac = opts.validate_fraction
    if frac is not None and not 0.0 < frac < 1.0:
        raise BagError(f'--validate-fraction must be in (0, 1), got {frac}')
    if frac is not None and opts.validate:
        raise BagError('give --validate or --validate-fraction, not both')
    out = Path(opts.output).resolve()
    for given in (opts.urdf, *opts.bags, *opts.validate):
        path = Path(given).resolve()
        if out == path or path in out.parents:
            raise BagError(f'-o {opts.output} would overwrite (or write into) the input {given}')
    if opts.start is not None and opts.end is not None and opts.end <= opts.start:
        raise BagError(f'--end {opts.end} must be after --start {opts.start}')
    delay = opts.effort_delay
    if delay is not None and not abs(delay) <= MAX_EFFORT_DELAY:
        raise BagError(f'--effort-delay must be within ±{MAX_EFFORT_DELAY:g} s, got {delay}')
    return terms


def _load(opts: IdentifyOptions):
    from invdyn_ros.core.model import RobotModel
    from invdyn_ros.description.parameters import ModelParameters
    from invdyn_ros.description.urdf import read_urdf_file
    try:
        xml = read_urdf_file(opts.urdf)
        model = RobotModel.from_urdf_string(xml, base_link=opts.base_link,
                                            tip_link=opts.tip_link)
    except InvdynError as err:
        raise BagError(f'--urdf {opts.urdf}: {err}') from None
    start = None
    if opts.model_params:
        try:
            start = ModelParameters.from_yaml(opts.model_params)
        except InvdynError as err:
            raise BagError(str(err)) from None
        where = f'--model-params {opts.model_params}'
        if start.robot != model.robot_name:
            raise BagError(f"{where}: robot '{start.robot}', but the URDF is "
                           f"'{model.robot_name}'")
        bad = sorted(set(start.joints) - set(model.joint_names))
        bad += sorted(set(start.links) - set(model.link_names))
        if bad:
            raise BagError(f'{where}: {", ".join(bad)} not in the model')
    if opts.tip_link and model.link_frame(opts.tip_link)[0] < 0:
        raise BagError(f'--tip-link {opts.tip_link} is fixed to the base: a load on it moves '
                       'no joint')
    return model, xml, start


def _read(opts: IdentifyOptions, names) -> Tuple[List[Samples], List[Samples], List[str]]:
    fit, val, problems = [], [], []
    for bag in opts.bags:
        samples, problem = read_samples(bag, names, opts.joint_states_topic, opts.accel_window)
        part = window(samples, opts.start, opts.end)
        if opts.validate_fraction:
            part, held = hold_out(part, opts.validate_fraction)
            val.append(held)
        fit.append(part)
        if problem:
            problems.append(f'bag {bag} is damaged; used the {len(samples)} joint states read '
                            f'before: {problem}')
    for bag in opts.validate:
        samples, problem = read_samples(bag, names, opts.joint_states_topic, opts.accel_window)
        val.append(samples)
        if problem:
            problems.append(f'validation bag {bag} is damaged: {problem}')
    return fit, val, problems


def _moving_speeds(model, limits) -> np.ndarray:
    """Per joint the speed [rad/s | m/s] above which it counts as moving (MOVING_SPEED)."""
    jtype = model.bodies.jtype
    out = np.empty(model.nq)
    for j, name in enumerate(model.joint_names):
        out[j] = MOVING_SPEED[int(jtype[model.body_joints.index(name)])]
        if name not in limits.missing:
            out[j] = min(out[j], 0.02 * float(limits.velocity[j]))
    return out


def _moving_joints(fit: Samples, model, limits) -> Tuple[List[int], List[str]]:
    """Joints that move both ways in ≥ MOVING_SHARE of the samples, and warnings for the rest."""
    moving, warnings = [], []
    speeds = _moving_speeds(model, limits)
    for j, name in enumerate(model.joint_names):
        speed = float(speeds[j])
        up = float(np.mean(fit.v[:, j] > speed))
        down = float(np.mean(fit.v[:, j] < -speed))
        if min(up, down) >= MOVING_SHARE:
            moving.append(j)
        else:
            warnings.append(f'joint {name!r} barely moves ({100 * up:.0f} % of the samples '
                            f'faster than {speed:g} forwards, {100 * down:.0f} % backwards; '
                            f'{100 * MOVING_SHARE:.0f} % each way needed): its friction and '
                            'armature are left at the prior')
    return moving, warnings


def _fitted_rows(parts: List[Samples], speeds: np.ndarray, half_window: float,
                 skip_slow: bool, margin: float) -> np.ndarray:
    """
    Return (N, n): whether joint j's row at a sample enters the fit.

    Every row does but those within ``margin`` [s] of the ends of its bag (where a delayed
    state would be extrapolated), and, with ``skip_slow``, those where the joint is slower
    than its moving speed at some sample within the acceleration fit's window
    (±``half_window``). When the motion answers the friction (a closed loop, a real drive),
    the Coulomb term switches within milliseconds at a reversal: the acceleration fit smears
    that step over its window, and a drive's stiction is least like the model there.
    """
    out = []
    for part in parts:
        fast = np.abs(part.v) > speeds if skip_slow else np.ones(part.v.shape, dtype=bool)
        # A sample is slow if any sample within the window is: the window's extremes by index.
        lo = np.searchsorted(part.t, part.t - half_window, side='left')
        hi = np.searchsorted(part.t, part.t + half_window, side='right')
        slow_before = np.vstack([np.zeros((1, fast.shape[1])),
                                 np.cumsum(~fast, axis=0)])
        keep = (slow_before[hi] - slow_before[lo]) == 0
        inner = (part.t >= part.t[0] + margin) & (part.t <= part.t[-1] - margin)
        out.append(keep & inner[:, None])
    return np.concatenate(out)


def _delayed_rows(parts: List[Samples], X: np.ndarray, delay: float) -> np.ndarray:
    """Return X (..., N, k) of the stacked ``parts``, each part's rows at t − delay."""
    out, offset = np.empty_like(X), 0
    for part in parts:
        n = len(part)
        out[..., offset:offset + n, :] = delayed_rows(part.t, X[..., offset:offset + n, :],
                                                      delay)
        offset += n
    return out


def _search_delay(parts: List[Samples], A, known, rows, sigma, K, center) -> float:
    """
    Return the effort delay [s] with which the model explains the effort best (grid, golden).

    The rows (smooth functions of the state) are shifted, not the effort: interpolating noisy
    effort samples would average their noise and favour half-sample shifts.
    """
    effort = np.concatenate([p.effort for p in parts])

    def value(delay: float) -> float:
        A_d = _delayed_rows(parts, A, delay)
        b = (effort - _delayed_rows(parts, known, delay)) * rows
        H = sum((A_d[j] * (rows[:, j, None] / sigma[j] ** 2)).T @ A_d[j]
                for j in range(A.shape[0]))
        g = sum(A_d[j].T @ (b[:, j] / sigma[j] ** 2) for j in range(A.shape[0]))
        d = float(np.sum(b * b / sigma ** 2))
        return 0.5 * d + _quadratic_value(H, g, K, center)[0]

    grid = np.linspace(-MAX_EFFORT_DELAY, MAX_EFFORT_DELAY, DELAY_GRID)
    k = int(np.argmin([value(x) for x in grid]))
    return _golden(value, grid[max(k - 1, 0)], grid[min(k + 1, DELAY_GRID - 1)], 10)


def _unsaturated(design: Design, fit: Samples) -> List[str]:
    """Warn where the speeds rarely pass the Coulomb transition: Coulomb ≈ viscous there."""
    out = []
    for j in design.friction:
        s = design.scales[j]
        share = float(np.mean(np.abs(fit.v[:, j]) > 2.0 * s))
        if share < SATURATED:
            out.append(f'joint {design.model.joint_names[j]!r}: only {100 * share:.0f} % of the '
                       f'samples are faster than 2 x velocity_scale ({2 * s:.3g}): its coulomb '
                       'and viscous friction are not told apart (their sum near the speeds seen '
                       'is)')
    return out


def _fold_normals(A, b, lengths, folds) -> List[List[ident.Normal]]:
    """Return per fold, per joint the unweighted normal equations (contiguous blocks per bag)."""
    n = A.shape[0]
    out = [[None] * n for _ in range(folds)]
    offset = 0
    spans: List[List[slice]] = [[] for _ in range(folds)]
    for length in lengths:
        edges = offset + np.linspace(0, length, folds + 1).astype(int)
        for f in range(folds):
            spans[f].append(slice(edges[f], edges[f + 1]))
        offset += length
    for f in range(folds):
        for j in range(n):
            parts = [ident.Normal.of(A[j, s], b[s, j]) for s in spans[f]]
            out[f][j] = sum(parts[1:], parts[0])
    return out


def _totals(per_fold: List[List[ident.Normal]]) -> List[ident.Normal]:
    """Return per joint the normal equations of every fold together."""
    return [sum((fold[j] for fold in per_fold[1:]), per_fold[0][j])
            for j in range(len(per_fold[0]))]


def _weighted(per_joint: List[ident.Normal], sigma: np.ndarray) -> ident.Normal:
    w = 1.0 / sigma ** 2
    return ident.Normal(sum(n.H * w[j] for j, n in enumerate(per_joint)),
                        sum(n.g * w[j] for j, n in enumerate(per_joint)),
                        float(sum(n.d * w[j] for j, n in enumerate(per_joint))),
                        sum(n.count for n in per_joint))


def _sigma(residual: np.ndarray, effort: np.ndarray,
           rows: Optional[np.ndarray] = None) -> np.ndarray:
    """Return per joint the residual's RMS over its fitted ``rows`` (all if it has none)."""
    if rows is not None:
        rows = rows | ~rows.any(axis=0)
        residual = residual * rows
    count = residual.shape[0] if rows is None else rows.sum(axis=0)
    rms = np.sqrt(np.sum(residual ** 2, axis=0) / np.maximum(count, 1))
    scale = np.sqrt(np.mean(effort ** 2, axis=0))
    return np.maximum(rms, np.maximum(1e-3 * scale, 1e-6 * max(float(scale.max()), 1e-6)))


def _problem(design: Design, total: ident.Normal, terms) -> ident.Problem:
    P = design.size
    prior = design.prior()
    x0, Q = prior.copy(), []
    blocks = [idx for _, _, _, idx in design.blocks]
    for _, link, _, idx in design.blocks:
        x0[idx] = ip.padded_prior(prior[idx])
        Q.append(ip.pseudo_inertia(x0[idx]))
    if design.payload is not None:
        idx = design.payload[2]
        # A vague "no load" prior: 1 % of the arm's moving mass in a 5 cm ball on the tip.
        m0 = max(1e-3, 1e-2 * design.model.total_mass)
        x0[idx] = ip.from_inertial(m0, np.zeros(3), 0.4 * m0 * 0.05 ** 2 * np.eye(3))
        Q.append(ip.pseudo_inertia(x0[idx]))
        blocks.append(idx)
    diag = np.diag(total.H)
    floor = 1e-9 * max(float(np.mean(diag)), 1e-300)
    in_block = np.zeros(P, dtype=bool)
    for idx in blocks:
        in_block[idx] = True
    ridge = np.where(in_block, 0.0, 1e-9 * np.maximum(diag, floor))
    bounded = design.bounded()
    if bounded.size:
        eps = 0.1 / np.sqrt(np.maximum(diag[bounded], floor))
        x0[bounded] = np.maximum(x0[bounded], eps)
    return ident.Problem(blocks=np.array(blocks).reshape(-1, 10), Q=np.array(Q).reshape(-1, 4, 4),
                         bounded=bounded, ridge=ridge, x_ref=prior, x0=x0)


def _quadratic_value(H, g, K, c) -> Tuple[float, np.ndarray]:
    x = ident.solve_quadratic(ident.Normal(H, g, 0.0, 0), K, c)
    dx = x - c
    return float(0.5 * x @ H @ x - g @ x + 0.5 * dx @ K @ dx), x


def _search_scales(design: Design, A, b, v, sigma, totals, K, center) -> None:
    """Choose each fitted joint's velocity_scale: grid, then golden section; two sweeps."""
    H = sum(t.H / sigma[j] ** 2 for j, t in enumerate(totals))
    g = sum(t.g / sigma[j] ** 2 for j, t in enumerate(totals))
    logs = np.log(SCALE_GRID)
    for sweep in range(2):
        for j, idx in design.friction.items():
            c = idx[0]
            Aj = A[j]
            bj = b[:, j]

            def place(row, gc):
                H[c, :], H[:, c] = row, row
                g[c] = gc
                return _quadratic_value(H, g, K, center)[0]

            def value(log_s):
                col = np.tanh(v[:, j] / np.exp(log_s))
                Aj[:, c] = col
                return place((col @ Aj) / sigma[j] ** 2, (col @ bj) / sigma[j] ** 2)

            if sweep == 0:
                # The grid's columns at once: one product instead of one per candidate.
                C = np.tanh(v[:, j, None] / SCALE_GRID)
                rows = (C.T @ Aj) / sigma[j] ** 2
                rows[:, c] = np.einsum('nk,nk->k', C, C) / sigma[j] ** 2
                gcs = (C.T @ bj) / sigma[j] ** 2
                k = int(np.argmin([place(rows[i], gcs[i]) for i in range(len(logs))]))
                lo, hi = logs[max(k - 1, 0)], logs[min(k + 1, len(logs) - 1)]
                best = _golden(value, lo, hi, 10)
            else:
                here = np.log(design.scales[j])
                best = _golden(value, here - 0.15, here + 0.15, 6)
            value(best)  # leaves A[j]'s Coulomb column, H and g at the chosen scale
            design.scales[j] = float(np.exp(best))


def _golden(f, lo: float, hi: float, iters: int = 12) -> float:
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iters):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    return c if fc < fd else d


def _stats(time, measured, before, after) -> SetStats:
    def corr(model):
        out = np.full(measured.shape[1], np.nan)
        for j in range(measured.shape[1]):
            if np.std(model[:, j]) > 0 and np.std(measured[:, j]) > 0:
                out[j] = np.corrcoef(model[:, j], measured[:, j])[0, 1]
        return out

    rms = [np.sqrt(np.mean((m - measured) ** 2, axis=0)) for m in (before, after)]
    return SetStats(int(measured.shape[0]), rms[0], rms[1], corr(before), corr(after), time,
                    measured, before, after)


def _timeline(parts: List[Samples]) -> np.ndarray:
    """Sample times with the bags placed one after the other [s] (for plots)."""
    out, offset = [], 0.0
    for p in parts:
        out.append(p.t - p.t[0] + offset)
        offset = out[-1][-1] + 1.0
    return np.concatenate(out)


def identify(opts: IdentifyOptions) -> IdentifyResult:
    """Run the identification ``opts`` describe and write the parameters file (BagError)."""
    with ident.one_blas_thread():
        return _identify(opts)


def _identify(opts: IdentifyOptions) -> IdentifyResult:
    terms = _check(opts)
    model, xml, start = _load(opts)
    limits = joint_limits(xml, model.joint_names)
    fit_parts, val_parts, problems = _read(opts, model.joint_names)
    fit = Samples.stack(fit_parts)
    warnings: List[str] = []
    notes: List[str] = []
    moving = list(range(model.nq))
    if 'friction' in terms or 'armature' in terms:
        moving, warnings = _moving_joints(fit, model, limits)
    design = Design(model, xml, start, 'inertial' in terms, 'payload' in terms,
                    moving if 'friction' in terms else [], moving if 'armature' in terms else [])
    if design.skipped:
        notes.append('bodies without mass in the URDF are not identified: '
                     + ', '.join(design.skipped))
    if design.size == 0:
        raise BagError('nothing to identify: every joint barely moves (see the warnings)\n'
                       + '\n'.join(warnings))
    A, known, before = design.rows(fit)
    lengths = [len(p) for p in fit_parts]
    speeds = _moving_speeds(model, limits)
    sigma = _sigma(fit.effort - before, fit.effort)
    effort = fit.effort
    b = effort - known
    per_fold = _fold_normals(A, b, lengths, FOLDS)
    totals = _totals(per_fold)
    prob = _problem(design, _weighted(totals, sigma), terms)
    has_blocks = len(prob.blocks) > 0
    K = ident.quadratic_prior(prob, SEARCH_GAMMA)
    delay = opts.effort_delay
    if delay is None:
        search_rows = _fitted_rows(fit_parts, speeds, opts.accel_window, opts.skip_slow,
                                   MAX_EFFORT_DELAY)
        delay = _search_delay(fit_parts, A, known, search_rows, sigma,
                              ident.quadratic_prior(prob, DELAY_GAMMA), prob.x0)
        notes.append(f'the effort lags the joint states by {delay * 1e3:.3g} ms (estimated '
                     f'within ±{MAX_EFFORT_DELAY * 1e3:g} ms)')
    if delay:
        fit_parts = [p.delayed(delay) for p in fit_parts]
        val_parts = [p.delayed(delay) for p in val_parts]
        fit = Samples.stack(fit_parts)
        A, known, before = design.rows(fit)
        b = effort - known
        per_fold = _fold_normals(A, b, lengths, FOLDS)   # the rows moved: their equations too
        totals = _totals(per_fold)
    rows = _fitted_rows(fit_parts, speeds, opts.accel_window, opts.skip_slow, abs(delay))
    if design.friction:
        # On every row: the reversals are what shows the width of the Coulomb transition.
        _search_scales(design, A, b, fit.v, sigma, totals, K, prob.x0)
    if opts.skip_slow:
        notes.append(f'{100 * (1.0 - float(np.mean(rows))):.0f} % of the joint rows left out '
                     f'of the fit (--skip-slow): within {opts.accel_window * 1e3:g} ms of the '
                     'joint slower than its moving speed, or at the ends of a bag')
    if design.friction or not rows.all():
        # The scale search rewrote A's Coulomb columns, or rows are left out: equations anew.
        A_fit, b_fit = (A, b) if rows.all() else (A * rows.T[:, :, None], b * rows)
        per_fold = _fold_normals(A_fit, b_fit, lengths, FOLDS)
        totals = _totals(per_fold)
    x_quad = ident.solve_quadratic(_weighted(totals, sigma), K, prob.x0)
    sigma = _sigma(b - (A @ x_quad).T, effort, rows)
    total = _weighted(totals, sigma)
    gamma = None
    if has_blocks:
        cv = ident.choose_gamma([_weighted(per_fold[f], sigma) for f in range(FOLDS)], prob)
        gamma = cv.chosen
        table = ', '.join(f'{g:g}: {m:.4g}' for g, m in zip(cv.gammas, cv.mean))
        notes.append(f'prior weight γ = {gamma:g} by {FOLDS}-fold cross-validation (held-out '
                     f'weighted MSE per γ: {table})')
    x = ident.solve(total, prob, gamma or 1.0)
    base = structural_base(design, limits)
    cond, more_warnings, more_notes = excitation_report(
        design, prob, total, x, gamma, base, COND_LIMIT, LEFT_AT_PRIOR)
    warnings += more_warnings + _unsaturated(design, fit)
    notes += more_notes
    params = design.parameters(x, source=opts.output)
    _write(params, opts.output)
    fit_stats = _stats(_timeline(fit_parts), effort, before, design.predict(A, known, x))
    val_stats = None
    if val_parts:
        val = Samples.stack(val_parts)
        A_v, known_v, before_v = design.rows(val)
        val_stats = _stats(_timeline(val_parts), val.effort, before_v,
                           design.predict(A_v, known_v, x))
    payload = None
    if design.payload is not None:
        payload = ip.to_inertial(x[design.payload[2]])
    return IdentifyResult(joint_names=model.joint_names, identified=terms, parameters=params,
                          fit=fit_stats, validation=val_stats, condition_number=cond,
                          output=opts.output, warnings=warnings, notes=notes, gamma=gamma,
                          payload=payload, problems=problems, effort_delay=delay)


def _write(params, path: str) -> None:
    from invdyn_ros.description.parameters import ModelParameters
    try:
        params.to_yaml(path)
    except OSError as err:
        raise BagError(f'-o {path}: {err}') from None
    # What the node and invdyn_check will read: refuse to leave a file they would refuse.
    ModelParameters.from_yaml(path)
