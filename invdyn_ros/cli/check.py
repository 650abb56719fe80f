# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check: the command line of the offline bag check (exit 0 checked, 2 bad input)."""
from __future__ import annotations

import argparse
from dataclasses import fields
import sys
from typing import Optional, Sequence
import warnings

from invdyn_ros.bag.accel import DEFAULT_HALF_WINDOW
from invdyn_ros.bag.check import check, CheckOptions
from invdyn_ros.errors import BagError, URDFWarning
from invdyn_ros.live.settings import DEFAULTS


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_check."""
    p = argparse.ArgumentParser(
        prog='invdyn_check', description='Recompute inverse-dynamics torques from the joint '
        'states in a bag (offline, batched) and compare them with a reference.')
    p.add_argument('bag', help='rosbag2 directory (MCAP or sqlite3), .mcap file or ROS 1 .bag')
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
    p.add_argument('--json', action='store_true', help='print one JSON object instead')
    p.add_argument('--plot', metavar='FILE.png', help='write computed vs reference plots')
    p.add_argument('--output', metavar='OUT_BAG',
                   help='write the bag’s messages plus /computed_torques to a new MCAP bag')
    return p


def options(args: argparse.Namespace) -> CheckOptions:
    """Return the check options of parsed command line ``args``."""
    return CheckOptions(**{f.name: getattr(args, f.name) for f in fields(CheckOptions)
                           if hasattr(args, f.name)})


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status."""
    args = build_parser().parse_args(argv)
    from invdyn_ros.bag import report
    try:
        with warnings.catch_warnings():  # the report lists them (`warning:` lines, JSON)
            warnings.simplefilter('ignore', URDFWarning)
            result = check(options(args))
    except BagError as err:
        print(f'invdyn_check: {err}', file=sys.stderr)
        return 2
    if args.json:
        print(report.json_text(result))
    else:
        print(report.table(result))
    if args.plot:
        try:
            report.plot(result, args.plot)
        except OSError as err:
            print(f'invdyn_check: --plot {args.plot}: {err}', file=sys.stderr)
            return 2
        if not args.json:
            print(f'plot: {args.plot}')
    if args.output and not args.json:
        print(f'output bag: {args.output}')
    if result.problem:
        print(f'invdyn_check: bag {result.bag} is damaged; reported on the {result.samples} '
              f'samples read before: {result.problem}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
