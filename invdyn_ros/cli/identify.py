# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_identify: the command line of the identification (exit 0 written, 2 bad input)."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from invdyn_ros.bag.check.accel import DEFAULT_HALF_WINDOW
from invdyn_ros.bag.identify.fit import DEFAULT_TERMS, identify, IdentifyOptions, TERMS
from invdyn_ros.errors import InvdynError


def _delay(text: str) -> Optional[float]:
    """Parse --effort-delay: seconds, or auto (None: estimated)."""
    if text == 'auto':
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected seconds or auto, got {text!r}') from None


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_identify."""
    p = argparse.ArgumentParser(
        prog='invdyn_identify', description='Identify joint friction, armature, link inertial '
        'or payload parameters from bags of joint states with measured effort, and write them '
        'as a model-parameters file.')
    p.add_argument('bags', nargs='+', metavar='BAG', help='bags to fit on (stacked)')
    p.add_argument('--urdf', required=True, help='URDF file of the robot')
    p.add_argument('--base-link', help='model only the subtree below this link')
    p.add_argument('--tip-link', help='link a payload is fixed to (needed by payload)')
    p.add_argument('--start', type=float, metavar='S',
                   help='fit window start, seconds from each bag’s first joint state')
    p.add_argument('--end', type=float, metavar='S', help='fit window end [s], likewise')
    p.add_argument('--identify', default=','.join(DEFAULT_TERMS), metavar='TERMS',
                   help=f'comma-separated subset of {",".join(TERMS)} (default %(default)s)')
    held = p.add_mutually_exclusive_group()
    held.add_argument('--validate', nargs='+', default=[], metavar='BAG',
                      help='bags to report the fit on, never fitted')
    held.add_argument('--validate-fraction', type=float, metavar='F',
                      help='hold out the last F (0..1) of each bag’s window for validation')
    p.add_argument('--model-params', metavar='START_FILE',
                   help='model-parameters file to start from (the prior and the "before")')
    p.add_argument('-o', '--output', required=True, metavar='PARAMS.yaml',
                   help='model-parameters file to write')
    p.add_argument('--joint-states-topic', default='/joint_states')
    p.add_argument('--accel-window', type=float, default=DEFAULT_HALF_WINDOW, metavar='S',
                   help='half width of the velocity fit window [s] (default %(default)s)')
    p.add_argument('--effort-delay', type=_delay, default=0.0, metavar='S|auto',
                   help='delay of the measured effort behind the joint states [s] (a drive that '
                   'reports the torque of the last control period: about one period), or auto '
                   'to estimate it within ±5 ms; auto trades against free inertial parameters '
                   '(default %(default)s)')
    p.add_argument('--skip-slow', action='store_true',
                   help='leave each joint out of the fit within the acceleration window of its '
                   'slow samples (near reversals: closed-loop or real-drive data, where the '
                   'Coulomb switch shows in the motion)')
    p.add_argument('--json', action='store_true', help='print one JSON object instead')
    p.add_argument('--plot', metavar='FILE.png', help='write measured vs model plots')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status (0 written, 2 bad input)."""
    from invdyn_ros.core.kernels import quiet_idle_threads
    quiet_idle_threads()
    args = build_parser().parse_args(argv)
    from invdyn_ros.bag.identify import report
    opts = IdentifyOptions(
        bags=tuple(args.bags), urdf=args.urdf, output=args.output, base_link=args.base_link,
        tip_link=args.tip_link, start=args.start, end=args.end,
        identify=tuple(t.strip() for t in args.identify.split(',') if t.strip()),
        validate=tuple(args.validate), validate_fraction=args.validate_fraction,
        model_params=args.model_params, joint_states_topic=args.joint_states_topic,
        accel_window=args.accel_window, effort_delay=args.effort_delay,
        skip_slow=args.skip_slow)
    try:
        result = identify(opts)
    except InvdynError as err:
        print(f'invdyn_identify: {err}', file=sys.stderr)
        return 2
    if args.json:
        print(report.json_text(result))
    else:
        print(report.table(result))
    for line in result.warnings + result.problems:
        if args.json:
            print(f'invdyn_identify: warning: {line}', file=sys.stderr)
    if args.plot:
        try:
            report.plot(result, args.plot)
        except OSError as err:
            print(f'invdyn_identify: --plot {args.plot}: {err}', file=sys.stderr)
            return 2
        if not args.json:
            print(f'plot: {args.plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
