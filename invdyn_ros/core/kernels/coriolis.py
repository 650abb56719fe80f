# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled velocity-level kernels: the Coriolis matrix C(q, v) and the body Jacobian J_b at the tip.

Everything here is computed in the base frame {0} (Pinocchio's choice for the same algorithm):
body k's pose T_0k, its joint screw S_k = [Ad_T0k] 𝒜_k, its twist V_k = V_parent + S_k θ̇_k,
the column's rate Ṡ_k = [ad_Vk] S_k and its spatial inertia 𝒢⁰_k = [Ad_Tk0]ᵀ 𝒢_k [Ad_Tk0]. With
V ×* = −[ad_V]ᵀ (the wrench cross product) and h ×̄* the map m ↦ m ×* h,

    B_k = ½ (V_k×* 𝒢⁰_k − 𝒢⁰_k [ad_Vk] + (𝒢⁰_k V_k)×̄*),   C = Σ_k J_kᵀ (𝒢⁰_k J̇_k + B_k J_k)

(Echeandia & Wensing, J. Comput. Nonlinear Dynam. 16(9), 2021): C v = c(q, v), Ṁ − 2C is
skew-symmetric and C is the one built from the Christoffel symbols of M. B's right half is zero
(:func:`_b_block`): each body keeps 10 inertial numbers, a 3x3 block and its linear momentum.
With composites 𝒢ᶜ, Bᶜ of each subtree, C_ij = S_i · (𝒢ᶜ_j Ṡ_j + Bᶜ_j S_j) when body i is an
ancestor of (or is) j, C_ij = (𝒢ᶜ_i S_i) · Ṡ_j + (Bᶜ_iᵀ S_i) · S_j when j is an ancestor of i,
and 0 otherwise.

Body results project onto the actuated joints like τ: [src] += mul·x (mimic joints,
C = Pᵀ C_body P). The packing is this module's own (:func:`pack`), read from
``RobotModel.bodies``. Kernels answer a status (OK, BAD_INPUT, BAD_RESULT) and the model raises.
"""
from typing import Any, Tuple

from invdyn_ros.core.kernels.dynamics import FASTMATH
from invdyn_ros.core.kernels.jit import FloatArray, njit, prange
import numpy as np

Vec3 = Tuple[float, float, float]
Vec6 = Tuple[float, float, float, float, float, float]

# Columns of the packed per-body array.
PARENT, JTYPE, SRC, MUL, OFF = 0, 1, 2, 3, 4
AX0, RH0, PH0, S0, MASS, H0, I0 = 5, 8, 17, 20, 26, 27, 30
N_COL = 39
REVOLUTE = 0
OK, BAD_INPUT, BAD_RESULT = 0, 1, 2
CHUNKS = 64


def pack(bodies: Any) -> FloatArray:
    """Return the (nb, 39) float array of the kernels from a model's BodyArrays."""
    nb = len(bodies.parent)
    cb = np.zeros((nb, N_COL))
    cb[:, PARENT], cb[:, JTYPE], cb[:, SRC] = bodies.parent, bodies.jtype, bodies.src
    cb[:, MUL], cb[:, OFF] = bodies.mul, bodies.off
    axis = np.asarray(bodies.axis, dtype=float).reshape(nb, 3)
    cb[:, AX0:AX0 + 3] = axis
    cb[:, RH0:RH0 + 9] = np.asarray(bodies.R_home, dtype=float).reshape(nb, 9)
    cb[:, PH0:PH0 + 3] = np.asarray(bodies.p_home, dtype=float).reshape(nb, 3)
    for k in range(nb):
        start = S0 + 3 * int(bodies.jtype[k])
        cb[k, start:start + 3] = axis[k]
    # 𝒢 = [[I, [h]], [[h]ᵀ, m I₃]] about the body origin, h = m c.
    G = np.asarray(bodies.G, dtype=float).reshape(nb, 6, 6)
    cb[:, MASS] = G[:, 3, 3]
    cb[:, H0], cb[:, H0 + 1], cb[:, H0 + 2] = G[:, 2, 4], G[:, 0, 5], G[:, 1, 3]
    cb[:, I0:I0 + 9] = G[:, :3, :3].reshape(nb, 9)
    return cb


@njit(cache=True, inline='always')
def _finite(x: FloatArray) -> bool:
    for i in range(x.size):
        if not np.isfinite(x.flat[i]):
            return False
    return True


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _poses(cb: FloatArray, q: FloatArray, Rw: FloatArray, pw: FloatArray) -> None:
    """Fill Rw[k], pw[k] with T_0k, each body's pose in the base frame."""
    Rl = np.empty((3, 3))
    pl = np.empty(3)
    for k in range(cb.shape[0]):
        th = cb[k, MUL] * q[int(cb[k, SRC])] + cb[k, OFF]
        ax, ay, az = cb[k, AX0], cb[k, AX0 + 1], cb[k, AX0 + 2]
        # T_{parent,k} = M_{k,parent}⁻¹ e^{[𝒜]θ}: R = R_homeᵀ E, p = R_homeᵀ(a θ [prism.] − p_home)
        if cb[k, JTYPE] == REVOLUTE:
            s, c = np.sin(th), np.cos(th)
            t = 1.0 - c
            E = ((c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay),
                 (t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax),
                 (t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az))
            d0, d1, d2 = -cb[k, PH0], -cb[k, PH0 + 1], -cb[k, PH0 + 2]
        else:
            E = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
            d0, d1, d2 = ax * th - cb[k, PH0], ay * th - cb[k, PH0 + 1], az * th - cb[k, PH0 + 2]
        for i in range(3):
            h0, h1, h2 = cb[k, RH0 + i], cb[k, RH0 + 3 + i], cb[k, RH0 + 6 + i]  # R_homeᵀ row i
            for j in range(3):
                Rl[i, j] = h0 * E[0][j] + h1 * E[1][j] + h2 * E[2][j]
            pl[i] = h0 * d0 + h1 * d1 + h2 * d2
        par = int(cb[k, PARENT])
        if par < 0:
            Rw[k] = Rl
            pw[k] = pl
        else:
            for i in range(3):
                for j in range(3):
                    Rw[k, i, j] = Rw[par, i, 0] * Rl[0, j] + Rw[par, i, 1] * Rl[1, j] \
                        + Rw[par, i, 2] * Rl[2, j]
                pw[k, i] = pw[par, i] + Rw[par, i, 0] * pl[0] + Rw[par, i, 1] * pl[1] \
                    + Rw[par, i, 2] * pl[2]


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> Vec3:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _twists(cb: FloatArray, v: FloatArray, Rw: FloatArray, pw: FloatArray, S: FloatArray,
            V: FloatArray, dS: FloatArray) -> None:
    """Fill the world screws S, twists V and column rates Ṡ = [ad_V] S of every body."""
    for k in range(cb.shape[0]):
        for i in range(3):
            S[k, i] = Rw[k, i, 0] * cb[k, S0] + Rw[k, i, 1] * cb[k, S0 + 1] \
                + Rw[k, i, 2] * cb[k, S0 + 2]
        px = _cross(pw[k, 0], pw[k, 1], pw[k, 2], S[k, 0], S[k, 1], S[k, 2])
        for i in range(3):
            S[k, 3 + i] = px[i] + Rw[k, i, 0] * cb[k, S0 + 3] + Rw[k, i, 1] * cb[k, S0 + 4] \
                + Rw[k, i, 2] * cb[k, S0 + 5]
        vk = cb[k, MUL] * v[int(cb[k, SRC])]
        par = int(cb[k, PARENT])
        for i in range(6):
            V[k, i] = S[k, i] * vk + (V[par, i] if par >= 0 else 0.0)
        # [ad_V] S = (ω × s_ω, v × s_ω + ω × s_v)
        a = _cross(V[k, 0], V[k, 1], V[k, 2], S[k, 0], S[k, 1], S[k, 2])
        b = _cross(V[k, 3], V[k, 4], V[k, 5], S[k, 0], S[k, 1], S[k, 2])
        c = _cross(V[k, 0], V[k, 1], V[k, 2], S[k, 3], S[k, 4], S[k, 5])
        for i in range(3):
            dS[k, i] = a[i]
            dS[k, 3 + i] = b[i] + c[i]


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _world_inertia(cb: FloatArray, k: int, Rw: FloatArray, pw: FloatArray, Iw: FloatArray,
                   cw: FloatArray, mw: FloatArray) -> None:
    """
    Write 𝒢⁰_k = [[I⁰, [c]], [[c]ᵀ, m I₃]] as I⁰ (3, 3), c (3,) and m about the base origin.

    With u = R h: c = u + m p and I⁰ = R I Rᵀ − [p][u] − [u][p] − m[p][p]
    = R I Rᵀ − u pᵀ − p uᵀ − m p pᵀ + (2 p·u + m p·p) I₃.
    """
    m = cb[k, MASS]
    mw[k] = m
    p0, p1, p2 = pw[k, 0], pw[k, 1], pw[k, 2]
    u = (Rw[k, 0, 0] * cb[k, H0] + Rw[k, 0, 1] * cb[k, H0 + 1] + Rw[k, 0, 2] * cb[k, H0 + 2],
         Rw[k, 1, 0] * cb[k, H0] + Rw[k, 1, 1] * cb[k, H0 + 1] + Rw[k, 1, 2] * cb[k, H0 + 2],
         Rw[k, 2, 0] * cb[k, H0] + Rw[k, 2, 1] * cb[k, H0 + 1] + Rw[k, 2, 2] * cb[k, H0 + 2])
    p = (p0, p1, p2)
    diag = 2.0 * (p0 * u[0] + p1 * u[1] + p2 * u[2]) + m * (p0 * p0 + p1 * p1 + p2 * p2)
    for i in range(3):
        cw[k, i] = u[i] + m * p[i]
        # row i of R I
        t0 = Rw[k, i, 0] * cb[k, I0] + Rw[k, i, 1] * cb[k, I0 + 3] + Rw[k, i, 2] * cb[k, I0 + 6]
        t1 = Rw[k, i, 0] * cb[k, I0 + 1] + Rw[k, i, 1] * cb[k, I0 + 4] \
            + Rw[k, i, 2] * cb[k, I0 + 7]
        t2 = Rw[k, i, 0] * cb[k, I0 + 2] + Rw[k, i, 1] * cb[k, I0 + 5] \
            + Rw[k, i, 2] * cb[k, I0 + 8]
        for j in range(3):
            val = t0 * Rw[k, j, 0] + t1 * Rw[k, j, 1] + t2 * Rw[k, j, 2] \
                - (u[i] * p[j] + p[i] * u[j] + m * p[i] * p[j])
            Iw[k, 3 * i + j] = val + diag if i == j else val


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _b_block(V: FloatArray, k: int, Iw: FloatArray, cw: FloatArray, mw: FloatArray, Bt: FloatArray,
             fw: FloatArray) -> None:
    """
    Write body k's B = ½(V×* 𝒢⁰ − 𝒢⁰ [ad_V] + (𝒢⁰V)×̄*) in its two non-zero blocks.

    With V = (ω, l), 𝒢⁰ = [[I, [c]], [[c]ᵀ, m]] and ℋ = 𝒢⁰V = (n, f), f = m l + ω × c, the
    blocks multiply out (with [a][b] − [b][a] = [a × b]) to B = [[B̃, 0], [−[f], 0]],
    B̃ = ½([ω]I − I[ω] − [l][c] − [c][l] − [n]). B̃ goes to Bt[k] (row-major), f to fw[k].
    """
    w0, w1, w2, l0, l1, l2 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
    c0, c1, c2 = cw[k, 0], cw[k, 1], cw[k, 2]
    m = mw[k]
    cl = _cross(c0, c1, c2, l0, l1, l2)
    wc = _cross(w0, w1, w2, c0, c1, c2)
    n0 = Iw[k, 0] * w0 + Iw[k, 1] * w1 + Iw[k, 2] * w2 + cl[0]
    n1 = Iw[k, 3] * w0 + Iw[k, 4] * w1 + Iw[k, 5] * w2 + cl[1]
    n2 = Iw[k, 6] * w0 + Iw[k, 7] * w1 + Iw[k, 8] * w2 + cl[2]
    fw[k, 0], fw[k, 1], fw[k, 2] = m * l0 + wc[0], m * l1 + wc[1], m * l2 + wc[2]
    # X = [ω] I: column j is ω × I[:, j]; [ω]I − I[ω] = X + Xᵀ (I symmetric);
    # [l][c] + [c][l] = c lᵀ + l cᵀ − 2 (l·c) I₃.
    lc = l0 * c0 + l1 * c1 + l2 * c2
    X = np.empty((3, 3))
    for j in range(3):
        x = _cross(w0, w1, w2, Iw[k, j], Iw[k, 3 + j], Iw[k, 6 + j])
        X[0, j], X[1, j], X[2, j] = x[0], x[1], x[2]
    c = (c0, c1, c2)
    ll = (l0, l1, l2)
    for i in range(3):
        for j in range(3):
            val = X[i, j] + X[j, i] - c[i] * ll[j] - ll[i] * c[j]
            if i == j:
                val += 2.0 * lc
            Bt[k, 3 * i + j] = 0.5 * val
    # − [n]: the skew part
    Bt[k, 1] += 0.5 * n2
    Bt[k, 2] -= 0.5 * n1
    Bt[k, 3] -= 0.5 * n2
    Bt[k, 5] += 0.5 * n0
    Bt[k, 6] += 0.5 * n1
    Bt[k, 7] -= 0.5 * n0


@njit(cache=True)
def _scratch(nb: int) -> Tuple[FloatArray, ...]:
    return (np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 6)), np.empty((nb, 6)),
            np.empty((nb, 6)), np.empty((nb, 9)), np.empty((nb, 3)), np.empty(nb),
            np.empty((nb, 9)), np.empty((nb, 3)), np.empty((nb, 6)))


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _inertia_times(Iw: FloatArray, cw: FloatArray, mw: FloatArray, k: int, x0: float, x1: float,
                   x2: float, x3: float, x4: float, x5: float) -> Vec6:
    """Return 𝒢ᶜ_k x = (I x_ω + c × x_v, m x_v − c × x_ω) for a twist x."""
    a = _cross(cw[k, 0], cw[k, 1], cw[k, 2], x3, x4, x5)
    b = _cross(cw[k, 0], cw[k, 1], cw[k, 2], x0, x1, x2)
    m = mw[k]
    return (Iw[k, 0] * x0 + Iw[k, 1] * x1 + Iw[k, 2] * x2 + a[0],
            Iw[k, 3] * x0 + Iw[k, 4] * x1 + Iw[k, 5] * x2 + a[1],
            Iw[k, 6] * x0 + Iw[k, 7] * x1 + Iw[k, 8] * x2 + a[2],
            m * x3 - b[0], m * x4 - b[1], m * x5 - b[2])


