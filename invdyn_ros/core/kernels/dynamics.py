# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled RNEA and forward-kinematics kernels on a model's packed arrays (CRBA: ``crba``).

The kernels work on *bodies*: one per moving joint, mimic joints included, in topological order
(a parent's index is below its children's). Body k carries, in its link frame {k}:

* the home transform M_{k,p} = T_{k,p}(0) from its parent body {p} (or the base {0}),
* the unit joint axis a_k, giving 𝒜_k = (a_k, 0) for revolute and (0, a_k) for prismatic joints,
* the spatial inertia 𝒢_k (6x6, about the link origin, fixed-joint children lumped in),
* its coordinate map θ_k = mul_k · q[src_k] + off_k (identity for actuated joints).

T_{k,p}(θ) = e^{−[𝒜_k]θ_k} M_{k,p}, the iterations are those of the lecture notes, generalised from
chains to trees by parent indices, and body torques project onto actuated joints by
τ[src] += mul·τ_k (virtual work). The packed arrays' columns are those of ``layout``; a
kernel fails by raising a class of ``status``. With numba the kernels are compiled once and
cached on disk; without it (or with NUMBA_DISABLE_JIT=1) the same source runs in the
interpreter and gives the same numbers, slowly.
"""
from typing import Tuple

from invdyn_ros.core.kernels.jit import FloatArray, HAVE_NUMBA, JIT, njit, prange
from invdyn_ros.core.kernels.layout import (
    AX0, CTX_DV0, CTX_PT0, CTX_RT0, CTX_TIP_BODY, G0, JTYPE, MUL, OFF, P0, pack_bodies,
    pack_context, PARENT, R0, REVOLUTE, S0, SRC,
)
from invdyn_ros.core.kernels.status import NonFiniteInput, NonFiniteResult
import numpy as np

# The kernels, and what their callers need with them (the packing, whether they are compiled).
__all__ = ['fk_many', 'fk_one', 'HAVE_NUMBA', 'JIT', 'pack_bodies', 'pack_context', 'rnea_many',
           'rnea_one', 'wrench_to_tip_one']

# Contraction (FMA), reassociation, no signed zeros, reciprocals: never the flags that let the
# compiler assume finite values ('nnan', 'ninf', 'fast'), since the kernels test for NaN/inf.
FASTMATH = {'contract', 'reassoc', 'nsz', 'arcp'}
# A batch is cut into this many chunks for the threads; each chunk allocates its scratch once.
CHUNKS = 64


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _joint_transforms(fb: FloatArray, q: FloatArray, R: FloatArray, p: FloatArray) -> None:
    """Fill R[k], p[k] with T_{k,parent}(θ_k) = e^{−[𝒜_k]θ_k} M_{k,parent}."""
    for k in range(fb.shape[0]):
        th = fb[k, MUL] * q[int(fb[k, SRC])] + fb[k, OFF]
        ax, ay, az = fb[k, AX0], fb[k, AX0 + 1], fb[k, AX0 + 2]
        if fb[k, JTYPE] == REVOLUTE:
            # Rodrigues for e^{−[a]θ}: I − sinθ [a] + (1 − cosθ) [a]².
            s, c = np.sin(th), np.cos(th)
            t = 1.0 - c
            e00, e01, e02 = c + t * ax * ax, t * ax * ay + s * az, t * ax * az - s * ay
            e10, e11, e12 = t * ax * ay - s * az, c + t * ay * ay, t * ay * az + s * ax
            e20, e21, e22 = t * ax * az + s * ay, t * ay * az - s * ax, c + t * az * az
            for j in range(3):
                m0, m1, m2 = fb[k, R0 + j], fb[k, R0 + 3 + j], fb[k, R0 + 6 + j]
                R[k, 0, j] = e00 * m0 + e01 * m1 + e02 * m2
                R[k, 1, j] = e10 * m0 + e11 * m1 + e12 * m2
                R[k, 2, j] = e20 * m0 + e21 * m1 + e22 * m2
            m0, m1, m2 = fb[k, P0], fb[k, P0 + 1], fb[k, P0 + 2]
            p[k, 0] = e00 * m0 + e01 * m1 + e02 * m2
            p[k, 1] = e10 * m0 + e11 * m1 + e12 * m2
            p[k, 2] = e20 * m0 + e21 * m1 + e22 * m2
        else:
            for i in range(3):
                for j in range(3):
                    R[k, i, j] = fb[k, R0 + 3 * i + j]
            p[k, 0] = fb[k, P0] - ax * th
            p[k, 1] = fb[k, P0 + 1] - ay * th
            p[k, 2] = fb[k, P0 + 2] - az * th


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _ad_T(R: FloatArray, p: FloatArray, k: int, x0: float, x1: float, x2: float, x3: float,
          x4: float, x5: float, out: FloatArray, j: int) -> None:
    """
    out[j] = [Ad_(R[k],p[k])] x for a twist x = (ω, v): (Rω, p × Rω + Rv).

    Kernels pass whole arrays and indices, never row views: a view costs a reference count.
    """
    w0 = R[k, 0, 0] * x0 + R[k, 0, 1] * x1 + R[k, 0, 2] * x2
    w1 = R[k, 1, 0] * x0 + R[k, 1, 1] * x1 + R[k, 1, 2] * x2
    w2 = R[k, 2, 0] * x0 + R[k, 2, 1] * x1 + R[k, 2, 2] * x2
    out[j, 0], out[j, 1], out[j, 2] = w0, w1, w2
    out[j, 3] = p[k, 1] * w2 - p[k, 2] * w1 + R[k, 0, 0] * x3 + R[k, 0, 1] * x4 + R[k, 0, 2] * x5
    out[j, 4] = p[k, 2] * w0 - p[k, 0] * w2 + R[k, 1, 0] * x3 + R[k, 1, 1] * x4 + R[k, 1, 2] * x5
    out[j, 5] = p[k, 0] * w1 - p[k, 1] * w0 + R[k, 2, 0] * x3 + R[k, 2, 1] * x4 + R[k, 2, 2] * x5


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _ad_T_transpose_add(R: FloatArray, p: FloatArray, k: int, f0: float, f1: float, f2: float,
                        f3: float, f4: float, f5: float, out: FloatArray, j: int) -> None:
    """out[j] += [Ad_(R[k],p[k])]ᵀ F for a wrench F = (m, f): (Rᵀ(m − p × f), Rᵀf)."""
    m0 = f0 - (p[k, 1] * f5 - p[k, 2] * f4)
    m1 = f1 - (p[k, 2] * f3 - p[k, 0] * f5)
    m2 = f2 - (p[k, 0] * f4 - p[k, 1] * f3)
    for c in range(3):
        out[j, c] += R[k, 0, c] * m0 + R[k, 1, c] * m1 + R[k, 2, c] * m2
        out[j, 3 + c] += R[k, 0, c] * f3 + R[k, 1, c] * f4 + R[k, 2, c] * f5


@njit(cache=True, inline='always')
def _all_finite(x: FloatArray) -> bool:
    for i in range(x.size):
        if not np.isfinite(x.flat[i]):
            return False
    return True


@njit(cache=True, inline='always')
def _rnea_scratch(nb: int) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                    FloatArray, FloatArray]:
    """Allocate the RNEA's scratch once per call (or per chunk of a batch)."""
    return (np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 6)), np.empty((nb, 6)),
            np.empty((nb, 6)), np.empty(6))


