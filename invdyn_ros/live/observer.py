# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The generalized-momentum observer of external joint torques, with collision and wrench helpers.

De Luca & Mattone (ICRA 2005) and Haddadin, De Luca & Albu-Schäffer (IEEE T-RO 33(6), 2017):
with p = M(q) v and β = g(q) − C(q, v)ᵀv + τ_f(v) the robot obeys ṗ = τ_m + τ_ext − β, and

    r(t) = K ( p(t) − p(0) − ∫₀ᵗ (τ_m − β + r) ds ),   i.e.  ṙ = K (τ_ext − r),

so r is τ_ext filtered by K/(s + K) per joint, without accelerations. Discrete time (our choice):
over each step [t₀, t₁] of the actual stamps, the mean external torque is
d = (p₁ − p₀)/Δt − ½(u₀ + u₁) with u = τ_m − β (trapezoid rule), and the filter is advanced
exactly for a d held over the step: r₁ = e^{−KΔt} r₀ + (1 − e^{−KΔt}) d. This is stable for every
Δt and K (the Euler form r₁ = (1 − KΔt) r₀ + KΔt d is not for KΔt > 2), takes uneven stamps as
they come and has no drift (an error in one step decays like e^{−Kt}). The arithmetic is
compiled in the core (``RobotModel.observer_step`` / ``observer_run``); this module keeps the
stamps, the restarts and the checks.

Units: stamps [ns], q [rad | m], v [rad/s | m/s], τ and r [N m | N], gain K [1/s], wrenches
(m [N m], f [N]). Sign: r estimates τ_ext, the joint torques that the environment exerts on the
robot (M a + c + g + τ_f = τ_m + τ_ext). The model is any RobotModel (numba loads with it, not
with this module); its armature and friction are used when it has them.
"""
from __future__ import annotations

import math
from typing import Any, List, NamedTuple, Optional, Sequence, Tuple, TYPE_CHECKING, Union

from invdyn_ros.errors import StateError
import numpy as np

if TYPE_CHECKING:
    from invdyn_ros.core.model import RobotModel

RESET_AFTER = 0.1
"""Default gap [s] between stamps beyond which the observer starts over."""
RELEASE = 0.8
"""A joint's collision ends when |r| falls below this fraction of its threshold (hysteresis)."""
DAMPING = 0.02
"""Largest damping λ_max of the tip-wrench least squares (in the units of J_b's singular values,
whose rows mix rad/rad and m/rad: read as metres)."""
SINGULAR_REGION = 0.02
"""Singular value ε of J_b below which the damping fades in (a 7-DoF arm away from its
singularities stays above it, so the answer there is the exact least-squares one)."""

Gain = Union[float, Sequence[float], np.ndarray]


def _per_joint(x: Any, n: int, what: str, positive: bool) -> np.ndarray:
    """Return a scalar or (n,) value as (n,) float64, checked finite and > 0 (or ≥ 0)."""
    try:
        arr = np.array(x, dtype=float)   # a copy: the caller may change theirs later
    except (TypeError, ValueError) as err:
        raise StateError(f'{what} must be a number or {n} numbers ({err})') from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise StateError(f'{what} must be one number or {n} (one per joint), got shape '
                         f'{arr.shape}')
    bad = ~np.isfinite(arr) | ((arr <= 0.0) if positive else (arr < 0.0))
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise StateError(f'{what}[{j}] = {float(arr[j])!r}: must be finite and '
                         + ('> 0' if positive else '>= 0'))
    return arr


def _reset_after(x: Any) -> float:
    try:
        value = float(x)
    except (TypeError, ValueError):
        raise StateError(f'reset_after must be a number of seconds, got {x!r}') from None
    if not value > 0.0:  # inf is allowed: never start over
        raise StateError(f'reset_after must be > 0 s, got {value!r}')
    return value


