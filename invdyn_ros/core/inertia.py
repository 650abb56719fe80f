# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Single-body inertia tools from the lecture notes: primitives, frames, Steiner, compounds.

All quantities are SI: masses [kg], lengths [m], rotational inertias [kg m²]. A rotational inertia
``I_b`` is about a point (normally the centre of mass) with axes of frame {b}. Spatial inertias are
6x6 with the (angular, linear) ordering of twists and wrenches.
"""
from typing import cast, Iterable, Tuple

from invdyn_ros.core.spatial import adjoint, skew
from invdyn_ros.errors import InertiaError
import numpy as np

# Relative tolerance for symmetry: the loaders build symmetric matrices, a user's may be rounded.
_SYM_TOL = 1e-9
PSD_REL_TOL = 1e-3
"""
Negative principal moment tolerated, relative to the largest one: rounding, not an error.

Rounding each entry of an inertia to d significant digits moves an eigenvalue by at most
‖ΔI‖₂ ≤ ‖ΔI‖_F ≤ 3 · 5·10⁻ᵈ · λ_max: 1.5e-4 λ_max for 5 digits, a few 1e-4 in practice for the
4 digits some vendors write. Genuine errors are far larger (a flipped product of inertia: percent
level; the worst in the public robot collections: 22 %), and 1e-3 λ_max changes no torque by
more than 0.1 % of that link's share.
"""
PSD_ABS_TOL = 1e-7
"""
Negative principal moment [kg m²] tolerated whatever the largest one is.

Where λ_max itself is noise a relative test means nothing: converters write 2⁻⁶⁴-sized entries
for zero (iCub), and dummy links carry 1e-8 placeholders (Baxter's sensor frames, TIAGo's 1 mg
antennas). No real body of the public robot collections is below 1e-7 kg m², and an error of
1e-7 kg m² changes a torque by 1e-5 N m at 100 rad/s².
"""


def box_inertia(mass: float, lx: float, ly: float, lz: float) -> np.ndarray:
    """Return the inertia about the CoM of a uniform box with edges lx, ly, lz along x, y, z."""
    return mass / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def cylinder_inertia(mass: float, radius: float, height: float) -> np.ndarray:
    """Return the inertia about the CoM of a uniform solid cylinder whose axis is z."""
    side = mass * (3.0 * radius**2 + height**2) / 12.0
    return np.diag([side, side, mass * radius**2 / 2.0])


def ellipsoid_inertia(mass: float, a: float, b: float, c: float) -> np.ndarray:
    """Return the inertia about the CoM of a uniform ellipsoid, semi-axes a, b, c on x, y, z."""
    return mass / 5.0 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])


def sphere_inertia(mass: float, radius: float) -> np.ndarray:
    """Return the inertia about the centre of a uniform solid sphere."""
    return ellipsoid_inertia(mass, radius, radius, radius)


def rotated_inertia(I_b: np.ndarray, R_bc: np.ndarray) -> np.ndarray:
    """Return I_c = R_bcᵀ I_b R_bc: the same body's inertia expressed in a rotated frame {c}."""
    R_bc = np.asarray(R_bc, dtype=float)
    I_c: np.ndarray = R_bc.T @ np.asarray(I_b, dtype=float) @ R_bc
    return I_c


def steiner(I_com: np.ndarray, mass: float, q: np.ndarray) -> np.ndarray:
    """
    Return I_q = I_com + m (qᵀq I₃ − q qᵀ): the inertia about point q, axes unchanged.

    ``q`` [m] is given in the CoM-aligned frame; I_com is about the centre of mass.
    """
    q = np.asarray(q, dtype=float)
    I_q: np.ndarray = np.asarray(I_com, dtype=float) + mass * (q @ q * np.eye(3) - np.outer(q, q))
    return I_q


