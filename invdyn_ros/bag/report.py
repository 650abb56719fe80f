# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What invdyn_check tells: per-joint error table, one JSON object, a PNG, and an output bag.

Torques are N m for revolute joints and N for prismatic ones; errors are computed - reference.
"""
from __future__ import annotations

import json

from invdyn_ros.bag import msgs
from invdyn_ros.bag.bagio import BagReader, BagWriter
from invdyn_ros.bag.result import CheckResult
import numpy as np


def statistics(result: CheckResult) -> dict[str, np.ndarray]:
    """Per-joint RMS and max abs error, correlation and reference RMS, in joint order."""
    err = result.computed - result.reference
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    max_abs = np.max(np.abs(err), axis=0)
    ref_rms = np.sqrt(np.mean(result.reference ** 2, axis=0))
    corr = np.full(err.shape[1], np.nan)
    for j in range(err.shape[1]):
        a, b = result.computed[:, j], result.reference[:, j]
        if a.size > 1 and np.std(a) > 0 and np.std(b) > 0:
            corr[j] = float(np.corrcoef(a, b)[0, 1])
    return {'rms_error': rms, 'max_abs_error': max_abs, 'correlation': corr,
            'reference_rms': ref_rms}


def _span(result: CheckResult) -> float:
    """Return the time span [s] of the compared samples (stamps need not be in order)."""
    return float(result.time.max() - result.time.min()) if result.samples else 0.0


def table(result: CheckResult) -> str:
    """Return the human-readable report: a header, one line per joint, notes."""
    stats = statistics(result)
    duration = _span(result)
    width = max(8, *(len(n) for n in result.joint_names))
    lines = [
        f'invdyn_check {result.bag}: robot {result.robot!r}, {result.samples} samples over '
        f'{duration:.3f} s',
        f'  accelerations: {result.acceleration_source}',
        f'  reference:     {result.reference_source}',
    ]
    lines += [f'  note: {n}' for n in result.notes]
    lines += [f'  warning: {w}' for w in result.warnings]
    lines.append(f'{"joint":<{width}}  {"rms_error":>11}  {"max_abs_error":>13}  '
                 f'{"correlation":>11}  {"reference_rms":>13}')
    for j, name in enumerate(result.joint_names):
        corr = stats['correlation'][j]
        corr_text = f'{corr:11.6f}' if np.isfinite(corr) else f'{"n/a":>11}'
        lines.append(f'{name:<{width}}  {stats["rms_error"][j]:11.3e}  '
                     f'{stats["max_abs_error"][j]:13.3e}  {corr_text}  '
                     f'{stats["reference_rms"][j]:13.4f}')
    lines.append(f'{"all":<{width}}  {np.sqrt(np.mean(stats["rms_error"] ** 2)):11.3e}  '
                 f'{np.max(stats["max_abs_error"]):13.3e}  (torques in N m, forces in N)')
    if result.problem:
        lines.append(f'  WARNING: damaged bag, only the messages before the damage: '
                     f'{result.problem}')
    return '\n'.join(lines)


def to_json(result: CheckResult) -> dict:
    """Return the JSON report as a dict (per-joint lists follow `joint_names`)."""
    stats = statistics(result)

    def clean(values):
        return [None if not np.isfinite(x) else float(x) for x in values]

    return {
        'bag': result.bag,
        'robot': result.robot,
        'samples': result.samples,
        'duration': _span(result),
        'joint_names': list(result.joint_names),
        'rms_error': clean(stats['rms_error']),
        'max_abs_error': clean(stats['max_abs_error']),
        'correlation': clean(stats['correlation']),
        'reference_rms': clean(stats['reference_rms']),
        'reference': result.reference_source,
        'acceleration': result.acceleration_source,
        'notes': list(result.notes),
        'warnings': list(result.warnings),
        'truncated': result.problem,
    }


def json_text(result: CheckResult) -> str:
    """Return the JSON report on one line."""
    return json.dumps(to_json(result))


def plot(result: CheckResult, path: str, max_points: int = 20000) -> None:
    """Write a PNG: per joint, computed and reference over time, and their difference."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    step = max(1, result.samples // max_points)
    t = result.time[::step]
    n = len(result.joint_names)
    fig, axes = plt.subplots(n, 2, figsize=(13, 1.9 * n + 1.0), sharex=True, squeeze=False)
    for j, name in enumerate(result.joint_names):
        ax_val, ax_res = axes[j]
        ax_val.plot(t, result.reference[::step, j], color='0.55', lw=2.2, label='reference')
        ax_val.plot(t, result.computed[::step, j], color='tab:blue', lw=1.0, label='computed')
        ax_val.set_ylabel(name, fontsize=8)
        ax_res.plot(t, (result.computed - result.reference)[::step, j], color='tab:red', lw=0.8)
        ax_res.axhline(0.0, color='0.7', lw=0.6)
        ax_res.ticklabel_format(axis='y', style='sci', scilimits=(-3, 3))
    axes[0, 0].set_title(f'torque: computed vs {result.reference_source}', fontsize=9)
    axes[0, 1].set_title('residual computed - reference', fontsize=9)
    axes[0, 0].legend(loc='upper right', fontsize=7)
    axes[-1, 0].set_xlabel('time [s]')
    axes[-1, 1].set_xlabel('time [s]')
    fig.suptitle(f'invdyn_check {result.bag} ({result.samples} samples; N m / N)', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_output_bag(reader: BagReader, result: CheckResult, path: str,
                     topic: str = '/computed_torques') -> None:
    """
    Copy the bag's messages into a new MCAP bag and add `topic` (sensor_msgs/JointState).

    Each computed message carries the joint state's header stamp and is logged at its receive
    time; the bag appears under `path` only once complete.
    """
    ok = np.flatnonzero(np.all(np.isfinite(result.all_computed), axis=1))
    log = result.all_log[ok]
    order = np.argsort(log, kind='stable')
    rows = ok[order]
    computed = [(int(result.all_log[k]), msgs.joint_state_cdr(
        int(result.all_stamps[k]), result.joint_names, effort=result.all_computed[k]))
        for k in rows]
    with BagWriter(path, overwrite=True) as writer:
        # An earlier check's output holds the topic already: the new torques replace it.
        copied = [meta for meta in reader.topics.values() if meta.name != topic]
        for meta in copied:
            writer.add_topic(meta.name, meta.msgtype, latched=meta.latched,
                             typestore=reader.typestore if reader.kind != 'rosbag1' else None)
        writer.add_topic(topic, msgs.JOINT_STATE)
        k = 0
        for name, stamp, raw in reader.messages([meta.name for meta in copied]):
            while k < len(computed) and computed[k][0] <= stamp:
                writer.write(topic, *computed[k])
                k += 1
            writer.write(name, stamp, reader.cdr(raw, name))
        for item in computed[k:]:
            writer.write(topic, *item)
