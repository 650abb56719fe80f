# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_record: write selected topics to a new rosbag2 MCAP bag, as received.

Subscriptions are raw (messages are stored as the CDR bytes that arrive, never decoded) and are
made as soon as a topic shows up in the graph, with the QoS its publishers offer: transient local
when they all latch (robot_description), best effort when any of them is. Log times are the
receive times [ns, system clock]. The bag is written under a temporary name and appears at OUT
once closed: on --duration, --idle-timeout, SIGINT or SIGTERM.
"""
from __future__ import annotations

import sys
import threading
import time
from typing import Sequence

from invdyn_ros.bag.bagio.bags import BagWriter, ros2_typestore


class Recorder:
    """Subscribe to topics as they appear and append every message to a BagWriter."""

    def __init__(self, node, writer: BagWriter, topics: Sequence[str]) -> None:
        """Record `topics` through `node` into `writer`."""
        self.node = node
        self.writer = writer
        self.pending = list(dict.fromkeys(topics))
        self.subs = {}
        self.counts = dict.fromkeys(self.pending, 0)
        self.lock = threading.Lock()
        self.last_receive = None

    def discover(self) -> None:
        """Subscribe to every pending topic that now has a publisher with a known type."""
        from invdyn_ros.bag.bagio.ros import message_class
        types = dict(self.node.get_topic_names_and_types())
        for topic in list(self.pending):
            names = types.get(topic)
            if not names:
                continue
            msgtype = names[0]
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            latched, qos = self._qos(infos)
            if msgtype not in ros2_typestore().fielddefs:
                print(f'[invdyn_record] skipping {topic}: type {msgtype} unknown to rosbags',
                      file=sys.stderr)
                self.pending.remove(topic)
                continue
            self.writer.add_topic(topic, msgtype, latched=latched)
            self.subs[topic] = self.node.create_subscription(
                message_class(msgtype), topic, self._callback(topic), qos, raw=True)
            self.pending.remove(topic)

    @staticmethod
    def _qos(infos):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                          for i in infos)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=(ReliabilityPolicy.BEST_EFFORT if best_effort
                                      else ReliabilityPolicy.RELIABLE),
                         durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                     else DurabilityPolicy.VOLATILE))
        return latched, qos

    def _callback(self, topic: str):
        def store(data: bytes) -> None:
            now = time.time_ns()
            with self.lock:
                self.writer.write(topic, now, data)
                self.counts[topic] += 1
                self.last_receive = time.monotonic()
        return store

    def summary(self) -> str:
        """One line: messages per topic, topics never seen."""
        seen = ', '.join(f'{t} {n}' for t, n in self.counts.items() if t in self.subs)
        text = f'{sum(self.counts.values())} messages ({seen or "none"})'
        if self.pending:
            text += f'; never published: {", ".join(self.pending)}'
        return text


def record(args, stop) -> Recorder:
    """Record until a stop condition of `args` (or `stop`); return the recorder."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    writer = BagWriter(args.output, compress=not args.no_compress, overwrite=args.overwrite)
    node = rclpy.create_node('invdyn_record')
    recorder = Recorder(node, writer, args.topics)
    try:
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    except ImportError:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
    ok = False
    try:
        recorder.discover()
        spinner.start()
        started = time.monotonic()
        while not stop.is_set():
            with recorder.lock:
                recorder.discover()
            now = time.monotonic()
            if args.duration is not None and now - started >= args.duration:
                break
            if (args.idle_timeout is not None and recorder.last_receive is not None
                    and now - recorder.last_receive >= args.idle_timeout):
                break
            stop.wait(0.1)
        ok = True
    finally:
        stop.set()
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=2.0)
        node.destroy_node()
        with recorder.lock:
            if ok or writer.count:
                writer.close()
            else:
                writer.abort()
    return recorder


def _spin(executor, stop) -> None:
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
    except Exception as err:  # noqa: B902 - shutdown while waiting ends the thread
        if not stop.is_set():
            print(f'[invdyn_record] executor stopped: {err}', file=sys.stderr)
