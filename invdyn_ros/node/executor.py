# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
How invdyn_node spins: the input subscriptions on a hot thread, everything else beside it.

Two implementations, one contract — the hot callbacks (joint states, accelerations, wrench) run
one at a time on the spinning thread, and everything else (parameter services, the
robot_description topic, QoS events) on another thread, so that a model build never holds a
torque back:

- ``events`` (:class:`EventsRunner`, the default where rclpy has it): rclpy's EventsExecutor
  (C++, no wait set rebuilt per message) runs the hot subscriptions; a SingleThreadedExecutor on
  a second thread runs the rest. ``EventsExecutor.spin()`` in rclpy 7.1.6 busy-loops without
  running a callback, so a loop drives it with timeouts: ``spin_until_future_complete`` on a
  future that completes only at shutdown runs every callback that comes within SPIN_TIMEOUT,
  where ``spin_once`` would return (and re-enter from Python) after each one; measured, that
  costs ~60 µs of CPU per joint state more.
- ``single_threaded`` (:class:`HotPathExecutor`): one SingleThreadedExecutor runs the hot
  callbacks inline and hands every other callback to a worker thread.

The read-only ``executor`` parameter picks one (default ``auto``: events when available).
"""
from concurrent.futures import ThreadPoolExecutor
import threading
from typing import Any, Callable, List, Optional

from invdyn_ros.live.settings import EXECUTORS
import rclpy
from rclpy.executors import (
    ConditionReachedException, ExternalShutdownException, ShutdownException,
    SingleThreadedExecutor, TimeoutException,
)

KINDS = tuple(k for k in EXECUTORS if k != 'auto')
"""The executors there are (the executor parameter's values but auto)."""
SPIN_TIMEOUT = 0.5
"""Seconds one EventsExecutor spin call runs: how soon the hot loop sees a stop request."""


def events_available() -> bool:
    """Return True if this rclpy has rclpy.experimental.EventsExecutor."""
    try:
        from rclpy.experimental import EventsExecutor  # noqa: F401
    except ImportError:
        return False
    return True


def choose(kind: Optional[str] = None) -> str:
    """Return the executor kind to use: ``kind`` (the executor parameter), auto: the best."""
    kind = kind or 'auto'
    if kind == 'auto':
        return 'events' if events_available() else 'single_threaded'
    if kind not in KINDS:
        raise ValueError(f'executor={kind!r}: expected auto, {" or ".join(KINDS)}')
    if kind == 'events' and not events_available():
        raise ValueError('executor=events: this rclpy has no rclpy.experimental.EventsExecutor')
    return kind


def make(node, kind: Optional[str] = None, context=None):
    """Return a runner (``spin()``, ``shutdown()``, ``kind``) for ``node`` and its hot_group."""
    kind = choose(kind)
    if kind == 'events':
        return EventsRunner(node, node.hot_group, context=context)
    executor = HotPathExecutor(node.hot_group, context=context,
                               logger_name=node.get_logger().name)
    executor.add_node(node)
    return executor


class HotPathExecutor(SingleThreadedExecutor):
    """
    A single-threaded executor that hands every callback outside ``hot_group`` to one worker.

    The hot callbacks run inline as in SingleThreadedExecutor; the parameter services and the
    robot_description subscription run on a worker thread, so a model build there never blocks
    a torque. (rclpy's MultiThreadedExecutor sends everything through a thread pool and does not
    keep up at 1 kHz.) ``_spin_once_impl`` is what spin, spin_once and
    spin_until_future_complete all go through, so the split holds for each of them.
    """

    kind = 'single_threaded'
    # Read by Executor.__del__: set here so that an executor whose __init__ failed (the
    # context shut down meanwhile) is deleted without a second error.
    _sigint_gc = None

    def __init__(self, hot_group, *, context=None, logger_name: str = 'inverse_dynamics') -> None:
        super().__init__(context=context)
        self._hot_group = hot_group
        self._logger_name = logger_name
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix='invdyn_worker')
        self._in_flight = set()
        self._lock = threading.Lock()

    def _spin_once_impl(self, timeout_sec=None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        try:
            handler, entity, _ = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ShutdownException, TimeoutException, ConditionReachedException):
            return
        if entity is None or getattr(entity, 'callback_group', None) is self._hot_group:
            handler()
            handler.result()  # re-raise a callback's exception, as SingleThreadedExecutor does
            return
        with self._lock:
            # A task handed over but not started yet is offered again: never run it twice.
            if handler in self._in_flight:
                return
            self._in_flight.add(handler)
        self._worker.submit(self._run, handler)

    def _run(self, handler) -> None:
        try:
            handler()
            if handler.exception() is not None and self._context.ok():
                rclpy.logging.get_logger(self._logger_name).error(
                    f'callback failed on the worker thread: {handler.exception()!r}')
        finally:
            with self._lock:
                self._in_flight.discard(handler)

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        """Stop spinning, then let the worker finish what it runs."""
        done = super().shutdown(timeout_sec)
        self._worker.shutdown(wait=True, cancel_futures=True)
        return done


