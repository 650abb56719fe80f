# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check's desired inputs from a trajectory_msgs/JointTrajectory topic, as invdyn_node's.

Messages: joint_names in any order, matched to the model by name (names that are not
model joints are ignored; model joints a message does not name get zero acceleration and keep
their measured position and velocity):

- **One point** keeps its meaning: ``points[0].accelerations``, paired with the joint states as
  before (equal header stamps, else the latest received, zero when older than the timeout).
- **Several points** form a trajectory built and sampled by :mod:`invdyn_ros.live.trajectory`
  (the node's implementation: JointTrajectoryController's splines), starting at its header stamp
  (its receive time, the bag's log time, when zero). Refused ones (``not_increasing``,
  ``ragged``, ``nonfinite``, ``too_many_points``) are dropped and counted per key: the input held
  before stays the active one, as in the node.

Each joint state is answered from the latest accepted message received (logged) before it,
ties in bag order: a trajectory is sampled at the joint state's header stamp (its log time when
zero), the first point before the first point, the last position with zero velocity and
acceleration after the last, and from the timeout past the last point it is stale (zero
acceleration, measured state, counted as stale); a one-point message is paired as above.

``feedforward_state`` ``desired`` takes q_d, v_d from that input: a trajectory's sample, or a
one-point message's positions and velocities. An input without positions and velocities (an
acceleration-only trajectory) falls back to the measured state, counted (``fallback``).
Units: stamps [ns], time_from_start [s], q [rad | m], v [rad/s | m/s], a [rad/s² | m/s²].
"""
from __future__ import annotations

from collections import Counter
from typing import Any, Sequence

from invdyn_ros.bag.bagio import align
from invdyn_ros.bag.bagio.msgs import stamp_ns
from invdyn_ros.errors import BagError
from invdyn_ros.live import trajectory
from invdyn_ros.live.joint_map import JointMap
import numpy as np

FEEDFORWARD_STATES = ('measured', 'desired')
"""--feedforward-state choices (invdyn_node's ``feedforward_state`` parameter)."""
FIELDS = ('positions', 'velocities', 'accelerations')


def _duration(d) -> float:
    return float(d.sec) + float(d.nanosec) * 1e-9


def _points(names: Sequence[str], points: Sequence[Any]) -> tuple:
    """Return (times, arrays per field or None), or a Rejection: a field in every point or none."""
    width = len(names)
    arrays = []
    for name in FIELDS:
        lengths = [len(getattr(p, name)) for p in points]
        if not any(lengths):
            arrays.append(None)
            continue
        bad = [k for k, n in enumerate(lengths) if n != width]
        if bad:
            return trajectory.Rejection('ragged', f'points[{bad[0]}].{name} has '
                                                  f'{lengths[bad[0]]} values for {width} '
                                                  'joint names')
        arrays.append(np.array([getattr(p, name) for p in points], dtype=np.float64))
    return [_duration(p.time_from_start) for p in points], arrays


class Tracker:
    """Decodes a JointTrajectory topic into held rows and pairs joint states with them."""

    def __init__(self, joint_names: Sequence[str], topic: str, timeout: float,
                 state: str) -> None:
        """Prepare for model ``joint_names``; ``timeout`` [s]; ``state`` measured or desired."""
        self.names = tuple(joint_names)
        self.topic = topic
        self.timeout = float(timeout)
        self.desired = state == 'desired'
        self.state = state
        self.plans = JointMap(self.names, cache_size=1 << 16)
        self.accepted = 0
        """Trajectories (several points) accepted."""
        self.refused: Counter = Counter()
        self.first_refusal: dict[str, str] = {}
        self.sampled = 0
        """Joint states answered from a (fresh) trajectory's sample."""
        self.stale = 0
        """Joint states whose latest input is a trajectory past its last point + timeout."""
        self.fallback = 0
        """Joint states computed from the measured state although desired was asked."""

    # -- decoding ------------------------------------------------------------------------------
    def series(self, items: Sequence[tuple[int, Any]], where: str) -> tuple:
        """Return the rows (log, stamp, values) of decoded messages [(log_ns, msg)]."""
        n = len(self.names)
        keep, log, stamps, traj = [], [], [], []
        acc = np.zeros((len(items), n))
        q_d, v_d = np.zeros((len(items), n)), np.zeros((len(items), n))
        given = np.zeros((len(items), n), dtype=bool)
        for k, (t_log, msg) in enumerate(items):
            if not msg.points:
                raise BagError(f'{where}: a JointTrajectory without points')
            names = msg.joint_names
            plan = self.plans(names)
            if not plan.dst.size:
                raise BagError(f'{where}: joint names {list(names)} name no joint of the URDF '
                               f'(it has {list(self.names)})')
            stamp = stamp_ns(msg.header)
            if len(msg.points) == 1:
                point = msg.points[0]
                data = point.accelerations
                if len(data) != len(names):
                    raise BagError(f'{where}: {len(data)} accelerations for {len(names)} joint '
                                   'names')
                acc[k, plan.dst] = np.asarray(data, dtype=float)[plan.src]
                if len(point.positions) == len(names) == len(point.velocities):
                    q_d[k, plan.dst] = np.asarray(point.positions, dtype=float)[plan.src]
                    v_d[k, plan.dst] = np.asarray(point.velocities, dtype=float)[plan.src]
                    given[k, plan.dst] = True
                built: Any = None
            else:
                start = stamp if stamp else int(t_log)
                parts = _points(names, msg.points)
                built = parts if isinstance(parts, trajectory.Rejection) else \
                    trajectory.build(start, parts[0], *parts[1])
                if isinstance(built, trajectory.Rejection):
                    self.refused[built.key] += 1
                    self.first_refusal.setdefault(built.key, built.detail)
                    continue
                self.accepted += 1
                stamp = start  # always set: a trajectory's row never flips the stamp flag
                built = (built, plan.src, plan.dst)
            keep.append(k)
            log.append(int(t_log))
            stamps.append(stamp)
            traj.append(built)
        rows = np.array(keep, dtype=np.intp)
        objects = np.empty(len(traj), dtype=object)
        objects[:] = traj
        values = {'acceleration': acc[rows], 'desired_q': q_d[rows], 'desired_v': v_d[rows],
                  'desired_given': given[rows], 'trajectory': objects,
                  'is_trajectory': np.array([t is not None for t in traj], dtype=bool)}
        return np.array(log, dtype=np.int64), np.array(stamps, dtype=np.int64), values

    # -- pairing -------------------------------------------------------------------------------
    def pair(self, held: Any, stamp: np.ndarray, log: np.ndarray, q: np.ndarray,
             v: np.ndarray, by_stamp: bool) -> tuple:
        """
        Return (a, q, v, stale, by_log) for joint states (stamp, log [ns]; measured q, v).

        ``held`` holds the topic's rows (log, stamp, values of :meth:`series`); ``by_stamp``:
        pair one-point messages by header stamps (else receive times). ``stale`` counts the
        joint states left without a fresh input (zero acceleration), ``by_log`` the one-point
        pairings that fell back to the receive time.
        """
        count, n = stamp.shape[0], len(self.names)
        a = np.zeros((count, n))
        q_out, v_out = (q.copy(), v.copy()) if self.desired else (q, v)
        values = held.values
        if not held.log.size or 'is_trajectory' not in values:
            self.fallback += count if self.desired else 0
            by_log = count if by_stamp else 0  # as the exact pairing counts a miss
            return a, q_out, v_out, count, by_log
        is_traj = values['is_trajectory']
        current = align.hold_last(held.log, log)
        mode = (current >= 0) & is_traj[np.maximum(current, 0)]
        stale, by_log = self._one_point(held, np.flatnonzero(~mode), stamp, log, q, v, by_stamp,
                                        (a, q_out, v_out))
        # A trajectory is sampled on the joint state's clock: its stamp, or its log time.
        t_sample = np.where(stamp > 0, stamp, log)
        for row in np.unique(current[mode]):
            sel = np.flatnonzero(mode & (current == row))
            traj, src, dst = values['trajectory'][row]
            fresh = ~np.asarray(traj.stale(t_sample[sel], self.timeout))
            stale += int(np.sum(~fresh))
            self.stale += int(np.sum(~fresh))
            if self.desired:
                self.fallback += int(np.sum(~fresh))
            sel = sel[fresh]
            if not sel.size:
                continue
            s = traj.sample(t_sample[sel])
            cells = np.ix_(sel, dst)
            a[cells] = s.a[:, src]
            self.sampled += sel.size
            if self.desired and traj.has_state:
                q_out[cells], v_out[cells] = s.q[:, src], s.v[:, src]
            elif self.desired:
                self.fallback += sel.size
        return a, q_out, v_out, stale, by_log

    def _one_point(self, held: Any, rest: np.ndarray, stamp: np.ndarray, log: np.ndarray,
                   q: np.ndarray, v: np.ndarray, by_stamp: bool, out: tuple) -> tuple:
        """Pair joint states ``rest`` with the one-point rows (latest not after); fill ``out``."""
        a, q_out, v_out = out
        values = held.values
        ones = np.flatnonzero(~values['is_trajectory'])
        idx, age, by_log = align.pair_rows(held.stamp[ones], held.log[ones], stamp[rest],
                                           log[rest], True, by_stamp)
        fresh = (idx >= 0) & (age <= self.timeout * 1e9)
        stale = int(np.sum(~fresh))
        if self.desired:
            self.fallback += stale
        if not ones.size or not fresh.any():
            return stale, by_log
        dst, src = rest[fresh], ones[idx[fresh]]
        a[dst] = values['acceleration'][src]
        if self.desired:
            given = values['desired_given'][src]
            self.fallback += int(np.sum(~given.any(axis=1)))
            q_out[dst] = np.where(given, values['desired_q'][src], q[dst])
            v_out[dst] = np.where(given, values['desired_v'][src], v[dst])
        return stale, by_log

    # -- report --------------------------------------------------------------------------------
    def report(self) -> dict:
        """Return the JSON keys: feedforward_state, measured_state_fallback, trajectories."""
        return {'feedforward_state': self.state,
                'measured_state_fallback': self.fallback if self.desired else 0,
                'trajectories': {'accepted': self.accepted, 'sampled': self.sampled,
                                 'stale': self.stale, 'refused': dict(sorted(
                                     self.refused.items()))}}

    def notes(self, total: int) -> list:
        """Return the report's notes on trajectories and the desired state."""
        notes = []
        if self.accepted or self.refused:
            notes.append(f'{self.accepted} multi-point trajectories on {self.topic} sampled at '
                         f'{self.sampled} joint states (JointTrajectoryController splines; '
                         f'{self.stale} past the last point + {self.timeout:g} s: stale)')
        for key, count in sorted(self.refused.items()):
            notes.append(f'{count} trajectories refused as {key} (first: '
                         f'{self.first_refusal[key]})')
        if self.desired:
            notes.append(f'feedforward state desired: {self.fallback} of {total} joint states '
                         'used the measured state (no fresh input, or one without positions '
                         'and velocities)')
        return notes


def untracked(state: str, total: int) -> tuple[dict, list]:
    """Return (JSON keys, notes) when the accelerations come from no JointTrajectory topic."""
    desired = state == 'desired'
    notes = [f'feedforward state desired: all {total} joint states used the measured state '
             '(the accelerations come with no positions and velocities)'] if desired else []
    return {'feedforward_state': state, 'measured_state_fallback': total if desired else 0,
            'trajectories': None}, notes