@njit(cache=True, fastmath=FASTMATH)
def _rnea_body(fb: FloatArray, ctx: FloatArray, q: FloatArray, v: FloatArray, a: FloatArray,
               w: FloatArray, tau: FloatArray, R: FloatArray, p: FloatArray, V: FloatArray,
               Vd: FloatArray, F: FloatArray, P: FloatArray) -> None:
    """RNEA for one state into ``tau`` (n,), zeroed here, using the given scratch arrays."""
    nb = fb.shape[0]
    F[:, :] = 0.0
    _joint_transforms(fb, q, R, p)
    for k in range(nb):
        par = int(fb[k, PARENT])
        src = int(fb[k, SRC])
        vk = fb[k, MUL] * v[src]
        ak = fb[k, MUL] * a[src]
        if par >= 0:
            _ad_T(R, p, k, V[par, 0], V[par, 1], V[par, 2], V[par, 3], V[par, 4], V[par, 5],
                  V, k)
            _ad_T(R, p, k, Vd[par, 0], Vd[par, 1], Vd[par, 2], Vd[par, 3], Vd[par, 4],
                  Vd[par, 5], Vd, k)
        else:
            V[k, :] = 0.0
            _ad_T(R, p, k, ctx[CTX_DV0], ctx[CTX_DV0 + 1], ctx[CTX_DV0 + 2], ctx[CTX_DV0 + 3],
                  ctx[CTX_DV0 + 4], ctx[CTX_DV0 + 5], Vd, k)
        a0, a1, a2 = fb[k, S0], fb[k, S0 + 1], fb[k, S0 + 2]
        a3, a4, a5 = fb[k, S0 + 3], fb[k, S0 + 4], fb[k, S0 + 5]
        V[k, 0] += a0 * vk
        V[k, 1] += a1 * vk
        V[k, 2] += a2 * vk
        V[k, 3] += a3 * vk
        V[k, 4] += a4 * vk
        V[k, 5] += a5 * vk
        # 𝒱̇_k += [ad_𝒱k] 𝒜_k θ̇_k + 𝒜_k θ̈_k, with [ad_𝒱]𝒜 = (ω × a_ω, v × a_ω + ω × a_v).
        w0, w1, w2, l0, l1, l2 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
        Vd[k, 0] += (w1 * a2 - w2 * a1) * vk + a0 * ak
        Vd[k, 1] += (w2 * a0 - w0 * a2) * vk + a1 * ak
        Vd[k, 2] += (w0 * a1 - w1 * a0) * vk + a2 * ak
        Vd[k, 3] += (l1 * a2 - l2 * a1 + w1 * a5 - w2 * a4) * vk + a3 * ak
        Vd[k, 4] += (l2 * a0 - l0 * a2 + w2 * a3 - w0 * a5) * vk + a4 * ak
        Vd[k, 5] += (l0 * a1 - l1 * a0 + w0 * a4 - w1 * a3) * vk + a5 * ak
    tau[:] = 0.0
    tip = int(ctx[CTX_TIP_BODY])
    if tip >= 0:
        # F_tip = [Ad_T_tip_body]ᵀ w, with T_tip_body's R, p stored in ctx.
        px, py, pz = ctx[CTX_PT0], ctx[CTX_PT0 + 1], ctx[CTX_PT0 + 2]
        m0 = w[0] - (py * w[5] - pz * w[4])
        m1 = w[1] - (pz * w[3] - px * w[5])
        m2 = w[2] - (px * w[4] - py * w[3])
        for c in range(3):
            r0, r1, r2 = ctx[CTX_RT0 + c], ctx[CTX_RT0 + 3 + c], ctx[CTX_RT0 + 6 + c]
            F[tip, c] += r0 * m0 + r1 * m1 + r2 * m2
            F[tip, 3 + c] += r0 * w[3] + r1 * w[4] + r2 * w[5]
    for k in range(nb - 1, -1, -1):
        # ℱ_k += 𝒢_k 𝒱̇_k − [ad_𝒱k]ᵀ 𝒢_k 𝒱_k, where −[ad_𝒱]ᵀ P = (ω × P_m + v × P_f, ω × P_f).
        for i in range(6):
            s_acc = 0.0
            s_mom = 0.0
            for j in range(6):
                g = fb[k, G0 + 6 * i + j]
                s_acc += g * Vd[k, j]
                s_mom += g * V[k, j]
            F[k, i] += s_acc
            P[i] = s_mom
        w0, w1, w2, l0, l1, l2 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
        F[k, 0] += w1 * P[2] - w2 * P[1] + l1 * P[5] - l2 * P[4]
        F[k, 1] += w2 * P[0] - w0 * P[2] + l2 * P[3] - l0 * P[5]
        F[k, 2] += w0 * P[1] - w1 * P[0] + l0 * P[4] - l1 * P[3]
        F[k, 3] += w1 * P[5] - w2 * P[4]
        F[k, 4] += w2 * P[3] - w0 * P[5]
        F[k, 5] += w0 * P[4] - w1 * P[3]
        tk = 0.0
        for i in range(6):
            tk += F[k, i] * fb[k, S0 + i]
        tau[int(fb[k, SRC])] += fb[k, MUL] * tk
        par = int(fb[k, PARENT])
        if par >= 0:
            _ad_T_transpose_add(R, p, k, F[k, 0], F[k, 1], F[k, 2], F[k, 3], F[k, 4], F[k, 5],
                                F, par)


