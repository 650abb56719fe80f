# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's momentum observer live over DDS, on a robot the test simulates.

The robot (test/support/simulate.py: RK4 of the core's forward dynamics under a PD + gravity
controller, a known external joint-torque step or tip contact) is streamed as joint states whose
``effort`` is the motor torque. The oracle is r*, K/(s + K) of the true external torque,
integrated with the robot. Stated errors, as offline (test/live/test_observer.py): |r − r*| ≤
2e-3 N m at 1 kHz, and ≤ 2e-3 N m without contact while the arm moves.
"""
import re

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from invdyn_ros.live.observer import CollisionMonitor, external_wrench, MomentumObserver
from node_harness import ARM, Harness, NAMES, Q
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from simulate import even_stamps, NS, simulate

TIP = 'tool0'
K = 40.0
TOL = 2e-3
ON = 0.2
STEP = np.array([0.0, 3.0, 0.0, -2.0, 0.0, 0.0, 1.0])
THRESHOLD = [0.0, 2.0, 0.0, 1.5, 0.0, 0.0, 0.0]   # joint7's 1 N m step has none: never flagged
CONTACT = np.array([0.5, -0.3, 0.2, 10.0, -5.0, 8.0])   # (m [N m], f [N]) on the tip
OBSERVER = 'external torque observer'


@pytest.fixture(scope='module')
def arm(module_context):
    """Yield a harness around a node with the observer on, and the peer's observer topics."""
    h = Harness(module_context, [
        Parameter('robot_description', value=ARM), Parameter('tip_link', value=TIP),
        Parameter('observer.enabled', value=True), Parameter('observer.gain', value=[K]),
        Parameter('observer.collision_threshold', value=THRESHOLD)])
    h.external, h.wrenches, h.collisions = {}, {}, []
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)

    def keep(store):
        def callback(msg):
            with h.cond:
                stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
                if isinstance(store, list):
                    store.append(msg)
                else:
                    store[stamp] = msg
                h.cond.notify_all()
        return callback

    h.peer.create_subscription(JointState, 'external_torques', keep(h.external), qos)
    h.peer.create_subscription(WrenchStamped, 'external_wrench', keep(h.wrenches), qos)
    h.peer.create_subscription(JointState, 'collision', keep(h.collisions), qos)
    h.wait(lambda: all(p.get_subscription_count() > 0 for p in h.node._observer_pubs.values()),
           'the peer subscribing to the observer topics')
    # The node publishes r and F only once its publishers' matched events have told it.
    h.wait(lambda: all(h.node.observer.listening.values()), 'the node seeing the subscribers')
    yield h
    h.close()


