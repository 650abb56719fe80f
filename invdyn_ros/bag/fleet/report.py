# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What invdyn_check tells about many bags: one table, an all-bags line, and a trend plot.

Works on the per-bag JSON objects of `fleet.bag_report` (so local and Ray runs report alike).
RMS residuals are N m for revolute joints and N for prismatic ones.
"""
from __future__ import annotations

from datetime import datetime
from typing import Sequence

from invdyn_ros.bag import extras
import numpy as np


def joint_columns(items: Sequence[dict]) -> list[str]:
    """Return every joint of the checked bags, in first-seen order."""
    names: dict[str, None] = {}
    for item in items:
        if not item['error']:
            names.update(dict.fromkeys(item['joint_names']))
    return list(names)


def combined(items: Sequence[dict]) -> dict:
    """
    Return the all-bags figures: bags, samples, duration [s], per-joint RMS residual.

    A joint's RMS over all bags weighs each bag's by its samples: sqrt(sum n_i rms_i^2 / sum
    n_i), over the bags that have the joint.
    """
    checked = [i for i in items if not i['error']]
    rms = {}
    for name in joint_columns(items):
        pairs = [(i['samples'], i['rms_error'][i['joint_names'].index(name)]) for i in checked
                 if name in i['joint_names'] and i['rms_error'][i['joint_names'].index(name)]
                 is not None]
        count = sum(n for n, _ in pairs)
        rms[name] = float(np.sqrt(sum(n * r * r for n, r in pairs) / count)) if count else None
    starts = sorted(i['start_time'] for i in checked if i['start_time'])
    return {'bags': len(checked), 'samples': sum(i['samples'] for i in checked),
            'duration': sum(i['duration'] for i in checked), 'rms_error': rms,
            'first_start': starts[0] if starts else None}


def table(items: Sequence[dict]) -> str:
    """Return the summary table: a row per bag, an all-bags line, then failures and damage."""
    names = joint_columns(items)
    failed = [i for i in items if i['error']]
    width = max([3] + [len(i['bag']) for i in items])
    col = max([10] + [len(n) for n in names])
    head = (f'{"bag":<{width}}  {"start (UTC)":<24}  {"duration [s]":>12}  {"samples":>9}'
            + ''.join(f'  {n:>{col}}' for n in names))
    lines = [f'invdyn_check: {len(items)} bags, {len(items) - len(failed)} checked, '
             f'{len(failed)} failed; RMS residual (computed - reference) per joint [N m | N]',
             head]
    for item in items:
        if item['error']:
            lines.append(f'{item["bag"]:<{width}}  FAILED (below)')
            continue
        rms = dict(zip(item['joint_names'], item['rms_error']))
        lines.append(f'{item["bag"]:<{width}}  {item["start_time"] or "-":<24}  '
                     f'{item["duration"]:12.3f}  {item["samples"]:9d}'
                     + ''.join(f'  {_num(rms.get(n, "-")):>{col}}' for n in names))
    total = combined(items)
    lines.append(f'{"all":<{width}}  {str(total["bags"]) + " bags":<24}  '
                 f'{total["duration"]:12.3f}  {total["samples"]:9d}'
                 + ''.join(f'  {_num(total["rms_error"][n]):>{col}}' for n in names))
    for item in items:
        if item['error']:
            lines.append(f'FAILED {item["error"]}')
        elif item.get('truncated'):
            lines.append(f'DAMAGED {item["bag"]}: reported on the samples before the damage: '
                         f'{item["truncated"]}')
    return '\n'.join(lines)


def _num(value) -> str:
    if value is None:
        return 'n/a'
    return value if isinstance(value, str) else f'{value:.3e}'


def trend(items: Sequence[dict], path: str) -> int:
    """
    Write a PNG of each joint's RMS residual over the bags' start times; return the points.

    When the reports carry friction (`friction`: --model-params or --trend-identify), a second
    column plots each joint's coulomb [N m | N] and viscous [N m s/rad | N s/m] per bag.
    Bags without a start time or that failed are left out.
    """
    matplotlib = extras.load('matplotlib', 'the plot')
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    points = sorted(((datetime.fromisoformat(i['start_time'].replace('Z', '+00:00')), i)
                     for i in items if not i['error'] and i['start_time']),
                    key=lambda point: point[0])
    names = joint_columns(items)
    friction = any(i.get('friction') for _, i in points)
    rows = max(1, len(names))
    fig, axes = plt.subplots(rows, 2 if friction else 1,
                             figsize=(15 if friction else 10, 1.6 * rows + 1),
                             sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        when = [t for t, i in points if name in i['joint_names']]
        rms = [i['rms_error'][i['joint_names'].index(name)] for t, i in points
               if name in i['joint_names']]
        ax.plot(when, [np.nan if r is None else r for r in rms], 'o-', color='tab:red',
                lw=1.0, ms=3)
        ax.set_ylabel(name, fontsize=8)
        # From zero and without an offset: a joint that did not drift looks flat.
        ax.set_ylim(bottom=0.0, top=max([r for r in rms if r is not None] + [0.0]) * 1.15
                    or 1.0)
        ax.ticklabel_format(axis='y', style='sci', scilimits=(-3, 3), useOffset=False)
        ax.grid(True, color='0.9')
    if friction:
        # One scale for every joint's coulomb, one for viscous: a joint without friction looks
        # flat at zero instead of its round-off filling the axis.
        tops = [max([f[k] for _, i in points for f in (i.get('friction') or {}).values()]
                    + [0.0]) * 1.15 or 1.0 for k in ('coulomb', 'viscous')]
        for row, (ax, name) in enumerate(zip(axes[:, 1], names)):
            _friction_axes(ax, name, points, tops, legend=row == 0)
        axes[0, 0].set_title('RMS residual [N m | N]', fontsize=9)
        axes[0, 1].set_title('friction per bag: coulomb (left axis, N m | N), viscous (right, '
                             'N m s/rad | N s/m)', fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel('bag start time (UTC)')
    fig.autofmt_xdate()
    fig.suptitle(f'invdyn_check: RMS residual per joint over {len(points)} bags (N m / N)',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return len(points)


def _friction_axes(ax, name: str, points, tops, legend: bool) -> None:
    """Plot one joint's coulomb and viscous friction over the bags that have them."""
    have = [(t, i['friction'][name]) for t, i in points
            if i.get('friction') and name in i['friction']]
    when = [t for t, _ in have]
    coulomb = [f['coulomb'] for _, f in have]
    viscous = [f['viscous'] for _, f in have]
    ax.plot(when, coulomb, 'o-', color='tab:blue', lw=1.0, ms=3, label='coulomb')
    ax.set_ylim(bottom=0.0, top=tops[0])
    ax.set_ylabel(name, fontsize=8)
    ax.grid(True, color='0.9')
    twin = ax.twinx()
    twin.plot(when, viscous, 's--', color='tab:green', lw=1.0, ms=3, label='viscous')
    twin.set_ylim(bottom=0.0, top=tops[1])
    if legend:
        ax.legend(handles=ax.lines + twin.lines, loc='upper left', fontsize=7)
