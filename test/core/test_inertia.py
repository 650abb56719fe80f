# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Single-body tools (invdyn_ros.inertia) and the se(3) algebra (invdyn_ros.spatial).

Oracles: the notes' formulas typed in by hand, numerical integration of uniform solids (midpoint
rule in coordinates where the solid is a box), the physical kinetic energy and momentum of those
mass elements, and scipy.linalg.expm for the exponentials. Units SI; twists (ω, v), wrenches
(m, f); T_a_b maps coordinates in {b} to {a}.
"""
from invdyn_ros.core.inertia import (
    box_inertia, check_inertia, compound, cylinder_inertia, ellipsoid_inertia, nearest_psd,
    principal_axes, psd_tolerance, rotated_inertia, spatial_inertia, spatial_inertia_at,
    sphere_inertia, steiner, transform_spatial_inertia,
)
from invdyn_ros.core.spatial import (
    ad, adjoint, exp3, exp6, inv_T, log6, make_T, rpy_to_matrix, skew,
)
from invdyn_ros.errors import InertiaError
import numpy as np
import pytest
from scipy.linalg import expm

# Midpoint rule on n cells: second moments err by about 1/n² relative (for ρ⁴ dρ or
# sin³β dβ a small multiple of it). With n = 80 every moment below is within ~3e-4, so 2e-3.
N_CELLS = 80
INTEGRATION_RTOL = 2e-3


def _mid(lo: float, hi: float, n: int = N_CELLS) -> np.ndarray:
    edges = np.linspace(lo, hi, n + 1)
    return 0.5 * (edges[1:] + edges[:-1])


def _cloud_box(mass, lx, ly, lz):
    """Return mass elements (points (k, 3) [m], masses (k,) [kg]) of a uniform box."""
    grid = np.meshgrid(_mid(-lx / 2, lx / 2), _mid(-ly / 2, ly / 2), _mid(-lz / 2, lz / 2),
                       indexing='ij')
    pts = np.stack([g.ravel() for g in grid], axis=1)
    return pts, np.full(len(pts), mass / len(pts))


def _cloud_cylinder(mass, radius, height):
    rho, alpha, z = np.meshgrid(_mid(0, radius), _mid(0, 2 * np.pi, 48),
                                _mid(-height / 2, height / 2), indexing='ij')
    pts = np.stack([(rho * np.cos(alpha)).ravel(), (rho * np.sin(alpha)).ravel(), z.ravel()],
                   axis=1)
    w = rho.ravel()  # Jacobian ρ of cylindrical coordinates
    return pts, mass * w / w.sum()


def _cloud_ellipsoid(mass, a, b, c):
    rho, beta, alpha = np.meshgrid(_mid(0, 1), _mid(0, np.pi), _mid(0, 2 * np.pi, 48),
                                   indexing='ij')
    s = np.sin(beta)
    pts = np.stack([(a * rho * s * np.cos(alpha)).ravel(), (b * rho * s * np.sin(alpha)).ravel(),
                    (c * rho * np.cos(beta)).ravel()], axis=1)
    w = (rho**2 * s).ravel()  # Jacobian abc ρ² sin β of scaled spherical coordinates
    return pts, mass * w / w.sum()


def _integrate(pts, dm, about=None):
    """Return (mass, com, I about ``about`` (default: the CoM), axes of the points' frame)."""
    mass = dm.sum()
    com = dm @ pts / mass
    r = pts - (com if about is None else np.asarray(about))
    return mass, com, np.eye(3) * (dm @ np.sum(r * r, axis=1)) - (r * dm[:, None]).T @ r


def _rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _transform(rng, scale=1.0) -> np.ndarray:
    return make_T(_rotation(rng), rng.normal(0.0, scale, 3))


def _hat(V) -> np.ndarray:
    """Return the 4x4 se(3) matrix [V] of a twist V = (ω, v)."""
    out = np.zeros((4, 4))
    out[:3, :3] = skew(V[:3])
    out[:3, 3] = V[3:]
    return out


# ---------------------------------------------------------------- primitives
@pytest.mark.parametrize('m, lx, ly, lz', [(1.0, 1.0, 1.0, 1.0), (2.5, 0.3, 0.05, 0.12)])
def test_box(m, lx, ly, lz):
    # The notes: Ixx = m(w² + h²)/12, Iyy = m(l² + h²)/12, Izz = m(l² + w²)/12.
    expect = np.diag([m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12,
                      m * (lx**2 + ly**2) / 12])
    np.testing.assert_allclose(box_inertia(m, lx, ly, lz), expect, rtol=1e-15, atol=0)
    mass, com, I_num = _integrate(*_cloud_box(m, lx, ly, lz))
    np.testing.assert_allclose(com, 0.0, atol=1e-13)
    np.testing.assert_allclose(box_inertia(m, lx, ly, lz), I_num, rtol=INTEGRATION_RTOL,
                               atol=1e-15 * m)


@pytest.mark.parametrize('m, r, h', [(2.0, 0.1, 0.2), (0.4, 0.5, 0.05), (3.0, 0.02, 1.5)])
def test_cylinder(m, r, h):
    # The notes: Ixx = Iyy = m(3r² + h²)/12, Izz = m r²/2.
    expect = np.diag([m * (3 * r**2 + h**2) / 12] * 2 + [m * r**2 / 2])
    np.testing.assert_allclose(cylinder_inertia(m, r, h), expect, rtol=1e-15, atol=0)
    _, _, I_num = _integrate(*_cloud_cylinder(m, r, h))
    np.testing.assert_allclose(cylinder_inertia(m, r, h), I_num, rtol=INTEGRATION_RTOL,
                               atol=1e-12 * m)


@pytest.mark.parametrize('m, a, b, c', [(1.0, 0.3, 0.2, 0.1), (5.0, 0.05, 0.4, 0.25)])
def test_ellipsoid_and_sphere(m, a, b, c):
    # The notes: Ixx = m(b² + c²)/5, Iyy = m(a² + c²)/5, Izz = m(a² + b²)/5.
    expect = np.diag([m * (b**2 + c**2) / 5, m * (a**2 + c**2) / 5, m * (a**2 + b**2) / 5])
    np.testing.assert_allclose(ellipsoid_inertia(m, a, b, c), expect, rtol=1e-15, atol=0)
    _, _, I_num = _integrate(*_cloud_ellipsoid(m, a, b, c))
    np.testing.assert_allclose(ellipsoid_inertia(m, a, b, c), I_num, rtol=INTEGRATION_RTOL,
                               atol=1e-12 * m)
    np.testing.assert_allclose(sphere_inertia(m, a), np.eye(3) * 2 * m * a**2 / 5, rtol=1e-15)
    _, _, I_ball = _integrate(*_cloud_ellipsoid(m, a, a, a))
    np.testing.assert_allclose(sphere_inertia(m, a), I_ball, rtol=INTEGRATION_RTOL,
                               atol=1e-12 * m)


# ---------------------------------------------------------------- frames, Steiner, compounds
def test_rotated_inertia_and_kinetic_energy_invariance():
    rng = np.random.default_rng(1)
    pts, dm = _cloud_box(1.5, 0.4, 0.2, 0.1)
    I_b = box_inertia(1.5, 0.4, 0.2, 0.1)
    for _ in range(5):
        R_bc = _rotation(rng)
        I_c = rotated_inertia(I_b, R_bc)
        np.testing.assert_allclose(I_c, R_bc.T @ I_b @ R_bc, rtol=1e-14, atol=1e-16)
        # The same mass elements in {c} coordinates: r_c = R_bcᵀ r_b.
        _, _, I_num = _integrate(pts @ R_bc, dm)
        np.testing.assert_allclose(I_c, I_num, rtol=0, atol=INTEGRATION_RTOL * I_b.max())
        w_c = rng.normal(size=3)
        w_b = R_bc @ w_c
        assert 0.5 * w_c @ I_c @ w_c == pytest.approx(0.5 * w_b @ I_b @ w_b, rel=1e-13)


def test_steiner():
    # A point mass m at -q from the new point: I = m(qᵀq I₃ − q qᵀ), written out.
    m, q = 2.0, np.array([1.0, 2.0, 3.0])
    expect = 2.0 * np.array([[13.0, -2.0, -3.0], [-2.0, 10.0, -6.0], [-3.0, -6.0, 5.0]])
    np.testing.assert_allclose(steiner(np.zeros((3, 3)), m, q), expect, rtol=1e-15)
    np.testing.assert_allclose(steiner(np.zeros((3, 3)), m, -q), expect, rtol=1e-15)
    # A cylinder about an arbitrary point, against integration about that point.
    pts, dm = _cloud_cylinder(3.0, 0.1, 0.4)
    point = np.array([0.3, -0.2, 0.5])
    _, _, I_num = _integrate(pts, dm, about=point)
    np.testing.assert_allclose(steiner(cylinder_inertia(3.0, 0.1, 0.4), 3.0, point), I_num,
                               rtol=INTEGRATION_RTOL, atol=1e-12)


def test_compound_against_integration():
    rng = np.random.default_rng(2)
    R = _rotation(rng)
    bodies = [  # (mass elements in the common frame, (mass, com, I_com in common axes))
        (_cloud_box(1.0, 0.3, 0.1, 0.2), (1.0, np.zeros(3), box_inertia(1.0, 0.3, 0.1, 0.2))),
        (_cloud_cylinder(2.0, 0.05, 0.3), (2.0, np.zeros(3), cylinder_inertia(2.0, 0.05, 0.3))),
        (_cloud_ellipsoid(0.5, 0.1, 0.1, 0.1), (0.5, np.zeros(3), sphere_inertia(0.5, 0.1))),
    ]
    offsets = [np.array([0.2, 0.0, 0.1]), np.array([-0.1, 0.3, 0.0]), np.array([0, 0, -0.25])]
    clouds, parts = [], []
    for ((pts, dm), (m, _, I)), offset in zip(bodies, offsets):
        # Each body turned by R (its axes are R's columns in the common frame), then moved.
        clouds.append((pts @ R.T + offset, dm))
        parts.append((m, offset, R @ I @ R.T))
    mass, com, I_com = compound(parts)
    m_num, com_num, I_num = _integrate(np.vstack([c[0] for c in clouds]),
                                       np.concatenate([c[1] for c in clouds]))
    assert mass == pytest.approx(m_num, rel=1e-12)
    np.testing.assert_allclose(com, com_num, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(I_com, I_num, rtol=0, atol=INTEGRATION_RTOL * np.abs(I_num).max())
    # One part is itself; a massless part changes nothing but its own rotational inertia.
    one = compound(parts[:1])
    assert one[0] == 1.0
    np.testing.assert_allclose(one[1], offsets[0], rtol=1e-15)
    np.testing.assert_allclose(one[2], parts[0][2], rtol=1e-14, atol=1e-16)
    extra = 1e-3 * np.eye(3)
    plus = compound(parts + [(0.0, np.array([5.0, 5.0, 5.0]), extra)])
    assert plus[0] == pytest.approx(mass, rel=1e-15)
    np.testing.assert_allclose(plus[1], com, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(plus[2], I_com + extra, rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize('seed', range(6))
def test_principal_axes(seed):
    rng = np.random.default_rng(seed)
    R = _rotation(rng)
    moments = np.sort(rng.uniform(0.01, 1.0, 3))
    inertia = R @ np.diag(moments) @ R.T
    got, axes = principal_axes(inertia)
    np.testing.assert_allclose(got, moments, rtol=1e-12)
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-14)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-13)  # right-handed
    np.testing.assert_allclose(axes @ np.diag(got) @ axes.T, inertia, atol=1e-14)
    np.testing.assert_allclose(inertia @ axes, axes * got, atol=1e-14)  # columns are the axes
    # Each principal axis agrees with R's column up to sign (distinct moments).
    np.testing.assert_allclose(np.abs(axes.T @ R), np.eye(3), atol=1e-10)


def test_principal_axes_of_a_sphere_and_a_diagonal():
    got, axes = principal_axes(sphere_inertia(1.0, 0.2))
    np.testing.assert_allclose(got, [0.016] * 3, rtol=1e-14)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-14)
    got, axes = principal_axes(np.diag([3.0, 1.0, 2.0]))
    np.testing.assert_allclose(got, [1.0, 2.0, 3.0], rtol=1e-15)
    np.testing.assert_allclose(np.abs(axes), np.eye(3)[:, [1, 2, 0]], atol=1e-15)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-14)