@njit(cache=True)
def rnea_one(fb: FloatArray, ctx: FloatArray, q: FloatArray, v: FloatArray, a: FloatArray,
             w: FloatArray, tau: FloatArray) -> None:
    """
    Write τ = M a + c + g + J_tipᵀ w for one state (n,) into tau; ctx picks gravity and tip.

    ``tau`` is given rather than returned: boxing a new array costs more than the caller's
    np.empty on this path.
    """
    if not (_all_finite(q) and _all_finite(v) and _all_finite(a) and _all_finite(w)):
        raise NonFiniteInput()
    R, p, V, Vd, F, P = _rnea_scratch(fb.shape[0])
    _rnea_body(fb, ctx, q, v, a, w, tau, R, p, V, Vd, F, P)
    if not _all_finite(tau):
        raise NonFiniteResult()


@njit(cache=True, parallel=True)
def rnea_many(fb: FloatArray, ctx: FloatArray, Q: FloatArray, Vel: FloatArray, Acc: FloatArray,
              W: FloatArray) -> FloatArray:
    """Return τ (N, n) for a batch; W is (N, 6) or (1, 6)."""
    if not (_all_finite(Q) and _all_finite(Vel) and _all_finite(Acc) and _all_finite(W)):
        raise NonFiniteInput()
    Tau = np.empty(Q.shape)
    nw = W.shape[0]
    N = Q.shape[0]
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        R, p, V, Vd, F, P = _rnea_scratch(fb.shape[0])
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _rnea_body(fb, ctx, Q[s], Vel[s], Acc[s], W[s % nw], Tau[s], R, p, V, Vd, F, P)
    if not _all_finite(Tau):
        raise NonFiniteResult()
    return Tau


