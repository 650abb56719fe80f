# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The executor of invdyn_node: hot callbacks inline, everything else on one worker thread."""
from concurrent.futures import ThreadPoolExecutor
import threading
from typing import Callable, Optional

import rclpy
from rclpy.executors import (
    ConditionReachedException, ShutdownException, SingleThreadedExecutor, TimeoutException,
)


class HotPathExecutor(SingleThreadedExecutor):
    """
    A single-threaded executor that hands every callback outside ``hot_group`` to one worker.

    The hot callbacks (joint states, accelerations, wrench) run inline as in
    SingleThreadedExecutor; the parameter services and the robot_description subscription run
    on a worker thread, so a model build there never blocks a torque. (rclpy's
    MultiThreadedExecutor sends everything through a thread pool and does not keep up at 1 kHz.)
    ``_spin_once_impl`` is what spin, spin_once and spin_until_future_complete all go through,
    so the split holds for each of them.
    """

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
