# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What invdyn_node counts, and its /diagnostics status built from that (no rclpy here).

Counters are written by the torque path and read by the diagnostics thread; the refusal table
is shared by both threads and guarded by a lock. Times are time.monotonic() seconds.
"""
import threading
import time
from typing import Callable, Dict, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

RATES = ('joint_states', 'feedforward_torques', 'desired_accelerations', 'tip_wrench')
"""Topics whose message rates [Hz] the status reports."""
AGES = ('joint_states', 'desired_accelerations', 'tip_wrench')
"""Inputs whose age [s] (time since the last message) the status reports."""
STALE_JOINT_STATES = 1.0
"""Seconds without joint_states after which the status is WARN."""


class Activity:
    """Message counts, refusals by reason and input ages of one node."""

    def __init__(self, warn_period: float) -> None:
        self.warn_period = warn_period
        self.counts: Dict[str, int] = dict.fromkeys(RATES + ('robot_description',), 0)
        self.last: Dict[str, Optional[float]] = dict.fromkeys(AGES)
        self.rejected: Dict[str, int] = {}
        self._warned: Dict[str, Tuple[float, int]] = {}
        self._lock = threading.Lock()
        self._prev = (time.monotonic(), dict(self.counts), 0)
        self.native: Optional[Callable[[], Tuple[int, int, Optional[float]]]] = None
        """The compiled path's (joint states, torques, last receipt [s]), counted apart."""

    def retire_native(self) -> None:
        """
        Fold the compiled path's counts into ours as it goes (a managed node's deactivate).

        Without it the totals would fall back by what it answered, and the next status after
        an activation would show negative rates.
        """
        native, self.native = self.native, None
        if native is None:
            return
        js, answered, received = native()
        self.counts['joint_states'] += js
        self.counts['feedforward_torques'] += answered
        if received is not None and (self.last['joint_states'] or 0.0) < received:
            self.last['joint_states'] = received

    def refuse(self, key: str, now: float) -> Optional[int]:
        """
        Count a refusal under ``key`` (``topic/reason``).

        Answer None when a warning about ``key`` was given less than ``warn_period`` ago (this
        one is then only counted), else how many were counted silently since that warning.
        """
        with self._lock:
            self.rejected[key] = self.rejected.get(key, 0) + 1
            last = self._warned.get(key)
            if last is not None and now - last[0] < self.warn_period:
                self._warned[key] = (last[0], last[1] + 1)
                return None
            self._warned[key] = (now, 0)
        return last[1] if last else 0

    def status(self, name: str, cfg, now: float) -> DiagnosticStatus:
        """Return the status since the previous call: rates, ages, refusals, the model."""
        prev_t, prev_counts, prev_total = self._prev
        dt = max(now - prev_t, 1e-9)
        counts, last = dict(self.counts), dict(self.last)
        if self.native is not None:
            js, answered, received = self.native()
            counts['joint_states'] += js
            counts['feedforward_torques'] += answered
            if received is not None and (last['joint_states'] or 0.0) < received:
                last['joint_states'] = received
        with self._lock:
            rejected = dict(self.rejected)
        total = sum(rejected.values())
        self._prev = (now, counts, total)
        values = [KeyValue(key=f'{k} rate [Hz]', value=f'{(counts[k] - prev_counts[k]) / dt:.1f}')
                  for k in RATES]
        values += [KeyValue(key=f'{k} age [s]', value='never' if t is None else f'{now - t:.3f}')
                   for k, t in last.items()]
        values.append(KeyValue(key='rejected total', value=str(total)))
        values += [KeyValue(key=f'rejected {k}', value=str(c))
                   for k, c in sorted(rejected.items())]
        values.append(KeyValue(key='model', value=cfg.model.summary() if cfg else 'none'))
        values.append(KeyValue(key='joints', value=', '.join(cfg.joints) if cfg else ''))
        values += tuning(cfg)
        fixups = cfg.model.warnings if cfg else ()
        values.append(KeyValue(key='model warnings', value=str(len(fixups))))
        values += [KeyValue(key=f'model warning {i}', value=text)
                   for i, text in enumerate(fixups, start=1)]
        last_js = last['joint_states']
        if cfg is None:
            level, text = DiagnosticStatus.ERROR, 'no robot model: waiting for robot_description'
        elif total > prev_total:
            level, text = DiagnosticStatus.WARN, f'{total - prev_total} messages refused'
        elif last_js is None or now - last_js > STALE_JOINT_STATES:
            level, text = DiagnosticStatus.WARN, 'no joint_states in the last second'
        else:
            level, text = DiagnosticStatus.OK, 'computing feed-forward torques'
        return DiagnosticStatus(level=level, name=f'{name}: feed-forward torques', message=text,
                                hardware_id=cfg.model.robot_name if cfg else '', values=values)


def inputs_status(status: DiagnosticStatus, path, settings, now: float) -> None:
    """Add the held inputs to ``status``: feedforward_state in use, live gravity (WARN stale)."""
    values = status.values
    if settings.feedforward_state == 'desired':
        values.append(KeyValue(key='feedforward state', value=path.state_note))
    if settings.gravity_topic:
        text, stale = path.live_gravity.report(settings.gravity_topic, settings.gravity_timeout,
                                               now)
        values.append(KeyValue(key='gravity', value=text))
        if stale and status.level != DiagnosticStatus.ERROR:
            status.message = text if status.level == DiagnosticStatus.OK else (
                f'{status.message}; {text}')
            status.level = DiagnosticStatus.WARN


def tuning(cfg) -> List[KeyValue]:
    """Return the parameters file in use (or none) and what the published torque sums."""
    if cfg is None:
        return [KeyValue(key='model parameters file', value='none'),
                KeyValue(key='feedforward terms', value=''),
                KeyValue(key='friction velocity', value='')]
    settings = cfg.settings
    return [KeyValue(key='model parameters file', value=settings.model_parameters_file or 'none'),
            KeyValue(key='feedforward terms', value=', '.join(settings.feedforward_terms)),
            KeyValue(key='friction velocity', value=settings.friction_velocity)]


def observer_status(name: str, report, cfg) -> DiagnosticStatus:
    """
    Return the observer's status (:class:`invdyn_ros.live.observer_path.Report`) as a message.

    ERROR after a collision onset since the last status, naming the joints; WARN while the
    observer waits for joint states with effort; OK otherwise.
    """
    return DiagnosticStatus(level=bytes([report.level]),
                            name=f'{name}: external torque observer', message=report.message,
                            hardware_id=cfg.model.robot_name if cfg else '',
                            values=[KeyValue(key=k, value=v) for k, v in report.values])
