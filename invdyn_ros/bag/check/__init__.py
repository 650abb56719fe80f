# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check's library: recompute a bag's torques, compare, report, and judge live answers.

:func:`check` runs the chunked pass over one bag (:class:`CheckOptions` in,
:class:`CheckResult` out: per-joint statistics in N m, on request the per-sample torques);
``to_json`` and ``table`` are what the executable prints. :func:`judge` sorts a live node's
recorded answers into right, mispaired and wrong (:class:`Verdict`); :func:`compare` sets the
efforts of two JointState topics side by side. :func:`estimate_acceleration` is the local
quadratic fit both the check and the identification use.
"""
from invdyn_ros.bag.check.accel import DEFAULT_HALF_WINDOW, estimate_acceleration
from invdyn_ros.bag.check.checker import check, CheckOptions, load_parameters
from invdyn_ros.bag.check.comparison import compare, Comparison, efforts, EffortSeries
from invdyn_ros.bag.check.explain import judge, Verdict
from invdyn_ros.bag.check.report import json_text, OutputBag, plot, table, to_json
from invdyn_ros.bag.check.result import CheckResult
from invdyn_ros.bag.check.stats import Summary

__all__ = [
    'CheckOptions', 'CheckResult', 'Comparison', 'DEFAULT_HALF_WINDOW', 'EffortSeries',
    'OutputBag', 'Summary', 'Verdict', 'check', 'compare', 'efforts', 'estimate_acceleration',
    'json_text', 'judge', 'load_parameters', 'plot', 'table', 'to_json',
]
