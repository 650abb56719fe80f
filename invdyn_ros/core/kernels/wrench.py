# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Compiled damped least squares for the tip wrench F that explains joint torques τ = J_bᵀ F.

F = argmin ‖J_bᵀF − τ‖² + Σ λ_i² (u_iᵀF)², solved through the eigen-decomposition of the 6x6
matrix J_b J_bᵀ = Σ σ_i² u_i u_iᵀ (cyclic Jacobi: a few µs, and no LAPACK, which numba would only
reach through SciPy): F = Σ u_i (u_iᵀ J_b τ) / (σ_i² + λ_i²), with the damping fading in below a
singular value ε, λ_i² = λ² (1 − σ_i²/ε²) for σ_i < ε, else 0 (variable damping: Nakamura &
Hanafusa 1986; Chiaverini 1997). A direction the joints cannot feel (σ_i = 0) gets 0.
"""
from invdyn_ros.core.kernels.coriolis import _finite, _jacobian_body, BAD_INPUT, BAD_RESULT, OK
from invdyn_ros.core.kernels.jit import FloatArray, njit
import numpy as np

SWEEPS = 60


@njit(cache=True)
def _sym_eig(A: FloatArray, U: FloatArray) -> None:
    """Diagonalise the symmetric A (m, m) in place by Jacobi rotations; U gets the eigenvectors."""
    m = A.shape[0]
    U[:, :] = 0.0
    scale = 0.0
    for i in range(m):
        U[i, i] = 1.0
        for j in range(m):
            scale += A[i, j] * A[i, j]
    for _ in range(SWEEPS):
        off = 0.0
        for i in range(m):
            for j in range(i + 1, m):
                off += A[i, j] * A[i, j]
        if off <= 1e-32 * scale:
            return
        for p in range(m - 1):
            for q in range(p + 1, m):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(m):  # A ← Pᵀ A P with P the rotation in the (p, q) plane
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = c * akp - s * akq, s * akp + c * akq
                for k in range(m):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = c * apk - s * aqk, s * apk + c * aqk
                for k in range(m):
                    ukp, ukq = U[k, p], U[k, q]
                    U[k, p], U[k, q] = c * ukp - s * ukq, s * ukp + c * ukq


@njit(cache=True)
def _cholesky(A: FloatArray, shift: float, L: FloatArray) -> bool:
    """Write into L the Cholesky factor of A − shift·I (A untouched); False if not > 0."""
    m = A.shape[0]
    for j in range(m):
        d = A[j, j] - shift
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, m):
            x = A[i, j]
            for k in range(j):
                x -= L[i, k] * L[j, k]
            L[i, j] = x / L[j, j]
    return True


@njit(cache=True)
def _cholesky_solve(L: FloatArray, x: FloatArray) -> None:
    """Solve L Lᵀ y = x in place (L lower triangular from :func:`_cholesky`)."""
    m = L.shape[0]
    for i in range(m):
        for k in range(i):
            x[i] -= L[i, k] * x[k]
        x[i] /= L[i, i]
    for i in range(m - 1, -1, -1):
        for k in range(i + 1, m):
            x[i] -= L[k, i] * x[k]
        x[i] /= L[i, i]


@njit(cache=True)
def _dls(J: FloatArray, tau: FloatArray, damping: float, region: float, F: FloatArray,
         A: FloatArray, U: FloatArray) -> None:
    """Write into F (6,) the damped least-squares wrench for J (6, n) and τ (n,)."""
    n = J.shape[1]
    for i in range(6):
        for j in range(i, 6):
            acc = 0.0
            for k in range(n):
                acc += J[i, k] * J[j, k]
            A[i, j] = acc
            A[j, i] = acc
    if _cholesky(A, region * region, U) and _cholesky(A, 0.0, U):
        # Every σ_i² > ε²: no damping, F = (J Jᵀ)⁻¹ J τ — the sum below, without eigenvectors.
        for i in range(6):
            acc = 0.0
            for k in range(n):
                acc += J[i, k] * tau[k]
            F[i] = acc
        _cholesky_solve(U, F)
        return
    _sym_eig(A, U)
    b = np.zeros(6)
    for i in range(6):
        for k in range(n):
            b[i] += J[i, k] * tau[k]
    F[:] = 0.0
    for i in range(6):
        e = max(A[i, i], 0.0)            # σ_i²
        lam2 = 0.0
        if e < region * region:
            lam2 = damping * damping * (1.0 - e / (region * region))
        if e + lam2 <= 0.0:
            continue
        proj = 0.0
        for k in range(6):
            proj += U[k, i] * b[k]
        proj /= e + lam2
        for k in range(6):
            F[k] += U[k, i] * proj


@njit(cache=True)
def wrench_one(cb: FloatArray, q: FloatArray, tip: int, T_bt: FloatArray, tau: FloatArray,
               damping: float, region: float, F: FloatArray) -> int:
    """Write the tip wrench F (6,) explaining τ (n,) at q (n,); answer a status."""
    nb = cb.shape[0]
    return wrench_into(cb, q, tip, T_bt, tau, damping, region, F, np.empty((6, q.shape[0])),
                       np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((6, 6)),
                       np.empty((6, 6)))


@njit(cache=True)
def wrench_into(cb: FloatArray, q: FloatArray, tip: int, T_bt: FloatArray, tau: FloatArray,
                damping: float, region: float, F: FloatArray, J: FloatArray, Rw: FloatArray,
                pw: FloatArray, A: FloatArray, U: FloatArray) -> int:
    """:func:`wrench_one` with its scratch: J (6, n), Rw (nb, 3, 3), pw (nb, 3), A, U (6, 6)."""
    if not (_finite(q) and _finite(tau)):
        return BAD_INPUT
    _jacobian_body(cb, q, tip, T_bt, J, Rw, pw)
    _dls(J, tau, damping, region, F, A, U)
    return OK if _finite(F) else BAD_RESULT


@njit(cache=True)
def wrench_many(cb: FloatArray, Q: FloatArray, tip: int, T_bt: FloatArray, Tau: FloatArray,
                damping: float, region: float, Fs: FloatArray) -> int:
    """Write F (N, 6) for a batch; rows whose τ is not finite (an observer starting) get NaN."""
    if not _finite(Q):
        return BAD_INPUT
    nb, N, n = cb.shape[0], Q.shape[0], Q.shape[1]
    J, A, U = np.empty((6, n)), np.empty((6, 6)), np.empty((6, 6))
    Rw, pw = np.empty((nb, 3, 3)), np.empty((nb, 3))
    for s in range(N):
        if not _finite(Tau[s]):
            Fs[s, :] = np.nan
            continue
        _jacobian_body(cb, Q[s], tip, T_bt, J, Rw, pw)
        _dls(J, Tau[s], damping, region, Fs[s], A, U)
    return OK