@njit(cache=True, fastmath=FASTMATH)
def _coriolis_body(cb: FloatArray, q: FloatArray, v: FloatArray, C: FloatArray, Rw: FloatArray,
                   pw: FloatArray, S: FloatArray, V: FloatArray, dS: FloatArray, Iw: FloatArray,
                   cw: FloatArray, mw: FloatArray, Bt: FloatArray, fw: FloatArray,
                   F: FloatArray) -> None:
    """Write C(q, v) (n, n) for one state; the rest are scratch arrays."""
    nb = cb.shape[0]
    _poses(cb, q, Rw, pw)
    _twists(cb, v, Rw, pw, S, V, dS)
    for k in range(nb):
        _world_inertia(cb, k, Rw, pw, Iw, cw, mw)
        _b_block(V, k, Iw, cw, mw, Bt, fw)
    for k in range(nb - 1, -1, -1):  # composites of each subtree
        par = int(cb[k, PARENT])
        if par >= 0:
            for i in range(9):
                Iw[par, i] += Iw[k, i]
                Bt[par, i] += Bt[k, i]
            for i in range(3):
                cw[par, i] += cw[k, i]
                fw[par, i] += fw[k, i]
            mw[par] += mw[k]
    # F_j = 𝒢ᶜ_j Ṡ_j + Bᶜ_j S_j, with Bᶜ S = (B̃ᶜ s_ω, s_ω × fᶜ)
    for j in range(nb):
        g = _inertia_times(Iw, cw, mw, j, dS[j, 0], dS[j, 1], dS[j, 2], dS[j, 3], dS[j, 4],
                           dS[j, 5])
        sf = _cross(S[j, 0], S[j, 1], S[j, 2], fw[j, 0], fw[j, 1], fw[j, 2])
        for i in range(3):
            F[j, i] = g[i] + Bt[j, 3 * i] * S[j, 0] + Bt[j, 3 * i + 1] * S[j, 1] \
                + Bt[j, 3 * i + 2] * S[j, 2]
            F[j, 3 + i] = g[3 + i] + sf[i]
    C[:, :] = 0.0
    for j in range(nb):
        # U_j = 𝒢ᶜ_j S_j and W_j = Bᶜ_jᵀ S_j = (B̃ᶜᵀ s_ω + fᶜ × s_v, 0)
        U = _inertia_times(Iw, cw, mw, j, S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5])
        fs = _cross(fw[j, 0], fw[j, 1], fw[j, 2], S[j, 3], S[j, 4], S[j, 5])
        W0 = Bt[j, 0] * S[j, 0] + Bt[j, 3] * S[j, 1] + Bt[j, 6] * S[j, 2] + fs[0]
        W1 = Bt[j, 1] * S[j, 0] + Bt[j, 4] * S[j, 1] + Bt[j, 7] * S[j, 2] + fs[1]
        W2 = Bt[j, 2] * S[j, 0] + Bt[j, 5] * S[j, 1] + Bt[j, 8] * S[j, 2] + fs[2]
        sj, mj = int(cb[j, SRC]), cb[j, MUL]
        i = j
        while i >= 0:  # i runs over j and its ancestors
            si, mi = int(cb[i, SRC]), cb[i, MUL]
            cij = 0.0
            for a in range(6):
                cij += S[i, a] * F[j, a]
            C[si, sj] += mi * mj * cij
            if i != j:
                cji = W0 * S[i, 0] + W1 * S[i, 1] + W2 * S[i, 2]
                for a in range(6):
                    cji += U[a] * dS[i, a]
                C[sj, si] += mi * mj * cji
            i = int(cb[i, PARENT])


