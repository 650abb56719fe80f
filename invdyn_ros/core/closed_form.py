# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The lecture notes' stacked closed form of the dynamics, as a dense reference for the tests.

With 𝒲(θ) holding [Ad_T_{k,parent(k)}] in block (k, parent(k)) (a chain's sub-diagonal, a tree's
parent blocks), ℒ(θ) = (I − 𝒲)⁻¹, block-diagonal 𝒜 and 𝒢, and P mapping actuated joint rates to
body joint rates (mimic joints):

    𝒱 = ℒ(𝒜θ̇ + 𝒱_base),  𝒱̇ = ℒ(𝒜θ̈ − [ad_𝒜θ̇](𝒲𝒱 + 𝒱_base) + 𝒱̇_base),
    ℱ = ℒᵀ(𝒢𝒱̇ − [ad_𝒱]ᵀ𝒢𝒱 + ℱ̄_tip),  τ = Pᵀ𝒜ᵀℱ,  M = Pᵀ𝒜ᵀℒᵀ𝒢ℒ𝒜P.

It shares only the model's arrays with the compiled kernels: the transforms come from the general
matrix exponential of a screw, the sums from dense 6n x 6n algebra. Single states only.
"""
from typing import NamedTuple, Optional, TYPE_CHECKING

from invdyn_ros.core.spatial import ad, adjoint, exp6, make_T
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # a reference beside the model, not a part of it
    from invdyn_ros.core.model import RobotModel


class Stacked(NamedTuple):
    """Stacked matrices at one configuration (nb bodies, n actuated joints)."""

    W: np.ndarray       # (6nb, 6nb)
    L: np.ndarray       # (6nb, 6nb) = (I − W)⁻¹
    A: np.ndarray       # (6nb, nb) block-diagonal screw axes
    G: np.ndarray       # (6nb, 6nb) block-diagonal spatial inertias
    P: np.ndarray       # (nb, n) body rates = P @ actuated rates
    Ad_base: np.ndarray  # (6nb, 6) stacks [Ad_T_{k,0}] for bodies on the base, zero elsewhere
    Ad_tip: np.ndarray  # (6nb, 6) stacks [Ad_T_{tip,k}]ᵀ in the tip body's block


def stacked(model: 'RobotModel', q: ArrayLike) -> Stacked:
    """Return 𝒲, ℒ, 𝒜, 𝒢, P and the base/tip blocks of ``model`` at joint positions q (n,)."""
    b = model.bodies
    nb, n = len(b.parent), model.nq
    q = np.asarray(q, dtype=float)
    P = np.zeros((nb, n))
    A = np.zeros((6 * nb, nb))
    G = np.zeros((6 * nb, 6 * nb))
    W = np.zeros((6 * nb, 6 * nb))
    Ad_base = np.zeros((6 * nb, 6))
    Ad_tip = np.zeros((6 * nb, 6))
    for k in range(nb):
        P[k, b.src[k]] = b.mul[k]
        screw = np.zeros(6)
        screw[3 * int(b.jtype[k]):3 * int(b.jtype[k]) + 3] = b.axis[k]
        A[6 * k:6 * k + 6, k] = screw
        G[6 * k:6 * k + 6, 6 * k:6 * k + 6] = b.G[k]
        theta = b.mul[k] * q[b.src[k]] + b.off[k]
        T_k_parent = exp6(-screw, theta) @ make_T(b.R_home[k], b.p_home[k])
        if b.parent[k] >= 0:
            j = int(b.parent[k])
            W[6 * k:6 * k + 6, 6 * j:6 * j + 6] = adjoint(T_k_parent)
        else:
            Ad_base[6 * k:6 * k + 6] = adjoint(T_k_parent)
    if b.tip_body >= 0:
        Ad_tip[6 * b.tip_body:6 * b.tip_body + 6] = adjoint(b.T_tip_body).T
    L = np.linalg.inv(np.eye(6 * nb) - W)
    return Stacked(W, L, A, G, P, Ad_base, Ad_tip)


def _block_ad(stacked_twists: np.ndarray) -> np.ndarray:
    """Return the block-diagonal [ad_𝒱] (6nb, 6nb) of stacked twists (6nb,)."""
    nb = len(stacked_twists) // 6
    out = np.zeros((6 * nb, 6 * nb))
    for k in range(nb):
        out[6 * k:6 * k + 6, 6 * k:6 * k + 6] = ad(stacked_twists[6 * k:6 * k + 6])
    return out


def inverse_dynamics(model: 'RobotModel', q: ArrayLike, v: ArrayLike, a: ArrayLike,
                     tip_wrench: Optional[ArrayLike] = None) -> np.ndarray:
    """Return τ (n,) from the stacked closed form; same conventions as RobotModel."""
    s = stacked(model, q)
    nb = s.A.shape[1]
    V0_dot = np.concatenate([np.zeros(3), -np.asarray(model.gravity)])
    V_base = np.zeros(6 * nb)        # fixed base: 𝒱₀ = 0
    V_base_dot = s.Ad_base @ V0_dot
    A_qd = s.A @ (s.P @ np.asarray(v, dtype=float))
    ad_A_qd = _block_ad(A_qd)
    V = s.L @ (A_qd + V_base)
    V_dot = s.L @ (s.A @ (s.P @ np.asarray(a, dtype=float)) - ad_A_qd @ (s.W @ V + V_base)
                   + V_base_dot)
    ad_V = _block_ad(V)
    F_tip = np.zeros(6 * nb) if tip_wrench is None else s.Ad_tip @ np.asarray(tip_wrench, float)
    F = s.L.T @ (s.G @ V_dot - ad_V.T @ s.G @ V + F_tip)
    tau: np.ndarray = s.P.T @ (s.A.T @ F)
    return tau


def mass_matrix(model: 'RobotModel', q: ArrayLike) -> np.ndarray:
    """Return M(q) = Pᵀ𝒜ᵀℒᵀ𝒢ℒ𝒜P (n, n) from the stacked closed form."""
    s = stacked(model, q)
    LAP = s.L @ s.A @ s.P
    M: np.ndarray = LAP.T @ s.G @ LAP
    return M
