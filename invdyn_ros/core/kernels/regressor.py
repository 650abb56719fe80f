# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The joint-torque regressor Y(q, v, a): τ = Y π, linear in the bodies' inertial parameters.

Body k's parameters (10 per body, bodies in model order, Pinocchio's order)::

    π_k = (m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)

with h = m c the first moment [kg m] and I the rotational inertia [kg m²] about the ORIGIN of
the body frame (the frame of the body joint's child link), I = I_com + m [c]ᵀ[c]; that is, 𝒢_k =
[[I, [h]], [[h]ᵀ, m 1]]. Gravity is in the base acceleration as in the RNEA; the tip wrench,
friction and armature are not part of Y.

Per body j the wrench ℱ_j = 𝒢_j 𝒱̇_j − [ad_𝒱j]ᵀ 𝒢_j 𝒱_j is A_j π_j with (ω, v = body twist,
α = v̇ + ω × v the linear acceleration of the origin)::

    moment = L(ω̇) + [ω] L(ω)  (I columns)   − [α] h          force = m α + ([ω̇] + [ω]²) h

where I x = L(x) (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz). The wrench goes up the tree by
[Ad_T_{i,parent}]ᵀ and projects on each ancestor's screw: Y[src_i, cols_j] += mul_i 𝒜_iᵀ ℱ.
This module packs its own per-body array (from RobotModel.bodies) and shares no layout with the
RNEA kernels.
"""
from typing import Any

from invdyn_ros.core.kernels.jit import FloatArray, njit, prange
from invdyn_ros.core.kernels.status import NonFiniteInput
import numpy as np

N_PARAMS = 10
PARAM_NAMES = ('m', 'hx', 'hy', 'hz', 'ixx', 'ixy', 'iyy', 'ixz', 'iyz', 'izz')
# Columns of the packed per-body array.
R0, P0, AX0, S0, MUL, OFF, PARENT, JTYPE, SRC = 0, 9, 12, 15, 21, 22, 23, 24, 25
N_COL = 26
REVOLUTE = 0
FASTMATH = {'contract', 'reassoc', 'nsz', 'arcp'}
CHUNKS = 64


def pack(bodies: Any) -> FloatArray:
    """Return the (nb, 26) float array the kernels read, from RobotModel.bodies (BodyArrays)."""
    nb = len(bodies.parent)
    rb = np.zeros((nb, N_COL))
    rb[:, R0:R0 + 9] = np.asarray(bodies.R_home, dtype=float).reshape(nb, 9)
    rb[:, P0:P0 + 3] = bodies.p_home
    rb[:, AX0:AX0 + 3] = bodies.axis
    for k in range(nb):
        start = S0 + 3 * int(bodies.jtype[k])
        rb[k, start:start + 3] = bodies.axis[k]
    rb[:, MUL], rb[:, OFF] = bodies.mul, bodies.off
    rb[:, PARENT], rb[:, JTYPE], rb[:, SRC] = bodies.parent, bodies.jtype, bodies.src
    return rb


def base_acceleration(gravity: Any) -> FloatArray:
    """Return 𝒱̇₀ = (0, −g) (6,) for gravity g [m/s²] in the base frame."""
    out = np.zeros(6)
    out[3:] = -np.asarray(gravity, dtype=float)
    return out


@njit(cache=True, inline='always')
def _finite(x: FloatArray) -> bool:
    for i in range(x.size):
        if not np.isfinite(x.flat[i]):
            return False
    return True


@njit(cache=True, fastmath=FASTMATH)
def _transforms(rb: FloatArray, q: FloatArray, R: FloatArray, p: FloatArray) -> None:
    """R[k], p[k] = T_{k,parent}(θ_k) = e^{−[𝒜_k]θ_k} M_{k,parent}."""
    for k in range(rb.shape[0]):
        th = rb[k, MUL] * q[int(rb[k, SRC])] + rb[k, OFF]
        ax, ay, az = rb[k, AX0], rb[k, AX0 + 1], rb[k, AX0 + 2]
        if rb[k, JTYPE] == REVOLUTE:
            # Rodrigues for e^{−[a]θ}: I − sinθ [a] + (1 − cosθ) [a]²
            s, c = np.sin(th), np.cos(th)
            t = 1.0 - c
            e00, e01, e02 = c + t * ax * ax, t * ax * ay + s * az, t * ax * az - s * ay
            e10, e11, e12 = t * ax * ay - s * az, c + t * ay * ay, t * ay * az + s * ax
            e20, e21, e22 = t * ax * az + s * ay, t * ay * az - s * ax, c + t * az * az
            dx = dy = dz = 0.0
        else:
            e00, e01, e02 = 1.0, 0.0, 0.0
            e10, e11, e12 = 0.0, 1.0, 0.0
            e20, e21, e22 = 0.0, 0.0, 1.0
            dx, dy, dz = ax * th, ay * th, az * th
        for j in range(3):
            m0, m1, m2 = rb[k, R0 + j], rb[k, R0 + 3 + j], rb[k, R0 + 6 + j]
            R[k, 0, j] = e00 * m0 + e01 * m1 + e02 * m2
            R[k, 1, j] = e10 * m0 + e11 * m1 + e12 * m2
            R[k, 2, j] = e20 * m0 + e21 * m1 + e22 * m2
        m0, m1, m2 = rb[k, P0], rb[k, P0 + 1], rb[k, P0 + 2]
        p[k, 0] = e00 * m0 + e01 * m1 + e02 * m2 - dx
        p[k, 1] = e10 * m0 + e11 * m1 + e12 * m2 - dy
        p[k, 2] = e20 * m0 + e21 * m1 + e22 * m2 - dz


@njit(cache=True, fastmath=FASTMATH)
def _twists(rb: FloatArray, acc0: FloatArray, q: FloatArray, v: FloatArray, a: FloatArray,
            R: FloatArray, p: FloatArray, V: FloatArray, Vd: FloatArray) -> None:
    """Body twists V and accelerations Vd (nb, 6), as the RNEA's forward pass."""
    _transforms(rb, q, R, p)
    x = np.empty(6)
    for k in range(rb.shape[0]):
        par = int(rb[k, PARENT])
        vk = rb[k, MUL] * v[int(rb[k, SRC])]
        ak = rb[k, MUL] * a[int(rb[k, SRC])]
        for which in range(2):
            if par >= 0:
                for i in range(6):
                    x[i] = V[par, i] if which == 0 else Vd[par, i]
            else:
                for i in range(6):
                    x[i] = 0.0 if which == 0 else acc0[i]
            # [Ad_T] x = (R ω, p × R ω + R v)
            w0 = R[k, 0, 0] * x[0] + R[k, 0, 1] * x[1] + R[k, 0, 2] * x[2]
            w1 = R[k, 1, 0] * x[0] + R[k, 1, 1] * x[1] + R[k, 1, 2] * x[2]
            w2 = R[k, 2, 0] * x[0] + R[k, 2, 1] * x[1] + R[k, 2, 2] * x[2]
            l0 = R[k, 0, 0] * x[3] + R[k, 0, 1] * x[4] + R[k, 0, 2] * x[5]
            l1 = R[k, 1, 0] * x[3] + R[k, 1, 1] * x[4] + R[k, 1, 2] * x[5]
            l2 = R[k, 2, 0] * x[3] + R[k, 2, 1] * x[4] + R[k, 2, 2] * x[5]
            out = V if which == 0 else Vd
            out[k, 0], out[k, 1], out[k, 2] = w0, w1, w2
            out[k, 3] = p[k, 1] * w2 - p[k, 2] * w1 + l0
            out[k, 4] = p[k, 2] * w0 - p[k, 0] * w2 + l1
            out[k, 5] = p[k, 0] * w1 - p[k, 1] * w0 + l2
        for i in range(6):
            V[k, i] += rb[k, S0 + i] * vk
        s0, s1, s2 = rb[k, S0], rb[k, S0 + 1], rb[k, S0 + 2]
        s3, s4, s5 = rb[k, S0 + 3], rb[k, S0 + 4], rb[k, S0 + 5]
        w0, w1, w2, l0, l1, l2 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
        # 𝒱̇_k += [ad_𝒱k] 𝒜_k θ̇_k + 𝒜_k θ̈_k
        Vd[k, 0] += (w1 * s2 - w2 * s1) * vk + s0 * ak
        Vd[k, 1] += (w2 * s0 - w0 * s2) * vk + s1 * ak
        Vd[k, 2] += (w0 * s1 - w1 * s0) * vk + s2 * ak
        Vd[k, 3] += (l1 * s2 - l2 * s1 + w1 * s5 - w2 * s4) * vk + s3 * ak
        Vd[k, 4] += (l2 * s0 - l0 * s2 + w2 * s3 - w0 * s5) * vk + s4 * ak
        Vd[k, 5] += (l0 * s1 - l1 * s0 + w0 * s4 - w1 * s3) * vk + s5 * ak


@njit(cache=True, fastmath=FASTMATH)
def _body_wrench_matrix(V: FloatArray, Vd: FloatArray, k: int, W: FloatArray) -> None:
    """W (6, 10) = A_k: the wrench ℱ_k = A_k π_k of body k (see the module docstring)."""
    w0, w1, w2 = V[k, 0], V[k, 1], V[k, 2]
    d0, d1, d2 = Vd[k, 0], Vd[k, 1], Vd[k, 2]
    # α = v̇ + ω × v
    al0 = Vd[k, 3] + w1 * V[k, 5] - w2 * V[k, 4]
    al1 = Vd[k, 4] + w2 * V[k, 3] - w0 * V[k, 5]
    al2 = Vd[k, 5] + w0 * V[k, 4] - w1 * V[k, 3]
    W[:, :] = 0.0
    # m: force α
    W[3, 0], W[4, 0], W[5, 0] = al0, al1, al2
    # h: moment −[α] h; force ([ω̇] + [ω]²) h
    W[0, 2], W[0, 3] = al2, -al1
    W[1, 1], W[1, 3] = -al2, al0
    W[2, 1], W[2, 2] = al1, -al0
    W[3, 1] = -(w1 * w1 + w2 * w2)
    W[3, 2] = -d2 + w0 * w1
    W[3, 3] = d1 + w0 * w2
    W[4, 1] = d2 + w0 * w1
    W[4, 2] = -(w0 * w0 + w2 * w2)
    W[4, 3] = -d0 + w1 * w2
    W[5, 1] = -d1 + w0 * w2
    W[5, 2] = d0 + w1 * w2
    W[5, 3] = -(w0 * w0 + w1 * w1)
    # I (xx, xy, yy, xz, yz, zz): moment L(ω̇) + ω × L(ω)
    # L(x) rows: (x0, x1, 0, x2, 0, 0), (0, x0, x1, 0, x2, 0), (0, 0, 0, x0, x1, x2)
    W[0, 4], W[0, 5], W[0, 7] = d0, d1, d2
    W[1, 5], W[1, 6], W[1, 8] = d0, d1, d2
    W[2, 7], W[2, 8], W[2, 9] = d0, d1, d2
    # ω × L(ω): row0 = w1 L2 − w2 L1, row1 = w2 L0 − w0 L2, row2 = w0 L1 − w1 L0
    W[0, 5] -= w2 * w0
    W[0, 6] -= w2 * w1
    W[0, 7] += w1 * w0
    W[0, 8] += w1 * w1 - w2 * w2
    W[0, 9] += w1 * w2
    W[1, 4] += w2 * w0
    W[1, 5] += w2 * w1
    W[1, 7] += w2 * w2 - w0 * w0
    W[1, 8] -= w0 * w1
    W[1, 9] -= w0 * w2
    W[2, 4] -= w1 * w0
    W[2, 5] += w0 * w0 - w1 * w1
    W[2, 6] += w0 * w1
    W[2, 7] -= w1 * w2
    W[2, 8] += w0 * w2


@njit(cache=True, fastmath=FASTMATH)
def _regressor_body(rb: FloatArray, acc0: FloatArray, q: FloatArray, v: FloatArray,
                    a: FloatArray, Y: FloatArray, R: FloatArray, p: FloatArray, V: FloatArray,
                    Vd: FloatArray, W: FloatArray) -> None:
    """Fill Y (n, 10 nb), zeroed here, for one state."""
    nb = rb.shape[0]
    _twists(rb, acc0, q, v, a, R, p, V, Vd)
    Y[:, :] = 0.0
    for j in range(nb):
        _body_wrench_matrix(V, Vd, j, W)
        i = j
        while True:
            src, mul = int(rb[i, SRC]), rb[i, MUL]
            for c in range(N_PARAMS):
                acc = 0.0
                for r in range(6):
                    acc += rb[i, S0 + r] * W[r, c]
                Y[src, N_PARAMS * j + c] += mul * acc
            par = int(rb[i, PARENT])
            if par < 0:
                break
            # ℱ_parent = [Ad_T_{i,par}]ᵀ ℱ_i = (Rᵀ(m − p × f), Rᵀ f), column by column
            for c in range(N_PARAMS):
                f0, f1, f2 = W[3, c], W[4, c], W[5, c]
                m0 = W[0, c] - (p[i, 1] * f2 - p[i, 2] * f1)
                m1 = W[1, c] - (p[i, 2] * f0 - p[i, 0] * f2)
                m2 = W[2, c] - (p[i, 0] * f1 - p[i, 1] * f0)
                for r in range(3):
                    W[r, c] = R[i, 0, r] * m0 + R[i, 1, r] * m1 + R[i, 2, r] * m2
                    W[3 + r, c] = R[i, 0, r] * f0 + R[i, 1, r] * f1 + R[i, 2, r] * f2
            i = par


@njit(cache=True)
def regressor_one(rb: FloatArray, acc0: FloatArray, q: FloatArray, v: FloatArray,
                  a: FloatArray, n: int) -> FloatArray:
    """Return Y (n, 10 nb) for one state (n,)."""
    if not (_finite(q) and _finite(v) and _finite(a)):
        raise NonFiniteInput('non-finite input')
    nb = rb.shape[0]
    Y = np.empty((n, N_PARAMS * nb))
    _regressor_body(rb, acc0, q, v, a, Y, np.empty((nb, 3, 3)), np.empty((nb, 3)),
                    np.empty((nb, 6)), np.empty((nb, 6)), np.empty((6, N_PARAMS)))
    return Y


@njit(cache=True, parallel=True)
def regressor_many(rb: FloatArray, acc0: FloatArray, Q: FloatArray, Vel: FloatArray,
                   Acc: FloatArray) -> FloatArray:
    """Return Y (N, n, 10 nb) for a batch of states (N, n)."""
    if not (_finite(Q) and _finite(Vel) and _finite(Acc)):
        raise NonFiniteInput('non-finite input')
    nb = rb.shape[0]
    N, n = Q.shape
    out = np.empty((N, n, N_PARAMS * nb))
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        R, p = np.empty((nb, 3, 3)), np.empty((nb, 3))
        V, Vd, W = np.empty((nb, 6)), np.empty((nb, 6)), np.empty((6, N_PARAMS))
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _regressor_body(rb, acc0, Q[s], Vel[s], Acc[s], out[s], R, p, V, Vd, W)
    return out