# ---------------------------------------------------------------- spatial inertia
def test_spatial_inertia_blocks():
    inertia = box_inertia(2.0, 0.1, 0.2, 0.3)
    G = spatial_inertia(2.0, inertia)
    np.testing.assert_array_equal(G[:3, :3], inertia)
    np.testing.assert_array_equal(G[3:, 3:], 2.0 * np.eye(3))
    np.testing.assert_array_equal(G[:3, 3:], 0.0)
    np.testing.assert_array_equal(G[3:, :3], 0.0)


def test_spatial_inertia_at_is_generalised_steiner():
    rng = np.random.default_rng(3)
    for _ in range(5):
        m, com = rng.uniform(0.1, 5.0), rng.normal(0.0, 0.5, 3)
        I_com = rotated_inertia(box_inertia(m, *rng.uniform(0.05, 0.5, 3)), _rotation(rng))
        G_at = spatial_inertia_at(m, com, I_com)
        # {a} has the CoM frame's axes and sees the CoM at com: T_com_a = (I₃, −com).
        G_ad = transform_spatial_inertia(spatial_inertia(m, I_com), make_T(np.eye(3), -com))
        np.testing.assert_allclose(G_at, G_ad, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(G_at[:3, :3], steiner(I_com, m, com), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(G_at, G_at.T, atol=1e-15)
        assert np.linalg.eigvalsh(G_at).min() > 0.0


def test_spatial_inertia_gives_physical_energy_and_momentum():
    """½𝒱ᵀ𝒢𝒱 and 𝒢𝒱 equal Σ ½ dm |v + ω × r|² and Σ dm (r × ṙ, ṙ) of the mass elements."""
    rng = np.random.default_rng(4)
    pts, dm = _cloud_box(2.0, 0.3, 0.2, 0.1)
    R, com = _rotation(rng), np.array([0.4, -0.3, 0.2])
    pts_a = pts @ R.T + com  # the box turned by R, CoM at com in frame {a}
    _, _, I_num = _integrate(pts_a, dm)
    G_a = spatial_inertia_at(2.0, com, I_num)
    for _ in range(5):
        V = rng.normal(size=6)
        rdot = V[3:] + np.cross(V[:3], pts_a)
        kinetic = 0.5 * dm @ np.sum(rdot * rdot, axis=1)
        momentum = np.concatenate([dm @ np.cross(pts_a, rdot), dm @ rdot])
        assert 0.5 * V @ G_a @ V == pytest.approx(kinetic, rel=1e-12)
        np.testing.assert_allclose(G_a @ V, momentum, rtol=1e-12, atol=1e-14)


def test_transform_spatial_inertia_keeps_kinetic_energy():
    rng = np.random.default_rng(5)
    G_b = spatial_inertia_at(1.3, [0.1, 0.2, -0.1],
                             rotated_inertia(np.diag([0.01, 0.02, 0.025]), _rotation(rng)))
    for _ in range(5):
        T_ba = _transform(rng)
        G_a = transform_spatial_inertia(G_b, T_ba)
        Ad = adjoint(T_ba)
        np.testing.assert_allclose(G_a, Ad.T @ G_b @ Ad, rtol=1e-13, atol=1e-14)
        V_a = rng.normal(size=6)
        V_b = Ad @ V_a
        assert 0.5 * V_a @ G_a @ V_a == pytest.approx(0.5 * V_b @ G_b @ V_b, rel=1e-12)
        # Changing frames twice is changing once by the product.
        T_ac = _transform(rng)
        np.testing.assert_allclose(transform_spatial_inertia(G_a, T_ac),
                                   transform_spatial_inertia(G_b, T_ba @ T_ac), rtol=1e-12,
                                   atol=1e-12)


# ---------------------------------------------------------------- check_inertia
GOOD = np.diag([0.1, 0.2, 0.25])


@pytest.mark.parametrize('mass, inertia, words', [
    (-1.0, GOOD, 'negative'),
    (float('nan'), GOOD, 'not finite'),
    (float('inf'), GOOD, 'not finite'),
    (1.0, np.diag([0.1, float('nan'), 0.2]), 'not a finite'),
    (1.0, np.diag([0.1, 0.2, float('-inf')]), 'not a finite'),
    (1.0, np.ones((2, 2)), 'not a finite 3x3'),
    (1.0, GOOD + np.triu(np.full((3, 3), 0.01), 1), 'not symmetric'),
    (1.0, np.diag([0.1, -0.2, 0.25]), 'positive semi-definite'),
    (1.0, np.array([[0.1, 0.5, 0], [0.5, 0.1, 0], [0, 0, 0.1]]), 'positive semi-definite'),
])
def test_check_inertia_errors(mass, inertia, words):
    with pytest.raises(InertiaError) as info:
        check_inertia(mass, inertia, where="link 'forearm': ")
    assert isinstance(info.value, ValueError)
    assert str(info.value).startswith("link 'forearm': ")
    assert words in str(info.value)


def test_check_inertia_accepts_valid_and_rounded():
    """
    Exact and rounded inertias pass; the same defects a little larger do not.

    Symmetry is kept to 1e-9 of the largest entry, positive semi-definiteness to 1e-3 of the
    largest principal moment (psd_tolerance); each accepted case has a twin just past its
    tolerance that must fail, so the acceptance is not vacuous.
    """
    skew_once = np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0]])
    accepted = [(0.0, np.zeros((3, 3))),                  # a massless link
                (1.0, GOOD),
                (1.0, GOOD + 1e-14 * skew_once),          # CAD export: asymmetric by 1e-14
                (1.0, np.diag([0.1, 0.1, -1e-13])),       # a flat body, rounded below zero
                (1.0, np.diag([0.1, 0.1, -0.99e-4]))]     # within 1e-3 of the largest moment
    for mass, inertia in accepted:
        assert check_inertia(mass, inertia) is None
    refused = [(GOOD + 1e-9 * skew_once, 'not symmetric'),
               (np.diag([0.1, 0.1, -1.01e-4]), 'positive semi-definite')]
    for inertia, words in refused:
        with pytest.raises(InertiaError, match=words):
            check_inertia(1.0, inertia)
    # psd=False: the caller projects instead, but a negative mass is still refused.
    assert check_inertia(1.0, np.diag([0.1, -0.2, 0.25]), psd=False) is None
    with pytest.raises(InertiaError, match='negative'):
        check_inertia(-1.0, np.diag([0.1, -0.2, 0.25]), psd=False)


