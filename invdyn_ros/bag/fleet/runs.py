# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Many bags at once: find them, check each (local processes or a Ray cluster), gather reports.

One task per bag: `bag_report(bag, options, plot)` reads the bag where it runs (the bags sit on
storage the workers share) and returns a small JSON-ready dict, so nothing but paths, options
and those dicts crosses between processes or machines. A bag that fails gives a dict with its
`error` instead; the others go on. Times in the reports: `start_time` is the bag's first
message's log time, ISO 8601 in UTC.
"""
from __future__ import annotations

from dataclasses import replace
from datetime import datetime, timezone
import glob
import os
from pathlib import Path
import re
import sys
from typing import Optional, Sequence
import warnings

from invdyn_ros.bag.check.checker import check, CheckOptions
from invdyn_ros.errors import BagError, URDFWarning

BAG_SUFFIXES = ('.mcap', '.bag')
"""Files taken as bags when a directory or glob is expanded (rosbag2 directories always are)."""
RAY_HINT = 'pip install "invdyn_ros[ray]"'


def _split_name(stem: str) -> str:
    match = re.fullmatch(r'(.*)_\d+', stem)
    return match.group(1) if match else stem


def is_bag(path: Path) -> bool:
    """
    Return whether `path` is one bag, not a directory of bags.

    A file, a rosbag2 directory (metadata.yaml), or a directory whose .mcap files are one
    recording cut short (one file, or rosbag2's split files `<name>_<N>.mcap`).
    """
    if path.is_file():
        return True
    if not path.is_dir():
        return False
    if (path / 'metadata.yaml').is_file():
        return True
    mcaps = sorted(path.glob('*.mcap'))
    return len(mcaps) == 1 or (len(mcaps) > 1 and len({_split_name(p.stem) for p in mcaps}) == 1
                               and all(_split_name(p.stem) != p.stem for p in mcaps))


def _bags_under(folder: Path) -> list[Path]:
    """Return the bags in and below a directory of bags, in path order."""
    found = []
    for entry in sorted(folder.iterdir()):
        if entry.is_dir():
            found += [entry] if is_bag(entry) else _bags_under(entry)
        elif entry.suffix in BAG_SUFFIXES:
            found.append(entry)
    return found


def expand(arguments: Sequence[str]) -> tuple[list[str], bool]:
    """
    Turn BAG arguments (bags, directories of bags, globs) into bag paths, in argument order.

    Returns (paths, single): `single` when the one argument given names one bag itself (or
    nothing at all), the case reported as for one bag, as one object. A glob or a directory that
    holds no bag yields its argument, left for the check to report as failed.
    """
    if len(arguments) == 1 and not glob.has_magic(arguments[0]) and (
            is_bag(Path(arguments[0])) or not Path(arguments[0]).exists()):
        return [arguments[0]], True
    paths: list[str] = []
    for argument in arguments:
        if glob.has_magic(argument):
            matches = [Path(m) for m in sorted(glob.glob(argument, recursive=True))]
            found = [m for m in matches if m.is_dir() or m.suffix in BAG_SUFFIXES]
        else:
            found = [Path(argument)]
        bags = []
        for path in found:
            bags += [path] if is_bag(path) or not path.exists() else _bags_under(path)
        paths += [str(p) for p in bags] or [argument]
    unique = {}
    for path in paths:
        unique.setdefault(os.path.realpath(path), path)
    return list(unique.values()), False


def start_time(ns: Optional[int]) -> Optional[str]:
    """Return a log time [ns since the epoch] as ISO 8601 UTC with milliseconds, or None."""
    if not ns:
        return None
    when = datetime.fromtimestamp(ns // 1_000_000 / 1e3, tz=timezone.utc)
    return when.strftime('%Y-%m-%dT%H:%M:%S.') + f'{when.microsecond // 1000:03d}Z'


def bag_report(bag: str, options: CheckOptions, plot: Optional[str] = None,
               summary: bool = False) -> dict:
    """
    Check one bag (the per-bag task, local or on Ray); return its JSON object.

    Today's keys plus `start_time`, `error` (None), `friction` and `friction_source`
    (`fleet_friction.friction_of`: None without --model-params or --trend-identify); a bag that
    cannot be checked gives {bag, start_time: None, error: reason}. `plot`: write the bag's PNG
    there. `summary`: add the statistics' moments (a time range's task, for `ranges.merge`).
    """
    from invdyn_ros.bag.check import report
    try:
        with warnings.catch_warnings():  # the report lists them (`warning:` lines, JSON)
            warnings.simplefilter('ignore', URDFWarning)
            result = check(replace(options, bag=bag))
            from invdyn_ros.bag.fleet.friction import friction_of
            friction = friction_of(replace(options, bag=bag), result.joint_names)
        if plot:
            try:
                report.plot(result, plot)
            except OSError as err:
                raise BagError(f'--plot {plot}: {err}') from None
    except BagError as err:
        error = str(err)
    except Exception as err:  # noqa: B902 - one bad bag must not stop a night's run
        error = f'unexpected {type(err).__name__}: {err}'
    else:
        out = report.to_json(result)
        out['start_time'] = start_time(result.start_ns)
        out['error'] = None
        out['friction'], out['friction_source'] = friction[:2]
        out['notes'] += friction[2]
        if summary:
            from invdyn_ros.bag.fleet.ranges import summary_dict, SUMMARY_KEY
            out[SUMMARY_KEY] = summary_dict(result.summary)
        return out
    # Messages name the bag already, but an --output or --plot path or a crash may not.
    return {'bag': bag, 'start_time': None,
            'error': error if str(Path(bag)) in error else f'bag {bag}: {error}'}


def worker_report(bag: str, options: CheckOptions, plot: Optional[str] = None,
                  summary: bool = False) -> dict:
    """
    Run `bag_report` as one of many workers: on one thread.

    Each worker takes one core (a Ray task asks for one CPU), so the batched kernels' thread
    pool would only fight the other workers for the cores.
    """
    import numba
    numba.set_num_threads(1)
    return bag_report(bag, options, plot, summary)


def per_bag_paths(bags: Sequence[str], folder: Optional[str], suffix: str) -> list:
    """
    Name a file per bag in `folder` (None: no files).

    Each name is the bag's path relative to the bags' common parent, '/' as '_', plus `suffix`.
    """
    if not folder:
        return [None] * len(bags)
    full = [os.path.abspath(b) for b in bags]
    parent = os.path.dirname(full[0]) if len(full) == 1 else os.path.commonpath(full)
    names = []
    for path in full:
        rel = os.path.relpath(path, parent)
        rel = rel[:-len(Path(rel).suffix)] if Path(rel).suffix in BAG_SUFFIXES else rel
        names.append(str(Path(folder) / (rel.replace(os.sep, '_') + suffix)))
    return names


def tasks(bags: Sequence[str], options: CheckOptions, plot: Optional[str],
          single: bool) -> list[tuple]:
    """
    Return the (bag, options, plot) of each bag's task.

    For one bag, --output and --plot name its files; for many, directories that get a bag and
    a PNG per input bag (`per_bag_paths`).
    """
    if single:
        return [(bags[0], replace(options, bag=bags[0]), plot)]
    outputs = per_bag_paths(bags, options.output, '')
    plots = per_bag_paths(bags, plot, '.png')
    return [(b, replace(options, bag=b, output=o), p) for b, o, p in zip(bags, outputs, plots)]


def run_local(work: Sequence[tuple], jobs: int) -> list[dict]:
    """Run the `tasks` on `jobs` local processes (1: in this one); reports in task order."""
    if jobs <= 1 or len(work) <= 1:
        return [_progress(i, len(work), bag_report(*task)) for i, task in enumerate(work)]
    import concurrent.futures as futures
    import multiprocessing
    # forkserver: workers forked from a clean server process, never from one that may hold
    # threads (numba's pools), and without importing everything again as spawn would.
    context = multiprocessing.get_context('forkserver')
    context.set_forkserver_preload(['invdyn_ros.bag.fleet.runs'])
    with futures.ProcessPoolExecutor(max_workers=min(jobs, len(work)),
                                     mp_context=context) as pool:
        running = [pool.submit(worker_report, *task) for task in work]
        return [_progress(i, len(work), f.result()) for i, f in enumerate(running)]


def run_ray(work: Sequence[tuple], address: str) -> list[dict]:
    """
    Run the `tasks` as Ray tasks on the cluster at `address` ('auto': the local one's).

    Only the paths and options go to the workers, which read the bags themselves. Raises
    ImportError without Ray, BagError when the cluster cannot be reached.
    """
    import ray
    started = not ray.is_initialized()
    if started:
        kwargs = {'address': address, 'logging_level': 'ERROR', 'log_to_driver': False}
        host = address.split('://')[-1].rsplit(':', 1)[0]
        if host in ('127.0.0.1', 'localhost', '::1', '[::1]'):
            kwargs['_node_ip_address'] = '127.0.0.1'  # a loopback cluster: stay on loopback
        try:
            ray.init(**kwargs)
        except (ConnectionError, ValueError, RuntimeError) as err:
            raise BagError(f'--ray {address}: cannot connect: {err}') from None
    try:
        remote = ray.remote(num_cpus=1)(worker_report)
        refs = [remote.remote(*task) for task in work]
        return [_progress(i, len(work), ray.get(ref)) for i, ref in enumerate(refs)]
    finally:
        if started:
            ray.shutdown()


def _progress(index: int, total: int, item: dict) -> dict:
    if sys.stderr.isatty():
        state = 'FAILED' if item['error'] else 'checked'
        print(f'invdyn_check: [{index + 1}/{total}] {state} {item["bag"]}', file=sys.stderr)
    return item