def compound(
    parts: Iterable[Tuple[float, np.ndarray, np.ndarray]],
) -> Tuple[float, np.ndarray, np.ndarray]:
    """
    Combine rigidly joined bodies given in one common frame into one body.

    Each part is ``(mass, com, I_com)``: its mass, its CoM position in the common frame and its
    inertia about its own CoM with the common frame's axes. Returns ``(mass, com, I)`` with I about
    the compound CoM, axes of the common frame. Inertias add when taken about one point (Steiner).
    """
    parts = [(float(m), np.asarray(c, dtype=float), np.asarray(inertia, dtype=float))
             for m, c, inertia in parts]
    mass: float = sum(m for m, _, _ in parts)
    if mass <= 0.0:
        # Massless parts may still carry rotational inertia (a flywheel approximation): keep it.
        return 0.0, np.zeros(3), sum((inertia for _, _, inertia in parts), np.zeros((3, 3)))
    com = cast(np.ndarray, sum(m * c for m, c, _ in parts) / mass)
    inertia = np.zeros((3, 3))
    for m, c, I_c in parts:
        inertia += steiner(I_c, m, c - com)
    return mass, com, inertia


def principal_axes(inertia: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the principal moments (ascending) and axes (columns, right-handed) of an inertia."""
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] = -axes[:, 2]
    return moments, axes


def spatial_inertia(mass: float, I_com: np.ndarray) -> np.ndarray:
    """Return 𝒢 = diag(I_com, m I₃) for a frame at the CoM."""
    G = np.zeros((6, 6))
    G[:3, :3] = I_com
    G[3:, 3:] = mass * np.eye(3)
    return G


def spatial_inertia_at(mass: float, com: np.ndarray, I_com: np.ndarray) -> np.ndarray:
    """
    Return 𝒢 about a frame whose axes are those of I_com and in which the CoM is at ``com``.

    Equal to ``transform_spatial_inertia(spatial_inertia(m, I_com), T_com_frame)`` with a pure
    translation, written out: [[I_com + m[c]ᵀ[c], m[c]], [m[c]ᵀ, m I₃]].
    """
    C = skew(com)
    G = np.zeros((6, 6))
    G[:3, :3] = np.asarray(I_com, dtype=float) + mass * C.T @ C
    G[:3, 3:] = mass * C
    G[3:, :3] = mass * C.T
    G[3:, 3:] = mass * np.eye(3)
    return G


def transform_spatial_inertia(G_b: np.ndarray, T_ba: np.ndarray) -> np.ndarray:
    """Return 𝒢_a = [Ad_T_ba]ᵀ 𝒢_b [Ad_T_ba], the spatial inertia expressed in frame {a}."""
    Ad = adjoint(T_ba)
    G_a: np.ndarray = Ad.T @ np.asarray(G_b, dtype=float) @ Ad
    return G_a


def psd_tolerance(inertia: np.ndarray) -> float:
    """Return how negative [kg m²] the smallest principal moment of ``inertia`` may be."""
    largest = float(np.linalg.eigvalsh(np.asarray(inertia, dtype=float))[-1])
    return max(PSD_REL_TOL * max(largest, 0.0), PSD_ABS_TOL)


def nearest_psd(inertia: np.ndarray) -> np.ndarray:
    """
    Return the positive semi-definite matrix nearest to a symmetric ``inertia`` (Frobenius norm).

    That is the same principal axes with every negative principal moment set to zero.
    """
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    fixed = (axes * np.maximum(moments, 0.0)) @ axes.T
    nearest: np.ndarray = 0.5 * (fixed + fixed.T)
    return nearest


def check_inertia(mass: float, inertia: np.ndarray, where: str = '', psd: bool = True) -> None:
    """
    Raise InertiaError unless mass ≥ 0 and the inertia is finite, symmetric and PSD.

    PSD up to rounding: the smallest principal moment may be as negative as
    :func:`psd_tolerance`. ``psd=False`` skips that test (the caller projects instead).
    ``where`` prefixes the message, e.g. ``"link 'forearm': "``.
    """
    inertia = np.asarray(inertia, dtype=float)
    if not np.isfinite(mass):
        raise InertiaError(f'{where}<mass> is not finite ({mass})')
    if mass < 0.0:
        raise InertiaError(f'{where}<mass> is negative ({mass} kg)')
    if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
        raise InertiaError(f'{where}<inertia> is not a finite 3x3 matrix')
    scale = max(float(np.max(np.abs(inertia))), 1e-300)
    if np.max(np.abs(inertia - inertia.T)) > _SYM_TOL * scale:
        raise InertiaError(f'{where}<inertia> is not symmetric')
    if not psd:
        return
    lowest = float(np.linalg.eigvalsh(inertia)[0])
    if lowest < -psd_tolerance(inertia):
        raise InertiaError(
            f'{where}<inertia> is not positive semi-definite (smallest eigenvalue {lowest:.3g})')
