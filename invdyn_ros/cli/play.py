# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_play: the command line of the bag player (exit 0 done or stopped, 2 bad bag)."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence, Tuple

from invdyn_ros.bag.bagio.player import DEFAULT_WAIT, play


def _minimum(text: str) -> Tuple[str, int]:
    """Parse one --min-subscribers item TOPIC=N (N ≥ 1)."""
    topic, _, count = text.rpartition('=')
    if not topic or not count.isdigit() or int(count) < 1:
        raise argparse.ArgumentTypeError(f'--min-subscribers {text!r}: expected TOPIC=N, N ≥ 1')
    return topic, int(count)


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser of invdyn_play."""
    p = argparse.ArgumentParser(prog='invdyn_play', description='Publish the messages of a '
                                'rosbag2 (MCAP or sqlite3) or ROS 1 bag at their recorded timing.')
    p.add_argument('bag', help='rosbag2 directory, .mcap file or ROS 1 .bag file')
    p.add_argument('-r', '--rate', type=float, default=1.0,
                   help='playback speed factor (default 1.0 = recorded timing)')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='play only these topics')
    p.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                   help='skip the first S seconds of the bag')
    p.add_argument('-l', '--loop', action='store_true', help='play again and again until stopped')
    p.add_argument('--qos-reliability', choices=('reliable', 'best_effort'),
                   help='reliability of every publisher (default: reliable)')
    p.add_argument('--qos-profile-overrides-path', metavar='FILE',
                   help='YAML {topic: {reliability, durability, history, depth}} as for '
                   'ros2 bag play')
    p.add_argument('--wait-for-subscribers', type=float, default=DEFAULT_WAIT, metavar='S',
                   help='wait up to S seconds until every played topic has its subscribers '
                   f'matched (default {DEFAULT_WAIT:g}; 0: do not wait)')
    p.add_argument('--min-subscribers', nargs='+', type=_minimum, default=[], metavar='TOPIC=N',
                   help='with --wait-for-subscribers: also wait until TOPIC has at least N '
                   'matched subscriptions (the graph may not list a participant discovered '
                   'late yet)')
    p.add_argument('--quiet', action='store_true', help='no progress line')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line entry point; return the exit status (0 when done, 2 for a bad bag)."""
    args = build_parser().parse_args(argv)
    from invdyn_ros.bag.bagio.ros import run_with_rclpy
    status, _ = run_with_rclpy('invdyn_play', lambda stop: play(args, stop))
    return status


if __name__ == '__main__':
    sys.exit(main())
