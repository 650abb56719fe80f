# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
RobotModel's velocity-level methods: Coriolis matrix, momentum terms and observer, J_b at the tip.

They are a mixin of :class:`~invdyn_ros.core.model.RobotModel` (kept out of model.py for size)
and run the kernels of ``kernels.coriolis`` on their own packing of ``RobotModel.bodies``, built
on first use and kept (the model is immutable). Units are SI; twists and wrenches put the
angular part first.
"""
from typing import Any, Callable, ContextManager, Optional, Tuple

from invdyn_ros.core.kernels import coriolis as kern
from invdyn_ros.core.kernels import joint_terms
from invdyn_ros.core.kernels import momentum
from invdyn_ros.core.kernels import wrench as wrench_kernels
from invdyn_ros.core.kernels.layout import ARMATURE, N_TERMS
from invdyn_ros.errors import DynamicsError, StateError
import numpy as np

_ND = np.ndarray
_F64 = np.dtype(np.float64)
_NO_JOINT_TERMS = np.zeros((0, N_TERMS))
_NO_JOINT_TERMS.setflags(write=False)  # like a model's own (frozen): one kernel specialisation


def _real(x: Any, name: str, shape: Tuple[int, ...]) -> np.ndarray:
    """Return x as a C-contiguous float64 array of ``shape``, or raise StateError naming it."""
    try:
        arr = np.ascontiguousarray(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise StateError(f'{name} must be an array of real numbers ({err})') from None
    if arr.shape != shape:
        raise StateError(f'{name} has shape {arr.shape}, expected {shape}')
    return arr


class VelocityTerms:
    """C(q, v), p = M v with β = g − Cᵀv + τ_f, and the tip's body Jacobian J_b(q)."""

    # Provided by RobotModel.
    _state: Callable[..., np.ndarray]
    _jt: Optional[np.ndarray]
    _gravity: np.ndarray
    _shape: Tuple[int]
    _tip_body: int
    _T_tip_body: np.ndarray
    _tip_link: Optional[str]
    _batch_lock: ContextManager[Any]  # the batch kernels run one at a time
    _velocity_pack: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = None

    def velocity_arrays(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
        """
        Return what the observer and tip-wrench kernels are handed (read only).

        (packed bodies, gravity, T_tip_body⁻¹, joint terms ((0, 5) for none), tip body index),
        for compiled callers running the same kernels as :meth:`observer_step` and
        :meth:`tip_wrench_from_torques` (invdyn_node's native path).
        """
        return self._vpack() + (int(self._tip_body),)

    def _vpack(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return (packed bodies, gravity, T_tip_body⁻¹, joint terms), built once."""
        if self._velocity_pack is None:  # (two threads racing here build the same arrays)
            T = np.array(self._T_tip_body)
            T_body_tip = np.eye(4)
            T_body_tip[:3, :3] = T[:3, :3].T
            T_body_tip[:3, 3] = -T[:3, :3].T @ T[:3, 3]
            jt = _NO_JOINT_TERMS if self._jt is None else self._jt
            bodies = getattr(self, 'bodies')  # RobotModel's property (not declared here)
            self._velocity_pack = (kern.pack(bodies), np.array(self._gravity), T_body_tip, jt)
        return self._velocity_pack

    @staticmethod
    def _status(status: int, what: str, **inputs: np.ndarray) -> None:
        """Raise for a kernel's status: StateError naming the non-finite input, or overflow."""
        if status == kern.BAD_INPUT:
            bad = []
            for key, x in inputs.items():
                finite = np.isfinite(x)
                if not finite.all():
                    rows = (np.flatnonzero(~finite.all(axis=-1)) if x.ndim == 2
                            else np.zeros(0, dtype=np.intp))
                    bad.append(key + (f' (first at row {rows[0]})' if len(rows) else ''))
            raise StateError(f'{what}: {", ".join(bad)} contains NaN or inf')
        if status != kern.OK:
            raise DynamicsError(f'{what}: the result overflowed to inf/NaN; inputs are too large')

    def _qv(self, q: Any, v: Any) -> Tuple[np.ndarray, np.ndarray]:
        if (q.__class__ is _ND and v.__class__ is _ND and q.dtype is _F64 and v.dtype is _F64
                and q.shape == v.shape == self._shape and q.flags.c_contiguous
                and v.flags.c_contiguous):
            return q, v
        q = self._state(q, 'q')
        return q, self._state(v, 'v', 0 if q.ndim == 1 else q.shape[0])

    def coriolis_matrix(self, q: Any, v: Any) -> np.ndarray:
        """
        Return C(q, v) [N m s/rad | N s/m], (n, n) or (N, n, n), in Pinocchio's factorisation.

        C v = c(q, v) (:meth:`coriolis_torques`), Ṁ − 2C is skew-symmetric and C is the one
        given by the Christoffel symbols of M: C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j
        − ∂M_jk/∂q_i) v_k. Armature (constant) adds nothing; friction is not part of C.
        """
        q, v = self._qv(q, v)
        cb = self._vpack()[0]
        n = self._shape[0]
        if q.ndim == 1:
            C = np.empty((n, n))
            status = kern.coriolis_one(cb, q, v, C)
        else:
            C = np.empty((q.shape[0], n, n))
            with self._batch_lock:
                status = kern.coriolis_many(cb, q, v, C)
        if status != kern.OK:
            self._status(status, 'coriolis_matrix', q=q, v=v)
        return C

    def momentum_terms(self, q: Any, v: Any) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return (p, β): the generalized momentum p = M(q) v and β = g(q) − C(q, v)ᵀv + τ_f(v).

        With them ṗ = τ + τ_ext − β exactly (Ṁ = C + Cᵀ), which is what a momentum observer
        integrates; M holds the armature and τ_f the friction when the model has parameters.
        p [N m s | N s], β [N m | N]; (n,) each for one state, (N, n) for a batch. O(n): C is
        never formed.
        """
        q, v = self._qv(q, v)
        cb, grav, _, _ = self._vpack()
        p = np.empty(q.shape)
        beta = np.empty(q.shape)
        if q.ndim == 1:
            status = momentum.momentum_one(cb, grav, q, v, p, beta)
        else:
            with self._batch_lock:
                status = momentum.momentum_many(cb, grav, q, v, p, beta)
        if status != kern.OK:
            self._status(status, 'momentum_terms', q=q, v=v)
        if self._jt is not None:
            p += self._jt[:, ARMATURE] * v
            beta += joint_terms.friction(self._jt, v.reshape(-1, self._shape[0])).reshape(v.shape)
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(beta))):
                self._status(kern.BAD_RESULT, 'momentum_terms')
        return p, beta

    def tip_jacobian(self, q: Any) -> np.ndarray:
        """
        Return the body Jacobian J_b(q) of ``tip_link``, (6, n) or (N, 6, n).

        Rows are the tip's twist (ω, v) in tip_link coordinates, at its origin, per unit joint
        velocity: 𝒱_tip = J_b v. The tip-wrench term of :meth:`inverse_dynamics` is J_bᵀ F_tip.
        A tip on a link fixed to the base has J_b = 0.
        """
        if self._tip_link is None:
            raise StateError('tip_jacobian: the model has no tip_link')
        if not (q.__class__ is _ND and q.dtype is _F64 and q.shape == self._shape
                and q.flags.c_contiguous):
            q = self._state(q, 'q')
        cb, _, T_bt, _ = self._vpack()
        if q.ndim == 1:
            J = np.empty((6, self._shape[0]))
            status = kern.jacobian_one(cb, q, self._tip_body, T_bt, J)
        else:
            J = np.empty((q.shape[0], 6, self._shape[0]))
            with self._batch_lock:
                status = kern.jacobian_many(cb, q, self._tip_body, T_bt, J)
        if status != kern.OK:
            self._status(status, 'tip_jacobian', q=q)
        return J

    def tip_wrench_from_torques(self, q: Any, tau: Any, damping: float,
                                singular_region: float) -> np.ndarray:
        """
        Return the tip wrench F (m, f), (6,) or (N, 6), with J_b(q)ᵀ F = τ by damped least squares.

        F = Σ u_i (u_iᵀ J_b τ) / (σ_i² + λ_i²) over J_b = Σ σ_i u_i v_iᵀ, with λ_i² = 0 for
        σ_i ≥ ε = ``singular_region`` and λ² (1 − σ_i²/ε²) below, λ = ``damping`` (both > 0):
        the exact least-squares answer away from singularities, bounded near them. F is in
        tip_link coordinates at its origin. A batch row of τ with NaN (an observer that is
        starting) gives a NaN row.
        """
        if self._tip_link is None:
            raise StateError('tip_wrench_from_torques: the model has no tip_link')
        if not (float(damping) > 0.0 and float(singular_region) > 0.0):
            raise StateError(f'tip_wrench_from_torques: damping ({damping!r}) and '
                             f'singular_region ({singular_region!r}) must be > 0')
        q = self._state(q, 'q')
        batch = q.ndim == 2
        tau = _real(tau, 'tau', q.shape)
        cb, _, T_bt, _ = self._vpack()
        if batch:
            F = np.empty((q.shape[0], 6))
            status = wrench_kernels.wrench_many(cb, q, self._tip_body, T_bt, tau,
                                                float(damping), float(singular_region), F)
        else:
            F = np.empty(6)
            status = wrench_kernels.wrench_one(cb, q, self._tip_body, T_bt, tau, float(damping),
                                               float(singular_region), F)
        if status != kern.OK:
            self._status(status, 'tip_wrench_from_torques', q=q, tau=tau)
        return F

    def observer_step(self, q: Any, v: Any, tau: Any, dt: float, gain: np.ndarray,
                      memory: np.ndarray) -> np.ndarray:
        """
        Advance a generalized-momentum observer by one sample (compiled); return r (a view).

        ``memory`` (5, n) float64 holds (p, u, r) of the previous sample, u = τ − β (see
        :meth:`momentum_terms`), then two rows of scratch, and is updated in place; ``gain``
        (n,) K [1/s]; ``dt`` [s] > 0 steps r₁ = e^{−KΔt} r₀ + (1 − e^{−KΔt}) d with
        d = (p₁ − p₀)/Δt − ½(u₀ + u₁), dt ≤ 0 sets r = 0 (a (re)start). ``tau`` is the measured
        joint torque (n,). On bad input StateError names it and ``memory`` (rows p, u, r) is
        unchanged. ``invdyn_ros.live.observer`` keeps the stamps and the restart rules.
        """
        q, v = self._qv(q, v)
        if q.ndim != 1:
            raise StateError(f'observer_step: q has shape {q.shape}, expected {self._shape}')
        if not (tau.__class__ is _ND and tau.dtype is _F64 and tau.shape == self._shape
                and tau.flags.c_contiguous):
            tau = self._state(tau, 'tau_measured', 0)
        if memory.shape != (5,) + self._shape or gain.shape != self._shape:
            raise StateError('observer_step: memory must be (5, n) and gain (n,)')
        cb, grav, _, jt = self._vpack()
        status = momentum.observer_one(cb, grav, jt, q, v, tau, float(dt), gain, memory)
        if status != kern.OK:
            self._status(status, 'observer', q=q, v=v, tau_measured=tau)
        r: np.ndarray = memory[2]
        return r

    def observer_run(self, q: Any, v: Any, tau: Any, steps: np.ndarray,
                     gain: np.ndarray) -> np.ndarray:
        """
        Run the observer of :meth:`observer_step` over a recording: r (N, n), compiled.

        ``steps`` (N,) [s]: > 0 steps by that dt from the last sample used, 0 (and the first
        row) (re)starts (row NaN), < 0 skips the sample (row = the previous row). q, v, tau
        (N, n). The numbers are those of :meth:`observer_step` fed the same samples.
        """
        q, v = self._qv(q, v)
        N = q.shape[0] if q.ndim == 2 else -1
        tau = self._state(tau, 'tau', N)
        steps = np.ascontiguousarray(steps, dtype=float)
        if q.ndim != 2 or steps.shape != (N,) or gain.shape != self._shape:
            raise StateError('observer_run: q, v, tau must be (N, n), steps (N,) and gain (n,)')
        cb, grav, _, jt = self._vpack()
        R = np.empty(q.shape)
        with self._batch_lock:
            status = momentum.observer_many(cb, grav, jt, q, v, tau, steps, gain, R)
        if status != kern.OK:
            self._status(status, 'observer', q=q, v=v, tau=tau)
        return R

    def _warm_up_velocity(self) -> None:
        """Compile (or load) the kernels of this mixin for one state and a batch."""
        q = np.zeros(self._shape)
        Q = np.zeros((2,) + self._shape)
        for x in (q, Q):
            self.coriolis_matrix(x, x)
            self.momentum_terms(x, x)
            if self._tip_link is not None:
                self.tip_jacobian(x)
                self.tip_wrench_from_torques(x, x, 1.0, 1.0)
        gain = np.ones(self._shape)
        self.observer_step(q, q, q, 0.0, gain, np.zeros((5,) + self._shape))
        self.observer_run(Q, Q, Q, np.zeros(2), gain)
