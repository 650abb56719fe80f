# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
RobotModel's velocity-level methods: the Coriolis matrix, the momentum terms, J_b at the tip.

They are a mixin of :class:`~invdyn_ros.core.model.RobotModel` (kept out of model.py for size)
and run the kernels of ``kernels.coriolis`` on their own packing of ``RobotModel.bodies``, built
on first use and kept (the model is immutable). Units are SI; twists and wrenches put the
angular part first.
"""
from typing import Any, Callable, ContextManager, Optional, Tuple

from invdyn_ros.core.kernels import coriolis as kern
from invdyn_ros.core.kernels import joint_terms
from invdyn_ros.errors import DynamicsError, StateError
import numpy as np

_ND = np.ndarray
_F64 = np.dtype(np.float64)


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
    bodies: Any
    _batch_lock: ContextManager[Any]  # the batch kernels run one at a time
    nq: int
    _velocity_pack: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None

    def _vpack(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (packed bodies, gravity, T_tip_body⁻¹), built once (a race builds it twice)."""
        if self._velocity_pack is None:
            T = np.array(self._T_tip_body)
            T_body_tip = np.eye(4)
            T_body_tip[:3, :3] = T[:3, :3].T
            T_body_tip[:3, 3] = -T[:3, :3].T @ T[:3, 3]
            self._velocity_pack = (kern.pack(self.bodies), np.array(self._gravity), T_body_tip)
        return self._velocity_pack

    @staticmethod
    def _status(status: int, what: str, **inputs: np.ndarray) -> None:
        """Raise for a kernel's status: StateError naming the non-finite input, or overflow."""
        if status == kern.BAD_INPUT:
            bad = []
            for key, x in inputs.items():
                finite = np.isfinite(x)
                if not finite.all():
                    rows = np.flatnonzero(~finite.all(axis=-1)) if x.ndim == 2 else []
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
        n = self.nq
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
        cb, grav, _ = self._vpack()
        p = np.empty(q.shape)
        beta = np.empty(q.shape)
        if q.ndim == 1:
            status = kern.momentum_one(cb, grav, q, v, p, beta)
        else:
            with self._batch_lock:
                status = kern.momentum_many(cb, grav, q, v, p, beta)
        if status != kern.OK:
            self._status(status, 'momentum_terms', q=q, v=v)
        if self._jt is not None:
            p += self._jt[:, joint_terms.ARMATURE] * v
            beta += joint_terms.friction(self._jt, v.reshape(-1, self.nq)).reshape(v.shape)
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
        cb, _, T_bt = self._vpack()
        if q.ndim == 1:
            J = np.empty((6, self.nq))
            status = kern.jacobian_one(cb, q, self._tip_body, T_bt, J)
        else:
            J = np.empty((q.shape[0], 6, self.nq))
            with self._batch_lock:
                status = kern.jacobian_many(cb, q, self._tip_body, T_bt, J)
        if status != kern.OK:
            self._status(status, 'tip_jacobian', q=q)
        return J

    def _warm_up_velocity(self) -> None:
        """Compile (or load) the kernels of this mixin for one state and a batch."""
        q = np.zeros(self._shape)
        Q = np.zeros((2,) + self._shape)
        for x in (q, Q):
            self.coriolis_matrix(x, x)
            self.momentum_terms(x, x)
            if self._tip_link is not None:
                self.tip_jacobian(x)
