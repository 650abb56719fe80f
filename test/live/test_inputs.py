# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The held inputs on the torque path, fed CDR bytes (no DDS): trajectories, partial states, gravity.

Oracles: global polynomials that each spline rule reproduces exactly (a line, a cubic, a quintic,
a linear acceleration) for the sampled values, Pinocchio for the torques.
"""
import math

from invdyn_ros import RobotModel
from invdyn_ros.errors import SettingsError
from invdyn_ros.live import cdr, inputs
from invdyn_ros.live.settings import validate
from invdyn_ros.live.trajectory import build, NS
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states, urdf_text
import pytest
from test_torque_path import ARM, config, header, js, Path, STORE, T, TIP

NAMES = [f'joint{i}' for i in range(1, 8)]
START = 50 * NS
"""The trajectories' header stamp [ns]."""


def poly(coeffs, t, d=0):
    """Return the d-th derivative of sum c_i t^i at t (coeffs (deg+1, m))."""
    c = np.asarray(coeffs, float)
    for _ in range(d):
        c = c[1:] * np.arange(1, len(c))[:, None]
    return sum(c[i] * t ** i for i in range(len(c))) if len(c) else np.zeros(c.shape[1])


def traj_msg(names, times, p=None, v=None, a=None, sec=50, nsec=0):
    """Return a JointTrajectory's CDR bytes with points at ``times`` [s]."""
    points = []
    for k, t in enumerate(times):
        sec_k = math.floor(t)
        points.append(T['trajectory_msgs/msg/JointTrajectoryPoint'](
            positions=np.zeros(0) if p is None else np.ascontiguousarray(p[k], float),
            velocities=np.zeros(0) if v is None else np.ascontiguousarray(v[k], float),
            accelerations=np.zeros(0) if a is None else np.ascontiguousarray(a[k], float),
            effort=np.zeros(0), time_from_start=T['builtin_interfaces/msg/Duration'](
                sec=sec_k, nanosec=int(round((t - sec_k) * NS)))))
    return bytes(STORE.serialize_cdr(T['trajectory_msgs/msg/JointTrajectory'](
        header=header(sec, nsec), joint_names=list(names), points=points),
        'trajectory_msgs/msg/JointTrajectory'))


