# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Numerical identities of rigid-body dynamics, checked on the bundled robots (no oracle).

Each identity relates different methods (or one method at different states), so a wrong term
in any of them shows. Finite differences use central steps; the tolerances are set by their
truncation error, not by taste. Units SI; twists/wrenches (angular, linear); the tip wrench is
the wrench the tip exerts on the environment, in the tip_link frame.
"""
from invdyn_ros import RobotModel
from invdyn_ros.core.model import BATCH_KERNEL_MIN
import numpy as np
from pin_oracle import BUNDLED, random_states, urdf_text
import pytest

GRAVITY = (0.3, 4.9, -8.5)
TIPS = {'arm7': 'tool0', 'ur6': 'tool0', 'iiwa7': 'tool0', 'hand': 'thumb_tip',
        'dual_arm': 'right_tool0'}
# A link on the way from the base to each tip.
MIDDLE = {'arm7': 'link4', 'ur6': 'forearm_link', 'iiwa7': 'iiwa_link_4', 'hand': 'thumb_base',
          'dual_arm': 'right_upper_arm'}
N = 20
N_WRENCH = BATCH_KERNEL_MIN + 3  # a batch this large runs the blocked SIMD kernel


@pytest.fixture(params=BUNDLED)
def robot(request):
    """Return (model, xml) for a bundled robot, with a tip where one is known."""
    xml = urdf_text(request.param)
    model = RobotModel.from_urdf_string(xml, tip_link=TIPS.get(request.param), gravity=GRAVITY)
    return model, xml


def _states(robot, seed, size=None):
    model, xml = robot
    return random_states(np.random.default_rng(seed), xml, model.joint_names, size)


def _close(x, y, tol, what=''):
    err = np.linalg.norm(np.asarray(x) - np.asarray(y)) / max(1.0, np.linalg.norm(y))
    assert err <= tol, f'{what}: relative error {err:.3e} > {tol:g}\n{x}\n{y}'


def _twist_columns(model, q, link, h=1e-5):
    """Body Jacobian of ``link`` by central differences: columns (ω, v) of (T⁻¹ dT/dq_i)∨."""
    T_inv = np.linalg.inv(model.frame_transform(q, link))
    cols = []
    for i in range(model.nq):
        dq = np.zeros(model.nq)
        dq[i] = h
        dT = (model.frame_transform(q + dq, link) - model.frame_transform(q - dq, link)) / (2 * h)
        S = T_inv @ dT
        W = 0.5 * (S[:3, :3] - S[:3, :3].T)
        cols.append(np.concatenate([[W[2, 1], W[0, 2], W[1, 0]], S[:3, 3]]))
    return np.array(cols).T


def test_mass_matrix_symmetric_positive_definite(robot):
    model, _ = robot
    q, _, _ = _states(robot, 1, N)
    for M in model.mass_matrix(q):
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_acceleration_enters_through_mass_matrix(robot):
    """τ(q, v, a) − τ(q, v, 0) = M(q) a."""
    model, _ = robot
    q, v, a = _states(robot, 2, N)
    diff = model.inverse_dynamics(q, v, a) - model.inverse_dynamics(q, v, 0 * a)
    expect = np.einsum('nij,nj->ni', model.mass_matrix(q), a)
    for k in range(N):
        _close(diff[k], expect[k], 1e-10, f'sample {k}')


def test_forward_inverts_inverse(robot):
    """forward_dynamics(q, v, inverse_dynamics(q, v, a)) = a, with and without a tip wrench."""
    model, _ = robot
    q, v, a = _states(robot, 3, N)
    for k in range(N):
        _close(model.forward_dynamics(q[k], v[k], model.inverse_dynamics(q[k], v[k], a[k])),
               a[k], 1e-9, f'sample {k}')
    if model.tip_link is not None:
        w = np.random.default_rng(4).normal(0.0, 5.0, (N, 6))
        tau = model.inverse_dynamics(q, v, a, tip_wrench=w)
        back = model.forward_dynamics(q, v, tau, tip_wrench=w)
        for k in range(N):
            _close(back[k], a[k], 1e-9, f'sample {k} with wrench')


def test_batch_equals_loop(robot):
    model, _ = robot
    q, v, a = _states(robot, 5, N)
    w = np.random.default_rng(6).normal(0.0, 5.0, (N, 6)) if model.tip_link else None
    kw = {} if w is None else {'tip_wrench': w}
    tau = model.inverse_dynamics(q, v, a, **kw)
    g, c, M = model.gravity_torques(q), model.coriolis_torques(q, v), model.mass_matrix(q)
    acc = model.forward_dynamics(q, v, a, **kw)
    for k in range(N):
        kk = {} if w is None else {'tip_wrench': w[k]}
        np.testing.assert_allclose(tau[k], model.inverse_dynamics(q[k], v[k], a[k], **kk),
                                   rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(g[k], model.gravity_torques(q[k]), rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(c[k], model.coriolis_torques(q[k], v[k]), rtol=1e-13,
                                   atol=1e-12)
        np.testing.assert_allclose(M[k], model.mass_matrix(q[k]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(acc[k], model.forward_dynamics(q[k], v[k], a[k], **kk),
                                   rtol=1e-10, atol=1e-10)


def test_gravity_and_coriolis_split_of_rnea(robot):
    """g(q) = τ(q, 0, 0); τ(q, v, 0) = c + g; c(q, v) is even and quadratic in v."""
    model, _ = robot
    q, v, _ = _states(robot, 7, N)
    zero = np.zeros_like(q)
    np.testing.assert_allclose(model.gravity_torques(q), model.inverse_dynamics(q, zero, zero),
                               rtol=1e-12, atol=1e-12)
    c = model.coriolis_torques(q, v)
    np.testing.assert_allclose(c + model.gravity_torques(q),
                               model.inverse_dynamics(q, v, zero), rtol=1e-12, atol=1e-11)
    np.testing.assert_allclose(model.coriolis_torques(q, -v), c, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.coriolis_torques(q, 2.5 * v), 6.25 * c, rtol=1e-12,
                               atol=1e-11)
    assert np.abs(c).max() > 1e-6  # the velocity terms exist on these robots


def test_gravity_scales_with_the_gravity_vector(robot):
    """
    g(q) is linear in the gravity vector: g[g1 + g2] = g[g1] + g[g2], g[0] = 0.

    This does not pin gravity's sign: a model that used −g everywhere is linear too. Only
    Pinocchio (test_pinocchio) and the closed forms (test_seed_examples) pin the sign.
    """
    model, xml = robot
    q, _, _ = _states(robot, 8, N)
    g1 = RobotModel.from_urdf_string(xml, gravity=(0.0, 0.0, -9.81)).gravity_torques(q)
    g2 = RobotModel.from_urdf_string(xml, gravity=(0.3, 4.9, 1.31)).gravity_torques(q)
    np.testing.assert_allclose(g1 + g2, model.gravity_torques(q), rtol=1e-12, atol=1e-11)
    g0 = RobotModel.from_urdf_string(xml, gravity=(0.0, 0.0, 0.0)).gravity_torques(q)
    np.testing.assert_array_equal(g0, 0.0)


def test_gravity_is_a_gradient(robot):
    """
    Gravity g = ∂P/∂q for a potential P, so its Jacobian ∂g/∂q is symmetric.

    This does not pin gravity's sign: −g is the gradient of −P, just as symmetric. Only
    Pinocchio (test_pinocchio) and the closed forms (test_seed_examples) pin the sign.
    """
    model, _ = robot
    h = 1e-5
    for seed in (9, 10):
        q, _, _ = _states(robot, seed)
        J = np.empty((model.nq, model.nq))
        for j in range(model.nq):
            dq = np.zeros(model.nq)
            dq[j] = h
            J[:, j] = (model.gravity_torques(q + dq) - model.gravity_torques(q - dq)) / (2 * h)
        np.testing.assert_allclose(J, J.T, rtol=0, atol=1e-6 * max(1.0, np.abs(J).max()))


def test_tip_wrench_is_body_jacobian_transpose(robot):
    """
    τ(F) − τ(0) = J_bᵀ F over many states, one at a time and as one (SIMD kernel) batch.

    J_b comes from central differences of frame_transform(tip), i.e. the forward-kinematics
    kernel: nothing of the RNEA's wrench path. It catches what FD∘ID = id cannot (there a wrong
    wrench term cancels). v and a are random: the difference must not depend on them. The
    differences err by ~h² ≈ 1e-10 relative, so 1e-7.
    """
    model, _ = robot
    if model.tip_link is None:
        pytest.skip('no tip link for this robot')
    q, v, a = _states(robot, 12, N_WRENCH)
    w = np.random.default_rng(11).normal(0.0, 5.0, (N_WRENCH, 6))
    J = np.array([_twist_columns(model, qk, model.tip_link) for qk in q])  # (N, 6, n)
    assert np.abs(J).max(axis=(1, 2)).min() > 1e-3
    expect = np.einsum('kij,ki->kj', J, w)
    batch = model.inverse_dynamics(q, v, a, tip_wrench=w) - model.inverse_dynamics(q, v, a)
    for k in range(N_WRENCH):
        one = (model.inverse_dynamics(q[k], v[k], a[k], tip_wrench=w[k])
               - model.inverse_dynamics(q[k], v[k], a[k]))
        _close(one, expect[k], 1e-7, f'state {k}')
        _close(batch[k], expect[k], 1e-7, f'batch state {k}')


def test_wrench_to_tip_does_the_same_work(robot):
    """
    A wrench moved from another link to the tip does the same work on the joints above it.

    For a joint upstream of ``link`` the link and the tip move rigidly together, so its torque
    is (J_b,linkᵀ F_link)_i; joints between link and tip also carry the (moved) tip wrench.
    """
    model, _ = robot
    if model.tip_link is None:
        pytest.skip('no tip link for this robot')
    q, v, a = _states(robot, 15)
    link = MIDDLE[model.robot_name]
    w = np.random.default_rng(16).normal(0.0, 3.0, 6)
    w_tip = model.wrench_to_tip(q, w, link)
    J_link = _twist_columns(model, q, link)
    diff = model.inverse_dynamics(q, v, a, tip_wrench=w_tip) - model.inverse_dynamics(q, v, a)
    upstream = np.abs(J_link).max(axis=0) > 1e-9
    assert upstream.any() and not upstream.all()
    _close(diff[upstream], (J_link.T @ w)[upstream], 1e-7)
    # Same physical wrench: the force is only rotated, the moment gains p × f.
    T_tip_link = np.linalg.inv(model.frame_transform(q, model.tip_link)) @ \
        model.frame_transform(q, link)
    R, p = T_tip_link[:3, :3], T_tip_link[:3, 3]
    f = R @ w[3:]
    _close(w_tip, np.concatenate([R @ w[:3] + np.cross(p, f), f]), 1e-12)


def test_coriolis_from_christoffel_symbols(robot):
    """c(q, v) = Ṁ v − ½ ∂(vᵀ M v)/∂q, with Ṁ = dM/dt along v (finite differences)."""
    model, _ = robot
    h = 1e-5
    for seed in (17, 18):
        q, v, _ = _states(robot, seed)
        M_dot = (model.mass_matrix(q + h * v) - model.mass_matrix(q - h * v)) / (2 * h)
        grad = np.empty(model.nq)
        for i in range(model.nq):
            dq = np.zeros(model.nq)
            dq[i] = h
            grad[i] = v @ (model.mass_matrix(q + dq) - model.mass_matrix(q - dq)) @ v / (2 * h)
        c = model.coriolis_torques(q, v)
        _close(c, M_dot @ v - 0.5 * grad, 1e-6, f'seed {seed}')
        # The classic passivity identity vᵀ(Ṁ − 2C)v = 0, i.e. vᵀc = ½ vᵀ Ṁ v.
        assert abs(v @ c - 0.5 * v @ M_dot @ v) <= 1e-6 * max(1.0, abs(v @ c))


def test_kinetic_energy_conserved_under_gravity_compensation():
    """
    With τ = g(q) the arm coasts: ½ vᵀ M v stays constant along an RK4 trajectory.

    This does not pin gravity's sign: τ = g(q) cancels the model's own gravity whatever its
    sign. Only Pinocchio (test_pinocchio) and the closed forms (test_seed_examples) pin it.
    """
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml, gravity=GRAVITY)
    q, v, _ = random_states(np.random.default_rng(19), xml, model.joint_names)

    def f(x):
        qx, vx = x[:model.nq], x[model.nq:]
        return np.concatenate([vx, model.forward_dynamics(qx, vx, model.gravity_torques(qx))])

    def energy(x):
        qx, vx = x[:model.nq], x[model.nq:]
        return 0.5 * vx @ model.mass_matrix(qx) @ vx

    x, dt = np.concatenate([q, v]), 1e-3
    e0 = energy(x)
    for _ in range(300):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.linalg.norm(x[:model.nq] - q) > 0.1  # it really moved
    assert abs(energy(x) - e0) <= 1e-7 * e0


def test_continuous_and_revolute_joints_are_periodic():
    """τ is 2π-periodic in every joint angle of ur6 (continuous wrist_3 included)."""
    xml = urdf_text('ur6')
    model = RobotModel.from_urdf_string(xml, gravity=GRAVITY)
    q, v, a = random_states(np.random.default_rng(20), xml, model.joint_names)
    shift = 2 * np.pi * np.array([1, -1, 2, 0, 1, 3])
    _close(model.inverse_dynamics(q + shift, v, a), model.inverse_dynamics(q, v, a), 1e-12)
