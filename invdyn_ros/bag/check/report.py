# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What invdyn_check tells: per-joint error table, one JSON object, a PNG, and an output bag.

Torques are N m for revolute joints and N for prismatic ones; errors are computed - reference.
"""
from __future__ import annotations

from collections import deque
from contextlib import contextmanager
import json
from typing import Optional

from invdyn_ros.bag import extras
from invdyn_ros.bag.bagio import msgs
from invdyn_ros.bag.bagio.bags import BagReader, BagWriter
from invdyn_ros.bag.check.result import CheckResult
from invdyn_ros.bag.check.stats import Summary
from invdyn_ros.errors import BagError
import numpy as np


def statistics(result: CheckResult) -> dict[str, np.ndarray]:
    """Per-joint RMS and max abs error, correlation and reference RMS, in joint order."""
    if result.summary is not None:
        return result.summary.statistics()
    return Summary.of(result.time, result.computed, result.reference).statistics()


def _span(result: CheckResult) -> float:
    """Return the time span [s] of the compared samples (stamps need not be in order)."""
    if result.summary is not None:
        return result.summary.duration
    return float(result.time.max() - result.time.min()) if result.samples else 0.0


def table(result: CheckResult) -> str:
    """Return the human-readable report: a header, one line per joint, notes."""
    return table_of(to_json(result))


def table_of(report: dict) -> str:
    """Return the human-readable report of a JSON report (`to_json`, or a fleet task's)."""
    names = report['joint_names']
    width = max(8, *(len(n) for n in names))
    lines = [
        f'invdyn_check {report["bag"]}: robot {report["robot"]!r}, {report["samples"]} samples '
        f'over {report["duration"]:.3f} s',
        f'  accelerations: {report["acceleration"]}',
        f'  reference:     {report["reference"]}',
    ]
    if report.get('model_parameters'):
        lines.append(f'  parameters:    {report["model_parameters"]}')
    lines += [f'  note: {n}' for n in report['notes']]
    lines += [f'  warning: {w}' for w in report.get('warnings', ())]
    lines.append(f'{"joint":<{width}}  {"rms_error":>11}  {"max_abs_error":>13}  '
                 f'{"correlation":>11}  {"reference_rms":>13}')
    rms, worst, ref = (np.array(report[k], dtype=float)
                       for k in ('rms_error', 'max_abs_error', 'reference_rms'))
    for j, name in enumerate(names):
        corr = report['correlation'][j]
        corr_text = f'{corr:11.6f}' if corr is not None else f'{"n/a":>11}'
        lines.append(f'{name:<{width}}  {rms[j]:11.3e}  {worst[j]:13.3e}  {corr_text}  '
                     f'{ref[j]:13.4f}')
    lines.append(f'{"all":<{width}}  {np.sqrt(np.mean(rms ** 2)):11.3e}  '
                 f'{np.max(worst):13.3e}  (torques in N m, forces in N)')
    if report.get('observer'):
        from invdyn_ros.bag.check.observe import table as observer_table
        lines += observer_table(report)
    if report['truncated']:
        lines.append(f'  WARNING: damaged bag, only the messages before the damage: '
                     f'{report["truncated"]}')
    return '\n'.join(lines)


def to_json(result: CheckResult) -> dict:
    """Return the JSON report as a dict (per-joint lists follow `joint_names`)."""
    stats = statistics(result)

    def clean(values):
        return [None if not np.isfinite(x) else float(x) for x in values]

    report = {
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
        'model_parameters': result.model_parameters,
        'window': list(result.window) if result.window is not None else None,
    }
    report.update(result.extra)  # feedforward_state, measured_state_fallback, trajectories,
    # observer
    return report


def json_text(result: CheckResult) -> str:
    """Return the JSON report on one line."""
    return json.dumps(to_json(result))


def plot(result: CheckResult, path: str, max_points: int = 20000) -> None:
    """
    Write a PNG: per joint, computed and reference over time, and their difference.

    A long bag is drawn from every k-th compared sample (`result.shown`, at most 20 000).
    """
    matplotlib = extras.load('matplotlib', 'the plot')
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    if result.shown is not None:
        t, computed, reference = (result.shown[k] for k in ('time', 'computed', 'reference'))
    else:
        step = max(1, result.samples // max_points)
        arrays = (result.time, result.computed, result.reference)
        t, computed, reference = (x[::step] for x in arrays)
    n = len(result.joint_names)
    observed = (result.shown or {}).get('observer_r')  # --observer: a third column, r
    cols = 2 if observed is None else 3
    fig, axes = plt.subplots(n, cols, figsize=(6.5 * cols, 1.9 * n + 1.0), sharex=True,
                             squeeze=False)
    for j, name in enumerate(result.joint_names):
        ax_val, ax_res = axes[j][:2]
        ax_val.plot(t, reference[:, j], color='0.55', lw=2.2, label='reference')
        ax_val.plot(t, computed[:, j], color='tab:blue', lw=1.0, label='computed')
        ax_val.set_ylabel(name, fontsize=8)
        ax_res.plot(t, computed[:, j] - reference[:, j], color='tab:red', lw=0.8)
        ax_res.axhline(0.0, color='0.7', lw=0.6)
        ax_res.ticklabel_format(axis='y', style='sci', scilimits=(-3, 3))
    if observed is not None:
        obs = result.extra['observer']
        for j in range(n):
            ax = axes[j, 2]
            ax.plot(result.shown['observer_time'], observed[:, j], color='tab:purple', lw=0.8)
            thr = obs['collision_threshold'][j]
            for y in ((thr, -thr) if thr else ()):
                ax.axhline(y, color='tab:orange', lw=0.6, ls='--')
            for c in obs['crossings']:
                if c['joint'] == result.joint_names[j]:
                    ax.axvline(c['time'], color='tab:red', lw=0.6)
        axes[0, 2].set_title('external torque r (observer; threshold dashed, crossings red)',
                             fontsize=9)
        axes[-1, 2].set_xlabel('time [s]')
    axes[0, 0].set_title(f'torque: computed vs {result.reference_source}', fontsize=9)
    axes[0, 1].set_title('residual computed - reference', fontsize=9)
    axes[0, 0].legend(loc='upper right', fontsize=7)
    axes[-1, 0].set_xlabel('time [s]')
    axes[-1, 1].set_xlabel('time [s]')
    shown = f', {len(t)} shown' if len(t) < result.samples else ''
    fig.suptitle(f'invdyn_check {result.bag} ({result.samples} samples{shown}; N m / N)',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


class OutputBag:
    """
    The --output bag, written while the check reads: every message of the bag plus `topic`.

    `topic` (sensor_msgs/JointState, effort = computed torque) carries each joint state's
    header stamp and is logged at its receive time, before the bag's messages of later log
    times. Messages wait in `queue` until the torques of every joint state logged before them
    are known (`flush`). The bag appears under its path only when complete (`close`).
    """

    def __init__(self, reader: BagReader, path: str, topic: str = '/computed_torques',
                 external_topic: Optional[str] = None) -> None:
        """Open the new bag beside `path` under a temporary name; declare the topics."""
        self.reader, self.path, self.topic = reader, path, topic
        self.external_topic = external_topic  # --observer's r (JointState), or None
        self.queue: deque = deque()  # (topic, log [ns], stored bytes) in read order
        self._computed: deque = deque()  # (log [ns], CDR bytes) in log order
        self._external: deque = deque()  # the same for external_topic
        ours = {topic, external_topic}
        with self._guard():
            self._writer = BagWriter(path, overwrite=True)
            # An earlier check's output holds the topic already: the new torques replace it.
            for meta in reader.topics.values():
                if meta.name not in ours:
                    self._writer.add_topic(
                        meta.name, meta.msgtype, latched=meta.latched,
                        typestore=reader.typestore if reader.kind != 'rosbag1' else None)
            self._writer.add_topic(topic, msgs.JOINT_STATE)
            if external_topic:
                self._writer.add_topic(external_topic, msgs.JOINT_STATE)

    @contextmanager
    def _guard(self):
        try:
            yield
        except OSError as err:
            raise BagError(f'--output {self.path}: {err}') from None

    def computed(self, log: np.ndarray, cdrs: list) -> None:
        """Queue computed messages (log times [ns], non-decreasing, after earlier ones)."""
        self._computed.extend(zip(log.tolist(), cdrs))

    def external(self, log: np.ndarray, cdrs: list) -> None:
        """Queue external-torque messages (log times [ns], non-decreasing, after earlier ones)."""
        self._external.extend(zip(log.tolist(), cdrs))

    def flush(self, before_ns: Optional[int]) -> None:
        """Write the queued messages logged before `before_ns` (None: all, and the rest)."""
        queue, computed, writer, topic = self.queue, self._computed, self._writer, self.topic
        external, ext_topic = self._external, self.external_topic
        cdr = self.reader.cdr
        with self._guard():
            while queue and (before_ns is None or queue[0][1] < before_ns):
                name, stamp, raw = queue.popleft()
                while computed and computed[0][0] <= stamp:
                    writer.write(topic, *computed.popleft())
                while external and external[0][0] <= stamp:
                    writer.write(ext_topic, *external.popleft())
                if name != topic and name != ext_topic:
                    writer.write(name, stamp, cdr(raw, name))
            if before_ns is None:
                while computed:
                    writer.write(topic, *computed.popleft())
                while external:
                    writer.write(ext_topic, *external.popleft())

    def close(self) -> None:
        """Finish the bag and give it its name."""
        with self._guard():
            self.flush(None)
            self._writer.close()

    def abort(self) -> None:
        """Drop the bag."""
        self._writer.abort()
