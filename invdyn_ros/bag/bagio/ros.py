# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The rclpy side shared by invdyn_play and invdyn_record: message classes, QoS, signals.

Only the player and the recorder import this module; invdyn_check never does.
"""
from __future__ import annotations

import importlib
import signal
import sys
import threading
from typing import Any, Callable, Optional, Tuple

from invdyn_ros.errors import BagError
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
               'best_effort': ReliabilityPolicy.BEST_EFFORT}
DURABILITY = {'volatile': DurabilityPolicy.VOLATILE,
              'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}
HISTORY = {'keep_last': HistoryPolicy.KEEP_LAST, 'keep_all': HistoryPolicy.KEEP_ALL}


def message_class(msgtype: str):
    """Return the rclpy message class of 'pkg/msg/Name'; raise BagError if not installed."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise BagError(f'message type {msgtype!r} is not of the form pkg/msg/Name')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise BagError(f'message type {msgtype} is not installed (no Python module '
                       f'{parts[0]}.{parts[1]} with {parts[2]})') from None


def qos_profile(latched: bool, reliability: Optional[str] = None, depth: int = 100,
                override: Optional[dict] = None) -> QoSProfile:
    """
    Return the QoS of one topic: reliable keep-last(depth), transient local if latched.

    `reliability` ('reliable' | 'best_effort') and `override` (keys reliability, durability,
    history, depth as in `ros2 bag play --qos-profile-overrides-path`) take precedence.
    """
    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1 if latched else depth,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                     else DurabilityPolicy.VOLATILE))
    if reliability:
        profile.reliability = RELIABILITY[reliability]
    for key, value in (override or {}).items():
        table = {'reliability': RELIABILITY, 'durability': DURABILITY, 'history': HISTORY}
        if key == 'depth':
            profile.depth = int(value)
        elif key in table and str(value).lower() in table[key]:
            setattr(profile, key, table[key][str(value).lower()])
        else:
            raise BagError(f'QoS override {key}: {value!r} is not understood')
    return profile


class StopFlag:
    """A threading.Event set by SIGINT/SIGTERM, so long sleeps end at once on a signal."""

    def __init__(self) -> None:
        """Install the handlers (the process must have called rclpy.init without its own)."""
        self.event = threading.Event()
        self.signal: Optional[int] = None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)

    def _handle(self, signum, _frame) -> None:
        self.signal = signum
        self.event.set()

    def is_set(self) -> bool:
        """Return True once a signal arrived (or `set` was called)."""
        return self.event.is_set()

    def set(self) -> None:  # noqa: A003 - the threading.Event name, on purpose
        """Ask the loop to stop."""
        self.event.set()

    def wait(self, seconds: float) -> bool:
        """Sleep up to `seconds` [s]; return True if stopped meanwhile."""
        return self.event.wait(max(0.0, seconds))


def run_with_rclpy(prog: str, work: Callable[[StopFlag], Any]) -> Tuple[int, Any]:
    """
    Run ``work(stop)`` between rclpy.init (no rclpy signal handlers) and rclpy.try_shutdown.

    Answer (0, its result), or (2, None) after printing ``prog: reason`` for a BagError: the
    exit status and result of the player's and the recorder's main.
    """
    stop = StopFlag()  # before importing rclpy: a signal during that second is not lost
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        return 0, work(stop)
    except BagError as err:
        print(f'{prog}: {err}', file=sys.stderr)
        return 2, None
    finally:
        rclpy.try_shutdown()
