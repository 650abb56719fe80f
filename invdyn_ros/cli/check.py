# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check: the command line of the offline bag check (exit 0 checked, 2 bad input).

One bag reports on its own (a per-joint table, or one JSON object); several bags, a glob or a
directory of bags give one summary table (or a JSON list), checked on --jobs local processes or
on a Ray cluster (--ray).
"""
from __future__ import annotations

import argparse
from dataclasses import fields
import json
import os
from pathlib import Path
import sys
from typing import Optional, Sequence

from invdyn_ros.bag.check import observe
from invdyn_ros.bag.check.accel import DEFAULT_HALF_WINDOW
from invdyn_ros.bag.check.checker import CheckOptions
from invdyn_ros.bag.check.desired import FEEDFORWARD_STATES
from invdyn_ros.bag.check.observe import DEFAULT_GAIN
from invdyn_ros.bag.check.stream import CHUNK
from invdyn_ros.live.settings import DEFAULTS


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be at least 1, got {value}')
    return value


def _numbers(text: str):
    try:
        return observe.values(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_check."""
    p = argparse.ArgumentParser(
        prog='invdyn_check', description='Recompute inverse-dynamics torques from the joint '
        'states in bags (offline, in chunks) and compare them with a reference.')
    p.add_argument('bags', nargs='+', metavar='BAG',
                   help='rosbag2 directory (MCAP or sqlite3), .mcap file or ROS 1 .bag; a '
                   'directory of bags or a glob (quoted) for many')
    p.add_argument('--urdf', help='URDF file (default: the bag’s /robot_description)')
    p.add_argument('--robot-description-topic', default='/robot_description')
    p.add_argument('--base-link', help='model only the subtree below this link')
    p.add_argument('--tip-link', help='link the tip wrench acts on (default: the wrench frame)')
    p.add_argument('--joint-states-topic', default='/joint_states')
    p.add_argument('--accel-topic', default='/desired_accelerations')
    p.add_argument('--accel-source', choices=('auto', 'topic', 'estimate'), default='auto',
                   help='auto: the acceleration topic when the bag has it, else estimate from '
                   'the velocities')
    p.add_argument('--accel-field', choices=('auto', 'position', 'velocity', 'effort'),
                   default='auto', help='JointState field holding the accelerations (auto: the '
                   'one field that is filled)')
    p.add_argument('--accel-window', type=float, default=DEFAULT_HALF_WINDOW, metavar='S',
                   help='half width of the velocity fit window [s] (default %(default)s)')
    p.add_argument('--accel-timeout', type=float, default=DEFAULTS['acceleration_timeout'],
                   metavar='S',
                   help='an acceleration older than S s counts as zero, as in invdyn_node '
                   '(default %(default)s)')
    p.add_argument('--feedforward-state', choices=FEEDFORWARD_STATES, default='measured',
                   help='compute τ at the measured state, or at the desired (q_d, v_d) of the '
                   'trajectory on the acceleration topic, as invdyn_node’s feedforward_state '
                   '(default %(default)s)')
    p.add_argument('--observer', action='store_true',
                   help='run invdyn_node’s momentum observer over the joint states (needs '
                   'their effort): per joint RMS and peak of the external torque r, threshold '
                   'crossings; --plot and --output carry /external_torques')
    p.add_argument('--observer-gain', type=_numbers, default=DEFAULT_GAIN, metavar='K[,K...]',
                   help='observer gain [1/s], one value or one per model joint (the node’s '
                   'observer.gain; default %(default)s)')
    p.add_argument('--collision-threshold', type=_numbers, default=0.0, metavar='N[,N...]',
                   help='|r| [N m | N] above which a collision is flagged, one value or one per '
                   'model joint; 0 = off (the node’s observer.collision_threshold; default '
                   '%(default)s)')
    p.add_argument('--no-strict-inertia', dest='strict_inertia', action='store_false',
                   help='replace a URDF inertia that is not positive semi-definite by the '
                   'nearest valid one (reported as a warning) instead of refusing the URDF')
    p.add_argument('--wrench-topic', default='/tip_wrench')
    p.add_argument('--wrench-timeout', type=float, default=DEFAULTS['wrench_timeout'],
                   metavar='S',
                   help='a tip wrench older than S s counts as zero (default %(default)s)')
    ref = p.add_mutually_exclusive_group()
    ref.add_argument('--reference', choices=('effort',), default='effort',
                     help='compare with the measured effort of the joint states (default)')
    ref.add_argument('--reference-topic', metavar='TOPIC',
                     help='compare with the effort of this sensor_msgs/JointState topic')
    p.add_argument('--json', action='store_true',
                   help='print JSON instead: one object for one bag, a list for many')
    p.add_argument('--plot', metavar='FILE.png',
                   help='write computed vs reference plots (many bags: a directory, a PNG '
                   'per bag)')
    p.add_argument('--output', metavar='OUT_BAG',
                   help='write the bag’s messages plus /computed_torques to a new MCAP bag '
                   '(many bags: a directory, a bag per bag)')
    p.add_argument('--trend', metavar='FILE.png',
                   help='plot each joint’s RMS residual over the bags’ start times')
    p.add_argument('--trend-identify', dest='identify_friction', action='store_true',
                   help='identify each bag’s joint friction (invdyn_identify --identify '
                   'friction, in the --start/--end window) for the trend and the JSON')
    p.add_argument('--jobs', type=_positive, default=os.cpu_count() or 1, metavar='N',
                   help='check N bags at a time on local processes (default: the CPU count, '
                   '%(default)s)')
    p.add_argument('--ray', metavar='ADDRESS',
                   help='check the bags as tasks on the Ray cluster at ADDRESS (or auto); '
                   'needs pip install "invdyn_ros[ray]"')
    p.add_argument('--model-params', metavar='FILE',
                   help='model-parameters YAML (joint friction, armature, link inertials) '
                   'added to the URDF model, as invdyn_node’s model_parameters_file')
    p.add_argument('--use-urdf-dynamics', action='store_true',
                   help='take friction from the URDF’s <dynamics damping friction> and armature '
                   'from Drake’s rotor tags (a --model-params file overrides them per joint)')
    p.add_argument('--start', type=float, metavar='S',
                   help='check only joint states from S s after the first one (default: all)')
    p.add_argument('--end', type=float, metavar='S',
                   help='check only joint states before S s after the first one')
    p.add_argument('--range-seconds', type=float, metavar='S',
                   help='check a bag longer than S s as tasks of S s windows (--jobs, --ray), '
                   'merged into its one report (default: one task per bag)')
    p.add_argument('--chunk', type=_positive, default=CHUNK, metavar='N',
                   help='joint states computed at a time (memory, not results; default '
                   '%(default)s)')
    return p


