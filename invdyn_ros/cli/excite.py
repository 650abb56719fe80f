# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_excite: the command line of the excitation design (exit 0 written, 2 bad input)."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from invdyn_ros.bag.identify.excitation import excite, ExciteOptions, write_bag, write_yaml
from invdyn_ros.errors import InvdynError

_DEFAULTS = ExciteOptions(urdf='', output='')


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_excite."""
    p = argparse.ArgumentParser(
        prog='invdyn_excite', description='Design an excitation trajectory for invdyn_identify '
        '(finite Fourier series per joint, condition number minimised within the URDF limits) '
        'and write it as a bag with one JointTrajectory and as YAML.')
    p.add_argument('--urdf', required=True, help='URDF file of the robot')
    p.add_argument('-o', '--output', required=True, metavar='OUT_BAG',
                   help='bag to write (one trajectory_msgs/JointTrajectory)')
    p.add_argument('--yaml', metavar='FILE', help='YAML of the points (default OUT_BAG.yaml)')
    p.add_argument('--base-link', help='model only the subtree below this link')
    p.add_argument('--topic', default=_DEFAULTS.topic, help='topic in the bag (%(default)s)')
    p.add_argument('--period', type=float, default=_DEFAULTS.period, metavar='S',
                   help='period T of the series [s] (default %(default)s)')
    p.add_argument('--harmonics', type=int, default=_DEFAULTS.harmonics, metavar='L',
                   help='harmonics per joint (default %(default)s)')
    p.add_argument('--repeats', type=int, default=_DEFAULTS.repeats, metavar='K',
                   help='periods in the output (default %(default)s)')
    p.add_argument('--rate', type=float, default=_DEFAULTS.rate, metavar='HZ',
                   help='points per second (default %(default)s)')
    p.add_argument('--margin', type=float, default=_DEFAULTS.margin, metavar='F',
                   help='fraction of each URDF limit used at most (default %(default)s)')
    p.add_argument('--lead-in', type=float, default=_DEFAULTS.lead_in, metavar='S',
                   help='time_from_start of the first point [s] (default %(default)s)')
    p.add_argument('--time-budget', type=float, default=_DEFAULTS.time_budget, metavar='S',
                   help='wall-clock budget of the optimisation [s] (default %(default)s)')
    p.add_argument('--seed', type=int, default=_DEFAULTS.seed, help='random starts’ seed')
    p.add_argument('--overwrite', action='store_true', help='replace an existing OUT_BAG / YAML')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status (0 written, 2 bad input)."""
    from invdyn_ros.core.kernels import quiet_idle_threads
    quiet_idle_threads()
    args = build_parser().parse_args(argv)
    yaml_path = args.yaml or f'{args.output.rstrip("/")}.yaml'
    opts = ExciteOptions(
        urdf=args.urdf, output=args.output, base_link=args.base_link,
        period=args.period, harmonics=args.harmonics, repeats=args.repeats, rate=args.rate,
        margin=args.margin, time_budget=args.time_budget, seed=args.seed, topic=args.topic,
        lead_in=args.lead_in, overwrite=args.overwrite)
    try:
        result = excite(opts)
        write_bag(result, opts)
        write_yaml(result, opts, yaml_path)
    except InvdynError as err:
        print(f'invdyn_excite: {err}', file=sys.stderr)
        return 2
    names = result.joint_names
    print(f'invdyn_excite: {opts.repeats} x {opts.period:g} s, {opts.harmonics} harmonics, '
          f'{len(names)} joints; condition number {result.condition_number:.4g} of the '
          f'{result.base_parameters} base columns ({result.starts} start(s), '
          f'{result.elapsed:.1f} s)')
    width = max(8, *(len(n) for n in names))
    print(f'  {"joint":<{width}}  {"position":>8}  {"velocity":>8}  {"effort":>8}  '
          '(share of the limit used)')
    for j, name in enumerate(names):
        print(f'  {name:<{width}}  {result.position_use[j]:8.2f}  {result.velocity_use[j]:8.2f}'
              f'  {result.effort_use[j]:8.2f}')
    if result.missing_limits:
        print('  WARNING: no usable URDF limit for ' + ', '.join(result.missing_limits)
              + ' (±π rad, 1 rad/s or no effort bound used)')
    print(f'bag: {opts.output} ({opts.topic}, 1 trajectory_msgs/JointTrajectory)')
    print(f'yaml: {yaml_path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