class _HotView:
    """
    The node as the EventsExecutor sees it: only its hot callback group.

    The EventsExecutor reads a node's entity lists (subscriptions, timers, clients, services,
    waitables, guards) and sets its ``executor``; this view lists the entities of ``hot_group``
    (the input subscriptions and the QoS-event handlers of joint_states) and nothing else, so
    that the rest stays with the other thread's executor. The QoS events must come along: in a
    wait set they wake it on every message of their subscription.
    """

    def __init__(self, node, hot_group) -> None:
        self._node = node
        self._group = hot_group
        self.executor = None

    def _hot(self, entities) -> List[Any]:
        return [e for e in entities if e.callback_group is self._group]

    @property
    def subscriptions(self) -> List[Any]:
        """Return the node's subscriptions in the hot group."""
        return self._hot(self._node.subscriptions)

    @property
    def waitables(self) -> List[Any]:
        """Return the hot group's QoS-event handlers (waitables of the node)."""
        return self._hot(self._node.waitables)

    @property
    def timers(self) -> List[Any]:
        """Return no timer, client, service or guard condition (the hot group has none)."""
        return []

    clients = services = guards = timers

    def get_logger(self):
        """Return the node's logger (the EventsExecutor logs a failing callback with it)."""
        return self._node.get_logger()


class _RestExecutor(SingleThreadedExecutor):
    """
    A SingleThreadedExecutor for everything of the node outside its hot callback group.

    It is the node's ``executor``, so the node wakes it when entities come or go; it passes the
    wake on to ``also_wake`` (the EventsExecutor), which then picks up hot subscriptions made
    while spinning (a managed node's, on activation).
    """

    _sigint_gc = None

    def __init__(self, hot_group, *, context=None) -> None:
        super().__init__(context=context)
        self._hot_group = hot_group
        self.also_wake: Optional[Callable[[], None]] = None

    def wake(self) -> None:
        """Wake this executor and the hot one."""
        super().wake()
        if self.also_wake is not None:
            self.also_wake()

    def can_execute(self, entity) -> bool:
        """Leave out the hot group (the EventsExecutor has it)."""
        return entity.callback_group is not self._hot_group and super().can_execute(entity)


class EventsRunner:
    """The hot subscriptions on an EventsExecutor, the rest on a SingleThreadedExecutor thread."""

    kind = 'events'

    def __init__(self, node, hot_group, *, context=None) -> None:
        from rclpy.experimental import EventsExecutor
        from rclpy.task import Future
        self.context = context or node.context
        self._never = Future()  # completed by shutdown(): ends the current spin at once
        self.rest = _RestExecutor(hot_group, context=self.context)
        self.rest.add_node(node)
        self.hot = EventsExecutor(context=self.context)
        self.hot.add_node(_HotView(node, hot_group))
        self.rest.also_wake = self.hot.wake
        self._stop = threading.Event()
        self._rest_thread = threading.Thread(target=self._spin_rest, daemon=True,
                                             name='invdyn_rest')

    def _spin_rest(self) -> None:
        try:
            self.rest.spin()
        except ExternalShutdownException:
            pass

    def spin(self) -> None:
        """Spin until shutdown: the hot executor on this thread, the rest on another."""
        self._rest_thread.start()
        try:
            while not self._stop.is_set() and self.context.ok():
                self.hot.spin_until_future_complete(self._never, timeout_sec=SPIN_TIMEOUT)
        except ExternalShutdownException:
            if not self._stop.is_set():
                raise
        finally:
            self._stop.set()

    def wake(self) -> None:
        """Wake both executors."""
        self.rest.wake()

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        """Stop both executors and wait for the rest thread."""
        self._stop.set()
        if not self._never.done():
            self._never.set_result(None)
        done = self.hot.shutdown(timeout_sec)
        done = self.rest.shutdown(timeout_sec) and done
        if self._rest_thread.is_alive():
            self._rest_thread.join(timeout_sec)
        return done
