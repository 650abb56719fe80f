# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled momentum terms and the generalized-momentum observer's step, on ``coriolis``'s packing.

p = M v and Cᵀv are O(n) with the subtree momenta hᶜ_j = Σ 𝒢⁰ V (base frame, as in
``coriolis``): p_j = S_j · hᶜ_j and (Cᵀv)_j = Ṡ_j · hᶜ_j, since Bᵀ V = 0 for Echeandia and
Wensing's B; g(q) comes from the subtree masses and first moments. With the joint terms ``jt``
(``joint_terms``; an empty (0, 5) array for none) p gains armature·v and β = g − Cᵀv gains τ_f(v).

The observer step (De Luca & Mattone 2005): over [t₀, t₁] with u = τ_m − β, the mean external
torque is d = (p₁ − p₀)/Δt − ½(u₀ + u₁) (trapezoid rule) and r₁ = e^{−KΔt} r₀ + (1 − e^{−KΔt}) d,
the exact first-order step for d held over Δt. One compiled function serves the streaming and the
recording paths, so both give the same numbers.
"""
from typing import Tuple

from invdyn_ros.core.kernels.coriolis import (
    _cross, _finite, _poses, _twists, BAD_INPUT, BAD_RESULT, CHUNKS, H0, I0, MASS, MUL, OK, PARENT,
    SRC,
)
from invdyn_ros.core.kernels.dynamics import FASTMATH
from invdyn_ros.core.kernels.jit import FloatArray, njit, prange
from invdyn_ros.core.kernels.joint_terms import _friction
from invdyn_ros.core.kernels.layout import ARMATURE
import numpy as np


@njit(cache=True)
def _momentum_scratch(nb: int) -> Tuple[FloatArray, ...]:
    return (np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 6)), np.empty((nb, 6)),
            np.empty((nb, 6)), np.empty((nb, 6)), np.empty((nb, 4)))


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _world_momentum(cb: FloatArray, k: int, Rw: FloatArray, pw: FloatArray, V: FloatArray,
                    hc: FloatArray, cc: FloatArray) -> None:
    """
    Write body k's momentum 𝒢⁰_k V_k (6,) into hc[k], and (h⁰, m) (first moment, mass) into cc[k].

    Through the body frame (fewer flops than forming 𝒢⁰): V_b = [Ad_Tk0] V, ℋ_b = 𝒢_k V_b =
    (I ω_b + h × v_b, m v_b − h × ω_b), then ℋ⁰ = [Ad_Tk0]ᵀ ℋ_b = (R n_b + p × R f_b, R f_b).
    """
    m = cb[k, MASS]
    h0, h1, h2 = cb[k, H0], cb[k, H0 + 1], cb[k, H0 + 2]
    w0, w1, w2 = V[k, 0], V[k, 1], V[k, 2]
    pxw = _cross(pw[k, 0], pw[k, 1], pw[k, 2], w0, w1, w2)
    d0, d1, d2 = V[k, 3] - pxw[0], V[k, 4] - pxw[1], V[k, 5] - pxw[2]
    ob = (Rw[k, 0, 0] * w0 + Rw[k, 1, 0] * w1 + Rw[k, 2, 0] * w2,
          Rw[k, 0, 1] * w0 + Rw[k, 1, 1] * w1 + Rw[k, 2, 1] * w2,
          Rw[k, 0, 2] * w0 + Rw[k, 1, 2] * w1 + Rw[k, 2, 2] * w2)
    vb = (Rw[k, 0, 0] * d0 + Rw[k, 1, 0] * d1 + Rw[k, 2, 0] * d2,
          Rw[k, 0, 1] * d0 + Rw[k, 1, 1] * d1 + Rw[k, 2, 1] * d2,
          Rw[k, 0, 2] * d0 + Rw[k, 1, 2] * d1 + Rw[k, 2, 2] * d2)
    hv = _cross(h0, h1, h2, vb[0], vb[1], vb[2])
    hw = _cross(h0, h1, h2, ob[0], ob[1], ob[2])
    nb = (cb[k, I0] * ob[0] + cb[k, I0 + 1] * ob[1] + cb[k, I0 + 2] * ob[2] + hv[0],
          cb[k, I0 + 3] * ob[0] + cb[k, I0 + 4] * ob[1] + cb[k, I0 + 5] * ob[2] + hv[1],
          cb[k, I0 + 6] * ob[0] + cb[k, I0 + 7] * ob[1] + cb[k, I0 + 8] * ob[2] + hv[2])
    fb = (m * vb[0] - hw[0], m * vb[1] - hw[1], m * vb[2] - hw[2])
    for i in range(3):
        f = Rw[k, i, 0] * fb[0] + Rw[k, i, 1] * fb[1] + Rw[k, i, 2] * fb[2]
        hc[k, 3 + i] = f
        hc[k, i] = Rw[k, i, 0] * nb[0] + Rw[k, i, 1] * nb[1] + Rw[k, i, 2] * nb[2]
        cc[k, i] = Rw[k, i, 0] * h0 + Rw[k, i, 1] * h1 + Rw[k, i, 2] * h2 + m * pw[k, i]
    pf = _cross(pw[k, 0], pw[k, 1], pw[k, 2], hc[k, 3], hc[k, 4], hc[k, 5])
    for i in range(3):
        hc[k, i] += pf[i]
    cc[k, 3] = m


@njit(cache=True, fastmath=FASTMATH)
def _momentum_body(cb: FloatArray, grav: FloatArray, q: FloatArray, v: FloatArray, p: FloatArray,
                   beta: FloatArray, Rw: FloatArray, pw: FloatArray, S: FloatArray, V: FloatArray,
                   dS: FloatArray, hc: FloatArray, cc: FloatArray) -> None:
    """Write p = M v and β = g − Cᵀv (n,) for one state (no joint terms)."""
    nb = cb.shape[0]
    _poses(cb, q, Rw, pw)
    _twists(cb, v, Rw, pw, S, V, dS)
    for k in range(nb):
        _world_momentum(cb, k, Rw, pw, V, hc, cc)
    for k in range(nb - 1, -1, -1):
        par = int(cb[k, PARENT])
        if par >= 0:
            for i in range(6):
                hc[par, i] += hc[k, i]
            for i in range(4):
                cc[par, i] += cc[k, i]
    p[:] = 0.0
    beta[:] = 0.0
    a0, a1, a2 = -grav[0], -grav[1], -grav[2]
    for j in range(nb):
        pj = 0.0
        ctv = 0.0
        for i in range(6):
            pj += S[j, i] * hc[j, i]
            ctv += dS[j, i] * hc[j, i]
        # g_j = S_j · (h × a, m a) with a = −gravity: the wrench that holds the subtree up.
        t = _cross(cc[j, 0], cc[j, 1], cc[j, 2], a0, a1, a2)
        m = cc[j, 3]
        gj = (S[j, 0] * t[0] + S[j, 1] * t[1] + S[j, 2] * t[2]
              + m * (S[j, 3] * a0 + S[j, 4] * a1 + S[j, 5] * a2))
        src, mul = int(cb[j, SRC]), cb[j, MUL]
        p[src] += mul * pj
        beta[src] += mul * (gj - ctv)


@njit(cache=True)
def momentum_one(cb: FloatArray, grav: FloatArray, q: FloatArray, v: FloatArray, p: FloatArray,
                 beta: FloatArray) -> int:
    """Write p = M v and β = g − Cᵀv for one state; answer a status."""
    if not (_finite(q) and _finite(v)):
        return BAD_INPUT
    Rw, pw, S, V, dS, hc, cc = _momentum_scratch(cb.shape[0])
    _momentum_body(cb, grav, q, v, p, beta, Rw, pw, S, V, dS, hc, cc)
    return OK if _finite(p) and _finite(beta) else BAD_RESULT


@njit(cache=True, parallel=True)
def momentum_many(cb: FloatArray, grav: FloatArray, Q: FloatArray, Vel: FloatArray, P: FloatArray,
                  Beta: FloatArray) -> int:
    """Write p and β (N, n) for a batch of states; answer a status."""
    if not (_finite(Q) and _finite(Vel)):
        return BAD_INPUT
    N = Q.shape[0]
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        Rw, pw, S, V, dS, hc, cc = _momentum_scratch(cb.shape[0])
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _momentum_body(cb, grav, Q[s], Vel[s], P[s], Beta[s], Rw, pw, S, V, dS, hc, cc)
    return OK if _finite(P) and _finite(Beta) else BAD_RESULT


@njit(cache=True, inline='always', fastmath=FASTMATH)
def _sample(cb: FloatArray, grav: FloatArray, jt: FloatArray, q: FloatArray, v: FloatArray,
            tau: FloatArray, p: FloatArray, u: FloatArray, Rw: FloatArray, pw: FloatArray,
            S: FloatArray, V: FloatArray, dS: FloatArray, hc: FloatArray, cc: FloatArray) -> None:
    """Write p = M v (+ armature·v) and u = τ − β (β = g − Cᵀv + τ_f) for one sample."""
    _momentum_body(cb, grav, q, v, p, u, Rw, pw, S, V, dS, hc, cc)
    if jt.shape[0]:
        for j in range(p.shape[0]):
            p[j] += jt[j, ARMATURE] * v[j]
            u[j] += _friction(jt, j, v[j])
    for j in range(p.shape[0]):
        u[j] = tau[j] - u[j]


@njit(cache=True, inline='always')
def _advance(gain: FloatArray, dt: float, p0: FloatArray, u0: FloatArray, p1: FloatArray,
             u1: FloatArray, r: FloatArray) -> None:
    """Set r ← e^{−KΔt} r + (1 − e^{−KΔt}) d, d = (p₁ − p₀)/Δt − ½(u₀ + u₁), in place."""
    for j in range(r.shape[0]):
        d = (p1[j] - p0[j]) / dt - 0.5 * (u0[j] + u1[j])
        a = np.exp(-gain[j] * dt)
        r[j] = a * r[j] + (1.0 - a) * d


@njit(cache=True)
def observer_one(cb: FloatArray, grav: FloatArray, jt: FloatArray, q: FloatArray, v: FloatArray,
                 tau: FloatArray, dt: float, gain: FloatArray, mem: FloatArray) -> int:
    """
    Advance the observer by one sample: dt [s] > 0 steps r, dt ≤ 0 sets r = 0 (initialise).

    ``mem`` (5, n) rows: p, u, r (the previous sample's on entry, this one's on return), then
    two rows of scratch. Nothing is written unless the inputs are finite. Answer a status.
    """
    Rw, pw, S, V, dS, hc, cc = _momentum_scratch(cb.shape[0])
    return observer_into(cb, grav, jt, q, v, tau, dt, gain, mem, Rw, pw, S, V, dS, hc, cc)


@njit(cache=True)
def observer_into(cb: FloatArray, grav: FloatArray, jt: FloatArray, q: FloatArray,
                  v: FloatArray, tau: FloatArray, dt: float, gain: FloatArray, mem: FloatArray,
                  Rw: FloatArray, pw: FloatArray, S: FloatArray, V: FloatArray, dS: FloatArray,
                  hc: FloatArray, cc: FloatArray) -> int:
    """:func:`observer_one` with its scratch given (the shapes of ``_momentum_scratch``)."""
    if not (_finite(q) and _finite(v) and _finite(tau)):
        return BAD_INPUT
    p, u, r, p1, u1 = mem[0], mem[1], mem[2], mem[3], mem[4]
    _sample(cb, grav, jt, q, v, tau, p1, u1, Rw, pw, S, V, dS, hc, cc)
    if dt > 0.0:
        _advance(gain, dt, p, u, p1, u1, r)
    else:
        r[:] = 0.0
    p[:] = p1
    u[:] = u1
    return OK if _finite(r) and _finite(p) and _finite(u) else BAD_RESULT


@njit(cache=True, parallel=True)
def observer_many(cb: FloatArray, grav: FloatArray, jt: FloatArray, Q: FloatArray, Vel: FloatArray,
                  Tau: FloatArray, steps: FloatArray, gain: FloatArray, R: FloatArray) -> int:
    """
    Run the observer over N samples into R (N, n); answer a status.

    steps[k] > 0: advance by that dt [s] from the last sample used; 0: (re)initialise, R[k] = NaN;
    < 0: skip the sample (a repeated stamp), R[k] = R[k − 1]. The terms of all samples are
    computed in parallel first, then the recursion runs in order.
    """
    if not (_finite(Q) and _finite(Vel) and _finite(Tau)):
        return BAD_INPUT
    N, n = Q.shape
    P, U = np.empty((N, n)), np.empty((N, n))
    chunks = min(N, CHUNKS)
    for c in prange(chunks):
        Rw, pw, S, V, dS, hc, cc = _momentum_scratch(cb.shape[0])
        for s in range(c * N // chunks, (c + 1) * N // chunks):
            _sample(cb, grav, jt, Q[s], Vel[s], Tau[s], P[s], U[s], Rw, pw, S, V, dS, hc, cc)
    r = np.zeros(n)
    used = 0
    for k in range(N):
        if steps[k] > 0.0:
            _advance(gain, steps[k], P[used], U[used], P[k], U[k], r)
            R[k, :] = r
            used = k
        elif steps[k] == 0.0 or k == 0:
            r[:] = 0.0
            R[k, :] = np.nan
            used = k
        else:
            R[k, :] = R[k - 1, :]
    return OK if _finite(P) and _finite(U) else BAD_RESULT