@njit(cache=True, inline='always')
def _fk_body(fb: FloatArray, q: FloatArray, R: FloatArray, p: FloatArray, T: FloatArray) -> None:
    """Fill T (nb, 4, 4) with every body frame's pose in the base frame for one state."""
    nb = fb.shape[0]
    _joint_transforms(fb, q, R, p)
    for k in range(nb):
        # T_{p,k} = T_{k,p}⁻¹ = (Rᵀ, −Rᵀp); then T_{0,k} = T_{0,p} T_{p,k}.
        par = int(fb[k, PARENT])
        T[k, 3, :] = 0.0
        T[k, 3, 3] = 1.0
        for i in range(3):
            pt = -(R[k, 0, i] * p[k, 0] + R[k, 1, i] * p[k, 1] + R[k, 2, i] * p[k, 2])
            if par < 0:
                for j in range(3):
                    T[k, i, j] = R[k, j, i]
                T[k, i, 3] = pt
        if par >= 0:
            for i in range(3):
                for j in range(3):
                    T[k, i, j] = (T[par, i, 0] * R[k, j, 0] + T[par, i, 1] * R[k, j, 1]
                                  + T[par, i, 2] * R[k, j, 2])
                T[k, i, 3] = T[par, i, 3]
                for c in range(3):
                    T[k, i, 3] -= T[par, i, c] * (R[k, 0, c] * p[k, 0] + R[k, 1, c] * p[k, 1]
                                                  + R[k, 2, c] * p[k, 2])


@njit(cache=True)
def fk_one(fb: FloatArray, q: FloatArray, body: int) -> FloatArray:
    """Return T_base_body (4, 4) of one body for one state (n,), without waking threads."""
    nb = fb.shape[0]
    T = np.empty((nb, 4, 4))
    _fk_body(fb, q, np.empty((nb, 3, 3)), np.empty((nb, 3)), T)
    pose: FloatArray = T[body].copy()
    return pose