def options(args: argparse.Namespace, bag: Optional[str] = None) -> CheckOptions:
    """Return the check options of parsed command line ``args`` (for `bag`, else the first)."""
    values = {f.name: getattr(args, f.name) for f in fields(CheckOptions)
              if hasattr(args, f.name)}
    values['bag'] = bag if bag is not None else args.bags[0]
    return CheckOptions(**values)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status."""
    from invdyn_ros.core.kernels import quiet_idle_threads
    quiet_idle_threads()
    args = build_parser().parse_args(argv)
    from invdyn_ros.bag import fleet
    from invdyn_ros.errors import BagError
    if args.ray is not None:
        try:
            import ray  # noqa: F401 - only whether it is there
        except ImportError:
            print(f'invdyn_check: --ray needs Ray, an optional extra: {fleet.RAY_HINT}',
                  file=sys.stderr)
            return 2
    usage = _usage_error(args)
    if usage:
        print(f'invdyn_check: {usage}', file=sys.stderr)
        return 2
    bags, single = fleet.expand(args.bags)
    if args.plot and not single:
        try:
            Path(args.plot).mkdir(parents=True, exist_ok=True)
        except OSError as err:
            print(f'invdyn_check: --plot {args.plot}: {err}', file=sys.stderr)
            return 2
    work = fleet.tasks(bags, options(args, bags[0]), args.plot, single)
    work, groups = fleet.split(work, args.range_seconds)
    try:
        if args.ray is not None:
            items = fleet.run_ray(work, args.ray)
        else:
            items = fleet.run_local(work, 1 if single and len(work) == 1 else args.jobs)
    except BagError as err:
        print(f'invdyn_check: {err}', file=sys.stderr)
        return 2
    items = fleet.merge(items, groups)
    status = _single(items[0], args) if single else _many(items, args)
    if args.trend:
        try:
            fleet.trend(items, args.trend)
        except OSError as err:
            print(f'invdyn_check: --trend {args.trend}: {err}', file=sys.stderr)
            return 2
        if not args.json:
            print(f'trend: {args.trend}')
    return status


def _usage_error(args) -> Optional[str]:
    """Return why the window or the parameters file cannot be used (None: they can)."""
    from invdyn_ros.bag.check.checker import load_parameters, validate_window
    from invdyn_ros.errors import BagError, ParametersError
    try:
        validate_window(options(args))
    except BagError as err:
        return str(err)
    if args.range_seconds is not None and not args.range_seconds > 0:
        return f'--range-seconds must be > 0, got {args.range_seconds}'
    if args.model_params:
        try:
            load_parameters(args.model_params)
        except ParametersError as err:
            return f'--model-params: {err}'
    return None


def _single(item: dict, args) -> int:
    """Report one bag on its own: its table or one JSON object; exit 2 if it failed."""
    from invdyn_ros.bag.check import report
    if item['error']:
        print(f'invdyn_check: {item["error"]}', file=sys.stderr)
        return 2
    item = {k: v for k, v in item.items() if k != 'error'}
    print(json.dumps(item) if args.json else report.table_of(item))
    if not args.json:
        if args.plot:
            print(f'plot: {args.plot}')
        if args.output:
            print(f'output bag: {args.output}')
    if item['truncated']:
        print(f'invdyn_check: bag {item["bag"]} is damaged; reported on the {item["samples"]} '
              f'samples read before: {item["truncated"]}', file=sys.stderr)
        return 2
    return 0


def _many(items: list, args) -> int:
    """Report many bags: the summary table or a JSON list; exit 2 if any failed or is damaged."""
    from invdyn_ros.bag import fleet
    print(json.dumps(items) if args.json else fleet.table(items))
    bad = [i for i in items if i['error'] or i.get('truncated')]
    for item in bad:
        print(f'invdyn_check: {item["error"] or "bag " + item["bag"] + " is damaged: "}'
              f'{"" if item["error"] else item["truncated"]}', file=sys.stderr)
    return 2 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
