# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Inertial parameters, pseudo-inertias and the consistent least squares of the identification.

Oracles: bodies made of point masses (π and J summed point by point), a change of frame done on
the points, and least-squares problems whose answers are known in closed form.
"""
from invdyn_ros.core import identification as ident
from invdyn_ros.core import inertial_params as ip
from invdyn_ros.core.spatial import rpy_to_matrix
import numpy as np
import pytest


def _cloud(rng, count=6):
    return rng.uniform(0.1, 1.0, count), rng.normal(0.0, 0.3, (count, 3))


def _pi_of_points(masses, points):
    h = masses @ points
    inertia = sum(m * (p @ p * np.eye(3) - np.outer(p, p)) for m, p in zip(masses, points))
    return np.array([masses.sum(), *h, inertia[0, 0], inertia[0, 1], inertia[1, 1],
                     inertia[0, 2], inertia[1, 2], inertia[2, 2]])


def test_parameters_and_pseudo_inertia_of_point_masses():
    rng = np.random.default_rng(0)
    masses, points = _cloud(rng)
    pi = _pi_of_points(masses, points)
    J = sum(m * np.outer(np.append(p, 1.0), np.append(p, 1.0)) for m, p in zip(masses, points))
    np.testing.assert_allclose(ip.pseudo_inertia(pi), J, atol=1e-14)
    m, c, I_com = ip.to_inertial(pi)
    np.testing.assert_allclose(ip.from_inertial(m, c, I_com), pi, atol=1e-14)
    np.testing.assert_allclose(c, masses @ points / masses.sum(), atol=1e-14)
    np.testing.assert_allclose(ip.from_spatial(ip.spatial(pi)), pi, atol=1e-15)


def test_change_of_frame_is_the_points_moved():
    rng = np.random.default_rng(1)
    masses, points = _cloud(rng)
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix([0.3, -1.1, 2.0])
    T[:3, 3] = [0.2, -0.4, 0.7]
    moved = points @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(ip.transform(T) @ _pi_of_points(masses, points),
                               _pi_of_points(masses, moved), atol=1e-13)


def test_log_det_divergence():
    rng = np.random.default_rng(2)
    J = ip.pseudo_inertia(_pi_of_points(*_cloud(rng)))
    Q = ip.pseudo_inertia(_pi_of_points(*_cloud(rng)))
    assert ip.log_det_divergence(J, J) == pytest.approx(0.0, abs=1e-12)
    d = ip.log_det_divergence(J, Q)
    assert d > 0.0
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix([1.0, 0.2, -0.3])
    T[:3, 3] = [1.0, 2.0, 3.0]
    # Frame and unit invariance: congruence by T, and scaling both.
    assert ip.log_det_divergence(T @ J @ T.T, T @ Q @ T.T) == pytest.approx(d, rel=1e-9)
    assert ip.log_det_divergence(7.0 * J, 7.0 * Q) == pytest.approx(d, rel=1e-9)
    assert ip.log_det_divergence(-J, Q) == float('inf')


def test_padded_prior_of_a_point_mass():
    pi = ip.from_inertial(2.0, [0.1, 0.0, 0.3], np.zeros((3, 3)))
    assert np.linalg.eigvalsh(ip.pseudo_inertia(pi))[0] < 1e-12
    padded = ip.padded_prior(pi)
    assert np.linalg.eigvalsh(ip.pseudo_inertia(padded))[0] > 0.0
    np.testing.assert_allclose(padded[1:4] / padded[0], [0.1, 0.0, 0.3], atol=1e-15)
    assert padded[0] == pytest.approx(2.0, rel=2e-3)
    solid = ip.from_inertial(2.0, [0.1, 0.0, 0.3], 0.01 * np.eye(3))
    assert np.array_equal(ip.padded_prior(solid), solid)


def test_independent_columns_and_condition_number():
    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(3, 50))
    A = np.column_stack([a, b, a + b, 2 * a, c, np.zeros(50)])
    assert ident.independent_columns(A) in ([0, 1, 4], [0, 2, 4], [1, 2, 4], [1, 3, 4],
                                            [2, 3, 4])
    B = rng.normal(size=(200, 4))
    scaled = B * np.array([1e-3, 1.0, 1e4, 5.0])
    assert ident.condition_number(scaled.T @ scaled) == pytest.approx(
        ident.condition_number(B.T @ B), rel=1e-9)
    Bn = B / np.linalg.norm(B, axis=0)
    s = np.linalg.svd(Bn, compute_uv=False)
    assert ident.condition_number(B.T @ B) == pytest.approx(s[0] / s[-1], rel=1e-9)


def _one_body_problem(prior_pi, bounded=(), extra=0):
    P = 10 + extra
    x0 = np.concatenate([prior_pi, np.full(extra, 1.0)])
    ridge = np.concatenate([np.zeros(10), np.full(extra, 1e-12)])
    return ident.Problem(blocks=[np.arange(10)], Q=[ip.pseudo_inertia(prior_pi)],
                         bounded=list(bounded), ridge=ridge, x_ref=np.zeros(P), x0=x0)


def test_least_squares_answer_when_it_is_consistent():
    """Rich exact data of a consistent body: the fit is that body, whatever the (tiny) γ."""
    rng = np.random.default_rng(4)
    truth = _pi_of_points(*_cloud(rng))
    prior = _pi_of_points(*_cloud(rng))
    A = rng.normal(size=(500, 10))
    normal = ident.Normal.of(A, A @ truth)
    x = ident.solve(normal, _one_body_problem(prior), gamma=1e-6)
    np.testing.assert_allclose(x, truth, rtol=1e-5, atol=1e-6)


def test_infeasible_least_squares_is_projected_to_a_consistent_body():
    """Data of a body with negative mass: the answer is still a body (J ≻ 0, m > 0)."""
    rng = np.random.default_rng(5)
    prior = _pi_of_points(*_cloud(rng))
    bad = prior.copy()
    bad[0] = -1.0
    A = rng.normal(size=(300, 10))
    normal = ident.Normal.of(A, A @ bad + 0.01 * rng.normal(size=300))
    x = ident.solve(normal, _one_body_problem(prior), gamma=1e-3)
    assert np.linalg.eigvalsh(ip.pseudo_inertia(x))[0] > 0.0
    assert x[0] > 0.0
    # And it is better, for the data, than the prior it started from.
    assert normal.sse(x) < normal.sse(prior)


def test_unseen_directions_stay_at_the_prior_and_bounds_hold():
    """Unseen columns keep the prior; a bounded unknown whose LS optimum is < 0 ends at ~0."""
    rng = np.random.default_rng(6)
    prior = _pi_of_points(*_cloud(rng))
    heavier = 1.3 * prior[0]  # the prior body with more mass at its origin: still a body
    A = np.zeros((400, 11))
    A[:, 0] = rng.normal(size=400)          # only the mass is seen
    A[:, 10] = rng.normal(size=400)         # and the bounded extra unknown
    b = A[:, 0] * heavier - 0.5 * A[:, 10]
    prob = _one_body_problem(prior, bounded=[10], extra=1)
    normal = ident.Normal.of(A, b)
    x = ident.solve(normal, prob, gamma=1e-4)
    # With the bound active (x_10 = 0) the mass is the 1-D least-squares answer.
    assert x[0] == pytest.approx(A[:, 0] @ b / (A[:, 0] @ A[:, 0]), rel=1e-5)
    assert 0.0 < x[10] < 1e-5
    share = ident.data_share(normal, prob, x, 1e-4)
    assert share[0] > 0.99
    assert np.all(share[1:10] < 1e-6)


def test_cross_validation_picks_the_prior_when_it_is_right():
    rng = np.random.default_rng(7)
    truth = _pi_of_points(*_cloud(rng))
    A = rng.normal(size=(200, 10))
    b = A @ truth + 0.5 * rng.normal(size=200)
    folds = [ident.Normal.of(A[k::5], b[k::5]) for k in range(5)]
    right = ident.choose_gamma(folds, _one_body_problem(truth))
    wrong = ident.choose_gamma(folds, _one_body_problem(_pi_of_points(*_cloud(rng))))
    assert right.chosen == max(ident.GAMMAS)
    assert wrong.chosen < right.chosen


def test_friction_features():
    v = np.array([[-1.0, 0.0, 0.02]])
    f = ident.friction_features(v, [0.01, 0.01, 0.02])
    np.testing.assert_allclose(f[0, :, 0], np.tanh([-100.0, 0.0, 1.0]))
    np.testing.assert_allclose(f[0, :, 1], v[0])
    np.testing.assert_allclose(f[0, :, 2], 1.0)
