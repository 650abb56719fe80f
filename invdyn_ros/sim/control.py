# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim's controller without rclpy: the desired state of a trajectory and the PD torque.

A JointTrajectory is turned into :class:`invdyn_ros.live.trajectory.Trajectory` (the sampling
invdyn_node uses) over the simulated joints it names; joints it does not name keep their last
desired position with zero velocity. Before any trajectory the desired state is the initial
one, so a PD-controlled robot holds its start pose. Stamps are integer nanoseconds of the
simulation clock; a zero header stamp stands for the current state's stamp.
"""
from __future__ import annotations

from typing import Dict, Optional, Sequence, Tuple, Union

from invdyn_ros.errors import SimulationError
from invdyn_ros.live.trajectory import build, MAX_POINTS, NS, Rejection, Trajectory
import numpy as np


def per_joint(values: Sequence[float], n: int, name: str) -> np.ndarray:
    """Return ``values`` (one for every joint, or one per joint) as an (n,) array."""
    if len(values) == 1:
        return np.full(n, float(values[0]))
    if len(values) != n:
        raise SimulationError(f'{name} has {len(values)} values: give 1 or one per joint ({n})')
    return np.array(values, dtype=float)


def gains_problem(kp: np.ndarray, mass: np.ndarray, dt: float,
                  joints: Sequence[str]) -> Optional[str]:
    """
    Return why a position gain would make the simulation diverge, naming a joint, or None.

    kp (q_d − q) is held over a step, so the loop is stable only while the step is short
    against the fastest mode of M⁻¹ kp: dt²·λ_max(M⁻¹ kp) < 1 (with margin to semi-implicit
    Euler's bound 4), M the mass matrix (joints coupled: a light wrist under a heavy elbow
    has modes far faster than its diagonal entry says). The velocity gain needs no bound: the
    robot integrates it implicitly (:meth:`invdyn_ros.sim.robot.SimRobot.step`).
    """
    values, vectors = np.linalg.eig(np.linalg.solve(mass, np.diag(kp)))
    k = int(np.argmax(np.abs(values)))
    fastest = float(np.abs(values[k])) * dt * dt
    if fastest >= 1.0:
        joint = joints[int(np.argmax(np.abs(vectors[:, k])))]
        return (f'pd.kp is too high for {1 / dt:g} Hz: dt^2 times the fastest mode of M^-1 kp '
                f"is {fastest:.3g} (must be < 1), mostly joint '{joint}'; lower its gain or "
                'raise rate')
    return None


class Tracker:
    """The desired (q_d, v_d) of the simulated joints, from the latest accepted trajectory."""

    def __init__(self, joints: Sequence[str], q0: np.ndarray) -> None:
        """Start holding ``q0`` [rad | m] (``joints`` order)."""
        self.joints = tuple(joints)
        self._index = {name: k for k, name in enumerate(self.joints)}
        self._hold = np.array(q0, dtype=float)
        self._traj: Optional[Trajectory] = None
        self._dst = np.arange(0)

    def accept(self, stamp_ns: int, names: Sequence[str], times: Sequence[float],
               positions: Optional[np.ndarray], velocities: Optional[np.ndarray],
               accelerations: Optional[np.ndarray], now_ns: int) -> Optional[str]:
        """
        Take a trajectory's fields (points × joints arrays, None where not given).

        Return None when accepted, else why it is refused (naming nothing the sender chose).
        """
        if len(times) > MAX_POINTS:
            return f'more than {MAX_POINTS} points'
        dst = []
        for k, name in enumerate(names):
            j = self._index.get(name)
            if j is None:
                return f'joint_names[{k}] is not a simulated joint'
            dst.append(j)
        if len(set(dst)) != len(dst):
            return 'a joint is named twice'
        if positions is None:
            return 'no positions: the PD controller has nothing to track'
        traj: Union[Trajectory, Rejection] = build(stamp_ns or now_ns, list(times), positions,
                                                   velocities, accelerations)
        if isinstance(traj, Rejection):
            return traj.detail
        self._hold = self.desired(now_ns)[0]
        self._traj, self._dst = traj, np.array(dst, dtype=np.intp)
        return None

    def desired(self, stamp_ns: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return (q_d, v_d) at ``stamp_ns`` [ns]."""
        q, v = self._hold.copy(), np.zeros(len(self.joints))
        if self._traj is not None:
            sample = self._traj.sample(stamp_ns)
            if sample.q is not None:
                q[self._dst] = sample.q
            if sample.v is not None:
                v[self._dst] = sample.v
        return q, v

    def active(self, stamp_ns: int) -> bool:
        """Whether a trajectory's points span ``stamp_ns`` (first point to last)."""
        traj = self._traj
        if traj is None:
            return False
        start = traj.start_ns + int(round(float(traj.t[0]) * NS))
        return start <= stamp_ns <= traj.end_ns


def pd_held_torque(kp: np.ndarray, kd: np.ndarray, q_d: np.ndarray, v_d: np.ndarray,
                   q: np.ndarray) -> np.ndarray:
    """
    Return kp (q_d − q) + kd v_d [N m | N]: the PD torque but its −kd v term.

    That term is the robot's (:meth:`invdyn_ros.sim.robot.SimRobot.set_velocity_gain`), on the
    velocity at the end of the step, so that any kd is stable.
    """
    out: np.ndarray = kp * (q_d - q) + kd * v_d
    return out


class TrackingError:
    """Running RMS and max of q_d − q per joint, and a decimated time series for plots."""

    def __init__(self, n: int, every: int = 10, max_rows: int = 100_000) -> None:
        """Keep every ``every``-th sample, at most ``max_rows`` of them (memory bounded)."""
        self.squares, self.peak, self.count = np.zeros(n), np.zeros(n), 0
        self.every, self.max_rows = every, max_rows
        self.series: list = []

    def add(self, stamp_ns: int, error: np.ndarray) -> None:
        """Count one step's error [rad | m] at ``stamp_ns``."""
        self.squares += error * error
        np.maximum(self.peak, np.abs(error), out=self.peak)
        if self.count % self.every == 0 and len(self.series) < self.max_rows:
            self.series.append([stamp_ns / NS] + error.tolist())
        self.count += 1

    def rms(self) -> np.ndarray:
        """Return the RMS error per joint (zeros before any step)."""
        out: np.ndarray = np.sqrt(self.squares / max(self.count, 1))
        return out


def percentiles(delays: Sequence[int]) -> Dict[str, float]:
    """Return the count, p50, p99, p99.9 and max of ``delays`` [ns] in µs ({} when empty)."""
    if not delays:
        return {}
    d = np.asarray(delays, dtype=float) / 1e3
    return {'count': float(d.size), 'p50': float(np.percentile(d, 50)),
            'p99': float(np.percentile(d, 99)), 'p99.9': float(np.percentile(d, 99.9)),
            'max': float(d.max())}
