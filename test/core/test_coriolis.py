# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The Coriolis matrix, the momentum terms and the tip Jacobian.

Oracles: Pinocchio's computeCoriolisMatrix and frame Jacobian (joints mapped by name; mimic joints
by C = Pᵀ C_pin P, which holds because both are the Christoffel C), our own c(q, v) and M(q), and
finite differences of M: Ṁ − 2C is skew-symmetric and C_ij = Σ_k Γ_ijk v_k with the Christoffel
symbols Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i). Errors are relative (rel_err).
"""
from invdyn_ros import ModelParameters, RobotModel, StateError
import numpy as np
from pin_oracle import assert_close, BUNDLED, PinOracle, random_states, urdf_text
import pytest

TOL = 1e-9
FD_STEP = 1e-6
FD_TOL = 1e-7  # central differences: O(h²) truncation, O(eps/h) rounding
N_BATCH = 40
GRAVITY = (0.0, 4.9, -8.5)
TIPS = {'arm7': 'tool0', 'ur6': 'tool0', 'iiwa7': 'tool0', 'hand': 'f1_tip',
        'dual_arm': 'left_tool0'}
CASES = [(name, None, TIPS.get(name)) for name in BUNDLED] + [
    ('arm7', 'link3', 'hand'), ('hand', 'palm', 'thumb_tip'),
    ('dual_arm', 'chest', 'right_finger_b'), ('iiwa7', None, 'iiwa_flange')]


@pytest.fixture(params=CASES, ids=lambda c: f'{c[0]}:{c[1] or "root"}:{c[2] or "-"}')
def case(request):
    """Return (model, oracle, xml, tip) for one robot, sub-model and tip."""
    name, base, tip = request.param
    xml = urdf_text(name)
    model = RobotModel.from_urdf_string(xml, base_link=base, tip_link=tip, gravity=GRAVITY)
    return model, PinOracle(xml, model.joint_names, GRAVITY, base), xml, tip


def _mass_fd(model, q, dq):
    """Return the directional derivative of M along dq by central differences."""
    return (model.mass_matrix(q + FD_STEP * dq) - model.mass_matrix(q - FD_STEP * dq)) \
        / (2 * FD_STEP)


def test_coriolis_matrix_against_pinocchio(case):
    model, oracle, xml, _ = case
    rng = np.random.default_rng(1)
    for _ in range(4):
        q, v, _ = random_states(rng, xml, model.joint_names)
        assert_close(model.coriolis_matrix(q, v), oracle.coriolis_matrix(q, v), TOL, 'C')
    q, v, _ = random_states(rng, xml, model.joint_names, N_BATCH)
    assert_close(model.coriolis_matrix(q, v), oracle.coriolis_matrix(q, v), TOL, 'C batch',
                 batch=True)


def test_c_times_v_is_the_coriolis_torque(case):
    model, _, xml, _ = case
    q, v, _ = random_states(np.random.default_rng(2), xml, model.joint_names, N_BATCH)
    Cv = np.einsum('nij,nj->ni', model.coriolis_matrix(q, v), v)
    assert_close(Cv, model.coriolis_torques(q, v), TOL, 'C v = c', batch=True)


def test_mdot_minus_2c_is_skew_symmetric(case):
    model, _, xml, _ = case
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v, _ = random_states(rng, xml, model.joint_names)
        N = _mass_fd(model, q, v) - 2.0 * model.coriolis_matrix(q, v)
        scale = max(1.0, np.linalg.norm(N))
        assert np.linalg.norm(N + N.T) / scale < FD_TOL, 'Ṁ − 2C is not skew-symmetric'
        # and Ṁ = C + Cᵀ, the identity the momentum observer rests on
        C = model.coriolis_matrix(q, v)
        assert_close(C + C.T, _mass_fd(model, q, v), FD_TOL, 'Ṁ = C + Cᵀ')


@pytest.mark.parametrize('robot', ['arm7', 'hand'])
def test_coriolis_matrix_is_the_christoffel_one(robot):
    """C(q, e_k) holds Γ_·,·,k; they equal ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) of M itself."""
    xml = urdf_text(robot)
    model = RobotModel.from_urdf_string(xml)
    n = model.nq
    q, _, _ = random_states(np.random.default_rng(4), xml, model.joint_names)
    eye = np.eye(n)
    dM = np.stack([_mass_fd(model, q, eye[k]) for k in range(n)])     # dM[k] = ∂M/∂q_k
    gamma = np.stack([model.coriolis_matrix(q, eye[k]) for k in range(n)], axis=-1)
    ref = 0.5 * (np.transpose(dM, (1, 2, 0)) + np.transpose(dM, (1, 0, 2))
                 - np.transpose(dM, (0, 1, 2)))
    assert_close(gamma, ref, FD_TOL, 'Christoffel symbols')
    # C is linear in v
    v = np.random.default_rng(5).normal(size=n)
    assert_close(model.coriolis_matrix(q, v), gamma @ v, 1e-12, 'C(q, v) = Γ v')


def test_batch_equals_single(case):
    model, _, xml, tip = case
    q, v, _ = random_states(np.random.default_rng(6), xml, model.joint_names, 9)
    C = model.coriolis_matrix(q, v)
    p, beta = model.momentum_terms(q, v)
    J = model.tip_jacobian(q) if tip else None
    for i in range(len(q)):
        np.testing.assert_array_equal(model.coriolis_matrix(q[i], v[i]), C[i])
        p1, b1 = model.momentum_terms(q[i], v[i])
        np.testing.assert_allclose(p1, p[i], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(b1, beta[i], rtol=1e-14, atol=1e-13)
        if tip:
            np.testing.assert_array_equal(model.tip_jacobian(q[i]), J[i])


def test_momentum_terms_are_mv_and_g_minus_ctv(case):
    model, _, xml, _ = case
    q, v, _ = random_states(np.random.default_rng(7), xml, model.joint_names, N_BATCH)
    p, beta = model.momentum_terms(q, v)
    assert_close(p, np.einsum('nij,nj->ni', model.mass_matrix(q), v), TOL, 'p = M v', True)
    ctv = np.einsum('nji,nj->ni', model.coriolis_matrix(q, v), v)
    assert_close(beta, model.gravity_torques(q) - ctv, TOL, 'β = g − Cᵀv', True)


def test_momentum_terms_with_friction_and_armature():
    xml = urdf_text('ur6')
    base = RobotModel.from_urdf_string(xml)
    rng = np.random.default_rng(8)
    joints = {name: {'armature': float(rng.uniform(0.1, 0.5)),
                     'friction': {'coulomb': float(rng.uniform(0.5, 2.0)),
                                  'viscous': float(rng.uniform(0.1, 1.0)), 'offset': 0.1,
                                  'velocity_scale': 0.05}}
              for name in base.joint_names}
    model = base.with_parameters(ModelParameters.from_dict(
        {'invdyn_model_parameters': 1, 'robot': base.robot_name, 'joints': joints}, 'test'))
    q, v, _ = random_states(rng, xml, base.joint_names, N_BATCH)
    p, beta = model.momentum_terms(q, v)
    p0, beta0 = base.momentum_terms(q, v)
    assert_close(p, p0 + model.armature * v, TOL, 'p with armature', True)
    assert_close(beta, beta0 + model.friction_torques(v), TOL, 'β with friction', True)
    assert_close(p, np.einsum('nij,nj->ni', model.mass_matrix(q), v), TOL, 'p = M v', True)
    # armature is constant: C is the rigid-body one
    np.testing.assert_array_equal(model.coriolis_matrix(q, v), base.coriolis_matrix(q, v))


def test_tip_jacobian_against_pinocchio_and_the_tip_wrench(case):
    model, oracle, xml, tip = case
    if tip is None:
        pytest.skip('no tip')
    rng = np.random.default_rng(9)
    q, _, _ = random_states(rng, xml, model.joint_names, 12)
    J = model.tip_jacobian(q)
    assert_close(J, oracle.tip_jacobian(q, tip), TOL, 'J_b', batch=True)
    # inverse dynamics' tip term is J_bᵀ F_tip
    w = rng.normal(size=(12, 6))
    zero = np.zeros_like(q)
    tau_w = model.inverse_dynamics(q, zero, zero, tip_wrench=w) - model.gravity_torques(q)
    assert_close(np.einsum('nji,nj->ni', J, w), tau_w, TOL, 'J_bᵀ F', batch=True)


def test_tip_jacobian_maps_velocities_to_the_tip_twist():
    """(T⁻¹ Ṫ)^∨ of the tip pose by central differences along v is J_b v."""
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    q, v, _ = random_states(np.random.default_rng(10), xml, model.joint_names)
    T = model.frame_transform(q, 'tool0')
    dT = (model.frame_transform(q + FD_STEP * v, 'tool0')
          - model.frame_transform(q - FD_STEP * v, 'tool0')) / (2 * FD_STEP)
    X = np.linalg.inv(T) @ dT
    twist = np.array([X[2, 1], X[0, 2], X[1, 0], X[0, 3], X[1, 3], X[2, 3]])
    assert_close(model.tip_jacobian(q) @ v, twist, FD_TOL, 'J_b v')


def test_a_tip_fixed_to_the_base_has_a_zero_jacobian():
    model = RobotModel.from_urdf_string(urdf_text('arm7'), tip_link='link0')
    np.testing.assert_array_equal(model.tip_jacobian(np.ones(model.nq)), np.zeros((6, 7)))


def test_bad_input_is_named():
    model = RobotModel.from_urdf_string(urdf_text('arm7'))
    q = np.zeros(model.nq)
    bad = q.copy()
    bad[2] = np.nan
    with pytest.raises(StateError, match=r'coriolis_matrix: v contains NaN'):
        model.coriolis_matrix(q, bad)
    with pytest.raises(StateError, match=r'momentum_terms: q \(first at row 1\) contains NaN'):
        model.momentum_terms(np.stack([q, bad]), np.zeros((2, model.nq)))
    with pytest.raises(StateError, match=r'v has shape \(3,\)'):
        model.momentum_terms(q, np.zeros(3))
    with pytest.raises(StateError, match='no tip_link'):
        model.tip_jacobian(q)
    with pytest.raises(StateError, match=r'tip_jacobian: q contains NaN'):
        RobotModel.from_urdf_string(urdf_text('arm7'), tip_link='tool0').tip_jacobian(bad)


def test_observer_kernel_is_the_formula():
    """observer_step/observer_run against the formula written here on the momentum terms."""
    xml = urdf_text('ur6')
    base = RobotModel.from_urdf_string(xml)
    rng = np.random.default_rng(11)
    joints = {name: {'armature': 0.2, 'friction': {'coulomb': 1.0, 'viscous': 0.5,
                                                   'offset': 0.1, 'velocity_scale': 0.05}}
              for name in base.joint_names}
    model = base.with_parameters(ModelParameters.from_dict(
        {'invdyn_model_parameters': 1, 'robot': base.robot_name, 'joints': joints}, 'test'))
    N, n = 30, model.nq
    q, v, tau = random_states(rng, xml, base.joint_names, N)
    gain = rng.uniform(5.0, 50.0, n)
    steps = rng.uniform(1e-4, 3e-3, N)
    steps[[0, 10]] = 0.0     # (re)starts
    steps[[5, 6]] = -1.0     # skipped samples
    p, beta = model.momentum_terms(q, v)
    u = tau - beta
    ref = np.full((N, n), np.nan)
    r, used = np.zeros(n), 0
    memory = np.zeros((5, n))
    for k in range(N):
        if steps[k] < 0:
            ref[k] = ref[k - 1]
            continue
        if steps[k] > 0:
            d = (p[k] - p[used]) / steps[k] - 0.5 * (u[used] + u[k])
            a = np.exp(-gain * steps[k])
            r = a * r + (1 - a) * d
            ref[k] = r
        else:
            r = np.zeros(n)
        used = k
        out = model.observer_step(q[k], v[k], tau[k], steps[k], gain, memory)
        np.testing.assert_allclose(memory[:2], np.stack([p[k], u[k]]), rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(out, r, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(model.observer_run(q, v, tau, steps, gain), ref, rtol=1e-11,
                               atol=1e-11)
    bad = tau[0].copy()
    bad[1] = np.nan
    before = memory.copy()
    with pytest.raises(StateError, match='observer: tau_measured contains NaN'):
        model.observer_step(q[0], v[0], bad, 1e-3, gain, memory)
    np.testing.assert_array_equal(memory[:3], before[:3])