def test_psd_tolerance_is_relative_with_a_floor():
    # max(1e-3 lambda_max, 1e-7 kg m^2), lambda_max the largest principal moment.
    R = _rotation(np.random.default_rng(3))
    assert psd_tolerance(R @ np.diag([0.05, 0.02, 0.0]) @ R.T) == pytest.approx(5e-5, rel=1e-12)
    assert psd_tolerance(np.diag([1e-6, 0.0, 0.0])) == 1e-7
    assert psd_tolerance(np.zeros((3, 3))) == 1e-7
    assert psd_tolerance(-np.eye(3)) == 1e-7


def test_nearest_psd_sets_negative_principal_moments_to_zero():
    rng = np.random.default_rng(4)
    R = _rotation(rng)
    bad = R @ np.diag([0.3, 0.1, -0.05]) @ R.T
    fixed = nearest_psd(bad)
    np.testing.assert_allclose(fixed, R @ np.diag([0.3, 0.1, 0.0]) @ R.T, atol=1e-15)
    np.testing.assert_array_equal(fixed, fixed.T)
    # Nearest in the Frobenius norm: no other PSD matrix tried is closer (distance 0.05).
    best = np.linalg.norm(fixed - bad)
    assert best == pytest.approx(0.05, rel=1e-12)
    for _ in range(200):
        A = rng.normal(0.0, 0.05, (3, 3))
        candidate = fixed + A @ A.T * rng.uniform(0, 1)
        assert np.linalg.norm(candidate - bad) >= best - 1e-15
    np.testing.assert_allclose(nearest_psd(GOOD), GOOD, atol=1e-16)


