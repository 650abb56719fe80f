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
def add_one(jt: FloatArray, a: FloatArray, vf: FloatArray, tau: FloatArray) -> bool:
    """Add armature·a + τ_f(vf) to τ (n,) in place, for one state; answer whether τ is finite."""
    finite = True
    for j in range(tau.shape[0]):
        tau[j] += jt[j, ARMATURE] * a[j] + _friction(jt, j, vf[j])
        finite = finite and np.isfinite(tau[j])
    return finite


@njit(cache=True, fastmath=FASTMATH)
def add_many(jt: FloatArray, A: FloatArray, VF: FloatArray, Tau: FloatArray) -> bool:
    """Add armature·a + τ_f(vf) to τ (N, n) in place, for a batch; answer whether τ is finite."""
    finite = True
    for s in range(Tau.shape[0]):
        for j in range(Tau.shape[1]):
            Tau[s, j] += jt[j, ARMATURE] * A[s, j] + _friction(jt, j, VF[s, j])
            finite = finite and np.isfinite(Tau[s, j])
    return finite


@njit(cache=True, fastmath=FASTMATH)
def friction(jt: FloatArray, V: FloatArray) -> FloatArray:
    """Return τ_f (N, n) at the friction velocities V (N, n)."""
    out = np.empty(V.shape)
    for s in range(V.shape[0]):
        for j in range(V.shape[1]):
            out[s, j] = _friction(jt, j, V[s, j])
    return out
