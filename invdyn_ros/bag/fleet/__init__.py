# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Many bags at once: find them, check each (local processes or a Ray cluster), gather reports.

:func:`expand` turns paths, folders and globs into bags; :func:`tasks` makes one task per bag
(:func:`split` cuts long bags into time ranges, :func:`merge` joins their reports back), and
:func:`run_local` or :func:`run_ray` run them, each task calling :func:`bag_report`. The
reports are dicts with the keys of ``invdyn_check --json``; :func:`table`, :func:`combined` and
:func:`trend` are what ``invdyn_check`` prints and plots for them.
"""
from invdyn_ros.bag.fleet.ranges import merge, split, windows
from invdyn_ros.bag.fleet.report import combined, table, trend
from invdyn_ros.bag.fleet.runs import (
    bag_report, expand, is_bag, RAY_HINT, run_local, run_ray, tasks,
)

__all__ = [
    'RAY_HINT', 'bag_report', 'combined', 'expand', 'is_bag', 'merge', 'run_local', 'run_ray',
    'split', 'table', 'tasks', 'trend', 'windows',
]