def js_at(names, q, v, stamp_ns):
    """Return a JointState's bytes stamped ``stamp_ns``."""
    return bytes(STORE.serialize_cdr(T['sensor_msgs/msg/JointState'](
        header=header(stamp_ns // NS, stamp_ns % NS), name=list(names),
        position=np.asarray(q, float), velocity=np.asarray(v, float), effort=np.zeros(0)),
        'sensor_msgs/msg/JointState'))


RULES = {
    # rule: (degree of the global polynomial, fields given)
    'linear': (1, 'p'),
    'cubic': (3, 'pv'),
    'quintic': (5, 'pva'),
    'derivatives': (1, 'a'),  # accelerations only: a(t) linear
}


@pytest.mark.parametrize('rule', sorted(RULES))
def test_sampling_equals_the_closed_form(rule):
    deg, given = RULES[rule]
    rng = np.random.default_rng(len(rule))
    coeffs = rng.normal(0.0, 0.5, (deg + 1, 7))
    times = np.array([0.25, 0.5, 0.9, 1.3, 2.0])
    fields = {}
    if 'p' in given:
        fields['p'] = poly(coeffs, times[:, None])
    if 'v' in given:
        fields['v'] = poly(coeffs, times[:, None], 1)
    if 'a' in given:
        fields['a'] = poly(coeffs, times[:, None], 2) if 'p' in given else poly(
            coeffs, times[:, None])
    buf = traj_msg(NAMES, times, **fields)
    tr = cdr.joint_trajectory(buf)
    assert inputs.layout_refusal(tr) is None
    idx = np.arange(7)
    ti = inputs.read_trajectory(buf, tr, idx, idx, None, 7)
    assert not isinstance(ti, inputs.Rejection), ti
    assert ti.traj.rule == rule
    assert ti.has_state == (rule != 'derivatives')

    def sample(stamp):
        """Return what the compiled per-state sample gives: q, v, a (q, v None without a state)."""
        q, v, a = np.full(7, np.nan), np.full(7, np.nan), np.full(7, np.nan)
        got = inputs.sample_into(ti, int(stamp), 1.0, ti.has_state, a, np.zeros(7), q, v)
        assert got is a
        return (q, v, a) if ti.has_state else (None, None, a)

    for stamp in START + rng.integers(int(0.25 * NS), 2 * NS, 200):
        t = (stamp - START) / NS
        q, v, a = sample(stamp)
        ref = ti.traj.sample(int(stamp))   # the bag tools' batch sample
        if rule != 'derivatives':
            np.testing.assert_allclose(q, poly(coeffs, t), rtol=0, atol=1e-9)
            np.testing.assert_allclose(v, poly(coeffs, t, 1), rtol=0, atol=1e-9)
            np.testing.assert_allclose(a, poly(coeffs, t, 2), rtol=0, atol=1e-9)
            np.testing.assert_allclose(q, ref.q, rtol=0, atol=1e-12)
            np.testing.assert_allclose(v, ref.v, rtol=0, atol=1e-12)
        else:
            np.testing.assert_allclose(a, poly(coeffs, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a, ref.a, rtol=0, atol=1e-12)
    # The batch sample of many stamps at once (the bag tools') equals the per-state one.
    stamps = START + rng.integers(0, 3 * NS, 500)
    batch = ti.traj.sample(stamps)
    for i, stamp in enumerate(stamps):
        q, v, a = sample(stamp)
        np.testing.assert_allclose(a, batch.a[i], rtol=0, atol=1e-12)
        if q is not None:
            np.testing.assert_allclose(q, batch.q[i], rtol=0, atol=1e-12)
            np.testing.assert_allclose(v, batch.v[i], rtol=0, atol=1e-12)
    # Before the first point: the first point; after the last: last position, zero v and a.
    before = sample(START)
    after = sample(START + 3 * NS)
    if rule != 'derivatives':
        np.testing.assert_array_equal(before[0], fields['p'][0])
        np.testing.assert_array_equal(after[0], fields['p'][-1])
        assert not after[1].any()
    assert not after[2].any()
    if 'a' in given:
        np.testing.assert_array_equal(before[2], fields['a'][0])
    # Stale from the timeout past the last point: the zeros given, q and v untouched.
    zeros, q, v = np.zeros(7), np.ones(7), np.ones(7)
    end = START + 2 * NS
    assert inputs.sample_into(ti, end + NS // 2, 0.5, True, np.ones(7), zeros, q, v) is not zeros
    q[:], v[:] = 1.0, 1.0
    assert inputs.sample_into(ti, end + NS // 2 + 1, 0.5, True, np.ones(7), zeros, q,
                              v) is zeros
    assert (q == 1).all() and (v == 1).all()


def test_sampling_scatters_to_the_joints_named():
    """A trajectory over some model joints, in another order: the others zero, or kept."""
    names = [NAMES[5], NAMES[1]]
    times = np.array([0.0, 1.0])
    buf = traj_msg(names, times, p=np.array([[0.0, 0.0], [1.0, 2.0]]),
                   v=np.array([[0.0, 0.0], [1.0, 2.0]]))
    tr = cdr.joint_trajectory(buf)
    ti = inputs.read_trajectory(buf, tr, np.arange(2), np.array([5, 1]), None, 7)
    assert not isinstance(ti, inputs.Rejection), ti
    q, v, a = np.full(7, 9.0), np.full(7, 9.0), np.full(7, 9.0)
    inputs.sample_into(ti, START + NS // 2, 1.0, True, a, np.zeros(7), q, v)
    ref = ti.traj.sample(START + NS // 2)
    np.testing.assert_array_equal(q[[5, 1]], ref.q)
    np.testing.assert_array_equal(v[[5, 1]], ref.v)
    np.testing.assert_array_equal(a[[5, 1]], ref.a)
    others = [0, 2, 3, 4, 6]
    assert (q[others] == 9.0).all() and (v[others] == 9.0).all() and not a[others].any()


def test_torque_path_answers_the_sampled_state_against_pinocchio():
    model = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    oracle = PinOracle(ARM, model.joint_names)
    rng = np.random.default_rng(9)
    coeffs = rng.normal(0.0, 0.4, (6, 7))
    times = np.linspace(0.1, 1.1, 11)
    order = rng.permutation(7)  # joint_names in another order than the model's
    names = [NAMES[i] for i in order]
    buf = traj_msg(names, times, p=poly(coeffs, times[:, None])[:, order],
                   v=poly(coeffs, times[:, None], 1)[:, order],
                   a=poly(coeffs, times[:, None], 2)[:, order])
    for state in ('measured', 'desired'):
        p = Path(config(feedforward_state=state))
        p.path.accelerations(buf)
        assert not p.refused and p.path.state_note.startswith('desired')
        for k in range(20):
            stamp = START + int(rng.integers(int(0.1 * NS), int(1.1 * NS)))
            q, v, _ = random_states(rng, ARM, model.joint_names)
            p.path.joint_state(js_at(NAMES, q, v, stamp))
            t = (stamp - START) / NS
            qd, vd, ad = (poly(coeffs, t, d) for d in range(3))
            ref = oracle.inverse_dynamics(qd, vd, ad) if state == 'desired' else \
                oracle.inverse_dynamics(q, v, ad)
            assert_close(p.answers[-1].effort, ref, 1e-8, f'{state} at t={t}')
        assert not p.refused


def test_trajectory_timing_stale_and_replacement():
    p = Path(config(acceleration_timeout=0.2))
    a0, a1 = np.full(7, 1.0), np.full(7, 3.0)
    p.path.accelerations(traj_msg(NAMES, [0.0, 1.0], a=[a0, a1]))
    q = np.zeros(7)
    zero = p.path.config.model.inverse_dynamics(q, q, np.zeros(7))

    def answer(offset_s):
        p.path.joint_state(js_at(NAMES, q, q, START + int(offset_s * NS)))
        return np.array(p.answers[-1].effort)
    model = p.path.config.model
    np.testing.assert_allclose(answer(0.5), model.inverse_dynamics(q, q, np.full(7, 2.0)),
                               atol=1e-9)
    np.testing.assert_allclose(answer(-1.0), model.inverse_dynamics(q, q, a0), atol=1e-9)
    np.testing.assert_allclose(answer(1.1), zero, atol=1e-12)  # after: zero acceleration
    np.testing.assert_allclose(answer(1.3), zero, atol=1e-12)  # stale: zero too
    # A one-point message replaces the trajectory (today's meaning: latest, receipt-timed).
    p.path.accelerations(traj_msg(NAMES, [0.0], a=[a1]))
    np.testing.assert_allclose(answer(0.5), model.inverse_dynamics(q, q, a1), atol=1e-9)
    assert not p.refused


def test_trajectory_refusals_keep_the_previous_input():
    p = Path(config(acceleration_timeout=60.0))  # the one-point input must not go stale here
    good = np.full(7, 2.0)
    p.path.accelerations(traj_msg(NAMES, [0.0], a=[good]))
    q = np.zeros(7)
    model = p.path.config.model
    expected = model.inverse_dynamics(q, q, good)
    z = np.zeros(7)
    bad = {
        'not_increasing': traj_msg(NAMES, [0.0, 0.5, 0.5], a=[z, z, z]),
        'ragged': traj_msg(NAMES, [0.0, 0.5], p=[z, z], v=[z, np.zeros(6)]),
        'nonfinite': traj_msg(NAMES, [0.0, 0.5], p=[z, np.full(7, np.nan)]),
        'too_many_points': traj_msg(NAMES, np.arange(10_001) * 1e-3, a=np.zeros((10_001, 7))),
    }
    for key, buf in bad.items():
        p.refuses(p.path.accelerations, buf, f'desired_accelerations/{key}')
        p.path.joint_state(js_at(NAMES, q, q, START))
        np.testing.assert_allclose(p.answers[-1].effort, expected, atol=1e-9, err_msg=key)
    # Malformed bytes: a point count past the end, truncated buffers.
    buf = traj_msg(NAMES, [0.0, 0.5], a=[z, z])
    for cut in (len(buf) - 4, len(buf) // 2, 40):
        p.refuses(p.path.accelerations, buf[:cut], 'desired_accelerations/malformed')


DUAL = urdf_text('dual_arm')
FINGERS = ['left_finger_a_joint', 'right_finger_a_joint']
"""dual_arm's gripper joints (each finger_b mimics its finger_a)."""


def dual_config(**values):
    from invdyn_ros.live import feedforward
    from invdyn_ros.live.settings import DEFAULTS
    model = RobotModel.from_urdf_string(DUAL)
    arm = [j for j in model.joint_names if j not in FINGERS]
    settings = validate({**DEFAULTS, 'robot_description': DUAL, 'joints': arm, **values})
    cfg = feedforward.load(settings)
    assert not isinstance(cfg, str), cfg
    return cfg, model, arm


def test_partial_joint_states_take_the_held_gripper():
    cfg, model, arm = dual_config(joint_state_hold=0.5)
    p = Path(cfg)
    oracle = PinOracle(DUAL, model.joint_names)
    rng = np.random.default_rng(5)
    # Never seen fingers: refused, naming them.
    p.refuses(p.path.joint_state, js(arm, np.zeros(len(arm))), 'joint_states/missing_joint')
    assert 'left_finger_a_joint' in p.details[-1]
    grip_q, grip_v = rng.uniform(0.0, 0.02, 2), rng.normal(0.0, 0.1, 2)
    p.path.joint_state(js(FINGERS, grip_q, grip_v))  # only held: no answer, no refusal
    assert not p.answers and sum(p.refused.values()) == 1
    q_all = dict(zip(FINGERS, grip_q))
    v_all = dict(zip(FINGERS, grip_v))
    for k in range(5):
        q, v = rng.uniform(-1, 1, len(arm)), rng.normal(0, 1, len(arm))
        p.path.joint_state(js(arm, q, v, sec=10 + k))
        q_all.update(zip(arm, q))
        v_all.update(zip(arm, v))
        qm = np.array([q_all[j] for j in model.joint_names])
        vm = np.array([v_all[j] for j in model.joint_names])
        ref = oracle.inverse_dynamics(qm, vm, np.zeros(len(qm)))
        assert_close(p.answers[-1].effort, ref[[model.joint_names.index(j) for j in arm]],
                     1e-9, 'arm with held fingers')
    assert len(p.answers) == 5
    # An incomplete arm message is refused; fingers without velocities hold v = 0.
    p.refuses(p.path.joint_state, js(arm[1:], np.zeros(len(arm) - 1)),
              'joint_states/missing_joint')
    # Older than joint_state_hold: refused.
    p.path._hold.t[:] -= 1.0
    p.refuses(p.path.joint_state, js(arm, np.zeros(len(arm))), 'joint_states/missing_joint')
    assert 'joint_state_hold' in p.details[-1]


def tilt(rx, ry):
    """Return R = Rx(rx) Ry(ry)."""
    cx, sx, cy, sy = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry)
    return np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ np.array(
        [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])


def test_live_gravity_against_pinocchio_and_refusals():
    p = Path(config(gravity_topic='imu/gravity'))
    model = p.path.config.model
    rng = np.random.default_rng(3)
    g = tilt(0.3, -0.2) @ np.array([0.0, 0.0, -9.81])
    oracle = PinOracle(ARM, model.joint_names, gravity=g)
    p.path.gravity('', g)
    q, v, a = random_states(rng, ARM, model.joint_names)
    p.path.joint_state(js(NAMES, q, v))
    assert_close(p.answers[-1].effort, oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                 'tilted base')
    # A frame fixed to base_link: re-expressed; a moving link, NaN, |g| out of range: refused.
    base_child = [f for f in model.link_names if model.link_frame(f)[0] == -1
                  and f != model.base_link]
    for bad, key in ((('link3', g), 'moving_frame'), (('', [np.nan, 0, -9.8]), 'nonfinite'),
                     (('', [0, 0, -1.0]), 'out_of_range'), (('', [0, 0, -98.1]), 'out_of_range'),
                     (('nowhere', g), 'unknown_frame')):
        p.refuses(lambda b: p.path.gravity(*b), bad, f'imu/gravity/{key}')
    p.path.joint_state(js(NAMES, q, v))
    assert_close(p.answers[-1].effort, oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                 'gravity kept after refusals')
    if base_child:
        frame = base_child[0]
        R = model.link_frame(frame)[1][:3, :3]
        p.path.gravity(frame, R.T @ g)  # the same vector, given in that frame
        p.path.joint_state(js(NAMES, q, v))
        assert_close(p.answers[-1].effort, oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                     'gravity from a fixed frame')
    # A reloaded configuration keeps the live gravity; the stale report keeps the vector.
    p.path.install(config(gravity_topic='imu/gravity'))
    p.path.joint_state(js(NAMES, q, v))
    assert_close(p.answers[-1].effort, oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                 'after a reload')
    text, stale = p.path.live_gravity.report('imu/gravity', 1.0,
                                             p.path.live_gravity.received + 2.0)
    assert stale and text.startswith('gravity stale since')
    assert not p.path.live_gravity.report('imu/gravity', 1.0,
                                          p.path.live_gravity.received + 0.5)[1]


def test_build_and_layout_agree_on_rejections():
    z = np.zeros((3, 7))
    assert build(0, [0.0, 1.0, 1.0], None, None, z).key == 'not_increasing'


def test_new_parameters_validated_in_settings():
    from invdyn_ros.live.settings import DEFAULTS, PARAMETERS, RUNTIME
    base = {**DEFAULTS, 'robot_description': ARM}
    ok = validate({**base, 'feedforward_state': 'desired', 'joint_state_hold': 0.05,
                   'gravity_topic': '/imu/gravity', 'gravity_timeout': 0.0})
    assert (ok.feedforward_state, ok.joint_state_hold, ok.gravity_topic,
            ok.gravity_timeout) == ('desired', 0.05, '/imu/gravity', 0.0)
    for values, word in (({'feedforward_state': 'commanded'}, 'feedforward_state'),
                         ({'joint_state_hold': -1.0}, 'joint_state_hold'),
                         ({'joint_state_hold': 61.0}, 'joint_state_hold'),
                         ({'gravity_topic': 'imu//g'}, 'gravity_topic'),
                         ({'gravity_timeout': float('nan')}, 'gravity_timeout')):
        with pytest.raises(SettingsError) as err:
            validate({**base, **values})
        assert err.value.parameter == word and word in str(err.value), (values, err.value)
    assert {'feedforward_state', 'joint_state_hold', 'gravity_timeout'} <= RUNTIME
    assert 'gravity_topic' not in RUNTIME
    assert PARAMETERS['joint_state_hold'].fp_range == (0.0, 60.0)


def test_desired_state_leaves_the_measured_buffers_alone():
    """What follows the publish (the observer) reads cfg.q, cfg.v: the measured state."""
    p = Path(config(feedforward_state='desired'))
    times = np.array([0.0, 1.0])
    p.path.accelerations(traj_msg(NAMES, times, p=[np.zeros(7), np.ones(7)],
                                  v=[np.zeros(7), np.zeros(7)]))
    q, v = np.full(7, 0.3), np.full(7, -0.2)
    p.path.joint_state(js_at(NAMES, q, v, START + NS // 2))
    cfg = p.path.config
    np.testing.assert_array_equal(cfg.q, q)
    np.testing.assert_array_equal(cfg.v, v)
    qd = np.full(7, 0.5)  # the cubic's midpoint; v_d = 1.5 (3 Δp / 2 T at t = T/2)
    np.testing.assert_allclose(p.answers[-1].effort, cfg.model.inverse_dynamics(
        qd, np.full(7, 1.5), np.zeros(7)), atol=1e-9)
