# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled mass matrix (composite rigid bodies) and forward dynamics (Cholesky) kernels.

They share the packed model arrays, joint transforms and RNEA of ``dynamics``: M(q) by the
composite-rigid-body algorithm on the bodies' ten inertial parameters, projected onto the actuated
joints like τ (mimic joints: M = Pᵀ M_body P); a = M⁻¹(τ − h) with h from the RNEA at a = 0.
"""
from invdyn_ros.core.kernels.dynamics import (
    _ad_T_transpose_add, _all_finite, _joint_transforms, _rnea_body, _rnea_scratch, FASTMATH,
)
from invdyn_ros.core.kernels.jit import FloatArray, njit, prange
from invdyn_ros.core.kernels.layout import H0, I0, MASS, MUL, PARENT, S0, SRC
from invdyn_ros.core.kernels.status import NonFiniteInput, NonFiniteResult, NotPositiveDefinite
import numpy as np


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _composite_add(R: FloatArray, p: FloatArray, k: int, mass: FloatArray, h: FloatArray,
                   rot: FloatArray, par: int) -> None:
    """
    Add body k's composite (m, h, I) about its origin into its parent's, in parent axes.

    With T_{k,par} = (R, p), the origin of {k} sits at t = −Rᵀp in {par}; for the first moment
    h = Σ m r and the rotational inertia I = −Σ m [r]² about the origin, moving every point by
    r' = Rᵀr + t gives h' = Rᵀh + m t and I' = RᵀIR − [Rᵀh][t] − [t][Rᵀh] − m[t][t]. This is
    [Ad_T_{k,par}]ᵀ 𝒢 [Ad_T_{k,par}] written on the 10 inertial parameters (far fewer flops).
    """
    t0 = -(R[k, 0, 0] * p[k, 0] + R[k, 1, 0] * p[k, 1] + R[k, 2, 0] * p[k, 2])
    t1 = -(R[k, 0, 1] * p[k, 0] + R[k, 1, 1] * p[k, 1] + R[k, 2, 1] * p[k, 2])
    t2 = -(R[k, 0, 2] * p[k, 0] + R[k, 1, 2] * p[k, 1] + R[k, 2, 2] * p[k, 2])
    hr0 = R[k, 0, 0] * h[k, 0] + R[k, 1, 0] * h[k, 1] + R[k, 2, 0] * h[k, 2]
    hr1 = R[k, 0, 1] * h[k, 0] + R[k, 1, 1] * h[k, 1] + R[k, 2, 1] * h[k, 2]
    hr2 = R[k, 0, 2] * h[k, 0] + R[k, 1, 2] * h[k, 1] + R[k, 2, 2] * h[k, 2]
    m = mass[k]
    # RᵀIR
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for a in range(3):
                for b in range(3):
                    acc += R[k, a, i] * rot[k, a, b] * R[k, b, j]
            rot[par, i, j] += acc
    # With u = Rᵀh and [x][y] = y xᵀ − (xᵀy) I₃ the cross terms are
    # −t uᵀ − u tᵀ − m t tᵀ + (2 uᵀt + m tᵀt) I₃.
    ut = hr0 * t0 + hr1 * t1 + hr2 * t2
    tt = t0 * t0 + t1 * t1 + t2 * t2
    u = (hr0, hr1, hr2)
    t = (t0, t1, t2)
    for i in range(3):
        for j in range(3):
            val = -(t[i] * u[j] + u[i] * t[j]) - m * t[i] * t[j]
            if i == j:
                val += 2.0 * ut + m * tt
            rot[par, i, j] += val
    mass[par] += m
    h[par, 0] += hr0 + m * t0
    h[par, 1] += hr1 + m * t1
    h[par, 2] += hr2 + m * t2


@njit(cache=True, fastmath=FASTMATH)
def _crba_body(fb: FloatArray, q: FloatArray, M: FloatArray) -> None:
    """Composite-rigid-body mass matrix for one state into M (n, n), zeroed here."""
    nb = fb.shape[0]
    R = np.empty((nb, 3, 3))
    p = np.empty((nb, 3))
    mass = np.empty(nb)
    h = np.empty((nb, 3))
    rot = np.empty((nb, 3, 3))
    _joint_transforms(fb, q, R, p)
    for k in range(nb):
        mass[k] = fb[k, MASS]
        h[k, 0], h[k, 1], h[k, 2] = fb[k, H0], fb[k, H0 + 1], fb[k, H0 + 2]
        for i in range(3):
            for j in range(3):
                rot[k, i, j] = fb[k, I0 + 3 * i + j]
    for k in range(nb - 1, -1, -1):
        par = int(fb[k, PARENT])
        if par >= 0:
            _composite_add(R, p, k, mass, h, rot, par)
    M[:, :] = 0.0
    F = np.empty((1, 6))
    G = np.empty((1, 6))
    for i in range(nb):
        # F = 𝒢ᶜ_i 𝒜_i = (I s_ω + h × s_v, m s_v − h × s_ω).
        w0, w1, w2 = fb[i, S0], fb[i, S0 + 1], fb[i, S0 + 2]
        v0, v1, v2 = fb[i, S0 + 3], fb[i, S0 + 4], fb[i, S0 + 5]
        h0, h1, h2 = h[i, 0], h[i, 1], h[i, 2]
        for r in range(3):
            F[0, r] = rot[i, r, 0] * w0 + rot[i, r, 1] * w1 + rot[i, r, 2] * w2
        F[0, 0] += h1 * v2 - h2 * v1
        F[0, 1] += h2 * v0 - h0 * v2
        F[0, 2] += h0 * v1 - h1 * v0
        F[0, 3] = mass[i] * v0 - (h1 * w2 - h2 * w1)
        F[0, 4] = mass[i] * v1 - (h2 * w0 - h0 * w2)
        F[0, 5] = mass[i] * v2 - (h0 * w1 - h1 * w0)
        si, mi = int(fb[i, SRC]), fb[i, MUL]
        j = i
        while j >= 0:
            mij = 0.0
            for r in range(6):
                mij += F[0, r] * fb[j, S0 + r]
            sj, mj = int(fb[j, SRC]), fb[j, MUL]
            M[si, sj] += mi * mj * mij
            if j != i:
                M[sj, si] += mi * mj * mij
            par = int(fb[j, PARENT])
            if par >= 0:
                G[0, :] = 0.0
                _ad_T_transpose_add(R, p, j, F[0, 0], F[0, 1], F[0, 2], F[0, 3], F[0, 4],
                                    F[0, 5], G, 0)
                F[0, :] = G[0, :]
            j = par


@njit(cache=True)
def crba_one(fb: FloatArray, q: FloatArray) -> FloatArray:
    """Return the mass matrix M(q) (n, n) for one state."""
    if not _all_finite(q):
        raise NonFiniteInput()
    M = np.empty((q.shape[0], q.shape[0]))
    _crba_body(fb, q, M)
    if not _all_finite(M):
        raise NonFiniteResult()
    return M


@njit(cache=True, parallel=True)
def crba_many(fb: FloatArray, Q: FloatArray) -> FloatArray:
    """Return mass matrices (N, n, n) for a batch (N, n)."""
    if not _all_finite(Q):
        raise NonFiniteInput()
    M = np.empty((Q.shape[0], Q.shape[1], Q.shape[1]))
    for s in prange(Q.shape[0]):
        _crba_body(fb, Q[s], M[s])
    if not _all_finite(M):
        raise NonFiniteResult()
    return M


@njit(cache=True)
def _cholesky_solve(M: FloatArray, b: FloatArray, x: FloatArray) -> bool:
    """
    Solve M x = b for symmetric positive-definite M, overwriting M with its Cholesky factor.

    Each pivot is compared with its own diagonal entry, not the largest one: the diagonal mixes
    kg (prismatic) and kg m² (revolute) and may span many decades on a sound robot.
    """
    n = M.shape[0]
    for j in range(n):
        diag = M[j, j]
        d = diag
        for k in range(j):
            d -= M[j, k] * M[j, k]
        if not (diag > 0.0 and d > 1e-12 * diag):
            return False
        d = np.sqrt(d)
        M[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= M[i, k] * x[k]
        x[i] = s / M[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= M[k, i] * x[k]
        x[i] = s / M[i, i]
    return True


@njit(cache=True)
def _fd_body(fb: FloatArray, ctx: FloatArray, q: FloatArray, v: FloatArray, tau: FloatArray,
             w: FloatArray, out: FloatArray) -> bool:
    n = q.shape[0]
    h = np.empty(n)
    R, p, V, Vd, F, P = _rnea_scratch(fb.shape[0])
    _rnea_body(fb, ctx, q, v, np.zeros(n), w, h, R, p, V, Vd, F, P)
    M = np.empty((n, n))
    _crba_body(fb, q, M)
    return _cholesky_solve(M, tau - h, out)


@njit(cache=True)
def fd_one(fb: FloatArray, ctx: FloatArray, q: FloatArray, v: FloatArray, tau: FloatArray,
           w: FloatArray) -> FloatArray:
    """Return a = M⁻¹(τ − h − J_tipᵀ w) for one state (n,)."""
    if not (_all_finite(q) and _all_finite(v) and _all_finite(tau) and _all_finite(w)):
        raise NonFiniteInput()
    a = np.empty(q.shape[0])
    if not _fd_body(fb, ctx, q, v, tau, w, a):
        raise NotPositiveDefinite()
    if not _all_finite(a):
        raise NonFiniteResult()
    return a


@njit(cache=True, parallel=True)
def fd_many(fb: FloatArray, ctx: FloatArray, Q: FloatArray, Vel: FloatArray, Tau: FloatArray,
            W: FloatArray) -> FloatArray:
    """Return accelerations (N, n) for a batch; W is (N, 6) or (1, 6)."""
    if not (_all_finite(Q) and _all_finite(Vel) and _all_finite(Tau) and _all_finite(W)):
        raise NonFiniteInput()
    nw = W.shape[0]
    Acc = np.empty(Q.shape)
    good = np.zeros(Q.shape[0], dtype=np.bool_)
    for s in prange(Q.shape[0]):
        good[s] = _fd_body(fb, ctx, Q[s], Vel[s], Tau[s], W[s % nw], Acc[s])
    if not good.all():
        raise NotPositiveDefinite()
    if not _all_finite(Acc):
        raise NonFiniteResult()
    return Acc