# ---------------------------------------------------------------- spatial.py algebra
def test_skew_and_inv_T():
    rng = np.random.default_rng(6)
    w, x = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(w) @ x, np.cross(w, x), rtol=1e-15, atol=1e-15)
    T = _transform(rng)
    np.testing.assert_allclose(T @ inv_T(T), np.eye(4), atol=1e-14)
    np.testing.assert_allclose(inv_T(T), np.linalg.inv(T), atol=1e-14)


@pytest.mark.parametrize('seed', range(5))
def test_exp_against_matrix_exponential(seed):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=3)
    w /= np.linalg.norm(w)
    theta = rng.uniform(-3.0, 3.0)
    np.testing.assert_allclose(exp3(w, theta), expm(skew(w) * theta), atol=1e-14)
    revolute = np.concatenate([w, rng.normal(size=3)])  # unit ω, any v (a pitch screw)
    np.testing.assert_allclose(exp6(revolute, theta), expm(_hat(revolute) * theta), atol=1e-13)
    v = rng.normal(size=3)
    prismatic = np.concatenate([np.zeros(3), v / np.linalg.norm(v)])
    np.testing.assert_allclose(exp6(prismatic, theta), expm(_hat(prismatic) * theta),
                               atol=1e-14)


def test_log6_inverts_exp6():
    rng = np.random.default_rng(7)
    for _ in range(10):
        w = rng.normal(size=3)
        S = np.concatenate([w / np.linalg.norm(w), rng.normal(size=3)])
        theta = rng.uniform(0.05, 3.0)
        np.testing.assert_allclose(log6(exp6(S, theta)), S * theta, rtol=1e-10, atol=1e-12)
        T = _transform(rng)
        V = log6(T)
        np.testing.assert_allclose(expm(_hat(V)), T, atol=1e-12)
    np.testing.assert_allclose(log6(make_T(np.eye(3), [1.0, 2.0, 3.0])), [0, 0, 0, 1, 2, 3],
                               atol=1e-15)


