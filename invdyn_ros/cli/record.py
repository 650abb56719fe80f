# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_record: the command line of the recorder (exit 0 recorded, 2 bad arguments)."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from invdyn_ros.bag.bagio.recorder import record


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_record."""
    p = argparse.ArgumentParser(prog='invdyn_record', description='Record topics to a new '
                                'rosbag2 MCAP bag (zstd-compressed chunks).')
    p.add_argument('topics', nargs='+', metavar='TOPIC', help='topics to record')
    p.add_argument('-o', '--output', required=True, metavar='OUT', help='bag directory to create')
    p.add_argument('--duration', type=float, metavar='S', help='stop after S seconds')
    p.add_argument('--idle-timeout', type=float, metavar='S',
                   help='stop once no message arrived for S seconds (after the first one)')
    p.add_argument('--overwrite', action='store_true', help='replace an existing OUT')
    p.add_argument('--no-compress', action='store_true', help='store chunks uncompressed')
    p.add_argument('--quiet', action='store_true', help='no status lines')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status (0 recorded, 2 bad arguments)."""
    args = build_parser().parse_args(argv)
    from invdyn_ros.bag.bagio.ros import run_with_rclpy
    status, recorder = run_with_rclpy('invdyn_record', lambda stop: record(args, stop))
    if status:
        return status
    if not args.quiet:
        print(f'[invdyn_record] {args.output}: {recorder.summary()}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
