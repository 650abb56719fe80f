# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A rigid body's 10 inertial parameters, its pseudo-inertia, and their changes of frame.

π = (m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz) in one frame {b}: m [kg], h = m c
[kg m] with c the CoM in {b}, I [kg m²] the rotational inertia about the ORIGIN of {b} in its axes
(I = I_com + m [c]ᵀ[c]): the order of ``RobotModel.regressor`` and of Pinocchio.

The pseudo-inertia J = [[Σ, h], [hᵀ, m]] with Σ = ½ tr(I) 1 − I = ∫ r rᵀ dm is linear in π. A
parameter vector belongs to some real mass distribution (is *physically consistent*) exactly
when J ⪰ 0 (Wensing, Kim & Slotine, "Linear Matrix Inequalities for Physically Consistent
Inertial Parameter Identification", IEEE RA-L 3(1), 2018); J ≻ 0 adds m > 0 and a body that is
not flat. Under a change of frame J transforms as T J Tᵀ, which keeps it ⪰ 0.
"""
from typing import Tuple

from invdyn_ros.core.inertia import transform_spatial_inertia
from invdyn_ros.core.kernels.regressor import N_PARAMS, PARAM_NAMES
from invdyn_ros.core.spatial import inv_T
import numpy as np
from numpy.typing import ArrayLike

__all__ = ['N_PARAMS', 'PARAM_NAMES', 'from_inertial', 'to_inertial', 'from_spatial', 'spatial',
           'pseudo_inertia', 'PSEUDO_BASIS', 'transform', 'log_det_divergence', 'padded_prior']

_SYM = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))  # I_xx I_xy I_yy I_xz I_yz I_zz


def _inertia_vector(inertia: np.ndarray) -> np.ndarray:
    return np.array([inertia[i, j] for i, j in _SYM])


def _inertia_matrix(values: ArrayLike) -> np.ndarray:
    xx, xy, yy, xz, yz, zz = np.asarray(values, dtype=float)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def from_inertial(mass: float, com: ArrayLike, I_com: ArrayLike) -> np.ndarray:
    """Return π of a body of ``mass`` [kg] with CoM ``com`` [m] and inertia ``I_com`` about it."""
    c = np.asarray(com, dtype=float)
    I_origin = np.asarray(I_com, dtype=float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.concatenate(([mass], mass * c, _inertia_vector(I_origin)))


def to_inertial(pi: ArrayLike) -> Tuple[float, np.ndarray, np.ndarray]:
    """Return (mass [kg], com [m], I_com [kg m²] about the CoM) of π; mass must be > 0."""
    pi = np.asarray(pi, dtype=float)
    m = float(pi[0])
    if not m > 0.0:
        raise ValueError(f'mass {m} kg is not positive: no centre of mass')
    c = pi[1:4] / m
    I_com = _inertia_matrix(pi[4:]) - m * (c @ c * np.eye(3) - np.outer(c, c))
    return m, c, 0.5 * (I_com + I_com.T)


def from_spatial(G: np.ndarray) -> np.ndarray:
    """Return π (…, 10) of spatial inertias 𝒢 (…, 6, 6) = [[I, [h]], [[h]ᵀ, m 1]]."""
    G = np.asarray(G, dtype=float)
    cols = [G[..., 3, 3], G[..., 2, 4], G[..., 0, 5], G[..., 1, 3]]
    cols += [G[..., i, j] for i, j in _SYM]
    return np.stack(cols, axis=-1)


def spatial(pi: ArrayLike) -> np.ndarray:
    """Return 𝒢 (6, 6) of π (linear in π, defined for any π, consistent or not)."""
    pi = np.asarray(pi, dtype=float)
    hx, hy, hz = pi[1:4]
    H = np.array([[0.0, -hz, hy], [hz, 0.0, -hx], [-hy, hx, 0.0]])
    G = np.zeros((6, 6))
    G[:3, :3] = _inertia_matrix(pi[4:])
    G[:3, 3:] = H
    G[3:, :3] = H.T
    G[3:, 3:] = pi[0] * np.eye(3)
    return G


def pseudo_inertia(pi: ArrayLike) -> np.ndarray:
    """Return J (4, 4) = [[½ tr(I) 1 − I, h], [hᵀ, m]] of π (or (…, 4, 4) of (…, 10))."""
    out: np.ndarray = np.tensordot(np.asarray(pi, dtype=float), PSEUDO_BASIS, axes=(-1, 0))
    return out


def _basis() -> np.ndarray:
    B = np.zeros((N_PARAMS, 4, 4))
    B[0, 3, 3] = 1.0
    for k in range(3):
        B[1 + k, k, 3] = B[1 + k, 3, k] = 1.0
    for p, (i, j) in enumerate(_SYM):
        E = np.zeros((3, 3))
        E[i, j] = E[j, i] = 1.0
        B[4 + p, :3, :3] = 0.5 * np.trace(E) * np.eye(3) - E
    return B


PSEUDO_BASIS = _basis()
"""B (10, 4, 4) with J(π) = Σ_i π_i B_i."""


def transform(T_ab: np.ndarray) -> np.ndarray:
    """
    Return X (10, 10) with π_a = X π_b: parameters given in {b} re-expressed in {a}.

    ``T_ab`` (4x4) is the pose of {b} in {a}. 𝒢_a = [Ad_T_ba]ᵀ 𝒢_b [Ad_T_ba], linear in π_b.
    """
    T_ba = inv_T(np.asarray(T_ab, dtype=float))
    return np.column_stack([from_spatial(transform_spatial_inertia(spatial(e), T_ba))
                            for e in np.eye(N_PARAMS)])


def log_det_divergence(J: np.ndarray, Q: np.ndarray) -> float:
    """
    Return d(J ‖ Q) = −log det(Q⁻¹J) + tr(Q⁻¹J) − 4 ≥ 0 (0 only at J = Q); J, Q ≻ 0.

    The Bregman divergence of −log det on pseudo-inertias, invariant to the choice of frame and
    of units (Lee, Wensing & Park, "Geometric Robot Dynamic Identification: A Convex Programming
    Approach", IEEE T-RO 36(2), 2020).
    """
    try:
        np.linalg.cholesky(J)
    except np.linalg.LinAlgError:
        return float('inf')  # not ≻ 0: no body, infinitely far from any
    X = np.linalg.solve(Q, J)
    return float(-np.linalg.slogdet(X)[1] + np.trace(X) - 4.0)


def padded_prior(pi: ArrayLike, spread: float = 1e-3, min_radius: float = 0.01) -> np.ndarray:
    """
    Return π itself when its pseudo-inertia is ≻ 0, else π plus a small sphere that makes it so.

    A point mass or a flat body (a URDF's zero inertia) has J ⪰ 0 but singular, and the log-det
    prior needs J ≻ 0: a solid ball of mass ``spread``·m and radius max(min_radius, ‖c‖) [m] is
    added at the CoM (which does not move).
    """
    pi = np.asarray(pi, dtype=float)
    J = pseudo_inertia(pi)
    scale = max(float(np.max(np.abs(J))), 1e-300)
    if np.linalg.eigvalsh(J)[0] > 1e-9 * scale:
        return pi
    m = float(pi[0])
    if not m > 0.0:
        raise ValueError('a massless body has no prior to pad')
    c = pi[1:4] / m
    r = max(min_radius, float(np.linalg.norm(c)))
    dm = spread * m
    ball = from_inertial(dm, c, 0.4 * dm * r * r * np.eye(3))
    padded: np.ndarray = pi + ball
    return padded
