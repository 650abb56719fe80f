# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The stacked closed form (𝒲, ℒ) against the recursive kernels on every bundled robot."""
from pathlib import Path

from invdyn_ros import RobotModel
from invdyn_ros.core import closed_form
import numpy as np
import pytest

URDFS = sorted((Path(__file__).resolve().parents[2] / 'urdf').glob('*.urdf'))


@pytest.fixture(params=URDFS, ids=lambda p: p.stem)
def model(request):
    plain = RobotModel.from_urdf_file(request.param)
    # The last modelled link is a leaf: a tip there exercises the tip-wrench block.
    return RobotModel.from_urdf_file(request.param, tip_link=plain.link_names[-1],
                                     gravity=(1.2, -3.4, -8.9))


def test_bundled_robots_exist():
    assert len(URDFS) >= 4


def test_closed_form_matches_rnea_and_crba(model):
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v, a = rng.uniform(-2.0, 2.0, size=(3, model.nq))
        w = rng.normal(size=6) * 20.0
        tau = model.inverse_dynamics(q, v, a, tip_wrench=w)
        ref = closed_form.inverse_dynamics(model, q, v, a, tip_wrench=w)
        assert np.allclose(tau, ref, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(ref).max()))
        M_ref = closed_form.mass_matrix(model, q)
        assert np.allclose(model.mass_matrix(q), M_ref, rtol=1e-10,
                           atol=1e-12 * max(1.0, np.abs(M_ref).max()))


def test_W_is_nilpotent_and_L_is_its_series(model):
    q = np.random.default_rng(3).uniform(-1.0, 1.0, model.nq)
    s = closed_form.stacked(model, q)
    nb = s.A.shape[1]
    series = np.eye(6 * nb)
    power = np.eye(6 * nb)
    for _ in range(nb - 1):
        power = power @ s.W
        series += power
    np.testing.assert_array_equal(np.linalg.matrix_power(s.W, nb), 0.0)
    np.testing.assert_allclose(s.L, series, rtol=1e-12, atol=1e-12)


def test_L_blocks_are_the_adjoints_between_bodies(model):
    """ℒ's block (i, j) is [Ad_T_ij] for every ancestor j of body i, zero otherwise."""
    q = np.random.default_rng(5).uniform(-1.0, 1.0, model.nq)
    s = closed_form.stacked(model, q)
    parent = model.bodies.parent
    for i in range(len(parent)):
        ancestors = set()
        j = parent[i]
        while j >= 0:
            ancestors.add(int(j))
            j = parent[j]
        for j in range(len(parent)):
            block = s.L[6 * i:6 * i + 6, 6 * j:6 * j + 6]
            if j not in ancestors and j != i:
                np.testing.assert_allclose(block, 0.0, rtol=0, atol=1e-12)
        if parent[i] >= 0:
            k = int(parent[i])
            # One step: the block is exactly 𝒲's block, and products chain along the tree.
            np.testing.assert_allclose(s.L[6 * i:6 * i + 6, 6 * k:6 * k + 6],
                                       s.W[6 * i:6 * i + 6, 6 * k:6 * k + 6], rtol=1e-12,
                                       atol=1e-12)
