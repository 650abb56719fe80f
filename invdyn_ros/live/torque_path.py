# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's per-message work on raw CDR bytes: decode, check, compute, encode (no rclpy).

A message's layout is looked up in the configuration's cache (:mod:`invdyn_ros.live.layouts`:
walked once, with its joint-name plan or its refusal); a message of a known layout then costs
a few byte-slice compares, numpy gathers into the configuration's buffers, one compiled RNEA
call and the copy of the answer's bytes. The held inputs (accelerations or a trajectory, the
tip wrench, joint values outside ``joints``, live gravity: :mod:`invdyn_ros.live.inputs`) are
read per joint state. The momentum observer (:mod:`invdyn_ros.live.observer_path`) hooks in
after the torques are published.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Optional, Sequence, Tuple

from invdyn_ros.errors import DynamicsError, StateError
from invdyn_ros.live import cdr, inputs
from invdyn_ros.live.feedforward import Config
from invdyn_ros.live.joint_map import listed
from invdyn_ros.live.layouts import (
    accel_entry, AccelEntry, joint_state_entry, JointStateEntry, nonfinite_joints, Refusal,
    wrench_entry,
)
from invdyn_ros.live.terms import feedforward_torques
from invdyn_ros.live.trajectory import Rejection
import numpy as np

MAX_ACCELERATION = 1e6
"""Largest |θ̈_d| [rad/s² | m/s²] accepted: beyond it the torques overflow, not move a robot."""
MAX_WRENCH = 1e9
"""Largest |component| of a tip wrench [N m | N] accepted, for the same reason."""
_M_F = np.array([3, 4, 5, 0, 1, 2], dtype=np.intp)
"""WrenchStamped carries (force, torque); invdyn_ros orders wrenches (m, f)."""


