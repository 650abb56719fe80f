# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Per-time-range tasks of long bags (invdyn_check --range-seconds S): split, then merge back.

A bag longer than S seconds becomes tasks of consecutive windows [k S, (k+1) S) in seconds from
its first joint state (the first window open below, the last open above), each checked with
--start/--end: a window's pass reads the messages around it too, so its samples' accelerations,
wrenches and references are the whole-bag ones. The windows' statistics (`stats.Summary`, sent
back beside each window's report) are merged in time order into one per-bag report, equal to
the unsplit run's to round-off (1e-12 relative). Counts in the notes are summed.
"""
from __future__ import annotations

from dataclasses import asdict, replace
import math
import re
from typing import Optional, Sequence

from invdyn_ros.bag.check.stats import Summary
from invdyn_ros.bag.check.stream import EMPTY_WINDOW
import numpy as np

COUNT = re.compile(r'(?<![\w.])(\d+)(?= joint states| of \d)')
"""A count in a note: an integer before 'joint states' (or 'N of M joint states')."""
BY_LOG = re.compile(r' \((\d+) by receive time\)')
"""The count of accelerations paired by receive time in `align.pairing`'s text."""
SUMMARY_KEY = '_summary'
"""Key of a window's statistics in its task's report (removed by `merge`)."""


def windows(bag: str, seconds: float, start: Optional[float] = None,
            end: Optional[float] = None) -> list[tuple]:
    """
    Return the (start, end) [s] windows of one bag's tasks (one window: not split).

    The bag's span is its log-time span from the index (cheap); a bag that cannot be opened
    gets one task, which reports why.
    """
    from invdyn_ros.bag.bagio.bags import BagReader
    try:
        with BagReader(bag) as reader:
            span = (reader.end_ns - reader.start_ns) * 1e-9
    except Exception:  # noqa: B902 - the bag's own task reports what is wrong with it
        return [(start, end)]
    lo = start if start is not None else 0.0
    hi = end if end is not None else span
    count = max(1, math.ceil((hi - lo) / seconds - 1e-9))
    edges = [lo + k * seconds for k in range(1, count)]
    return list(zip([start] + edges, edges + [end]))


def split(work: Sequence[tuple], seconds: Optional[float]) -> tuple[list, list]:
    """
    Split each (bag, options, plot) task of `fleet.tasks` into its windows' tasks.

    Returns (tasks, group sizes in task order). A task that writes a plot or an output bag, or
    identifies the bag's friction, is not split (each needs the whole bag in one task).
    """
    tasks, groups = [], []
    for bag, options, plot in work:
        if not seconds or plot or options.output or options.identify_friction:
            tasks.append((bag, options, plot))
            groups.append(1)
            continue
        parts = windows(bag, seconds, options.start, options.end)
        tasks += [(bag, replace(options, start=s, end=e), None, True) for s, e in parts]
        groups.append(len(parts))
    return tasks, groups


def summary_dict(summary: Summary) -> dict:
    """Return a Summary as plain lists and floats (what a task sends back)."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v)
            for k, v in asdict(summary).items()}


def merge(items: Sequence[dict], groups: Sequence[int]) -> list[dict]:
    """Merge each group of window reports (task order) into one per-bag report."""
    out, at = [], 0
    for size in groups:
        out.append(_merged(list(items[at:at + size])))
        at += size
    return out


def _merged(parts: list[dict]) -> dict:
    if len(parts) == 1 and SUMMARY_KEY not in parts[0]:
        return parts[0]
    failed = [p for p in parts if p['error'] and not p['error'].endswith(EMPTY_WINDOW)]
    done = [p for p in parts if not p['error']]
    if failed or not done:
        first = (failed or parts)[0]
        return {k: v for k, v in first.items() if k != SUMMARY_KEY}
    summary = Summary.empty(len(done[0]['joint_names']))
    for part in done:
        values = {k: (np.array(v) if isinstance(v, list) else v)
                  for k, v in part[SUMMARY_KEY].items()}
        summary = summary.merge(Summary(**values))
    stats = summary.statistics()
    merged = {k: v for k, v in done[0].items() if k != SUMMARY_KEY}
    merged.update({key: [None if not np.isfinite(x) else float(x) for x in stats[key]]
                   for key in ('rms_error', 'max_abs_error', 'correlation', 'reference_rms')})
    merged['samples'] = summary.count
    merged['duration'] = summary.duration
    merged['window'] = [summary.t_min, summary.t_max]
    merged['notes'] = _notes([p['notes'] for p in done])
    merged['acceleration'] = _acceleration([p['acceleration'] for p in done])
    merged['truncated'] = next((p['truncated'] for p in done if p['truncated']), None)
    return merged


def _notes(per_part: Sequence[Sequence[str]]) -> list[str]:
    """
    Merge the windows' notes: notes alike but for their joint-state counts, summed.

    The check writes its notes in a fixed order; a note that only some windows have goes where
    they have it (before the notes that follow it there).
    """
    merged: dict = {}
    order: list = []
    for notes in per_part:
        keys = []
        for note in notes:
            tokens = re.split(COUNT, note)
            key = tuple(t if i % 2 == 0 else '#' for i, t in enumerate(tokens))
            keys.append(key)
            old = merged.get(key)
            merged[key] = tokens if old is None else [
                t if i % 2 == 0 else str(int(t) + int(old[i])) for i, t in enumerate(tokens)]
        for i, key in enumerate(keys):
            if key not in order:
                later = [order.index(k) for k in keys[i + 1:] if k in order]
                order.insert(min(later) if later else len(order), key)
    return [''.join(merged[key]) for key in order]


def _acceleration(texts: Sequence[str]) -> str:
    """Merge the windows' acceleration sources: their counts paired by receive time, summed."""
    total = sum(int(m.group(1)) for m in map(BY_LOG.search, texts) if m)
    text = BY_LOG.sub('', texts[0])
    return text.replace('equal stamps', f'equal stamps ({total} by receive time)', 1) \
        if total else text
