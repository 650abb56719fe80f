# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's momentum observer on the joint-state path: external torques, tip wrench, collisions.

The torque path (:mod:`invdyn_ros.live.torque_path`) hands every joint state it answered to
:meth:`ObserverPath.joint_state`, with q and v already gathered into the configuration's
buffers. This module reads the message's measured ``effort`` (τ_m), advances the observer
(:class:`invdyn_ros.live.observer.MomentumObserver`) and publishes, as CDR bytes:

- ``external_torques`` (sensor_msgs/JointState): effort = r [N m | N] in ``joints`` order, the
  input's stamp, position and velocity empty;
- ``external_wrench`` (geometry_msgs/WrenchStamped, with a tip_link): F solving J_bᵀ F = r by
  damped least squares (:func:`invdyn_ros.live.observer.external_wrench`, λ = ε = 0.02), the
  wrench the environment exerts ON the tip link, frame_id = tip_link, at its origin;
- ``collision`` (sensor_msgs/JointState), once per onset: name = the joints whose |r| has just
  risen above their threshold, effort = their r, the input's stamp.

A joint state without effort (or with an effort array of another length than its names) is
not observed: its torques went out already, and the diagnostics say the observer is waiting.
The observer starts over on a stamp gap > RESET_AFTER s or a stamp going back, and on every
new configuration (a model reload or payload change): nothing is published while it
(re)initialises. No rclpy here: ``publish(topic, bytes)`` is the node's.
"""
from __future__ import annotations

import struct
import threading
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Tuple

from invdyn_ros.errors import StateError
from invdyn_ros.live import cdr
from invdyn_ros.live.feedforward import Config
from invdyn_ros.live.joint_map import listed
from invdyn_ros.live.observer import (CollisionMonitor, external_wrench, MomentumObserver,
                                      RESET_AFTER)
import numpy as np

NS = 1_000_000_000
_STAMP = struct.Struct('<iI')
_F_M = np.array([3, 4, 5, 0, 1, 2], dtype=np.intp)
"""invdyn_ros's (m, f) to WrenchStamped's (force, torque)."""

OK, WARN, ERROR = 0, 1, 2
"""Diagnostic levels (diagnostic_msgs/DiagnosticStatus's values)."""


class Report(NamedTuple):
    """The observer's diagnostic status: level, message and key/value pairs."""

    level: int
    message: str
    values: List[Tuple[str, str]]


def per_joint(values: Tuple[float, ...], cfg: Config, name: str) -> np.ndarray:
    """
    Return a setting given as one value or one per output joint as (n,) in model joint order.

    Raise StateError naming the parameter when the count fits neither, or when per-joint values
    are given but ``joints`` leaves model joints out (they would have no value).
    """
    n = cfg.model.nq
    if len(values) == 1:
        return np.full(n, float(values[0]))
    if len(values) != len(cfg.joints):
        raise StateError(f'{name} has {len(values)} values: give one, or one per joint '
                         f'({len(cfg.joints)}: {", ".join(cfg.joints)})')
    if len(cfg.joints) != n:
        left = [j for j in cfg.base_model.joint_names if j not in cfg.joints]
        raise StateError(f'{name} has one value per joint of `joints`, which leaves out model '
                         f'joint(s) {listed(left)}: give one value, or list every joint')
    out = np.empty(n)
    out[cfg.out_index] = values
    return out


class State:
    """The observer of one configuration, its collision monitor and output buffers."""

    def __init__(self, cfg: Config) -> None:
        settings = cfg.settings
        model = cfg.model
        self.cfg = cfg
        self.gain = per_joint(settings.observer_gain, cfg, 'observer.gain')
        self.thresholds = per_joint(settings.observer_threshold, cfg,
                                    'observer.collision_threshold')
        self.observer = MomentumObserver(model, self.gain, RESET_AFTER)
        monitor = CollisionMonitor(model.joint_names, self.thresholds)
        self.monitor: Optional[CollisionMonitor] = monitor if monitor.enabled else None
        self.tau = np.zeros(model.nq)
        self.torques = cdr.joint_state_template(cfg.joints)
        self.wrench = (None if model.tip_link is None
                       else cdr.wrench_stamped_template(model.tip_link))


def check(cfg: Config) -> str:
    """Return why ``cfg``'s observer settings do not fit its model, or '' (also when off)."""
    if not cfg.settings.observer_enabled:
        return ''
    try:
        State(cfg)
    except StateError as err:
        return str(err)
    return ''


def warm_up(cfg: Config) -> None:
    """Load the observer's compiled kernels with ``cfg``'s model (not on the first message)."""
    model = cfg.model
    n = model.nq
    obs = MomentumObserver(model, 1.0)
    zero = np.zeros(n)
    obs.update(0, zero, zero, zero)
    r = obs.update(1_000_000, zero, zero, zero)
    if model.tip_link is not None:
        external_wrench(model, zero, r)


class ObserverPath:
    """
    The observer's share of the joint-state callback, and what the diagnostics read.

    ``publish(topic, message)`` sends CDR bytes on ``external_torques``, ``external_wrench``
    or ``collision``; the first two only while :attr:`listening` says someone subscribes.
    Counters are written on the hot thread and read by the diagnostics thread (ints and list
    appends: atomic in CPython; the collision log has a lock).
    """

    def __init__(self, publish: Callable[[str, bytes], None]) -> None:
        self.publish = publish
        self.listening = {'external_torques': True, 'external_wrench': True}
        """Whether a topic has subscribers (the node keeps it up to date from its publishers'
        matched events): r and F are encoded and published only for someone. The observer and
        the collision monitor run either way, and ``collision`` is always published."""
        self._state: Optional[State] = None
        self.counts: Dict[str, int] = dict.fromkeys(
            ('observed', 'no_effort', 'nonfinite_effort', 'restarts', 'collisions'), 0)
        self.waiting = ''
        """Why the last joint state was not observed ('' when it was)."""
        self._onsets: List[Tuple[str, float, float]] = []
        self._lock = threading.Lock()
        self._reported = dict(self.counts)
        self.native: Optional[Callable[[], Dict[str, int]]] = None
        """Counts of the node's compiled path, which steps this observer too (its arrays)."""
        self._waiting_mark = 0

    def reset(self) -> None:
        """Drop the observer: the next joint state starts it over."""
        self._state = None

    @property
    def state(self) -> Optional[State]:
        """Return the observer of the configuration in use (None before the first state)."""
        return self._state

    def totals(self, native: Optional[Dict[str, int]] = None) -> Dict[str, int]:
        """Return the counts of both paths that step this observer (Python's and compiled)."""
        counts = dict(self.counts)
        for key, value in (self._native_counts() if native is None else native).items():
            counts[key] += value
        return counts

    def _native_counts(self) -> Dict[str, int]:
        return self.native() if self.native is not None else {}

    def _wait(self, text: str) -> None:
        """Say why this joint state is not observed, until one is (here or compiled)."""
        self.waiting = text
        self._waiting_mark = self._native_counts().get('observed', 0)

    def start(self, cfg: Config) -> Optional[State]:
        """Start the observer over on ``cfg`` (the next joint state initialises it)."""
        return self._switch(cfg)

    def _switch(self, cfg: Config) -> Optional[State]:
        try:
            state = State(cfg)
        except StateError as err:  # checked at load (:func:`check`): only a stand-in's config
            self.waiting = str(err)
            return None
        self._state = state
        return state

    def joint_state(self, cfg: Config, buf: bytes, names: Tuple[str, ...],
                    take: Optional[np.ndarray], effort: cdr.Array, dtype: Any,
                    stamp: bytes) -> None:
        """
        Observe one answered joint state; cfg.q and cfg.v hold its q and v already.

        ``take`` is each model joint's index in ``names``; None for a partial state, which is
        not observed (counted as without effort: the held joints have no measured torque).
        """
        state = self._state
        if state is None or state.cfg is not cfg:
            state = self._switch(cfg)
            if state is None:
                return
        counts = self.counts
        if take is None:
            counts['no_effort'] += 1
            self._wait('joint_states lack model joints (held from other messages, '
                       "joint_state_hold): the observer needs every joint's measured torque")
            return
        if effort.count != len(names):
            counts['no_effort'] += 1
            self._wait(f'joint_states carry no effort ({effort.count} values for '
                       f'{len(names)} names): the observer needs the measured torque')
            return
        np.frombuffer(buf, dtype, effort.count, effort.offset).take(take, out=state.tau)
        sec, nsec = _STAMP.unpack(stamp)
        observer = state.observer
        restarts = observer.restarts
        stamp_ns = sec * NS + nsec
        try:
            r = observer.update(stamp_ns, cfg.q, cfg.v, state.tau)
        except StateError:
            counts['nonfinite_effort'] += 1
            bad = [names[take[k]] for k in np.flatnonzero(~np.isfinite(state.tau))]
            self._wait(f'effort of {listed(bad)} is NaN or inf' if bad else
                       'the observer could not use this joint state (not finite)')
            return
        self.waiting = ''
        counts['observed'] += 1
        if observer.restarts != restarts:
            counts['restarts'] += 1
        if r is None:  # (re)initialising; a restart also ends the collisions
            if state.monitor is not None:
                state.monitor.update(0, None)
            return
        listening = self.listening
        if listening['external_torques']:
            out = state.torques
            r.take(cfg.out_index, out=out.values)
            self.publish('external_torques', out.message(stamp))
        if state.wrench is not None and listening['external_wrench']:
            F = external_wrench(cfg.model, cfg.q, r)   # compiled: no numpy warnings to silence
            F.take(_F_M, out=state.wrench.values)
            self.publish('external_wrench', state.wrench.message(stamp))
        if state.monitor is not None:
            onsets = state.monitor.update(stamp_ns, r)
            if onsets:
                self.collision(state, onsets, stamp)

    def collision(self, state: State, onsets: List[Any], stamp: bytes) -> None:
        """Publish one collision event and keep it for the diagnostics."""
        joint_names = state.cfg.model.joint_names
        names = [joint_names[c.joint] for c in onsets]
        event = cdr.joint_state_template(names)
        event.values[:] = [c.value for c in onsets]
        self.publish('collision', event.message(stamp))
        self.counts['collisions'] += len(onsets)
        with self._lock:
            self._onsets += [(joint_names[c.joint], c.value, float(state.thresholds[c.joint]))
                             for c in onsets]

    # ------------------------------------------------------------------ diagnostics (thread)
    def report(self) -> Report:
        """Return the status since the previous call: ERROR after a collision onset."""
        native = self._native_counts()
        counts = self.totals(native)
        prev, self._reported = self._reported, counts
        with self._lock:
            onsets, self._onsets = self._onsets, []
        state = self._state
        values = [(f'observer {k}', str(v)) for k, v in counts.items()]
        active: Tuple[str, ...] = ()
        if state is not None:
            cfg = state.cfg
            values.append(('observer gain [1/s]', _listed(state.gain[cfg.out_index])))
            values.append(('collision threshold', _listed(state.thresholds[cfg.out_index])))
            last = state.observer.estimate
            if last is not None:
                values += [(f'external torque {j}', f'{last[i]:.3f}')
                           for j, i in zip(cfg.joints, cfg.out_index)]
            if state.monitor is not None:
                active = state.monitor.active_joints()
        if onsets or active:
            hits = [f'{j} (|r| = {abs(v):.3g} > {t:.3g})' for j, v, t in onsets]
            hits += [f'{j} (still)' for j in active if j not in {o[0] for o in onsets}]
            return Report(ERROR, 'collision at ' + ', '.join(hits), values)
        waiting = self.waiting
        if waiting and native.get('observed', 0) > self._waiting_mark:
            waiting = self.waiting = ''   # the compiled path observed since
        if waiting:
            return Report(WARN, f'observer waiting: {waiting}', values)
        if counts['observed'] == prev['observed']:
            return Report(OK, 'observer idle: no joint_states with effort', values)
        return Report(OK, 'observing external torques', values)


def _listed(x: np.ndarray) -> str:
    return ', '.join(f'{v:g}' for v in x)
