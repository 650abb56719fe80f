# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node in-process over real DDS: its torques against the core and against Pinocchio."""
import time

from diagnostic_msgs.msg import DiagnosticStatus
from node_harness import ARM, Harness, overrides, Q, trajectory, wrench_msg
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states
import pinocchio as pin
import pytest

TIP = 'tool0'
EXTRA = ('gripper_finger_joint', 'wheel_left_joint')


def shuffled(rng, model, q, v):
    """Return (names, q, v) in a random order with extra non-model joints carrying NaN."""
    names = list(model.joint_names) + list(EXTRA)
    qs = list(q) + [float('nan')] * len(EXTRA)
    vs = list(v) + [float('inf')] * len(EXTRA)
    order = rng.permutation(len(names))
    return [names[i] for i in order], [qs[i] for i in order], [vs[i] for i in order]


def pin_tip_wrench(oracle: PinOracle, q, w, frame: str) -> np.ndarray:
    """Re-express a wrench (m, f) given in link ``frame`` at the tip, by Pinocchio's kinematics."""
    pin.framesForwardKinematics(oracle.model, oracle.data, oracle.q_pin(q))
    oMf = oracle.data.oMf
    fM_tip = oMf[oracle.model.getFrameId(frame)].actInv(oMf[oracle.model.getFrameId(TIP)])
    f_tip = fM_tip.actInv(pin.Force(np.asarray(w[3:]), np.asarray(w[:3])))
    return np.concatenate([f_tip.angular, f_tip.linear])


def test_torques_shuffled_names_extra_joints(arm, model, oracle):
    rng = np.random.default_rng(3)
    assert arm.node.config.joints == model.joint_names
    for _ in range(4):
        q, v, _a = random_states(rng, ARM, model.joint_names)
        names, qs, vs = shuffled(rng, model, q, v)
        tau = arm.torques(names, qs, vs)
        zero = np.zeros(model.nq)
        np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, zero), rtol=0, atol=1e-12)
        assert_close(tau, oracle.inverse_dynamics(q, v, zero), 1e-9, 'node vs pinocchio')
    answer = arm.answers[max(arm.answers)]
    assert list(answer.name) == list(model.joint_names)
    assert len(answer.position) == len(answer.velocity) == 0


def test_empty_velocity_is_zero_velocity(arm, model, oracle):
    q, _v, _a = random_states(np.random.default_rng(4), ARM, model.joint_names)
    tau = arm.torques(model.joint_names, q)
    np.testing.assert_allclose(tau, model.gravity_torques(q), rtol=0, atol=1e-12)
    assert_close(tau, oracle.gravity_torques(q), 1e-9, 'gravity vs pinocchio')


def send_and_count(h: Harness, topic: str, publisher, msg) -> None:
    """Publish ``msg`` and wait until the node has accepted it."""
    before = h.node.activity.counts[topic]
    publisher.publish(msg)
    h.wait(lambda: h.node.activity.counts[topic] > before, f'the node accepting a {topic} message')


def test_accelerations_other_order_partial(held, model, oracle):
    rng = np.random.default_rng(5)
    q, v, a = random_states(rng, ARM, model.joint_names)
    names = list(model.joint_names)
    # Named in reverse, joint3 left out (so 0), one joint the model does not have (ignored).
    given = [j for j in reversed(names) if j != 'joint3'] + ['gripper_finger_joint']
    acc = [a[names.index(j)] if j in names else 99.0 for j in given]
    send_and_count(held, 'desired_accelerations', held.pub_acc, trajectory(given, acc))
    a_expected = a.copy()
    a_expected[names.index('joint3')] = 0.0
    names_s, qs, vs = shuffled(rng, model, q, v)
    tau = held.torques(names_s, qs, vs)
    np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, a_expected), rtol=0, atol=1e-11)
    assert_close(tau, oracle.inverse_dynamics(q, v, a_expected), 1e-9, 'with accelerations')
    # M θ̈ + c + g, the contract's form, from the core's separate terms.
    parts = (model.mass_matrix(q) @ a_expected + model.coriolis_torques(q, v)
             + model.gravity_torques(q))
    np.testing.assert_allclose(tau, parts, rtol=1e-9, atol=1e-9)
    send_and_count(held, 'desired_accelerations', held.pub_acc,
                   trajectory(names, np.zeros(model.nq)))


@pytest.mark.parametrize('frame', ['', TIP, 'link4', 'link0'])
def test_tip_wrench_in_frames(held, model, oracle, frame):
    rng = np.random.default_rng(6)
    q, v, _a = random_states(rng, ARM, model.joint_names)
    w = rng.normal(0.0, 5.0, 6)
    send_and_count(held, 'tip_wrench', held.pub_wrench, wrench_msg(w, frame))
    tau = held.torques(model.joint_names, q, v)
    zero = np.zeros(model.nq)
    w_tip = w if frame in ('', TIP) else model.wrench_to_tip(q, w, frame)
    np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, zero, w_tip), rtol=0,
                               atol=1e-10)
    w_pin = w if frame in ('', TIP) else pin_tip_wrench(oracle, q, w, frame)
    ref = oracle.inverse_dynamics(q, v, zero, tip_link=TIP, tip_wrench=w_pin)
    assert_close(tau, ref, 1e-9, f'wrench in {frame or "(empty)"} vs pinocchio')
    # The wrench is what the robot exerts: it must differ from plain gravity + Coriolis.
    assert not np.allclose(tau, model.inverse_dynamics(q, v, zero), atol=1e-6)
    send_and_count(held, 'tip_wrench', held.pub_wrench, wrench_msg(np.zeros(6)))