def test_adjoint_and_ad():
    rng = np.random.default_rng(8)
    for _ in range(5):
        T1, T2 = _transform(rng), _transform(rng)
        np.testing.assert_allclose(adjoint(T1 @ T2), adjoint(T1) @ adjoint(T2), atol=1e-12)
        np.testing.assert_allclose(adjoint(inv_T(T1)), np.linalg.inv(adjoint(T1)), atol=1e-12)
        V1, V2 = rng.normal(size=6), rng.normal(size=6)
        # Definition: [Ad_T 𝒱] = T [𝒱] T⁻¹.
        np.testing.assert_allclose(_hat(adjoint(T1) @ V1), T1 @ _hat(V1) @ inv_T(T1),
                                   atol=1e-12)
        np.testing.assert_allclose(ad(V1) @ V2, -ad(V2) @ V1, atol=1e-14)
        # The Lie bracket: [ad_𝒱1 𝒱2] = [𝒱1][𝒱2] − [𝒱2][𝒱1].
        np.testing.assert_allclose(_hat(ad(V1) @ V2), _hat(V1) @ _hat(V2) - _hat(V2) @ _hat(V1),
                                   atol=1e-13)


def test_rpy_is_fixed_axis_roll_pitch_yaw():
    rng = np.random.default_rng(9)
    e = np.eye(3)
    for _ in range(5):
        r, p, y = rng.uniform(-3, 3, 3)
        expect = expm(skew(e[2]) * y) @ expm(skew(e[1]) * p) @ expm(skew(e[0]) * r)
        np.testing.assert_allclose(rpy_to_matrix([r, p, y]), expect, atol=1e-14)
