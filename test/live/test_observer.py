# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The momentum observer on a simulated robot (test/support/simulate.py) with known external torques.

The oracle is r*, K/(s + K) of the true external torque, integrated by RK4 together with the
robot (and, for a step, its closed form T(1 − e^{−K(t − t_on)})). Stated error: |r − r*| ≤ 2e-3
N m at 1 kHz (the trapezoid rule's O(Δt²) on a robot tracking a 0.7 Hz sine with K = 40 1/s;
measured ~7e-4), 5e-3 N m with steps of 0.3..2 ms. The robots are simulated by the core's forward
dynamics and, independently, by Pinocchio's ABA (with its armature and the friction formula
written here).
"""
from dataclasses import asdict

from invdyn_ros import ModelParameters, RobotModel, StateError
from invdyn_ros.live.observer import (
    CollisionMonitor, crossings, DAMPING, exceeding, external_wrench, MomentumObserver, observe,
    SINGULAR_REGION,
)
import numpy as np
from pin_oracle import PinOracle, urdf_text
import pytest
from simulate import even_stamps, NS, simulate, uneven_stamps

K = 40.0
TOL = 2e-3
TOL_UNEVEN = 5e-3
ON = 0.2
STEP = np.array([0.0, 3.0, 0.0, -2.0, 0.0, 0.0, 1.0])
CONTACT = np.array([0.5, -0.3, 0.2, 10.0, -5.0, 8.0])   # (m [N m], f [N]) on the tip


@pytest.fixture(scope='module')
def arm():
    return RobotModel.from_urdf_string(urdf_text('arm7'), tip_link='tool0')


def _stream(model, run, gain=K, **kw):
    """Feed a run sample by sample; return r (N, n) with NaN where update answered None."""
    obs = MomentumObserver(model, gain, **kw)
    out = []
    for k in range(len(run.stamps_ns)):
        r = obs.update(run.stamps_ns[k], run.q[k], run.v[k], run.tau[k])
        out.append(np.full(model.nq, np.nan) if r is None else r)
    return np.array(out), obs


def _params(model, seed):
    rng = np.random.default_rng(seed)
    joints = {name: {'armature': float(rng.uniform(0.05, 0.3)),
                     'friction': {'coulomb': float(rng.uniform(0.5, 1.5)),
                                  'viscous': float(rng.uniform(0.2, 1.0)),
                                  'offset': float(rng.uniform(-0.2, 0.2)),
                                  'velocity_scale': 0.05}} for name in model.joint_names}
    return ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': model.robot_name,
                                      'joints': joints}, 'test')


def test_without_contact_the_estimate_stays_near_zero(arm):
    run = simulate(arm, even_stamps(0.6), K, on_after=10.0)
    r, _ = _stream(arm, run)
    assert np.isnan(r[0]).all() and not np.isnan(r[1:]).any()
    assert np.abs(run.v).max() > 0.1, 'the robot must move for this to mean anything'
    assert np.abs(r[1:]).max() < TOL


def test_a_joint_torque_step_is_followed_at_k_over_s_plus_k(arm):
    run = simulate(arm, even_stamps(0.6), K, joint_step=STEP, on_after=ON)
    r, _ = _stream(arm, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    t = run.t
    closed = np.where((t >= ON)[:, None], STEP * (1 - np.exp(-K * (t - ON)))[:, None], 0.0)
    np.testing.assert_allclose(r[1:], closed[1:], atol=TOL, rtol=0)
    assert np.abs(r[t >= ON + 10 / K] - STEP).max() < TOL   # settled to the step


def test_a_gain_per_joint(arm):
    gains = np.linspace(10.0, 80.0, arm.nq)
    run = simulate(arm, even_stamps(0.6), gains, joint_step=np.ones(arm.nq), on_after=ON)
    r, _ = _stream(arm, run, gain=gains)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    k = np.searchsorted(run.t, ON + 0.03)
    expect = 1 - np.exp(-gains * (run.t[k] - ON))
    np.testing.assert_allclose(r[k], expect, atol=TOL)
    assert r[k, 0] < 0.3 < 0.9 < r[k, -1], 'each joint has its own time constant'


def test_a_contact_wrench_at_the_tip(arm):
    run = simulate(arm, even_stamps(0.6), K, contact=CONTACT, on_after=ON)
    r, _ = _stream(arm, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    assert np.abs(r[1:][run.t[1:] < ON]).max() < TOL
    F = external_wrench(arm, run.q, r)
    assert np.isnan(F[0]).all()
    assert np.abs(F[1:][run.t[1:] < ON]).max() < 0.1, 'no contact, (almost) no wrench'


def test_the_tip_wrench_of_a_steady_contact(arm):
    """Held still (no sine), τ_ext = J_bᵀF is constant and F is recovered once r settles."""
    run = simulate(arm, even_stamps(1.0), K, contact=CONTACT, on_after=ON, amplitude=0.0)
    r, _ = _stream(arm, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    s_min = np.linalg.svd(arm.tip_jacobian(run.q[-1]), compute_uv=False).min()
    assert s_min > SINGULAR_REGION
    # Exact least squares there: ‖F − F_ext‖ ≤ ‖r − J_bᵀF_ext‖ / σ_min.
    miss = np.linalg.norm(r[-1] - run.tau_ext[-1])
    assert miss < TOL
    assert np.linalg.norm(external_wrench(arm, run.q[-1], r[-1]) - CONTACT) \
        <= miss / s_min + 1e-9
    k = np.searchsorted(run.t, ON + np.log(2) / K)   # about half way up
    rise = 1 - np.exp(-K * (run.t[k] - ON))
    np.testing.assert_allclose(external_wrench(arm, run.q[k], r[k]), rise * CONTACT, atol=0.05)


@pytest.mark.skipif(int(__import__('pinocchio').__version__.split('.')[0]) < 3,
                    reason="Pinocchio 2's aba ignores model.armature (3.0 added it)")
def test_pinocchio_simulation_with_friction_and_armature():
    """ur6 simulated by pin.aba (model.armature; friction by its formula) against our observer."""
    xml = urdf_text('ur6')
    rigid = RobotModel.from_urdf_string(xml, tip_link='tool0')
    params = _params(rigid, 5)
    model = rigid.with_parameters(params)
    oracle = PinOracle(xml, rigid.joint_names)
    oracle.set_armature(model.armature)

    def friction(v):
        out = np.zeros_like(v)
        for j, name in enumerate(rigid.joint_names):
            f = params.joints[name].friction
            out[j] = f.coulomb * np.tanh(v[j] / f.velocity_scale) + f.viscous * v[j] + f.offset
        return out

    def fd(q, v, tau, w):
        return oracle.forward_dynamics(q, v, tau - friction(v), 'tool0', w)

    run = simulate(model, even_stamps(0.6), K, fd=fd, contact=CONTACT, on_after=ON)
    r, _ = _stream(model, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    # Without the joint terms the observer takes friction for contact.
    wrong, _ = _stream(rigid, run)
    assert np.abs(wrong[1:] - run.r_ideal[1:]).max() > 0.3


def test_core_simulation_with_friction_and_armature(arm):
    model = arm.with_parameters(_params(arm, 6))
    run = simulate(model, even_stamps(0.6), K, joint_step=STEP, on_after=ON)
    r, _ = _stream(model, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    no_armature = arm.with_parameters(ModelParameters.from_dict({
        'invdyn_model_parameters': 1, 'robot': arm.robot_name,
        'joints': {n: {'friction': asdict(j.friction)} for n, j in
                   model.parameters.joints.items()}}, 'test'))
    wrong, _ = _stream(no_armature, run)
    assert np.abs(wrong[1:] - run.r_ideal[1:]).max() > 10 * TOL, 'armature must matter'


def test_uneven_stamps(arm):
    run = simulate(arm, uneven_stamps(0.6, 0.3e-3, 2e-3, seed=2), K, joint_step=STEP,
                   on_after=ON)
    assert np.ptp(np.diff(run.stamps_ns)) > 1_000_000
    r, _ = _stream(arm, run)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL_UNEVEN, rtol=0)


def test_a_gap_restarts_the_observer(arm):
    run = simulate(arm, even_stamps(0.7), K, joint_step=STEP, on_after=ON)
    t = run.t
    keep = (t < 0.35) | (t >= 0.5)
    gap = run.select(keep)
    r, obs = _stream(arm, gap, reset_after=0.1)
    first = np.searchsorted(gap.t, 0.5 - 1e-9)
    assert np.isnan(r[first]).all() and not np.isnan(r[first + 1:]).any()
    assert obs.restarts == 1
    since = gap.t[first:] - gap.t[first]
    restarted = STEP * (1 - np.exp(-K * since))[:, None]
    np.testing.assert_allclose(r[first + 1:], restarted[1:], atol=TOL)
    # A longer timeout bridges the gap with one 0.15 s trapezoid step: r jumps by ~1 N m (what
    # the restart avoids) and the error then decays like e^{−Kt}.
    r_long, obs_long = _stream(arm, gap, reset_after=0.2)
    assert obs_long.restarts == 0
    assert np.abs(r_long[first] - STEP).max() > 0.1
    settled = gap.t >= gap.t[first] + 10 / K
    np.testing.assert_allclose(r_long[settled], np.broadcast_to(STEP, r_long[settled].shape),
                               atol=TOL)


def test_repeated_and_backward_stamps(arm):
    run = simulate(arm, even_stamps(0.05), K)
    obs = MomentumObserver(arm, K)
    for k in range(10):
        r = obs.update(run.stamps_ns[k], run.q[k], run.v[k], run.tau[k])
    again = obs.update(run.stamps_ns[9], run.q[5], run.v[5], run.tau[5])
    np.testing.assert_array_equal(again, r)
    assert obs.update(run.stamps_ns[3], run.q[3], run.v[3], run.tau[3]) is None
    assert obs.restarts == 1 and obs.estimate is None
    obs.reset()
    assert obs.update(run.stamps_ns[20], run.q[20], run.v[20], run.tau[20]) is None
    assert obs.restarts == 1, 'an explicit reset is not a restart'


def test_batch_observe_equals_the_streaming_observer(arm):
    run = simulate(arm, uneven_stamps(0.5, 0.3e-3, 2e-3, seed=3), K, joint_step=STEP,
                   on_after=ON)
    idx = np.arange(len(run.stamps_ns))
    idx = np.concatenate((idx[:50], [49, 49], idx[50:120], idx[200:]))  # repeats and a gap
    sub = run.select(idx)
    sub.tau[50] += 1.0    # a repeated stamp with other values is skipped by both
    gains = np.linspace(20, 60, arm.nq)
    r_stream, _ = _stream(arm, sub, gain=gains, reset_after=0.05)
    r_batch = observe(arm, sub.stamps_ns, sub.q, sub.v, sub.tau, gains, reset_after=0.05)
    assert np.isnan(r_batch).all(axis=1).sum() == 2
    np.testing.assert_array_equal(np.isnan(r_batch), np.isnan(r_stream))
    np.testing.assert_allclose(r_batch, r_stream, rtol=0, atol=1e-12)


def test_collision_is_flagged_when_the_first_order_response_says(arm):
    thr = np.zeros(arm.nq)
    thr[1], thr[3] = 2.0, 1.5   # joint 6's step (1 N m) has no threshold: never flagged
    run = simulate(arm, even_stamps(0.6), K, joint_step=STEP, on_after=ON)
    r, _ = _stream(arm, run)
    found = crossings(run.stamps_ns, r, thr)
    assert sorted(c.joint for c in found) == [1, 3]
    for c in found:
        predicted = ON - np.log(1 - thr[c.joint] / abs(STEP[c.joint])) / K
        t_flag = (c.stamp_ns - run.stamps_ns[0]) / NS
        assert predicted - 1e-4 <= t_flag <= predicted + 1e-3 + 1e-4
        assert abs(c.value) > thr[c.joint]
    # the streaming monitor agrees, and holds the collision while |r| stays up
    monitor = CollisionMonitor(arm.joint_names, thr)
    onsets = [c for k in range(len(r))
              for c in monitor.update(run.stamps_ns[k], None if np.isnan(r[k]).any() else r[k])]
    assert onsets == found
    assert monitor.active_joints() == (arm.joint_names[1], arm.joint_names[3])
    assert list(monitor.counts) == [0, 1, 0, 1, 0, 0, 0] and monitor.last == found[-1]


def test_noise_below_the_threshold_is_never_flagged(arm):
    run = simulate(arm, even_stamps(1.5), K, noise=0.3, seed=4, on_after=10.0)
    r, _ = _stream(arm, run)
    assert np.nanstd(r) > 0.01, 'the noise must show in r'
    assert crossings(run.stamps_ns, r, 0.5) == []
    step = simulate(arm, even_stamps(0.5), K, joint_step=np.full(arm.nq, 1.0), noise=0.3,
                    seed=4, on_after=ON)
    r, _ = _stream(arm, step)
    assert {c.joint for c in crossings(step.stamps_ns, r, 0.5)} == set(range(arm.nq))


def test_exceeding_hysteresis_and_off():
    thr = np.array([1.0, 0.0, 2.0])
    r = np.array([1.5, 100.0, -2.5])
    assert exceeding(r, thr).tolist() == [True, False, True]
    assert exceeding(np.array([0.9, 0, -1.7]), thr, np.array([True, False, True])).tolist() \
        == [True, False, True]
    assert exceeding(np.array([0.7, 0, -1.5]), thr, np.array([True, False, True])).tolist() \
        == [False, False, False]
    assert exceeding(np.array([np.nan] * 3), thr).tolist() == [False] * 3
    assert exceeding(np.stack([r, -r]), thr).shape == (2, 3)


def _dls_reference(J, r):
    """Return the damped least squares by numpy's SVD: Σ σ/(σ² + λ_i²) u_i v_iᵀ r."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    lam2 = np.where(s >= SINGULAR_REGION, 0.0,
                    (1 - (s / SINGULAR_REGION) ** 2) * DAMPING ** 2)
    return U @ (s / (s * s + lam2) * (Vt @ r))


