# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
so(3)/se(3) algebra in the lecture notes' notation (Lynch & Park).

Twists are ordered 𝒱 = (ω, v) and wrenches ℱ = (m, f): angular part first. A homogeneous transform
``T_a_b`` (4x4) maps coordinates in frame {b} to frame {a}. These dense helpers serve model
building, the closed-form reference and the tests; the compiled kernels in ``dynamics`` inline the
same algebra.
"""
from invdyn_ros.errors import DynamicsError
import numpy as np


def skew(w: np.ndarray) -> np.ndarray:
    """Return the 3x3 skew-symmetric matrix [w] with [w] x = w × x."""
    w = np.asarray(w, dtype=float)
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def make_T(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Return the 4x4 homogeneous transform with rotation R and translation p [m]."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def inv_T(T: np.ndarray) -> np.ndarray:
    """Return T⁻¹ = (Rᵀ, −Rᵀp) without a general matrix inverse."""
    R = T[:3, :3]
    return make_T(R.T, -R.T @ T[:3, 3])


def exp3(omega: np.ndarray, theta: float) -> np.ndarray:
    """Return e^{[ω]θ} for a unit axis ω and angle θ [rad] (Rodrigues' formula)."""
    W = skew(omega)
    R: np.ndarray = np.eye(3) + np.sin(theta) * W + (1.0 - np.cos(theta)) * (W @ W)
    return R


def exp6(screw: np.ndarray, theta: float) -> np.ndarray:
    """
    Return e^{[𝒮]θ} ∈ SE(3) for a screw axis 𝒮 = (ω, v) and joint value θ.

    With ‖ω‖ = 1 (revolute) θ is an angle [rad]; with ω = 0 and ‖v‖ = 1 (prismatic) θ is a
    distance [m].
    """
    screw = np.asarray(screw, dtype=float)
    omega, v = screw[:3], screw[3:]
    if np.linalg.norm(omega) < 1e-12:
        return make_T(np.eye(3), v * theta)
    W = skew(omega)
    G = (np.eye(3) * theta + (1.0 - np.cos(theta)) * W + (theta - np.sin(theta)) * (W @ W))
    return make_T(exp3(omega, theta), G @ v)


def adjoint(T: np.ndarray) -> np.ndarray:
    """Return the 6x6 adjoint [Ad_T] = [[R, 0], [[p]R, R]] that maps twists from {b} to {a}."""
    R, p = T[:3, :3], T[:3, 3]
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[3:, 3:] = R
    Ad[3:, :3] = skew(p) @ R
    return Ad


def ad(V: np.ndarray) -> np.ndarray:
    """Return the 6x6 Lie bracket matrix [ad_𝒱] = [[[ω], 0], [[v], [ω]]] of a twist 𝒱 = (ω, v)."""
    V = np.asarray(V, dtype=float)
    out = np.zeros((6, 6))
    W = skew(V[:3])
    out[:3, :3] = W
    out[3:, 3:] = W
    out[3:, :3] = skew(V[3:])
    return out


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """Return R = Rz(yaw) Ry(pitch) Rx(roll), the URDF fixed-axis roll-pitch-yaw convention."""
    r, p, y = (float(x) for x in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def log6(T: np.ndarray) -> np.ndarray:
    """Return the twist 𝒱 = (ω, v)θ with e^{[𝒱]} = T (matrix logarithm of SE(3))."""
    R, p = T[:3, :3], T[:3, 3]
    cos_theta = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(cos_theta))
    if theta < 1e-9:
        return np.concatenate([np.zeros(3), p])
    if np.pi - theta < 1e-6:
        raise DynamicsError('log6: rotation angle too close to π for a unique logarithm')
    W = (R - R.T) * (theta / (2.0 * np.sin(theta)))
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    Wn = W / theta
    G_inv = (np.eye(3) / theta - Wn / 2.0
             + (1.0 / theta - 0.5 / np.tan(theta / 2.0)) * (Wn @ Wn))
    return np.concatenate([w, G_inv @ p * theta])