def stamp_of(ns: int):
    """Return (sec, nanosec) of a stamp in ns."""
    return int(ns // NS), int(ns % NS)


def stream(h: Harness, run, effort: bool = True, order=None):
    """Publish a run's samples (names in ``order``), each after the last one's torques came."""
    order = np.arange(len(NAMES)) if order is None else np.asarray(order)
    stamps = []
    for k, ns in enumerate(run.stamps_ns):
        msg = JointState(name=[NAMES[i] for i in order], position=run.q[k][order].tolist(),
                         velocity=run.v[k][order].tolist(),
                         effort=run.tau[k][order].tolist() if effort else [])
        stamp = stamp_of(int(ns))
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
        h.pub_js.publish(msg)
        stamps.append(stamp)
        h.wait(lambda: stamp in h.answers, f'the torques of sample {k}')
    return stamps


def external(h: Harness, stamps, store='external'):
    """Wait for the observer's answers to ``stamps`` (all but the first: it initialises)."""
    got = getattr(h, store)
    h.wait(lambda: all(s in got for s in stamps[1:]), f'{store} for every sample but the first')
    assert stamps[0] not in got, 'the first sample initialises the observer: no answer'
    return [got[s] for s in stamps[1:]]


def observer_statuses(h: Harness, since: int):
    """Return the observer statuses of the diagnostics received after index ``since``."""
    with h.cond:
        arrays = list(h.diagnostics[since:])
    return [s for a in arrays for s in a.status if s.name.endswith(OBSERVER)]


def wait_status(h: Harness, since: int, predicate, what: str):
    """Wait for an observer status after ``since`` satisfying ``predicate``; return it."""
    h.wait(lambda: any(predicate(s) for s in observer_statuses(h, since)), what, timeout=15.0)
    return next(s for s in observer_statuses(h, since) if predicate(s))


def test_without_contact_the_estimate_is_zero(arm, model):
    run = simulate(model, even_stamps(0.4, start_ns=5 * NS), K, on_after=10.0)
    stamps = stream(arm, run, order=[3, 0, 6, 1, 5, 2, 4])
    r = np.array([m.effort for m in external(arm, stamps)])
    assert np.abs(run.v).max() > 0.1, 'the robot must move for this to mean anything'
    assert list(arm.external[stamps[1]].name) == NAMES
    assert np.abs(r).max() < TOL


def test_a_step_follows_k_over_s_plus_k_and_is_flagged(arm, model):
    diag_before = len(arm.diagnostics)
    events_before = len(arm.collisions)
    run = simulate(model, even_stamps(0.6, start_ns=20 * NS), K, joint_step=STEP, on_after=ON)
    stamps = stream(arm, run)
    r = np.array([m.effort for m in external(arm, stamps)])
    np.testing.assert_allclose(r, run.r_ideal[1:], atol=TOL, rtol=0)
    assert np.abs(r[run.t[1:] >= ON + 10 / K] - STEP).max() < TOL   # settled to the step
    # The collision events: joint2 and joint4 once each, when K/(s + K) crosses the threshold.
    arm.wait(lambda: len(arm.collisions) >= events_before + 2, 'two collision events')
    events = arm.collisions[events_before:]
    flagged = sorted((n, m.header.stamp.sec * NS + m.header.stamp.nanosec, e)
                     for m in events for n, e in zip(m.name, m.effort))
    assert [f[0] for f in flagged] == ['joint2', 'joint4']
    for name, ns, value in flagged:
        j = NAMES.index(name)
        predicted = ON - np.log(1 - THRESHOLD[j] / abs(STEP[j])) / K
        t_flag = (ns - run.stamps_ns[0]) / NS
        assert predicted - 1e-4 <= t_flag <= predicted + 1e-3 + 1e-4, name
        assert abs(value) > THRESHOLD[j]
    status = wait_status(arm, diag_before, lambda s: s.level == DiagnosticStatus.ERROR,
                         'an ERROR status after the collision')
    assert 'joint2' in status.message and 'joint4' in status.message, status.message
    assert 'joint7' not in status.message


def test_the_compiled_path_steps_the_same_observer(arm, model):
    # With the native hot path, the DDS-thread callback steps the observer for every state of a
    # known layout; its r, F and collision onsets must be the Python observer's, number for
    # number, fed the same samples (the Python path answers only each layout's first state).
    native = arm.node.native
    if native is None:
        pytest.skip('the python hot path runs: no compiled observer')
    before = native.observer_counts()['observed']
    events_before = len(arm.collisions)
    run = simulate(model, even_stamps(0.5, start_ns=60 * NS), K, joint_step=STEP, contact=CONTACT,
                   on_after=ON)
    stamps = stream(arm, run)
    live = np.array([m.effort for m in external(arm, stamps)])
    wrenches = [arm.wrenches[s] for s in stamps[1:]]   # external() waited for r, F comes first
    assert native.observer_counts()['observed'] - before >= len(stamps) - 1
    reference = MomentumObserver(model, K)
    monitor = CollisionMonitor(NAMES, THRESHOLD)
    expected, onsets = [], []
    for k, ns in enumerate(run.stamps_ns):
        r = reference.update(int(ns), run.q[k], run.v[k], run.tau[k])
        onsets += monitor.update(int(ns), r)
        if k:
            expected.append(r)
    np.testing.assert_allclose(live, expected, rtol=0, atol=1e-12)
    F = external_wrench(model, run.q[1:], np.array(expected))
    got_F = np.array([[w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z, w.wrench.force.x,
                       w.wrench.force.y, w.wrench.force.z] for w in wrenches])
    np.testing.assert_allclose(got_F, F, rtol=0, atol=1e-9)
    arm.wait(lambda: len(arm.collisions) >= events_before + len(onsets), 'the collision events')
    events = arm.collisions[events_before:]
    got = sorted((m.header.stamp.sec * NS + m.header.stamp.nanosec, n, e)
                 for m in events for n, e in zip(m.name, m.effort))
    assert got == sorted((c.stamp_ns, NAMES[c.joint], pytest.approx(c.value, abs=1e-12))
                         for c in onsets)
    assert len(got) >= 2


def test_the_contact_wrench_at_the_tip(arm, model):
    run = simulate(model, even_stamps(1.0, start_ns=40 * NS), K, contact=CONTACT, on_after=ON,
                   amplitude=0.0)
    stamps = stream(arm, run)
    r = np.array([m.effort for m in external(arm, stamps)])
    np.testing.assert_allclose(r, run.r_ideal[1:], atol=TOL, rtol=0)
    wrenches = external(arm, stamps, 'wrenches')
    assert {w.header.frame_id for w in wrenches} == {TIP}
    last = wrenches[-1].wrench
    F = np.array([last.torque.x, last.torque.y, last.torque.z,
                  last.force.x, last.force.y, last.force.z])
    # Settled (t - ON = 20/K): r = J_bᵀ F_ext + Δr; the least squares' error is ≤ ‖Δr‖/σ_min.
    J = model.tip_jacobian(run.q[-1])
    sigma_min = np.linalg.svd(J, compute_uv=False).min()
    dr = np.linalg.norm(r[-1] - run.tau_ext[-1])
    assert np.linalg.norm(F - CONTACT) <= dr / sigma_min + 1e-9
    assert np.linalg.norm(F - CONTACT) < 0.05 * np.linalg.norm(CONTACT)


def test_noise_below_the_threshold_is_never_flagged(arm, model):
    events_before = len(arm.collisions)
    run = simulate(model, even_stamps(1.2, start_ns=60 * NS), K, noise=0.3, seed=4,
                   on_after=10.0)
    # The first sample restarts the observer (ending an earlier test's collision); the status
    # after it still reports that test's onsets, so the check starts with the next one.
    stamps = stream(arm, run.select(slice(0, 1)))
    n = len(arm.diagnostics)
    arm.wait(lambda: len(arm.diagnostics) > n, 'a status after the restart', timeout=5.0)
    diag_before = len(arm.diagnostics)
    stamps += stream(arm, run.select(slice(1, None)))
    r = np.array([m.effort for m in external(arm, stamps)])
    assert r.std() > 0.01, 'the noise must show in r'
    # One status reported after the last sample covers every sample since the one before.
    n = len(arm.diagnostics)
    arm.wait(lambda: len(arm.diagnostics) > n, 'a status after the run', timeout=5.0)
    statuses = observer_statuses(arm, diag_before)
    assert statuses and all(s.level != DiagnosticStatus.ERROR for s in statuses)
    assert len(arm.collisions) == events_before


def test_states_without_effort_get_torques_and_no_external_torques(arm, model):
    run = simulate(model, even_stamps(0.05, start_ns=80 * NS), K, on_after=10.0)
    diag_before = len(arm.diagnostics)
    stamps = stream(arm, run, effort=False)   # every answer with torques (stream waits)
    status = wait_status(arm, diag_before, lambda s: 'waiting' in s.message,
                         'the observer saying it waits')
    assert status.level == DiagnosticStatus.WARN
    assert 'effort' in status.message, status.message
    assert not any(s in arm.external for s in stamps)
    # Effort of another length than the names: refused for the observer alike.
    stamp = (90, 0)
    msg = JointState(name=NAMES, position=Q, velocity=[0.0] * 7, effort=[0.0] * 3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    arm.pub_js.publish(msg)
    arm.wait(lambda: stamp in arm.answers, 'the torques of a state with 3 efforts')
    assert stamp not in arm.external


@pytest.mark.parametrize('gain, culprit', [
    ([40.0, 40.0], 'observer.gain has 2 values: give one, or one per joint (7'),
    ([40.0, 0.0], 'observer.gain[1] = 0.0: must be finite and > 0')])
def test_bad_observer_parameters_stop_the_start_naming_them(ros_context, gain, culprit):
    from invdyn_ros.node.node import InverseDynamicsNode, StartupError
    with pytest.raises(StartupError, match=re.escape(culprit)):
        InverseDynamicsNode(context=ros_context, parameter_overrides=[
            Parameter('robot_description', value=ARM), Parameter('observer.enabled', value=True),
            Parameter('observer.gain', value=gain)])


def test_per_joint_values_need_every_joint_in_joints(ros_context):
    from invdyn_ros.node.node import InverseDynamicsNode, StartupError
    with pytest.raises(StartupError, match='leaves out model joint'):
        InverseDynamicsNode(context=ros_context, parameter_overrides=[
            Parameter('robot_description', value=ARM), Parameter('joints', value=NAMES[:2]),
            Parameter('observer.enabled', value=True),
            Parameter('observer.collision_threshold', value=[1.0, 2.0])])


def test_a_new_model_starts_the_observer_over(arm, model):
    run = simulate(model, even_stamps(0.01, start_ns=100 * NS), K, on_after=10.0)
    first = stream(arm, run.select(slice(0, 4)))
    external(arm, first)   # observed: the first initialises, the others answer
    try:
        assert all(r.successful for r in arm.set_params(**{'payload.mass': 0.5}))
        rest = stream(arm, run.select(slice(4, None)))   # the stamps go on without a gap
        got = external(arm, rest)   # the first after the new model initialises again
        assert len(got) == len(rest) - 1
    finally:
        assert all(r.successful for r in arm.set_params(**{'payload.mass': 0.0}))


def test_without_subscribers_nothing_is_encoded_but_collisions_still_are(module_context, model):
    h = Harness(module_context, [
        Parameter('robot_description', value=ARM), Parameter('tip_link', value=TIP),
        Parameter('observer.enabled', value=True), Parameter('observer.gain', value=[K]),
        Parameter('observer.collision_threshold', value=THRESHOLD)])
    try:
        got = []
        h.peer.create_subscription(JointState, 'collision', got.append, 10)
        h.wait(lambda: h.node._observer_pubs['collision'].get_subscription_count() > 0,
               'the peer subscribing to collision')
        assert h.node.observer.listening == {'external_torques': False,
                                             'external_wrench': False}
        run = simulate(model, even_stamps(0.4, start_ns=5 * NS), K, joint_step=STEP,
                       on_after=ON)
        stream(h, run)
        h.wait(lambda: len(got) >= 2, 'the collision events without other subscribers')
        assert sorted(n for m in got for n in m.name) == ['joint2', 'joint4']
        # The observer steps after the torques are out: the last answer can come before its
        # step is counted.
        h.wait(lambda: h.node.observer.totals()['observed'] == len(run.stamps_ns),
               'every state observed')
    finally:
        h.close()


def test_partial_states_get_torques_and_the_observer_says_why_it_waits(module_context, model,
                                                                       capfd):
    """Joints outside `joints` held from a full state: partial states answered, not observed."""
    h = Harness(module_context, [
        Parameter('robot_description', value=ARM), Parameter('joints', value=NAMES[:5]),
        Parameter('observer.enabled', value=True), Parameter('observer.gain', value=[K])])
    try:
        full = np.array(Q) + 0.1
        h.torques(NAMES, full, [0.0] * 7)
        diag_before = len(h.diagnostics)
        q = full.copy()
        q[:5] -= 0.2
        for _ in range(3):
            stamp = h.next_stamp()
            msg = JointState(name=NAMES[:5], position=q[:5].tolist(), velocity=[0.0] * 5,
                             effort=[1.0] * 5)
            msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
            h.pub_js.publish(msg)
            h.wait(lambda: stamp in h.answers, 'the torques of a partial state')
            np.testing.assert_allclose(h.answers[stamp].effort,
                                       model.gravity_torques(q)[:5], rtol=0, atol=1e-9)
        status = wait_status(h, diag_before, lambda s: 'lack model joints' in s.message,
                             'the observer saying why it waits')
        assert status.level == DiagnosticStatus.WARN
        assert 'joint state handling failed' not in capfd.readouterr().err
    finally:
        h.close()