class TorquePath:
    """
    The three input callbacks of invdyn_node and the answers they publish, on CDR bytes.

    ``activity`` has the counters (``counts``, ``last``) the diagnostics read; ``reject(topic,
    key, detail)`` counts and logs a refusal; ``publish(torques, command)`` sends the answer's
    bytes (``command`` None without an effort_command_topic). :attr:`config` is swapped whole
    by the node; all three callbacks run on one thread.
    """

    def __init__(self, activity: Any, reject: Callable[[str, str, str], None],
                 publish: Callable[[bytes, Optional[bytes]], None]) -> None:
        self.activity = activity
        self.reject = reject
        self.publish = publish
        self.config: Optional[Config] = None
        self.observer: Optional[Any] = None
        """An :class:`invdyn_ros.live.observer_path.ObserverPath`, fed each answered state."""
        # Latest accepted inputs: (receipt time [s], the base model they were checked against,
        # ...). A new URDF drops them; a payload change keeps them.
        self._acc: Optional[Tuple[float, Any, np.ndarray]] = None
        self._wrench: Optional[Tuple[float, Any, Optional[str], np.ndarray]] = None
        # A multi-point trajectory (replacing, and replaced by, a one-point _acc), the
        # held values of joints outside `joints`, and live gravity; gravity and model swaps
        # are serialised by _swap (they run on two threads).
        self._traj: Optional[inputs.TrajectoryInput] = None
        self._hold: Optional[inputs.JointHold] = None
        self._desired_qv: Optional[Tuple[np.ndarray, np.ndarray]] = None
        self.live_gravity = inputs.LiveGravity()
        self._swap = threading.Lock()
        self.state_note = 'measured: no trajectory'
        """What feedforward_state 'desired' uses now, for the diagnostics."""
        self.answered: Optional[Tuple[Config, JointStateEntry, bytes]] = None
        """The configuration, layout and bytes of the last joint state answered: what the
        compiled path (node/native_path.py) answers on."""

    # ------------------------------------------------------------------ joint states
    def joint_state(self, buf: bytes) -> None:
        """Answer one sensor_msgs/JointState (CDR bytes) with the torques, or refuse it."""
        activity = self.activity
        activity.counts['joint_states'] += 1
        now = time.monotonic()
        activity.last['joint_states'] = now
        cfg = self.config
        if cfg is None:
            self.reject('joint_states', 'no_model', 'no robot model yet (waiting for '
                        'robot_description)')
            return
        entry = joint_state_entry(cfg, buf)
        if type(entry) is Refusal:
            self.reject('joint_states', entry.key, entry.detail)
            return
        if entry.refusal is not None:
            self.reject('joint_states', entry.refusal.key, entry.refusal.detail)
            return
        q, v, dtype, take = cfg.q, cfg.v, entry.layout.dtype, entry.take
        pos, vel = entry.position, entry.velocity
        if take is None:  # model joints outside `joints` missing: held values, or refused
            if not self._partial(cfg, buf, entry, now):
                return
        else:
            np.frombuffer(buf, dtype, pos.count, pos.offset).take(take, out=q)
            if vel.count:
                np.frombuffer(buf, dtype, vel.count, vel.offset).take(take, out=v)
            else:
                v.fill(0.0)
            if entry.record.size:
                self._held(cfg).record(entry.record, q[entry.record], v[entry.record], now)
        settings = cfg.settings
        a = cfg.a_zero
        vf = None  # friction at the v given to the torques
        acc = self._acc
        if (acc is not None and acc[1] is cfg.base_model
                and now - acc[0] <= settings.acceleration_timeout):
            a = acc[2]
        elif self._traj is not None:
            a, q, v, vf = self._sampled(cfg, buf, entry.layout, q, v)
        wr = self._wrench
        try:
            w = None
            if (wr is not None and wr[1] is cfg.base_model
                    and now - wr[0] <= settings.wrench_timeout):
                w = wr[3] if wr[2] is None else self._wrench_at_tip(cfg, q, wr[2], wr[3])
                if w is None:
                    return
            tau = feedforward_torques(cfg, q, v, a, w, vf)
        except StateError:
            names, at = (entry.names, take) if take is not None else (
                cfg.names.joints, np.arange(q.size))
            self.reject('joint_states', 'nonfinite', nonfinite_joints(names, at, q, v))
            return
        except DynamicsError as err:
            self.reject('joint_states', 'overflow', str(err))
            return
        if cfg.limits is not None:
            cfg.limits.apply(tau)
        out = cfg.torques
        tau.take(cfg.out_index, out=out.values)
        command = None
        if cfg.command is not None:
            np.copyto(cfg.command.values, out.values)
            command = cfg.command.message()
        stamp = cdr.stamp(buf, entry.layout)
        self.publish(out.message(stamp), command)
        activity.counts['feedforward_torques'] += 1
        answered = self.answered
        if answered is None or answered[1] is not entry or answered[0] is not cfg:
            self.answered = (cfg, entry, buf)
        if self.observer is not None:
            self.observer.joint_state(cfg, buf, entry.names, take, entry.effort, dtype, stamp)

    def _held(self, cfg: Config) -> inputs.JointHold:
        hold = self._hold
        if hold is None or hold.base_model is not cfg.base_model:
            hold = self._hold = inputs.JointHold(cfg.base_model, cfg.q.size)
        return hold

    def _partial(self, cfg: Config, buf: bytes, entry: JointStateEntry, now: float) -> bool:
        """Fill q, v of a message lacking joints outside `joints`; False: not answered."""
        refusal = inputs.fill_partial(self._held(cfg), cfg, buf, entry, now)
        if refusal is not None:
            self.reject('joint_states', 'missing_joint', refusal)
        return refusal is None and entry.answer

    def _sampled(self, cfg: Config, buf: bytes, layout: cdr.Layout, q: np.ndarray,
                 v: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray,
                                         Optional[np.ndarray]]:
        """
        Return (θ̈_d, θ, θ̇, θ̇_f) for the torques: the trajectory at the joint state's stamp.

        θ and θ̇ are q_d and v_d with feedforward_state 'desired' (inputs.desired_use), in
        buffers of their own: ``q`` and ``v`` (cfg.q, cfg.v) keep the measured state for what
        follows the publish. θ̇_f is the velocity friction is evaluated at (friction_velocity),
        None for θ̇ itself. Where the trajectory is stale the measured state stands in for the
        desired one.
        """
        ti = self._traj
        assert ti is not None
        if ti.base_model is not cfg.base_model:
            return cfg.a_zero, q, v, None
        settings = cfg.settings
        stamp = inputs.stamp_ns(buf, layout)
        state, friction = inputs.desired_use(settings, ti)
        if not (state or friction):
            return inputs.sample_into(ti, stamp, settings.acceleration_timeout, False,
                                      cfg.held_a, cfg.a_zero, q, v), q, v, None
        qv = self._desired_qv
        if qv is None or qv[0].size != q.size:
            qv = self._desired_qv = (np.empty(q.size), np.empty(q.size))
        np.copyto(qv[0], q)
        np.copyto(qv[1], v)
        a = inputs.sample_into(ti, stamp, settings.acceleration_timeout, True, cfg.held_a,
                               cfg.a_zero, qv[0], qv[1])
        q_used, v_used = qv if state else (q, v)
        v_friction = qv[1] if friction else v
        return a, q_used, v_used, None if v_friction is v_used else v_friction

    def _wrench_at_tip(self, cfg: Config, q: np.ndarray, frame: str,
                       w: np.ndarray) -> Optional[np.ndarray]:
        # A wrench accepted in another frame is re-expressed at the current θ; should that
        # overflow, the fault is the wrench's, and numpy must not print warnings at 1 kHz.
        with np.errstate(all='ignore'):
            w_tip = cfg.model.wrench_to_tip(q, w, frame)
        if np.isfinite(w_tip).all():
            return w_tip
        self.reject('tip_wrench', 'overflow', f'the wrench in {frame} re-expressed at the tip '
                    'is not finite; the joint state is not answered')
        return None

    # ------------------------------------------------------------------ held inputs
    def _config_for(self, topic: str) -> Optional[Config]:
        cfg = self.config
        if cfg is None:
            self.reject(topic, 'no_model', 'no robot model yet')
        return cfg

    def _accepted(self, topic: str) -> float:
        now = time.monotonic()
        self.activity.last[topic] = now
        self.activity.counts[topic] += 1
        return now

    def accelerations(self, buf: bytes) -> None:
        """Hold θ̈_d from a trajectory_msgs/JointTrajectory (CDR bytes), or refuse it."""
        topic = 'desired_accelerations'
        cfg = self._config_for(topic)
        if cfg is None:
            return
        entry = accel_entry(cfg, buf)
        if type(entry) is not Refusal and entry.trajectory is not None and entry.refusal is None:
            self._trajectory(cfg, buf, entry)
            return
        refusal = entry if type(entry) is Refusal else (
            entry.refusal or self._check_accelerations(cfg, buf, entry))
        if refusal is not None:
            self.reject(topic, refusal.key, refusal.detail)
            return
        self._acc = (self._accepted(topic), cfg.base_model, cfg.held_a)
        if self._traj is not None:
            self._traj = None
            self.state_note = 'measured: a one-point message replaced the trajectory'

    def _trajectory(self, cfg: Config, buf: bytes, entry: AccelEntry) -> None:
        """Hold a multi-point trajectory (replacing what was held), or refuse it."""
        assert entry.trajectory is not None
        ti = inputs.read_trajectory(buf, entry.trajectory, entry.src, entry.dst,
                                    cfg.base_model, cfg.q.size)
        if isinstance(ti, Rejection):
            self.reject('desired_accelerations', ti.key, ti.detail)
            return
        self._traj, self._acc = ti, None
        self._accepted('desired_accelerations')
        self.state_note = ('desired: the trajectory has positions and velocities'
                           if ti.has_state else
                           f'measured: the trajectory ({ti.traj.rule}) has no positions and '
                           'velocities')

    @staticmethod
    def _check_accelerations(cfg: Config, buf: bytes, entry: AccelEntry) -> Optional[Refusal]:
        given, values = entry.scratch, entry.values
        assert values is not None  # None only without points, refused by accel_entry
        np.frombuffer(buf, entry.layout.dtype, values.count, values.offset).take(
            entry.src, out=given)
        largest = np.abs(given).max()
        if not largest <= MAX_ACCELERATION:  # NaN compares false: caught here too
            finite = np.isfinite(given)
            if not finite.all():
                bad = [entry.names[entry.src[k]] for k in np.flatnonzero(~finite)]
                return Refusal('nonfinite', f'accelerations of {listed(bad)} are NaN or inf')
            return Refusal('overflow', f'an acceleration exceeds {MAX_ACCELERATION:g} '
                                       f'(largest {largest:g})')
        # Written only once accepted: the held θ̈_d of a refused message stays as it was.
        held = cfg.held_a
        held.fill(0.0)
        held[entry.dst] = given
        return None

    # ------------------------------------------------------------------ live gravity
    def install(self, cfg: Config) -> None:
        """Make ``cfg`` the configuration in use, with the live gravity if there is one."""
        with self._swap:
            self.config = self.live_gravity.applied(cfg)

    def gravity(self, frame: str, g: Sequence[float]) -> None:
        """Use gravity ``g`` [m/s²] in ``frame`` (a gravity_topic message), or refuse it."""
        cfg = self.config
        topic = cfg.settings.gravity_topic if cfg is not None else 'gravity_topic'
        cfg = self._config_for(topic)
        if cfg is None:
            return
        vec = inputs.gravity_in_base(cfg.base_model, frame, g, topic)
        if isinstance(vec, Rejection):
            self.reject(topic, vec.key, vec.detail)
            return
        now = time.monotonic()
        with self._swap:
            self.live_gravity.accept(cfg.base_model, vec, now)
            current = self.config
            if current is not None:
                self.config = self.live_gravity.applied(current)
        self.activity.counts['gravity'] = self.activity.counts.get('gravity', 0) + 1
        self.activity.last['gravity'] = now

    def wrench(self, buf: bytes) -> None:
        """Hold F_tip from a geometry_msgs/WrenchStamped (CDR bytes), or refuse it."""
        topic = 'tip_wrench'
        cfg = self._config_for(topic)
        if cfg is None:
            return
        if cfg.model.tip_link is None:
            self.reject(topic, 'no_tip_link',
                        'tip_link is not set, so a tip wrench has nowhere to act')
            return
        entry = wrench_entry(cfg, buf)
        if type(entry) is Refusal:
            self.reject(topic, entry.key, entry.detail)
            return
        w = cfg.w_scratch
        np.frombuffer(buf, entry.layout.dtype, 6, entry.offset).take(_M_F, out=w)
        largest = np.abs(w).max()
        refusal = entry.refusal
        if not largest <= MAX_WRENCH:  # NaN compares false: caught here too
            if np.isfinite(w).all():
                refusal = Refusal('overflow', f'wrench (torque, force) {w.tolist()} exceeds '
                                              f'{MAX_WRENCH:g} in a component')
            else:
                refusal = Refusal('nonfinite',
                                  f'wrench (torque, force) {w.tolist()} has NaN or inf')
        if refusal is not None:
            self.reject(topic, refusal.key, refusal.detail)
            return
        np.copyto(cfg.held_w, w)
        self._wrench = (self._accepted(topic), cfg.base_model, entry.frame, cfg.held_w)