@njit(cache=True, parallel=True)
def fk_many(fb: FloatArray, Q: FloatArray, body: int) -> FloatArray:
    """Return T_base_body (N, 4, 4) of one body for a batch of states (N, n)."""
    nb = fb.shape[0]
    out = np.empty((Q.shape[0], 4, 4))
    N = Q.shape[0]
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        R = np.empty((nb, 3, 3))
        p = np.empty((nb, 3))
        T = np.empty((nb, 4, 4))
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _fk_body(fb, Q[s], R, p, T)
            out[s] = T[body]
    return out


@njit(cache=True, inline='always')
def _link_pose(T: FloatArray, body: int, T_body_link: FloatArray, out: FloatArray) -> None:
    """Write T_base_link = T_base_body T_body_link (4, 4) into out (T_body_link for body −1)."""
    if body < 0:
        out[:, :] = T_body_link
        return
    for i in range(4):
        for j in range(4):
            out[i, j] = (T[body, i, 0] * T_body_link[0, j] + T[body, i, 1] * T_body_link[1, j]
                         + T[body, i, 2] * T_body_link[2, j] + T[body, i, 3] * T_body_link[3, j])


@njit(cache=True)
def wrench_to_tip_one(fb: FloatArray, q: FloatArray, frame_body: int, T_body_frame: FloatArray,
                      tip_body: int, T_body_tip: FloatArray, w: FloatArray, R: FloatArray,
                      p: FloatArray, T: FloatArray, S: FloatArray, out: FloatArray) -> None:
    """
    Write a wrench w = (m, f) given in a link frame (at its origin), in the tip frame, to out.

    ℱ_tip = [Ad_T_frame_tip]ᵀ ℱ_frame = (Rᵀ(m − p × f), Rᵀf) with (R, p) = T_frame_tip at the
    joint positions q (n,); the frame and the tip are (body, T_body_link) as
    ``RobotModel.link_frame`` gives them (body −1: fixed to the base). Scratch, nothing
    allocated: R (nb, 3, 3), p (nb, 3), T (nb, 4, 4), S (2, 4, 4). Units: m [N m], f [N].
    """
    if frame_body >= 0 or tip_body >= 0:
        _fk_body(fb, q, R, p, T)
    Tf, Tt = S[0], S[1]
    _link_pose(T, frame_body, T_body_frame, Tf)
    _link_pose(T, tip_body, T_body_tip, Tt)
    d0, d1, d2 = Tt[0, 3] - Tf[0, 3], Tt[1, 3] - Tf[1, 3], Tt[2, 3] - Tf[2, 3]
    # p = R_fᵀ (p_tip − p_frame), in the frame's axes
    p0 = Tf[0, 0] * d0 + Tf[1, 0] * d1 + Tf[2, 0] * d2
    p1 = Tf[0, 1] * d0 + Tf[1, 1] * d1 + Tf[2, 1] * d2
    p2 = Tf[0, 2] * d0 + Tf[1, 2] * d1 + Tf[2, 2] * d2
    f0, f1, f2 = w[3], w[4], w[5]
    m0 = w[0] - (p1 * f2 - p2 * f1)
    m1 = w[1] - (p2 * f0 - p0 * f2)
    m2 = w[2] - (p0 * f1 - p1 * f0)
    for i in range(3):   # column i of R = R_fᵀ R_tip
        r0 = Tf[0, 0] * Tt[0, i] + Tf[1, 0] * Tt[1, i] + Tf[2, 0] * Tt[2, i]
        r1 = Tf[0, 1] * Tt[0, i] + Tf[1, 1] * Tt[1, i] + Tf[2, 1] * Tt[2, i]
        r2 = Tf[0, 2] * Tt[0, i] + Tf[1, 2] * Tt[1, i] + Tf[2, 2] * Tt[2, i]
        out[i] = r0 * m0 + r1 * m1 + r2 * m2
        out[3 + i] = r0 * f0 + r1 * f1 + r2 * f2
