# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's held inputs: trajectories, held joint values and live gravity.

The torque path (:mod:`invdyn_ros.live.torque_path`) keeps what it accepted here and reads it
per joint state:

- :class:`TrajectoryInput`, a multi-point JointTrajectory on ``desired_accelerations`` made a
  :class:`invdyn_ros.live.trajectory.Trajectory` over the model joints it names, and
  :func:`sample_into`, the per-joint-state sample (a bisection and one polynomial sum,
  compiled: the function invdyn_node's compiled callback calls too), with
  :func:`desired_use`, which of the sampled state the torques use;
- :class:`JointHold`, the latest position and velocity of each model joint outside ``joints``
  seen on ``joint_states`` (receipt time.monotonic() [s]), for messages that lack them;
- :func:`gravity_in_base`, a geometry_msgs/Vector3Stamped checked and re-expressed in base_link.

Stamps are integer nanoseconds of the joint states' clock; a zero stamp stands for the time of
receipt (time.time_ns(), the system clock ROS stamps use by default).
"""
from __future__ import annotations

import dataclasses
import math
import struct
import time
from typing import Any, NamedTuple, Optional, Sequence, Tuple, Union

from invdyn_ros.live import cdr
from invdyn_ros.live import terms as terms_mod
from invdyn_ros.live.joint_map import listed
from invdyn_ros.live.trajectory import build, MAX_POINTS, NS, Rejection, Sample, Trajectory
import numpy as np

GRAVITY_RANGE = (5.0, 15.0)
"""Accepted |g| [m/s²] on gravity_topic: outside it the vector is a unit slip (g in units of
g, mm/s²) or a driver fault, not the gravity of a place a robot works."""
_FIELDS = ('positions', 'velocities', 'accelerations')


_STAMP = {order: struct.Struct(order + 'iI') for order in ('<', '>')}


def stamp_ns(buf: bytes, layout: cdr.Layout) -> int:
    """Return the header stamp of ``buf`` [ns]; a zero stamp: the time of receipt."""
    sec, nsec = _STAMP[layout.order].unpack_from(buf, 4)
    ns: int = sec * NS + nsec
    return ns if ns else time.time_ns()


def layout_refusal(tr: cdr.TrajectoryLayout) -> Optional[Rejection]:
    """Return why a multi-point layout cannot be a trajectory (its numbers aside), or None."""
    if tr.points > MAX_POINTS:
        return Rejection('too_many_points', f'{tr.points} points, more than {MAX_POINTS}')
    n = len(tr.names)
    for i, field in enumerate(_FIELDS):
        counts = [point[i].count for point in tr.fields]
        if any(counts) and any(c != n for c in counts):
            k = next(k for k, c in enumerate(counts) if c != n)
            return Rejection('ragged', f'points[{k}].{field} has {counts[k]} values for {n} '
                                       f'joint_names (a field is given in every point or in '
                                       'none)')
    if not any(tr.fields[0][i].count for i in range(3)):
        return Rejection('malformed', 'points carry no positions, velocities or accelerations')
    return None


class TrajectoryInput(NamedTuple):
    """An accepted trajectory over the model joints ``dst`` (model indices), ready to sample."""

    base_model: Any
    traj: Trajectory
    dst: np.ndarray
    """(m,) int64: the model joint of each trajectory joint."""
    has_state: bool
    end_ns: int
    """The stamp of the last point [ns]."""
    qva: np.ndarray
    """(K-1, 6, 3 m): per segment, the coefficients of dt^0..dt^5 in [q | v | a]."""
    ends: np.ndarray
    """(2, 3, m): (q, v, a) held before the first point and after the last (zeros: not given)."""

    def stale_ns(self, timeout: float) -> int:
        """Return the stamp [ns] after which it is stale (``timeout`` [s] past its last point)."""
        return min(self.end_ns + round(timeout * NS), _INT64_MAX)


_INT64_MAX = 2 ** 63 - 1


def _qva(traj: Trajectory) -> np.ndarray:
    """Return the q, v, a polynomial coefficients of each segment (see TrajectoryInput.qva)."""
    c = traj.coeffs
    out = np.zeros(c.shape[:2] + (3,) + c.shape[2:])
    if traj.rule == 'derivatives':  # rows 0-1 the velocity's line, 2-3 the acceleration's
        out[:, :2, 1], out[:, :2, 2] = c[:, 0:2], c[:, 2:4]
    else:
        i = np.arange(6)[None, :, None]
        out[:, :, 0] = c
        out[:, :5, 1] = (i[:, 1:] * c[:, 1:])
        out[:, :4, 2] = (i[:, 2:] * (i[:, 2:] - 1) * c[:, 2:])
    return np.ascontiguousarray(out.reshape(c.shape[0], 6, -1))


def _held(sample: Sample, m: int) -> np.ndarray:
    """Return a held Sample as (3, m) rows q, v, a (zeros where not given)."""
    return np.array([np.zeros(m) if x is None else x for x in sample])


def read_trajectory(buf: bytes, tr: cdr.TrajectoryLayout, src: np.ndarray, dst: np.ndarray,
                    base_model: Any, n: int) -> Union[TrajectoryInput, Rejection]:
    """Return the trajectory of a multi-point message (layout ``tr``) for ``n`` model joints."""
    given = []
    for i in range(3):
        arrays = [point[i] for point in tr.fields]
        given.append(cdr.point_values(buf, tr.layout, arrays)[:, src]
                     if arrays[0].count else None)
    times = cdr.durations(buf, tr.layout, tr.times)
    traj = build(stamp_ns(buf, tr.layout), times.tolist(), *given)
    if isinstance(traj, Rejection):
        return traj
    # The held states before the first point and after the last, sampled once.
    m = dst.size
    before = traj.start_ns + math.floor(float(traj.t[0]) * NS) - NS
    ends = np.array([_held(traj.sample(before), m), _held(traj.sample(traj.end_ns + NS), m)])
    return TrajectoryInput(base_model, traj, np.ascontiguousarray(dst, np.int64),
                           traj.has_state, traj.end_ns, _qva(traj), ends)


def sample_into(ti: TrajectoryInput, stamp: int, timeout: float, state: bool,
                held_a: np.ndarray, a_zero: np.ndarray, q: np.ndarray,
                v: np.ndarray) -> np.ndarray:
    """
    Return θ̈_d (n,) of ``ti`` at ``stamp`` [ns] written into ``held_a`` (``a_zero`` if stale).

    With ``state`` (a trajectory with positions and velocities: :func:`desired_use`), its q_d
    and v_d overwrite ``q`` and ``v`` (n,) at the joints it names; the other joints keep
    theirs. The compiled sample every caller uses (core.kernels.sampling).
    """
    # Imported here: numba loads with the first model, not with the node's modules.
    from invdyn_ros.core.kernels.sampling import sample_trajectory
    if sample_trajectory(ti.traj.t, ti.qva, ti.ends, ti.traj.start_ns, ti.stale_ns(timeout),
                         stamp, ti.dst, state, held_a, q, v):
        return held_a
    return a_zero


def desired_use(settings: Any, ti: TrajectoryInput) -> Tuple[bool, bool]:
    """
    Return (θ, θ̇ are q_d, v_d; friction is evaluated at v_d) for a held trajectory.

    feedforward_state and friction_velocity 'desired' need a trajectory with positions and
    velocities; without them both fall back to the measured state.
    """
    return (settings.feedforward_state == 'desired' and ti.has_state,
            settings.friction_velocity == 'desired' and ti.has_state)


class JointHold:
    """The latest q, v and receipt time [s] of each model joint, for partial joint states."""

    def __init__(self, base_model: Any, n: int) -> None:
        self.base_model = base_model
        self.q = np.zeros(n)
        self.v = np.zeros(n)
        self.t = np.full(n, -math.inf)

    def record(self, dst: np.ndarray, q: np.ndarray, v: Optional[np.ndarray],
               now: float) -> None:
        """Hold q (and v, zero when None) of model joints ``dst``, received at ``now``."""
        self.q[dst] = q
        if v is None:
            self.v[dst] = 0.0
        else:
            self.v[dst] = v
        self.t[dst] = now

    def too_old(self, joints: np.ndarray, now: float, hold: float) -> np.ndarray:
        """Return those of ``joints`` not seen within ``hold`` [s] of ``now`` (never: too old)."""
        old: np.ndarray = joints[~(now - self.t[joints] <= hold)]
        return old


def fill_partial(hold: JointHold, cfg: Any, buf: bytes, entry: Any,
                 now: float) -> Optional[str]:
    """
    Hold what a partial JointState (``entry``) names, and fill cfg.q, cfg.v from it.

    Model joints outside ``joints`` that it names are held (receipt ``now`` [s]); an answered
    message then takes the ones it lacks from ``hold``. Return the refusal detail when one of
    those was not seen within joint_state_hold, else None (an unanswered message: just held).
    """
    dtype, pos, vel = entry.layout.dtype, entry.position, entry.velocity
    qs = np.frombuffer(buf, dtype, pos.count, pos.offset)
    vs = np.frombuffer(buf, dtype, vel.count, vel.offset) if vel.count else None
    if entry.record.size:
        hold.record(entry.record, qs[entry.record_src],
                    None if vs is None else vs[entry.record_src], now)
    if not entry.answer:
        return None
    limit = cfg.settings.joint_state_hold
    old = hold.too_old(entry.fill, now, limit)
    if old.size:
        return (f'model joint(s) {missing_names(cfg.names.joints, old)} missing from name and '
                f'not seen on joint_states in the last {limit:g} s (joint_state_hold)')
    q, v = cfg.q, cfg.v
    q[entry.dst] = qs[entry.src]
    v[entry.dst] = 0.0 if vs is None else vs[entry.src]
    q[entry.fill] = hold.q[entry.fill]
    v[entry.fill] = hold.v[entry.fill]
    return None


def gravity_in_base(model: Any, frame: str, g: Sequence[float],
                    topic: str) -> Union[np.ndarray, Rejection]:
    """
    Return gravity ``g`` [m/s²] given in ``frame`` re-expressed in base_link, or its refusal.

    ``frame`` must be base_link ('' stands for it) or a link rigidly fixed to it; |g| must lie
    in :data:`GRAVITY_RANGE`.
    """
    vec = np.array([float(x) for x in g])
    if not np.all(np.isfinite(vec)):
        return Rejection('nonfinite', f'{topic}: vector {vec.tolist()} has NaN or inf')
    size = float(np.linalg.norm(vec))
    low, high = GRAVITY_RANGE
    if not low <= size <= high:
        return Rejection('out_of_range', f'{topic}: |g| = {size:g} m/s^2 is outside '
                                         f'[{low:g}, {high:g}] (a vector in m/s^2 is expected)')
    if frame in ('', model.base_link):
        return vec
    if frame not in model.link_names:
        return Rejection('unknown_frame', f"{topic}: frame_id '{frame[:100]}' is not a link of "
                                          'the model')
    body, T = model.link_frame(frame)
    if body != -1:
        return Rejection('moving_frame', f"{topic}: frame_id '{frame}' moves with joints; it "
                                         f'must be {model.base_link} or a link fixed to it')
    out: np.ndarray = np.asarray(T[:3, :3] @ vec)
    return out


def missing_names(names: Sequence[str], index: np.ndarray) -> str:
    """Return the model joint names at ``index``, listed for a refusal."""
    return listed([names[k] for k in index])


def held_only(missing: Tuple[str, ...], joints: Sequence[str]) -> bool:
    """Whether a message lacking ``missing`` lacks every output joint (it then only holds)."""
    return all(j in missing for j in joints)


class LiveGravity:
    """
    The gravity_topic's last accepted vector, applied to each configuration installed.

    Until a vector is accepted the ``gravity`` parameter holds. When the topic goes quiet for
    longer than ``gravity_timeout`` the last vector stays in use (a base does not stop being
    tilted because its IMU driver stalled, and falling back to the parameter would be a silent
    jump in every torque) and :meth:`report` says since when it is stale, for a WARN.
    """

    def __init__(self) -> None:
        self.value: Optional[Tuple[str, np.ndarray]] = None
        """(base_link it is expressed in, g (3,) [m/s²])."""
        self.received: Optional[float] = None
        """time.monotonic() [s] of the last accepted vector."""
        self.wall: Optional[float] = None
        """time.time() [s] of it, for the stale report."""

    def accept(self, model: Any, g: np.ndarray, now: float) -> None:
        """Hold ``g`` [m/s²] (in ``model``'s base_link), received at ``now`` (monotonic)."""
        self.value = (model.base_link, g)
        self.received, self.wall = now, time.time()

    def applied(self, cfg: Any) -> Any:
        """Return ``cfg`` with the held gravity in its model (``cfg`` itself without one)."""
        if self.value is None or self.value[0] != cfg.base_model.base_link:
            return cfg
        model = cfg.model.with_gravity(self.value[1])
        if getattr(cfg, 'terms', None) is None:
            return dataclasses.replace(cfg, model=model)
        # The published terms (feedforward_terms) are prepared for the model: again for this one.
        return dataclasses.replace(cfg, model=model, terms=terms_mod.prepare(
            model, cfg.settings.feedforward_terms))

    def report(self, topic: str, timeout: float, now: float) -> Tuple[str, bool]:
        """Return (the diagnostics text, whether it is a warning) at ``now`` (monotonic)."""
        if self.value is None or self.received is None or self.wall is None:
            return f'parameter (no vector accepted on {topic} yet)', False
        g = ', '.join(f'{x:.4g}' for x in self.value[1])
        age = now - self.received
        if timeout > 0.0 and age > timeout:
            since = time.strftime('%H:%M:%S', time.gmtime(self.wall))
            return (f'gravity stale since {since} UTC ({age:.1f} s without a message on '
                    f'{topic}); still using [{g}] m/s^2'), True
        return f'[{g}] m/s^2 from {topic}', False
