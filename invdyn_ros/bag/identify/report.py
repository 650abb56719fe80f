# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""What invdyn_identify tells: a per-joint before/after table, one JSON object, a PNG."""
from __future__ import annotations

import json
from typing import Optional

from invdyn_ros.bag import extras
from invdyn_ros.bag.identify.fit import IdentifyResult, SetStats
import numpy as np


def _clean(values) -> list:
    return [None if not np.isfinite(x) else float(x) for x in values]


def _set_json(stats: Optional[SetStats]) -> Optional[dict]:
    if stats is None:
        return None
    return {'samples': stats.samples, 'rms_before': _clean(stats.rms_before),
            'rms_after': _clean(stats.rms_after)}


def to_json(result: IdentifyResult) -> dict:
    """Return the JSON report (per-joint lists follow ``joint_names``)."""
    cond = result.condition_number
    return {'joint_names': list(result.joint_names), 'identified': list(result.identified),
            'fit': _set_json(result.fit), 'validation': _set_json(result.validation),
            'condition_number': float(cond) if np.isfinite(cond) else None,
            'output': result.output, 'effort_delay': result.effort_delay}


def json_text(result: IdentifyResult) -> str:
    """Return the JSON report on one line."""
    return json.dumps(to_json(result))


def _corr(x: float) -> str:
    return f'{x:8.3f}' if np.isfinite(x) else f'{"n/a":>8}'


def _table(title: str, names, stats: SetStats) -> list:
    width = max(8, *(len(n) for n in names))
    lines = [f'{title}: {stats.samples} samples',
             f'  {"joint":<{width}}  {"rms_before":>10}  {"rms_after":>10}  {"ratio":>6}  '
             f'{"corr_before":>11}  {"corr_after":>10}']
    for j, name in enumerate(names):
        before, after = stats.rms_before[j], stats.rms_after[j]
        ratio = after / before if before > 0 else float('nan')
        lines.append(f'  {name:<{width}}  {before:10.4g}  {after:10.4g}  {ratio:6.3f}  '
                     f'{_corr(stats.corr_before[j]):>11}  {_corr(stats.corr_after[j]):>10}')
    ratios = stats.rms_after / np.where(stats.rms_before > 0, stats.rms_before, np.nan)
    lines.append(f'  {"mean":<{width}}  {np.mean(stats.rms_before):10.4g}  '
                 f'{np.mean(stats.rms_after):10.4g}  {np.nanmean(ratios):6.3f}'
                 '  (RMS of measured − model, N m / N)')
    return lines


def table(result: IdentifyResult) -> str:
    """Return the human-readable report: parameters written, tables, warnings and notes."""
    p = result.parameters
    lines = [f'invdyn_identify: {", ".join(result.identified)} of robot {p.robot!r} '
             f'-> {result.output}']
    for name, joint in p.joints.items():
        f = joint.friction
        lines.append(f'  {name}: coulomb {f.coulomb:.4g}, viscous {f.viscous:.4g}, offset '
                     f'{f.offset:.4g}, velocity_scale {f.velocity_scale:.3g}, armature '
                     f'{joint.armature:.4g}')
    for name, link in p.links.items():
        lines.append(f'  {name}: mass {link.mass:.4g} kg, com '
                     f'[{", ".join(f"{c:.4g}" for c in link.com)}] m, inertia '
                     f'[{", ".join(f"{c:.4g}" for c in link.inertia)}] kg m²')
    if result.payload is not None:
        m, c, I_com = result.payload
        lines.append(f'  payload on the tip link: mass {m:.4g} kg, com '
                     f'[{", ".join(f"{x:.4g}" for x in c)}] m (tip_link frame), inertia about it '
                     f'[{", ".join(f"{x:.4g}" for x in (I_com[0, 0], I_com[0, 1], I_com[0, 2]))}'
                     f', {", ".join(f"{x:.4g}" for x in (I_com[1, 1], I_com[1, 2], I_com[2, 2]))}'
                     '] kg m²')
    lines += _table('fit', result.joint_names, result.fit)
    if result.validation is not None:
        lines += _table('validation', result.joint_names, result.validation)
    lines.append(f'condition number of the base regressor: {result.condition_number:.4g}')
    lines += [f'  note: {n}' for n in result.notes]
    lines += [f'WARNING: {w}' for w in result.warnings + result.problems]
    return '\n'.join(lines)


def plot(result: IdentifyResult, path: str, max_points: int = 20000) -> None:
    """Write a PNG: per joint, measured, before and after torques, and the residual after."""
    matplotlib = extras.load('matplotlib', 'the plot')
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    stats = result.validation or result.fit
    which = 'validation' if result.validation is not None else 'fit'
    step = max(1, stats.samples // max_points)
    t = stats.time[::step]
    n = len(result.joint_names)
    fig, axes = plt.subplots(n, 2, figsize=(13, 1.9 * n + 1.0), sharex=True, squeeze=False)
    for j, name in enumerate(result.joint_names):
        left, right = axes[j]
        left.plot(t, stats.measured[::step, j], color='0.55', lw=2.2, label='measured')
        left.plot(t, stats.before[::step, j], color='tab:orange', lw=0.9, label='before')
        left.plot(t, stats.after[::step, j], color='tab:blue', lw=0.9, label='after')
        left.set_ylabel(name, fontsize=8)
        for model, color in ((stats.before, 'tab:orange'), (stats.after, 'tab:blue')):
            right.plot(t, (stats.measured - model)[::step, j], color=color, lw=0.7)
        right.axhline(0.0, color='0.7', lw=0.6)
    axes[0, 0].set_title(f'torque on the {which} samples (bags end to end)', fontsize=9)
    axes[0, 1].set_title('residual measured − model', fontsize=9)
    axes[0, 0].legend(loc='upper right', fontsize=7)
    axes[-1, 0].set_xlabel('time [s]')
    axes[-1, 1].set_xlabel('time [s]')
    fig.suptitle(f'invdyn_identify {", ".join(result.identified)} ({stats.samples} '
                 f'{which} samples; N m / N)', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