class MomentumObserver:
    """
    Streaming observer: feed joint states in stamp order, get r (n,) in model joint order.

    ``gain`` K [1/s], one for all joints or (n,); the estimate settles in about 3/K. A gap of more
    than ``reset_after`` [s] or a stamp going back starts it over: that sample answers None, as
    the first one does, and r starts again from 0. A repeated stamp answers the last r unchanged
    (its values are not read). Each sample is one compiled call (``model.observer_step``).
    """

    def __init__(self, model: RobotModel, gain: Gain, reset_after: float = RESET_AFTER) -> None:
        self.model = model
        self.gain = _per_joint(gain, model.nq, 'gain', positive=True)
        self.reset_after = _reset_after(reset_after)
        self._reset_ns = math.inf if math.isinf(self.reset_after) else self.reset_after * 1e9
        self._memory = np.zeros((5, model.nq))   # p, u = τ_m − β, r of the last sample; scratch
        self.clock = np.zeros(4, dtype=np.int64)
        """The streaming state, in an array so that compiled code can step the same observer
        (invdyn_node's native path): last stamp [ns], has a last stamp, ready, restarts."""
        self.reset()

    @property
    def restarts(self) -> int:
        """How often a gap or a stamp going back started the observer over."""
        return int(self.clock[3])

    def reset(self) -> None:
        """Forget the past: the next sample initialises (and answers None)."""
        self.clock[1] = self.clock[2] = 0

    @property
    def estimate(self) -> Optional[np.ndarray]:
        """Return the last r (a copy), or None before the second sample since a (re)start."""
        return self._memory[2].copy() if self.clock[2] else None

    def update(self, stamp_ns: int, q: Any, v: Any, tau_measured: Any) -> Optional[np.ndarray]:
        """
        Take one sample; return r (n,) [N m | N], or None when (re)initialising.

        ``tau_measured`` is the measured joint torque τ_m (n,), model joint order (a driver's
        JointState.effort). Raise StateError naming a non-finite or misshapen input; the
        observer's state is then unchanged.
        """
        stamp = int(stamp_ns)
        clock = self.clock
        last = int(clock[0]) if clock[1] else None
        if last is not None and stamp == last:
            return self.estimate
        restart = last is None or stamp < last or stamp - last > self._reset_ns
        dt = 0.0 if last is None or restart else (stamp - last) * 1e-9
        r = self.model.observer_step(q, v, tau_measured, dt, self.gain, self._memory)
        if restart and last is not None:
            clock[3] += 1
        clock[0], clock[1], clock[2] = stamp, 1, 0 if restart else 1
        return None if restart else r.copy()


def observe(model: RobotModel, stamps_ns: Any, q: Any, v: Any, tau: Any, gain: Gain,
            reset_after: float = RESET_AFTER) -> np.ndarray:
    """
    Run the observer over a recording: r (N, n), NaN on each (re)initialising row.

    ``stamps_ns`` (N,) integers in recording order; q, v, tau (N, n) in model joint order. The
    numbers are those of :class:`MomentumObserver` fed the same samples one by one (one compiled
    call, ``model.observer_run``).
    """
    stamps = np.asarray(stamps_ns)
    if stamps.ndim != 1 or stamps.dtype.kind not in 'iu':
        raise StateError(f'stamps_ns must be a 1-D array of integer nanoseconds, got '
                         f'{stamps.dtype} {stamps.shape}')
    K = _per_joint(gain, model.nq, 'gain', positive=True)
    limit = _reset_after(reset_after) * 1e9
    N = len(stamps)
    if N == 0:
        return np.zeros((0, model.nq))
    q_rows = np.shape(q)[0] if np.ndim(q) == 2 else -1
    if q_rows != N:
        raise StateError(f'q has {q_rows} rows but stamps_ns has {N}' if q_rows >= 0 else
                         f'q must be (N, {model.nq}) for a recording')
    # The streaming rules per sample: skip a repeated stamp (-1), restart (0), else step dt [s].
    diff = np.diff(stamps.astype(np.int64)).astype(np.float64)   # exact below 2⁵³ ns
    steps = np.zeros(N)
    steps[1:] = np.where(diff == 0, -1.0,
                         np.where((diff < 0) | (diff > limit), 0.0, diff * 1e-9))
    r: np.ndarray = model.observer_run(q, v, tau, steps, K)
    return r


# ---------------------------------------------------------------------- collisions
class Crossing(NamedTuple):
    """A joint's |r| rising above its threshold: when [ns], which joint (index), r [N m | N]."""

    stamp_ns: int
    joint: int
    value: float


def thresholds_for(n: int, thresholds: Gain) -> np.ndarray:
    """Return per-joint collision thresholds (n,) [N m | N] from one value or n; 0 = off."""
    return _per_joint(thresholds, n, 'collision_threshold', positive=False)


def exceeding(r: Any, thresholds: np.ndarray, active: Optional[np.ndarray] = None,
              release: float = RELEASE) -> np.ndarray:
    """
    Return which joints are in collision, (n,) or (N, n) bool, for r of that shape.

    |r_j| > threshold_j, for thresholds > 0 (0 = off). With ``active`` (the last answer) a joint
    already in collision stays so until |r_j| < release·threshold_j. NaN counts as no collision.
    """
    mag = np.abs(np.asarray(r, dtype=float))
    thr = np.asarray(thresholds, dtype=float)
    limit = np.where(thr > 0.0, thr, np.inf)   # off: never exceeded (NaN neither)
    above: np.ndarray = mag > limit
    if active is not None:
        above |= active & (mag >= release * limit)
    return above


