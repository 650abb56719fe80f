# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_play: publish a bag's messages with rclpy at their recorded timing.

Messages go out as the serialized bytes stored in the bag (ROS 1 bags are converted to ROS 2
CDR first), so no message is decoded on the way. Before the first message the player waits (up
to ``--wait-for-subscribers``, DEFAULT_WAIT by default) until every subscriber the graph knows
of each played topic is matched, so that a running node loses nothing to discovery. It sleeps
until each message is due (no busy wait), prints a progress line to stderr and exits 0 once
done or stopped by a signal.
"""
from __future__ import annotations

from pathlib import Path
import sys
import time
from typing import Optional, Sequence

from invdyn_ros.bag.bagio.bags import BagReader
from invdyn_ros.errors import BagError
import yaml

DEFAULT_WAIT = 5.0
"""Seconds the player waits by default for the subscribers of the played topics to match."""


class Progress:
    """A progress line on stderr: redrawn in place on a terminal, every ~10 % otherwise."""

    def __init__(self, total: int, duration: float, quiet: bool) -> None:
        """Track `total` messages over `duration` [s] of bag time."""
        self.total, self.duration, self.quiet = max(total, 1), duration, quiet
        self.tty = sys.stderr.isatty()
        self.next_time = 0.0
        self.next_share = 0.1

    def update(self, count: int, bag_time: float, force: bool = False) -> None:
        """Show `count` messages sent and the bag time [s] reached."""
        if self.quiet:
            return
        now = time.monotonic()
        share = count / self.total
        if self.tty and (force or now >= self.next_time):
            self.next_time = now + 0.25
            sys.stderr.write(f'\r[invdyn_play] {bag_time:8.2f} / {self.duration:.2f} s  '
                             f'{count}/{self.total} messages ({100 * share:5.1f} %)')
            sys.stderr.flush()
        elif not self.tty and (force or share >= self.next_share):
            self.next_share = share + 0.1
            print(f'[invdyn_play] {bag_time:.2f} / {self.duration:.2f} s, {count}/{self.total} '
                  f'messages ({100 * share:.0f} %)', file=sys.stderr, flush=True)

    def finish(self, text: str) -> None:
        """End the line with a summary."""
        if not self.quiet:
            sys.stderr.write(('\n' if self.tty else '') + f'[invdyn_play] {text}\n')
            sys.stderr.flush()


def _overrides(path: Optional[str]) -> dict:
    if not path:
        return {}
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise BagError(f'--qos-profile-overrides-path {path}: {err}') from None
    if not isinstance(data, dict):
        raise BagError(f'--qos-profile-overrides-path {path}: expected a mapping of topics')
    return data


def play(args, stop) -> int:
    """Play the bag of `args` until done (or `stop` is set); return the messages published."""
    from invdyn_ros.bag.bagio.ros import message_class, qos_profile
    import rclpy
    from rclpy.duration import Duration

    overrides = _overrides(args.qos_profile_overrides_path)
    with BagReader(args.bag) as reader:
        if reader.problem:
            print(f'[invdyn_play] warning: {reader.problem}', file=sys.stderr)
        topics = list(args.topics) if args.topics else list(reader.topics)
        missing = [t for t in topics if t not in reader.topics]
        if missing:
            raise BagError(f'bag {reader.path}: no topic {", ".join(missing)} '
                           f'({reader.describe()})')
        minimum = dict(args.min_subscribers)
        unplayed = [t for t in minimum if t not in topics]
        if unplayed:
            raise BagError(f'--min-subscribers: {", ".join(unplayed)} not played '
                           f'(played: {", ".join(topics)})')
        node = rclpy.create_node('invdyn_play')
        pubs = {}
        for name in topics:
            meta = reader.topics[name]
            pubs[name] = node.create_publisher(
                message_class(meta.msgtype), name,
                qos_profile(meta.latched, args.qos_reliability, override=overrides.get(name)))
        try:
            _wait_for_subscribers(node, pubs, minimum, args.wait_for_subscribers, stop,
                                  args.quiet)
            count = 0
            while not stop.is_set():
                count += _play_once(reader, pubs, topics, args, stop)
                if not args.loop:
                    break
            for pub in pubs.values():
                if pub.qos_profile.reliability == rclpy.qos.ReliabilityPolicy.RELIABLE:
                    pub.wait_for_all_acked(Duration(seconds=2.0))
        finally:
            node.destroy_node()
    return count


def _unmatched(node, pubs: dict, minimum: dict) -> list:
    """Return 'topic (k of n)' for each topic whose subscribers are not all matched."""
    lonely = []
    for topic, pub in pubs.items():
        matched = pub.get_subscription_count()
        need = max(1, node.count_subscribers(topic), minimum.get(topic, 1))
        if matched < need:
            lonely.append(f'{topic} ({matched} of {need})')
    return lonely


def _wait_for_subscribers(node, pubs: dict, minimum: dict, seconds: float, stop,
                          quiet: bool) -> None:
    """
    Wait up to ``seconds`` until every played topic has all its subscribers matched.

    A publisher whose subscriber has not matched it yet sends into the void: that is how a
    replay into a running node lost its first messages. Matched here means the publisher counts
    at least one subscription, as many as the ROS graph lists for the topic, and at least
    ``minimum[topic]``. The graph learns of each participant on its own: one discovered seconds
    after another (a missed announcement waits for the next) is not listed yet, so a caller
    that knows who will listen says how many.
    """
    if seconds <= 0:
        return
    started = time.monotonic()
    if not quiet:
        print(f'[invdyn_play] waiting up to {seconds:g} s for the subscribers of '
              f'{len(pubs)} topic(s) to match (--wait-for-subscribers)', file=sys.stderr)
    while not stop.is_set():
        lonely = _unmatched(node, pubs, minimum)
        waited = time.monotonic() - started
        if not lonely:
            if not quiet:
                print(f'[invdyn_play] subscribers matched after {waited:.2f} s',
                      file=sys.stderr)
            return
        if waited >= seconds:
            print(f'[invdyn_play] subscribers not all matched after {seconds:g} s: '
                  f'{", ".join(lonely)}; playing anyway', file=sys.stderr)
            return
        stop.wait(0.02)


def _play_once(reader: BagReader, pubs: dict, topics: Sequence[str], args, stop) -> int:
    """Publish one pass over the bag at the recorded timing / rate; return messages sent."""
    start = reader.start_ns + int(round(args.start_offset * 1e9))
    duration = max(0.0, (reader.end_ns - start) * 1e-9)
    total = sum(reader.topics[t].count for t in topics)
    progress = Progress(total, duration, args.quiet)
    count = 0
    if args.start_offset > 0:
        # Latched topics (robot descriptions) recorded before the offset still matter to
        # late joiners, so their last message is sent first.
        last = {}
        for name, stamp, raw in reader.messages([t for t in topics if reader.topics[t].latched]):
            if stamp < start:
                last[name] = raw
        for name, raw in last.items():
            pubs[name].publish(reader.cdr(raw, name))
            count += 1
    wall0 = time.monotonic()
    rate = args.rate if args.rate > 0 else 1.0
    bag_time = 0.0
    for name, stamp, raw in reader.messages(topics, start_ns=start):
        bag_time = (stamp - start) * 1e-9
        delay = wall0 + bag_time / rate - time.monotonic()
        if delay > 0 and stop.wait(delay):
            break
        pubs[name].publish(reader.cdr(raw, name))
        count += 1
        progress.update(count, bag_time)
    progress.update(count, bag_time, force=True)
    state = 'stopped' if stop.is_set() else 'done'
    progress.finish(f'{state}: {count} messages in {time.monotonic() - wall0:.2f} s')
    if reader.problem:
        print(f'[invdyn_play] warning: {reader.problem}', file=sys.stderr)
    return count