@njit(cache=True)
def coriolis_one(cb: FloatArray, q: FloatArray, v: FloatArray, C: FloatArray) -> int:
    """Write C(q, v) (n, n) for one state into C; answer OK, BAD_INPUT or BAD_RESULT."""
    if not (_finite(q) and _finite(v)):
        return BAD_INPUT
    Rw, pw, S, V, dS, Iw, cw, mw, Bt, fw, F = _scratch(cb.shape[0])
    _coriolis_body(cb, q, v, C, Rw, pw, S, V, dS, Iw, cw, mw, Bt, fw, F)
    return OK if _finite(C) else BAD_RESULT


@njit(cache=True, parallel=True)
def coriolis_many(cb: FloatArray, Q: FloatArray, Vel: FloatArray, Cs: FloatArray) -> int:
    """Write C (N, n, n) for a batch of states (N, n) into Cs; answer a status."""
    if not (_finite(Q) and _finite(Vel)):
        return BAD_INPUT
    N = Q.shape[0]
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        Rw, pw, S, V, dS, Iw, cw, mw, Bt, fw, F = _scratch(cb.shape[0])
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _coriolis_body(cb, Q[s], Vel[s], Cs[s], Rw, pw, S, V, dS, Iw, cw, mw, Bt, fw, F)
    return OK if _finite(Cs) else BAD_RESULT