class CollisionMonitor:
    """
    Per-joint collision flags on a stream of r, with onsets (rising edges) for events.

    ``update`` answers the joints whose collision began at this sample (publish an event when
    it is not empty); :attr:`active` holds the joints in collision now, :attr:`last` the last
    onset and :attr:`counts` the onsets per joint since the start.
    """

    def __init__(self, joint_names: Sequence[str], thresholds: Gain,
                 release: float = RELEASE) -> None:
        self.joint_names = tuple(joint_names)
        self.thresholds = thresholds_for(len(self.joint_names), thresholds)
        if not 0.0 < float(release) <= 1.0:
            raise StateError(f'release must be in (0, 1], got {release!r}')
        self.release = float(release)
        self._limit = np.where(self.thresholds > 0.0, self.thresholds, np.inf)
        self._hold = self.release * self._limit
        self.active = np.zeros(len(self.joint_names), dtype=bool)
        """Joints in collision now; written in place (compiled code shares it)."""
        self._any = np.zeros(1, dtype=np.uint8)
        self.counts = np.zeros(len(self.joint_names), dtype=np.int64)
        self.last: Optional[Crossing] = None

    @property
    def enabled(self) -> bool:
        """Whether any joint has a threshold."""
        return bool(np.any(self.thresholds > 0.0))

    def update(self, stamp_ns: int, r: Optional[np.ndarray]) -> List[Crossing]:
        """Take one r (n,) (None: observer initialising, no collision); return the onsets."""
        if r is None:
            self.active[:] = False
            self._any[0] = 0
            return []
        mag = np.abs(r)
        now = mag > self._limit        # exceeding(), written out for the per-sample path
        if not self._any[0]:
            if not now.any():
                return []
            onsets = [Crossing(int(stamp_ns), int(j), float(r[j])) for j in np.flatnonzero(now)]
        else:
            now |= self.active & (mag >= self._hold)
            onsets = [Crossing(int(stamp_ns), int(j), float(r[j]))
                      for j in np.flatnonzero(now & ~self.active)]
        self.active[:] = now
        self._any[0] = now.any()
        if onsets:
            self.record(onsets)
        return onsets

    def record(self, onsets: Sequence[Crossing]) -> None:
        """Count onsets found by :meth:`update` or by compiled code sharing these arrays."""
        self.counts[[c.joint for c in onsets]] += 1
        self.last = onsets[-1]

    def active_joints(self) -> Tuple[str, ...]:
        """Return the names of the joints in collision now (for diagnostics)."""
        return tuple(self.joint_names[j] for j in np.flatnonzero(self.active))


def crossings(stamps_ns: Any, r: np.ndarray, thresholds: Gain,
              release: float = RELEASE) -> List[Crossing]:
    """Return every collision onset of a recording's r (N, n), as CollisionMonitor sees them."""
    r = np.asarray(r, dtype=float)
    monitor = CollisionMonitor([str(j) for j in range(r.shape[1])], thresholds, release)
    found: List[Crossing] = []
    for k, stamp in enumerate(np.asarray(stamps_ns)):
        row = r[k]
        found += monitor.update(int(stamp), None if np.isnan(row).any() else row)
    return found


# ---------------------------------------------------------------------- tip wrench
def external_wrench(model: RobotModel, q: Any, r: Any, damping: float = DAMPING,
                    singular_region: float = SINGULAR_REGION) -> np.ndarray:
    """
    Return the external wrench F (m, f) on the tip that explains r, (6,) or (N, 6).

    Solves J_bᵀ F = r by damped least squares (``model.tip_wrench_from_torques``, compiled): F is
    the wrench the environment exerts ON the tip link, in tip_link coordinates at its origin (the
    sign of a wrist F/T sensor; the opposite of ``tip_wrench``), since r estimates
    τ_ext = J_bᵀ F. The damping acts per singular direction of J_b = Σ σ_i u_i v_iᵀ,
    F = Σ σ_i/(σ_i² + λ_i²) u_i v_iᵀ r, and fades in only near a singularity (variable damping,
    Nakamura & Hanafusa 1986; Chiaverini 1997): λ_i² = 0 while σ_i ≥ ε, else
    (1 − (σ_i/ε)²) λ_max², with λ_max = ``damping`` and ε = ``singular_region``. Away from
    singularities F is the exact least-squares answer; with λ_max = ε (the defaults) the gain
    from r to F is at most 1/ε; directions the joints cannot feel (σ = 0) get 0. NaN rows of r
    (the observer starting) give NaN rows. Needs a model with a tip_link.
    """
    F: np.ndarray = model.tip_wrench_from_torques(q, r, damping, singular_region)
    return F