def test_stale_inputs_count_as_absent(module_context, model):
    # Long timeouts for the fresh half, then zero set at runtime: stale at once, no sleep.
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          acceleration_timeout=30.0, wrench_timeout=30.0))
    try:
        rng = np.random.default_rng(7)
        q, v, a = random_states(rng, ARM, model.joint_names)
        w = rng.normal(0.0, 5.0, 6)
        send_and_count(h, 'desired_accelerations', h.pub_acc, trajectory(model.joint_names, a))
        send_and_count(h, 'tip_wrench', h.pub_wrench, wrench_msg(w))
        fresh = h.torques(model.joint_names, q, v)
        np.testing.assert_allclose(fresh, model.inverse_dynamics(q, v, a, w), atol=1e-10)
        results = h.set_params(acceleration_timeout=0.0, wrench_timeout=0.0)
        assert all(r.successful for r in results), results
        stale = h.torques(model.joint_names, q, v)
        np.testing.assert_allclose(stale, model.inverse_dynamics(q, v, np.zeros(7)),
                                   atol=1e-10)
    finally:
        h.close()


def test_effort_command_topic_in_joints_order(module_context, model):
    joints = ['joint7', 'joint3', 'joint1']
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP, joints=joints,
                                          effort_command_topic='effort_controller/commands'),
                command_topic='effort_controller/commands')
    try:
        h.wait(lambda: h.node._cmd_pub.get_subscription_count() > 0, 'the command subscriber')
        q, v, _a = random_states(np.random.default_rng(8), ARM, model.joint_names)
        tau = h.torques(model.joint_names, q, v)
        full = model.inverse_dynamics(q, v, np.zeros(7))
        expected = [full[model.joint_names.index(j)] for j in joints]
        np.testing.assert_allclose(tau, expected, atol=1e-12)
        assert list(h.answers[max(h.answers)].name) == joints
        h.wait(lambda: h.commands, 'a Float64MultiArray command')
        np.testing.assert_allclose(h.commands[-1], expected, atol=1e-12)
    finally:
        h.close()


def _statuses(h: Harness, name: str) -> list:
    """Return (stamp [s], level, message, values) of each status ``name`` received so far."""
    with h.cond:
        diags = list(h.diagnostics)
    return [(d.header.stamp.sec + 1e-9 * d.header.stamp.nanosec, st.level, st.message,
             {kv.key: kv.value for kv in st.values})
            for d in diags for st in d.status if st.name == name]


def test_diagnostics(module_context, model):
    """
    The /diagnostics status's values, from a node of its own with a known history.

    After a first status (no joint states yet), N states are answered and one is refused.
    Rates [Hz] times the time between statuses sum to the messages sent (refused ones count
    for joint_states); the refusal is counted under its reason; inputs never received are
    'never'; the joint_states age is at most the time since the last state was sent.
    """
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP))
    # Fully qualified, so that two robots' nodes in two namespaces are two statuses.
    name = f'{h.namespace}/inverse_dynamics: feed-forward torques'
    try:
        h.wait(lambda: _statuses(h, name), 'a first status', timeout=4.0)
        _, level, message, values = _statuses(h, name)[0]
        assert (level, message) == (DiagnosticStatus.WARN, 'no joint_states in the last second')
        assert values['joint_states age [s]'] == 'never'
        assert values['rejected total'] == '0'
        n = 20
        for _ in range(n):
            h.torques(model.joint_names, Q)
        h.send_state(['joint1'], [0.0])  # refused: model joints missing
        sent = time.monotonic()
        h.wait(lambda: any(st[3]['rejected total'] == '1' for st in _statuses(h, name)),
               'diagnostics counting the refusal', timeout=4.0)
        seen = time.monotonic()
    finally:
        h.close()
    statuses = _statuses(h, name)
    last = next(i for i, st in enumerate(statuses) if st[3]['rejected total'] == '1')
    stamp, level, message, values = statuses[last]
    assert (level, message) == (DiagnosticStatus.WARN, '1 messages refused')
    assert values['rejected joint_states/missing_joint'] == '1'
    assert not [k for k in values if k.startswith('rejected ') and k != 'rejected total'
                and k != 'rejected joint_states/missing_joint']
    assert values['model'] == model.summary()
    assert values['joints'] == ', '.join(model.joint_names)
    assert values['desired_accelerations age [s]'] == 'never'
    assert values['tip_wrench age [s]'] == 'never'
    assert 0.0 <= float(values['joint_states age [s]']) <= seen - sent
    # Σ rate · Δt over the statuses after the first (before it nothing was sent); the rates
    # are printed to 0.1 Hz, so each term is within 0.05 messages (+ stamp jitter).
    sums = dict.fromkeys(('joint_states', 'feedforward_torques', 'desired_accelerations',
                          'tip_wrench'), 0.0)
    for (t0, *_), (t1, _, _, vals) in zip(statuses[:last], statuses[1:last + 1]):
        for topic in sums:
            sums[topic] += float(vals[f'{topic} rate [Hz]']) * (t1 - t0)
    tol = 0.1 * last + 0.5
    assert abs(sums['joint_states'] - (n + 1)) <= tol, sums
    assert abs(sums['feedforward_torques'] - n) <= tol, sums
    assert sums['desired_accelerations'] == sums['tip_wrench'] == 0.0, sums