@njit(cache=True, fastmath=FASTMATH)
def _jacobian_body(cb: FloatArray, q: FloatArray, tip: int, T_bt: FloatArray, J: FloatArray,
                   Rw: FloatArray, pw: FloatArray) -> None:
    """Write the body Jacobian J_b (6, n) of the frame T_body_tip on body ``tip``."""
    J[:, :] = 0.0
    if tip < 0:
        return
    _poses(cb, q, Rw, pw)
    R = np.empty((3, 3))  # T_0,tip = T_0,body T_body,tip
    o = np.empty(3)
    for i in range(3):
        for j in range(3):
            R[i, j] = Rw[tip, i, 0] * T_bt[0, j] + Rw[tip, i, 1] * T_bt[1, j] \
                + Rw[tip, i, 2] * T_bt[2, j]
        o[i] = pw[tip, i] + Rw[tip, i, 0] * T_bt[0, 3] + Rw[tip, i, 1] * T_bt[1, 3] \
            + Rw[tip, i, 2] * T_bt[2, 3]
    k = tip
    while k >= 0:
        w = np.empty(3)
        lin = np.empty(3)
        for i in range(3):
            w[i] = Rw[k, i, 0] * cb[k, S0] + Rw[k, i, 1] * cb[k, S0 + 1] \
                + Rw[k, i, 2] * cb[k, S0 + 2]
        px = _cross(pw[k, 0] - o[0], pw[k, 1] - o[1], pw[k, 2] - o[2], w[0], w[1], w[2])
        for i in range(3):
            lin[i] = px[i] + Rw[k, i, 0] * cb[k, S0 + 3] + Rw[k, i, 1] * cb[k, S0 + 4] \
                + Rw[k, i, 2] * cb[k, S0 + 5]
        # [Ad_T_tip,0] S = (Rᵀω, Rᵀ(v − o × ω)), written with the screw moved to the tip origin.
        src, mul = int(cb[k, SRC]), cb[k, MUL]
        for i in range(3):
            J[i, src] += mul * (R[0, i] * w[0] + R[1, i] * w[1] + R[2, i] * w[2])
            J[3 + i, src] += mul * (R[0, i] * lin[0] + R[1, i] * lin[1] + R[2, i] * lin[2])
        k = int(cb[k, PARENT])


@njit(cache=True)
def jacobian_one(cb: FloatArray, q: FloatArray, tip: int, T_bt: FloatArray, J: FloatArray) -> int:
    """Write J_b (6, n) at one state into J; answer a status."""
    if not _finite(q):
        return BAD_INPUT
    nb = cb.shape[0]
    _jacobian_body(cb, q, tip, T_bt, J, np.empty((nb, 3, 3)), np.empty((nb, 3)))
    return OK if _finite(J) else BAD_RESULT


@njit(cache=True, parallel=True)
def jacobian_many(cb: FloatArray, Q: FloatArray, tip: int, T_bt: FloatArray,
                  Js: FloatArray) -> int:
    """Write J_b (N, 6, n) for a batch of states into Js; answer a status."""
    if not _finite(Q):
        return BAD_INPUT
    nb = cb.shape[0]
    N = Q.shape[0]
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        Rw, pw = np.empty((nb, 3, 3)), np.empty((nb, 3))
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _jacobian_body(cb, Q[s], tip, T_bt, Js[s], Rw, pw)
    return OK if _finite(Js) else BAD_RESULT
