# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_excite: an excitation trajectory for identification, as a bag and as YAML.

Per joint a finite Fourier series of base frequency ω_f = 2π/T (Swevers, Ganseman, Tükel, De
Schutter & Van Brussel, "Optimal Robot Excitation and Identification", IEEE T-RA 13(5), 1997)::

    q_j(t) = q0_j + Σ_{l=1..L} a_jl/(ω_f l) sin(ω_f l t) − b_jl/(ω_f l) cos(ω_f l t)

It is periodic, so several periods can be averaged or split for validation, and it starts and
ends at rest: a_j1 = −Σ_{l≥2} a_jl (v(0) = 0) and b_j1 = −Σ_{l≥2} l b_jl (v̇(0) = 0); q0 is
the centre of each joint's range. The free a, b minimise the condition number of the
column-normalised base columns of ``model.regressor`` on a grid over one period, subject to
|q − centre| ≤ margin·half range, |v| ≤ margin·velocity limit and |τ| ≤ margin·effort limit
(τ = model.inverse_dynamics, the URDF's rigid body): each candidate is scaled into those limits
(see _Design), and Powell's method searches the shapes from random starts within a wall-clock
budget.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import time
from typing import Optional, Tuple

from invdyn_ros.bag import extras
from invdyn_ros.bag.identify.checks import regressor_base
from invdyn_ros.bag.identify.urdf_info import joint_limits, JointLimits
from invdyn_ros.core import identification as ident
from invdyn_ros.errors import BagError, InvdynError
import numpy as np


@dataclass(frozen=True)
class ExciteOptions:
    """What trajectory to design and where to write it (times in s, rates in Hz)."""

    urdf: str
    output: str
    base_link: Optional[str] = None
    period: float = 10.0
    harmonics: int = 5
    repeats: int = 1
    rate: float = 100.0
    margin: float = 0.8
    time_budget: float = 30.0
    seed: int = 0
    topic: str = '/joint_trajectory'
    lead_in: float = 3.0
    overwrite: bool = False


@dataclass
class Fourier:
    """A rest-to-rest finite Fourier series per joint (module docstring); a, b (n, L)."""

    period: float
    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def sample(self, t: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return q, v, v̇ (N, n) at times t (N,) [s]."""
        wf = 2.0 * np.pi / self.period
        L = self.a.shape[1]
        wl = wf * np.arange(1, L + 1)                      # (L,)
        s, c = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))   # (N, L)
        q = self.q0 + s @ (self.a / wl).T - c @ (self.b / wl).T
        v = c @ self.a.T + s @ self.b.T
        acc = -s @ (self.a * wl).T + c @ (self.b * wl).T
        return q, v, acc


def fourier(z: np.ndarray, n: int, L: int, period: float) -> Fourier:
    """Return the series of unknowns z = (q0 (n), free a (n, L−1), free b (n, L−1))."""
    q0 = z[:n]
    af = z[n:n + n * (L - 1)].reshape(n, L - 1)
    bf = z[n + n * (L - 1):].reshape(n, L - 1)
    a = np.column_stack([-af.sum(axis=1), af])
    b = np.column_stack([-(bf * np.arange(2, L + 1)).sum(axis=1), bf])
    return Fourier(period, q0, a, b)


@dataclass
class ExciteResult:
    """The trajectory, its condition number and how close it comes to each limit (0 … 1)."""

    trajectory: Fourier
    joint_names: Tuple[str, ...]
    condition_number: float
    base_parameters: int
    position_use: np.ndarray
    velocity_use: np.ndarray
    effort_use: np.ndarray
    starts: int
    elapsed: float
    missing_limits: Tuple[str, ...]


class _Budget(Exception):
    pass


class _Design:
    """
    The optimisation on one time grid over a period: w → a trajectory within the limits → cost.

    w holds the free a, b of every joint (q0 stays at the centre of each range). Each joint's
    coefficients are scaled so that its motion just reaches the margin of its position range or
    velocity limit (whichever comes first), then all of them together until every effort is
    within its margin: the optimiser searches shapes only, and every trajectory it sees is
    feasible, so no constraint can be violated by a long step.
    """

    def __init__(self, model, limits: JointLimits, opts: ExciteOptions, base) -> None:
        self.model, self.limits, self.opts, self.base = model, limits, opts, base
        self.n, self.L = model.nq, opts.harmonics
        grid = max(200, 40 * opts.harmonics)
        self.t = np.linspace(0.0, opts.period, grid, endpoint=False)
        self.centre = 0.5 * (limits.lower + limits.upper)
        self.half = 0.5 * (limits.upper - limits.lower)
        self._key, self._value = None, None
        self.deadline = np.inf
        self.best, self.best_value = None, np.inf   # best z seen, and its log cond

    def uses(self, z: np.ndarray, t: np.ndarray):
        """Return the share of the position range, velocity and effort limit used per joint."""
        q, v, acc = fourier(z, self.n, self.L, self.opts.period).sample(t)
        pos = np.max(np.abs(q - self.centre) / self.half, axis=0)
        vel = np.max(np.abs(v) / self.limits.velocity, axis=0)
        eff = np.max(np.abs(self.model.inverse_dynamics(q, v, acc)) / self.limits.effort,
                     axis=0)
        return pos, vel, eff

    def project(self, w: np.ndarray, t: Optional[np.ndarray] = None) -> np.ndarray:
        """Return z = (centre, scaled w) whose motion is within every margin on the grid t."""
        t = self.t if t is None else t
        n, margin = self.n, self.opts.margin
        z = np.concatenate([self.centre, w])
        pos, vel, _ = self.uses(z, t)
        reach = np.maximum(pos, vel)
        coeffs = z[n:].reshape(2, n, self.L - 1)
        coeffs *= np.where(reach > 0, margin / np.maximum(reach, 1e-300), 0.0)[:, None]
        z[n:] = coeffs.reshape(-1)
        for _ in range(100):
            pos, vel, eff = self.uses(z, t)
            worst = max(np.max(pos), np.max(vel), np.max(eff)) / margin
            if worst <= 1.0 + 1e-9:
                return z
            z[n:] *= min(0.98, 1.0 / worst)
        raise BagError('no excitation within the limits: gravity alone needs more than '
                       f'{margin:g} of some effort limit at the centre of the joint ranges')

    def log_cond(self, z: np.ndarray, t: Optional[np.ndarray] = None) -> float:
        """Return log cond of the column-normalised base regressor of z on the grid."""
        t = self.t if t is None else t
        q, v, acc = fourier(z, self.n, self.L, self.opts.period).sample(t)
        Yb = self.model.regressor(q, v, acc).reshape(-1, 10 * len(self.model.body_joints))
        Yb = Yb[:, self.base]
        cond = ident.condition_number(Yb.T @ Yb)
        return float(np.log(cond)) if np.isfinite(cond) else 1e3

    def objective(self, w: np.ndarray) -> float:
        """Return log cond of w's projected trajectory; keep the best; stop at the deadline."""
        key = w.tobytes()
        if key == self._key:
            return self._value
        if self.best is not None and time.monotonic() > self.deadline:
            raise _Budget()  # (the first start is always evaluated: there is an answer)
        z = self.project(w)
        value = self.log_cond(z)
        self._key, self._value = key, value
        if value < self.best_value:
            self.best, self.best_value = z, value
        return value


def excite(opts: ExciteOptions) -> ExciteResult:
    """Design the trajectory ``opts`` describe (BagError for bad input); does not write it."""
    with ident.one_blas_thread():
        return _excite(opts)


def _excite(opts: ExciteOptions) -> ExciteResult:
    minimize = extras.load('scipy.optimize', 'invdyn_excite').minimize
    from invdyn_ros.core.model import RobotModel
    from invdyn_ros.description.urdf import read_urdf_file
    _check(opts)
    try:
        xml = read_urdf_file(opts.urdf)
        model = RobotModel.from_urdf_string(xml, base_link=opts.base_link)
    except InvdynError as err:
        raise BagError(f'--urdf {opts.urdf}: {err}') from None
    limits = joint_limits(xml, model.joint_names)
    base = regressor_base(model, limits)
    design = _Design(model, limits, opts, base)
    rng = np.random.default_rng(opts.seed)
    began = time.monotonic()
    design.deadline = began + opts.time_budget
    starts = 0
    while starts == 0 or design.deadline - time.monotonic() > 0.3 * opts.time_budget:
        starts += 1
        w = rng.normal(0.0, 1.0, 2 * model.nq * (opts.harmonics - 1))
        try:
            design.objective(w)
            # Powell's derivative-free line searches: the scaling into the limits makes the
            # cost piecewise smooth (a max over samples), where gradient methods stall.
            minimize(design.objective, w, method='Powell', options={'maxiter': 100000})
        except _Budget:
            pass
    # Limits hold on the grid; the output's own times (and its repeats) are checked again.
    best = _shrink_to_fit(design, design.best)
    traj = fourier(best, model.nq, opts.harmonics, opts.period)
    t_out = _output_times(opts)[:int(opts.period * opts.rate) + 1]
    pos, vel, eff = design.uses(best, t_out)
    return ExciteResult(traj, model.joint_names, float(np.exp(design.log_cond(best, t_out))),
                        len(base), pos, vel, eff, starts, time.monotonic() - began,
                        limits.missing)


def _shrink_to_fit(design: _Design, z: np.ndarray) -> np.ndarray:
    """Scale the motion down until the limits also hold on the output's time grid."""
    t = _output_times(design.opts)
    z = z.copy()
    for _ in range(100):
        pos, vel, eff = design.uses(z, t)
        if max(np.max(pos), np.max(vel), np.max(eff)) <= design.opts.margin:
            return z
        z[design.n:] *= 0.99
    raise BagError('the excitation trajectory cannot be brought within the limits')


def _output_times(opts: ExciteOptions) -> np.ndarray:
    count = int(round(opts.repeats * opts.period * opts.rate))
    return np.arange(count + 1) / opts.rate


def _check(opts: ExciteOptions) -> None:
    checks = [(opts.period > 0, f'--period must be > 0 s, got {opts.period}'),
              (opts.harmonics >= 2, f'--harmonics must be >= 2, got {opts.harmonics}'),
              (opts.repeats >= 1, f'--repeats must be >= 1, got {opts.repeats}'),
              (opts.rate > 0, f'--rate must be > 0 Hz, got {opts.rate}'),
              (0 < opts.margin <= 1, f'--margin must be in (0, 1], got {opts.margin}'),
              (opts.time_budget > 0, f'--time-budget must be > 0 s, got {opts.time_budget}'),
              (opts.lead_in >= 0, f'--lead-in must be >= 0 s, got {opts.lead_in}')]
    for ok, message in checks:
        if not ok:
            raise BagError(message)


def trajectory_points(result: ExciteResult, opts: ExciteOptions):
    """Return (time_from_start (N,) [s], q, v, v̇ (N, n)) of the points to send."""
    t = _output_times(opts)
    q, v, acc = result.trajectory.sample(t)
    return t + opts.lead_in, q, v, acc


def write_bag(result: ExciteResult, opts: ExciteOptions) -> None:
    """
    Write one trajectory_msgs/JointTrajectory with every point on ``opts.topic``.

    An existing bag is replaced only with ``opts.overwrite`` (never a directory that is not a
    bag: BagWriter refuses that).
    """
    from invdyn_ros.bag.bagio.bags import BagWriter, ros2_typestore
    store = ros2_typestore()
    types = store.types
    times, q, v, acc = trajectory_points(result, opts)
    points = []
    for k, t in enumerate(times):
        sec = int(np.floor(t))
        points.append(types['trajectory_msgs/msg/JointTrajectoryPoint'](
            positions=q[k], velocities=v[k], accelerations=acc[k], effort=np.zeros(0),
            time_from_start=types['builtin_interfaces/msg/Duration'](
                sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)))
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='')
    msg = types['trajectory_msgs/msg/JointTrajectory'](
        header=header, joint_names=list(result.joint_names), points=points)
    data = store.serialize_cdr(msg, 'trajectory_msgs/msg/JointTrajectory')
    try:
        with BagWriter(opts.output, overwrite=opts.overwrite) as writer:
            writer.add_topic(opts.topic, 'trajectory_msgs/msg/JointTrajectory')
            writer.write(opts.topic, time.time_ns(), bytes(data))
    except OSError as err:
        raise BagError(f'-o {opts.output}: {err}') from None


def write_yaml(result: ExciteResult, opts: ExciteOptions, path: str) -> None:
    """Write the same trajectory as the YAML of a trajectory_msgs/JointTrajectory message."""
    import yaml
    times, q, v, acc = trajectory_points(result, opts)
    points = []
    for k, t in enumerate(times):
        sec = int(np.floor(t))
        points.append({'positions': q[k].tolist(), 'velocities': v[k].tolist(),
                       'accelerations': acc[k].tolist(),
                       'time_from_start': {'sec': sec, 'nanosec': int(round((t - sec) * 1e9))
                                           % 1_000_000_000}})
    doc = {'header': {'stamp': {'sec': 0, 'nanosec': 0}, 'frame_id': ''},
           'joint_names': list(result.joint_names), 'points': points}
    head = (f'# invdyn_excite: {opts.repeats} x {opts.period:g} s Fourier series, '
            f'{opts.harmonics} harmonics, condition number {result.condition_number:.4g}\n'
            '# a trajectory_msgs/JointTrajectory: ros2 topic pub --once '
            '<controller>/joint_trajectory trajectory_msgs/msg/JointTrajectory "$(cat FILE)"\n')
    if Path(path).exists() and not opts.overwrite:
        raise BagError(f'--yaml {path} exists already (give --overwrite to replace it)')
    try:
        with open(path, 'w', encoding='utf-8') as out:
            out.write(head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                            width=1000))
    except OSError as err:
        raise BagError(f'--yaml {path}: {err}') from None