def test_external_wrench_is_least_squares_away_from_singularities(arm):
    rng = np.random.default_rng(7)
    q = rng.uniform(-1, 1, (20, arm.nq))
    regular = np.linalg.svd(arm.tip_jacobian(q), compute_uv=False).min(axis=1) > SINGULAR_REGION
    q = q[regular]
    assert len(q) >= 10
    r = rng.normal(size=q.shape)
    F = external_wrench(arm, q, r)
    for k in range(len(q)):
        J = arm.tip_jacobian(q[k])
        lsq = np.linalg.lstsq(J.T, r[k], rcond=None)[0]
        np.testing.assert_allclose(F[k], lsq, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(external_wrench(arm, q[k], r[k]), F[k], rtol=1e-13,
                                   atol=1e-13)
    # with 4 joints (a sub-model) the joints feel 4 directions: the minimum-norm wrench
    short = RobotModel.from_urdf_string(urdf_text('arm7'), base_link='link3', tip_link='tool0')
    q4, r4 = np.full(4, 0.4), rng.normal(size=4)
    np.testing.assert_allclose(external_wrench(short, q4, r4),
                               np.linalg.lstsq(short.tip_jacobian(q4).T, r4, rcond=None)[0],
                               rtol=1e-9, atol=1e-10)


def test_external_wrench_is_damped_near_a_singularity():
    ur6 = RobotModel.from_urdf_string(urdf_text('ur6'), tip_link='tool0')
    rng = np.random.default_rng(8)
    for wrist in (0.0, 0.005, 0.015):     # wrist_2 = 0 aligns the wrist axes
        q = np.array([0.3, -1.0, 1.2, -0.5, wrist, 0.2])
        J = ur6.tip_jacobian(q)
        assert np.linalg.svd(J, compute_uv=False).min() < SINGULAR_REGION
        r = rng.normal(size=6)
        F = external_wrench(ur6, q, r)
        np.testing.assert_allclose(F, _dls_reference(J, r), rtol=1e-8, atol=1e-9)
        assert np.linalg.norm(F) <= np.linalg.norm(r) / SINGULAR_REGION
        if wrist:   # along the weakest direction the pseudo-inverse blows up, DLS does not
            weak = np.linalg.svd(J)[2][-1]
            F_weak = external_wrench(ur6, q, weak)
            assert np.linalg.norm(F_weak) <= 1 / SINGULAR_REGION
            assert np.linalg.norm(np.linalg.pinv(J.T) @ weak) > 3 * np.linalg.norm(F_weak)


def test_external_wrench_rows_of_a_starting_observer_are_nan(arm):
    q = np.zeros((3, arm.nq))
    r = np.ones((3, arm.nq))
    r[0] = np.nan
    F = external_wrench(arm, q, r)
    assert np.isnan(F[0]).all() and np.isfinite(F[1:]).all()
    with pytest.raises(StateError, match=r'tau has shape \(3, 5\)'):
        external_wrench(arm, q, np.ones((3, 5)))
    with pytest.raises(StateError, match='must be > 0'):
        external_wrench(arm, q[0], r[1], damping=0.0)


def test_bad_arguments_are_named(arm):
    with pytest.raises(StateError, match=r'gain\[2\] = 0.0'):
        MomentumObserver(arm, [1, 1, 0, 1, 1, 1, 1])
    with pytest.raises(StateError, match='one number or 7'):
        MomentumObserver(arm, [1, 2])
    with pytest.raises(StateError, match='reset_after must be > 0'):
        MomentumObserver(arm, 10.0, reset_after=0)
    obs = MomentumObserver(arm, 10.0)
    q = np.zeros(arm.nq)
    with pytest.raises(StateError, match=r'tau_measured has shape \(6,\)'):
        obs.update(0, q, q, np.zeros(6))
    with pytest.raises(StateError, match='tau_measured contains NaN'):
        obs.update(0, q, q, np.full(7, np.nan))
    with pytest.raises(StateError, match='observer: v contains NaN'):
        obs.update(0, q, np.full(7, np.nan), q)
    assert obs.update(0, q, q, q) is None, 'a refused sample leaves the observer as it was'
    with pytest.raises(StateError, match='integer nanoseconds'):
        observe(arm, np.zeros(3), np.zeros((3, 7)), np.zeros((3, 7)), np.zeros((3, 7)), 1.0)
    with pytest.raises(StateError, match=r'observer: tau \(first at row 1\) contains NaN'):
        bad = np.zeros((3, 7))
        bad[1, 2] = np.inf
        observe(arm, np.arange(3), np.zeros((3, 7)), np.zeros((3, 7)), bad, 1.0)
    with pytest.raises(StateError, match=r'collision_threshold\[0\] = -1.0'):
        CollisionMonitor(arm.joint_names, [-1.0] + [0.0] * 6)
