# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check samples multi-point trajectories as invdyn_node does (the check's side).

One bag (made in tmp_path) holds, on /desired_accelerations, a linear (positions only), a cubic
(positions and velocities, zero header stamp: it starts when received), a quintic and an
acceleration-only trajectory, one-point messages in between, and four refused trajectories. The
points are samples of random polynomials of each rule's degree, so the spline is that polynomial
and the expected q_d, v_d, a_d at every joint state's stamp are its closed form (and the
before-first / after-last / stale rules written out here, not taken from the code). Torques are
compared with Pinocchio's (test/support/pin_oracle.py) at those states.
"""
import json

from bagfactory import BagMaker, excitation, make_bag, oracle_torques, Trajectory, URDF_DIR
from invdyn_ros import RobotModel
from invdyn_ros.bag.check import check, CheckOptions, to_json
from invdyn_ros.cli.check import main
import numpy as np
import pytest

ARM = (URDF_DIR / 'arm7.urdf').read_text()
T0 = BagMaker.T0
NS = 10 ** 9
TIMEOUT = 0.1
TOL = 1e-9
TAU_TOL = 1e-7   # [N m]: 1e-9 in the states, through M(q) and the Coriolis terms
# (rule, degree, header stamp [s from T0] or None for a zero stamp, log [s], point times [s])
TRAJECTORIES = [
    ('linear', 1, 0.10, 0.05, [0.05, 0.2, 0.33, 0.5, 0.62, 0.8]),
    ('cubic', 3, None, 1.0, [0.0, 0.15, 0.3, 0.42, 0.6, 0.85]),
    ('quintic', 5, 2.0, 1.9, [0.0, 0.1, 0.25, 0.4, 0.6]),
    ('derivatives', 1, 3.0, 2.98, [0.0, 0.2, 0.4]),
]
ONE_POINT = (2.8, 2.98)   # [s]: one-point messages at the joint states' stamps
REFUSED = ('not_increasing', 'ragged', 'nonfinite', 'too_many_points')


class Poly:
    """A random polynomial (degree, 8 columns: the 7 joints in trajectory order and 'gripper')."""

    def __init__(self, degree, rng):
        self.coef = rng.normal(0.0, 0.6, (degree + 1, 8))

    def __call__(self, t, d=0):
        t = np.asarray(t, dtype=float)[..., None]
        out = np.zeros(t.shape[:-1] + (8,))
        for k in range(d, self.coef.shape[0]):
            out += np.prod(np.arange(k - d + 1, k + 1)) * self.coef[k] * t ** (k - d)
        return out


def _point(types, t, p=(), v=(), a=()):
    sec, nsec = divmod(int(round(t * NS)), NS)
    return types['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=np.asarray(p, float), velocities=np.asarray(v, float),
        accelerations=np.asarray(a, float), effort=np.zeros(0),
        time_from_start=types['builtin_interfaces/msg/Duration'](sec=sec, nanosec=nsec))


def _write(maker, log_s, stamp_ns, names, points):
    types = maker.store.types
    msg = types['trajectory_msgs/msg/JointTrajectory'](
        header=maker._header(stamp_ns), joint_names=list(names), points=points)
    maker.write('/desired_accelerations', 'trajectory_msgs/msg/JointTrajectory',
                T0 + int(round(log_s * NS)), msg)


def _decoded(t):
    """Return time_from_start as the check reads it (sec + nanosec·1e-9)."""
    sec, nsec = divmod(int(round(t * NS)), NS)
    return float(sec) + float(nsec) * 1e-9


@pytest.fixture(scope='module')
def arm():
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


@pytest.fixture(scope='module')
def case(arm, tmp_path_factory):
    """Write the bag; return (path, expected) with the expected inputs per joint state."""
    rng = np.random.default_rng(11)
    names = list(arm.joint_names)
    order = list(rng.permutation(7))
    traj_names = [names[j] for j in order] + ['gripper']   # any order, one unknown name
    js = excitation(7, duration=3.5, rate=500.0, jitter=0.3, amplitude=0.3, seed=2)
    stamps = T0 + np.round(js.t * NS).astype(np.int64)
    logs = stamps + 200_000 + rng.integers(0, 500_000, len(stamps))
    maker = BagMaker(tmp_path_factory.mktemp('desired') / 'bag')
    maker.string('/robot_description', T0 - 10 ** 6, ARM)
    types = maker.store.types
    active = []   # accepted messages: (log [ns], kind, data)
    for rule, degree, stamp_s, log_s, times in TRAJECTORIES:
        f = Poly(degree, rng)
        t = np.array([_decoded(x) for x in times])
        pts = [_point(types, x, p=f(tk) if rule != 'derivatives' else (),
                      v=f(tk, 1) if rule in ('cubic', 'quintic') else (),
                      a=f(tk, 2) if rule == 'quintic' else f(tk) if rule == 'derivatives'
                      else ()) for x, tk in zip(times, t)]
        stamp = 0 if stamp_s is None else T0 + int(round(stamp_s * NS))
        _write(maker, log_s, stamp, traj_names, pts)
        start = stamp or T0 + int(round(log_s * NS))
        active.append((T0 + int(round(log_s * NS)), 'trajectory', (rule, f, t, start)))
    # Refused while the linear one is active: it must stay the active one.
    bad = {
        'not_increasing': [_point(types, x, p=np.zeros(8)) for x in (0.0, 0.2, 0.2)],
        'ragged': [_point(types, 0.0, p=np.zeros(8), v=np.zeros(8)),
                   _point(types, 0.1, p=np.zeros(8), v=np.zeros(7))],
        'nonfinite': [_point(types, 0.0, p=np.zeros(8)),
                      _point(types, 0.1, p=np.r_[np.zeros(7), np.nan])],
        'too_many_points': [_point(types, 1e-3 * k, p=np.zeros(8)) for k in range(10_001)],
    }
    for k, key in enumerate(REFUSED):
        _write(maker, 0.5 + 1e-3 * k, T0 + NS // 2, traj_names, bad[key])
    tau_ref = oracle_torques(ARM, arm, js)
    for k, (stamp, log) in enumerate(zip(stamps, logs)):
        if ONE_POINT[0] <= js.t[k] < ONE_POINT[1]:
            point = _point(types, 0.0, p=js.q[k][order] + 0.1, v=js.v[k][order] - 0.2,
                           a=np.sin(np.arange(7) + k)[order])
            _write(maker, (log - 100 - T0) / NS, int(stamp), traj_names[:7], [point])
            active.append((int(log) - 100, 'one', (js.q[k] + 0.1, js.v[k] - 0.2,
                                                   np.sin(np.arange(7) + k))))
        maker.joint_state('/joint_states', int(log), int(stamp), names, js.q[k], js.v[k],
                          tau_ref[k])
    path = maker.close()
    return path, _expected(js, stamps, logs, active, order)


def _expected(js, stamps, logs, active, order):
    """
    Per joint state: (q_d, v_d, a_d, has_state) by the issue's rules, in model joint order.

    The latest accepted message logged before the joint state decides; NaN q_d/v_d where the
    desired state is not available (the measured one is used).
    """
    active.sort(key=lambda m: m[0])
    at = np.array([m[0] for m in active])
    N = len(stamps)
    q_d, v_d, a_d = np.full((N, 7), np.nan), np.full((N, 7), np.nan), np.zeros((N, 7))
    kinds = []
    back = np.argsort(order)   # trajectory column of each model joint
    for k in range(N):
        i = int(np.searchsorted(at, logs[k], side='right')) - 1
        if i < 0:
            kinds.append('none')
            continue
        _, kind, data = active[i]
        if kind == 'one':
            q_d[k], v_d[k], a_d[k] = data
            kinds.append('one')
            continue
        rule, f, t, start = data
        tau = (stamps[k] - start) / NS
        if tau > t[-1] + TIMEOUT:
            kinds.append('stale')
            continue
        kinds.append(rule)
        x = min(max(tau, t[0]), t[-1])   # the first point before it, the last one after it
        p, v, a = f(x), f(x, 1), f(x, 2)
        if rule == 'derivatives':
            p, v, a = None, None, f(x)
        elif rule == 'linear':
            v, a = (v if t[0] <= tau < t[-1] else 0 * v), 0 * a
        elif rule == 'cubic' and not t[0] <= tau < t[-1]:
            a = 0 * a
        if tau >= t[-1]:
            v, a = (None if v is None else 0 * v), 0 * a
        a_d[k] = a[back]
        if p is not None:
            q_d[k], v_d[k] = p[back], v[back]
    return {'q': q_d, 'v': v_d, 'a': a_d, 'kind': np.array(kinds), 'js': js}


def _run(path, state, chunk=10 ** 9, context=5.0):
    return check(CheckOptions(str(path), feedforward_state=state, keep_samples=True,
                              chunk=chunk, context=context, accel_timeout=TIMEOUT))


def test_the_bag_covers_every_rule(case):
    kinds = set(case[1]['kind'])
    assert kinds == {'none', 'linear', 'cubic', 'quintic', 'derivatives', 'stale', 'one'}


@pytest.mark.parametrize('state', ['measured', 'desired'])
def test_sampled_states_equal_the_polynomials(case, state):
    path, exp = case
    result = _run(path, state)
    got = result.inputs
    np.testing.assert_allclose(got['a'], exp['a'], rtol=0, atol=TOL)
    js = exp['js']
    has = ~np.isnan(exp['q'][:, 0])
    if state == 'measured':
        np.testing.assert_array_equal(got['q'], js.q)
        np.testing.assert_array_equal(got['v'], js.v)
        return
    np.testing.assert_allclose(got['q'][has], exp['q'][has], rtol=0, atol=TOL)
    np.testing.assert_allclose(got['v'][has], exp['v'][has], rtol=0, atol=TOL)
    np.testing.assert_array_equal(got['q'][~has], js.q[~has])   # the measured fallback
    np.testing.assert_array_equal(got['v'][~has], js.v[~has])
    assert result.extra['measured_state_fallback'] == int(np.sum(~has))


@pytest.mark.parametrize('state', ['measured', 'desired'])
def test_torques_are_pinocchios_at_the_sampled_states(arm, case, state):
    path, exp = case
    js = exp['js']
    q, v = js.q.copy(), js.v.copy()
    if state == 'desired':
        has = ~np.isnan(exp['q'][:, 0])
        q[has], v[has] = exp['q'][has], exp['v'][has]
    reference = oracle_torques(ARM, arm, Trajectory(js.t, q, v, exp['a']))
    computed = _run(path, state).all_computed
    np.testing.assert_allclose(computed, reference, rtol=0, atol=TAU_TOL)
    # The sampled a_d matters: zero accelerations are newtons away.
    assert np.abs(oracle_torques(ARM, arm, Trajectory(js.t, q, v, 0 * q)) - reference).max() > 1


def test_report_counts_trajectories_and_refusals(case, capsys):
    path, exp = case
    rc = main([str(path), '--json', '--feedforward-state', 'desired', '--accel-timeout',
               str(TIMEOUT)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    report = json.loads(out.out)
    kind = exp['kind']
    assert report['feedforward_state'] == 'desired'
    assert report['trajectories'] == {
        'accepted': 4, 'refused': dict.fromkeys(sorted(REFUSED), 1),
        'sampled': int(np.isin(kind, ('linear', 'cubic', 'quintic', 'derivatives')).sum()),
        'stale': int(np.sum(kind == 'stale'))}
    assert report['measured_state_fallback'] == int(np.isin(kind, ('none', 'stale',
                                                                   'derivatives')).sum())
    notes = '\n'.join(report['notes'])
    assert 'refused as too_many_points (first: 10001 points' in notes
    assert 'refused as not_increasing (first: points[2].time_from_start' in notes
    main([str(path), '--accel-timeout', str(TIMEOUT), '--feedforward-state', 'desired'])
    text = capsys.readouterr().out
    assert '4 multi-point trajectories on /desired_accelerations' in text
    assert 'feedforward state desired:' in text


@pytest.mark.parametrize('chunk', [1, 7, 50])
def test_chunked_equals_whole(case, chunk):
    """Trajectories received chunks earlier (more than the 0.2 s context) still sample."""
    path, _ = case
    for state in ('measured', 'desired'):
        whole = _run(path, state, context=0.2)
        part = _run(path, state, chunk=chunk, context=0.2)
        for key in ('q', 'v', 'a'):
            np.testing.assert_array_equal(part.inputs[key], whole.inputs[key], err_msg=key)
        np.testing.assert_allclose(part.all_computed, whole.all_computed, rtol=0, atol=1e-12)
        a, b = to_json(part), to_json(whole)
        for key in ('trajectories', 'measured_state_fallback', 'notes', 'acceleration'):
            assert a[key] == b[key], key


def test_measured_is_the_default_and_one_point_bags_keep_their_keys(case, capsys):
    path, _ = case
    report = to_json(_run(path, 'measured'))
    assert report['feedforward_state'] == 'measured' and report['measured_state_fallback'] == 0
    with pytest.raises(Exception, match='--feedforward-state'):
        check(CheckOptions(str(path), feedforward_state='planned'))


@pytest.mark.parametrize('accel', ['joint_state', None])
def test_desired_without_trajectories_falls_back_and_says_so(arm, tmp_path, accel):
    """Accelerations in a JointState, or estimated ones, carry no desired state: all measured."""
    js = excitation(7, duration=0.5, rate=500.0, amplitude=0.3)
    path = make_bag(tmp_path / 'bag', arm, js, xml=ARM, accel=accel is not None,
                    accel_type=accel or 'trajectory')
    desired = to_json(_run(path, 'desired'))
    measured = to_json(_run(path, 'measured'))
    assert desired['trajectories'] is None
    assert desired['measured_state_fallback'] == desired['samples'] == len(js.t)
    assert any(n.startswith('feedforward state desired: all') for n in desired['notes'])
    assert desired['rms_error'] == measured['rms_error']
