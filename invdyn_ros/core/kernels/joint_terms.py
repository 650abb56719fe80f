# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled joint terms added to the rigid-body torque: rotor inertia and friction, per joint.

``jt`` is (n, N_TERMS) per actuated joint j, the fields of ``layout.JOINT_TERMS``: armature
[kg m² | kg], Coulomb [N m | N], viscous [N m s/rad | N s/m], offset [N m | N] and
1 / velocity_scale [s/rad | s/m]; the terms are
τ_j += armature·a_j + coulomb·tanh(v_j / velocity_scale) + viscous·v_j + offset, with v the
friction velocity. A model without joint terms never calls these kernels.
"""
from invdyn_ros.core.kernels.dynamics import FASTMATH
from invdyn_ros.core.kernels.jit import FloatArray, njit
from invdyn_ros.core.kernels.layout import ARMATURE, COULOMB, INV_SCALE, OFFSET, VISCOUS
import numpy as np


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _friction(jt: FloatArray, j: int, v: float) -> float:
    tau_f: float = (jt[j, COULOMB] * np.tanh(v * jt[j, INV_SCALE]) + jt[j, VISCOUS] * v
                    + jt[j, OFFSET])
    return tau_f


@njit(cache=True, fastmath=FASTMATH)
def _add_one(jt: FloatArray, a: FloatArray, vf: FloatArray, tau: FloatArray) -> None:
    for j in range(tau.shape[0]):
        tau[j] += jt[j, ARMATURE] * a[j] + _friction(jt, j, vf[j])


@njit(cache=True, fastmath=FASTMATH)
def _add_many(jt: FloatArray, A: FloatArray, VF: FloatArray, Tau: FloatArray) -> None:
    for s in range(Tau.shape[0]):
        for j in range(Tau.shape[1]):
            Tau[s, j] += jt[j, ARMATURE] * A[s, j] + _friction(jt, j, VF[s, j])


# The finiteness checks are compiled without fast-math: under its flags LLVM folded
# np.isfinite of the sum to True (an overflow to inf was answered as finite, numba 0.68).
@njit(cache=True)
def add_one(jt: FloatArray, a: FloatArray, vf: FloatArray, tau: FloatArray) -> bool:
    """Add armature·a + τ_f(vf) to τ (n,) in place, for one state; answer whether τ is finite."""
    _add_one(jt, a, vf, tau)
    for j in range(tau.shape[0]):
        if not np.isfinite(tau[j]):
            return False
    return True


@njit(cache=True)
def add_many(jt: FloatArray, A: FloatArray, VF: FloatArray, Tau: FloatArray) -> bool:
    """Add armature·a + τ_f(vf) to τ (N, n) in place, for a batch; answer whether τ is finite."""
    _add_many(jt, A, VF, Tau)
    for s in range(Tau.shape[0]):
        for j in range(Tau.shape[1]):
            if not np.isfinite(Tau[s, j]):
                return False
    return True


@njit(cache=True, fastmath=FASTMATH)
def friction(jt: FloatArray, V: FloatArray) -> FloatArray:
    """Return τ_f (N, n) at the friction velocities V (N, n)."""
    out = np.empty(V.shape)
    for s in range(V.shape[0]):
        for j in range(V.shape[1]):
            out[s, j] = _friction(jt, j, V[s, j])
    return out
