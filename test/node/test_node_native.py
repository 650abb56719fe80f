# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's compiled joint-state path (node/native_path.py) in-process over real DDS.

Which path answered is read from ``node.native.counts()[1]`` (torques the compiled callback
published): the first message of a layout is Python's, the following ones of that layout are
the compiled path's. Its answers are checked against the core (``RobotModel.inverse_dynamics``)
and Pinocchio; its refusals against a node on the Python path fed the same messages.
Flow, reloads, diagnostics and the lifecycle: test_node_native_flow.py.
"""
import time

from invdyn_ros import ModelParameters, RobotModel
from native_support import compiled, first_then_compiled, settle
from node_harness import ARM, Harness, NAMES, overrides, Q, trajectory, wrench_msg
import numpy as np
from pin_oracle import assert_close, random_states
import pytest
import test_node_inputs as inputs
from test_node_params import FILE   # the parameters file those tests load

TIP = 'tool0'
HELD = 2.0
"""acceleration_timeout and wrench_timeout [s] of the held-inputs harness."""


def test_the_pass_runs_its_hot_path(arm, hot_path):
    assert arm.node.hot_path == hot_path
    assert (arm.node.native is None) == (hot_path == 'python')


def shuffled(rng, names, q, v, extra=()):
    """Return (names, q, v) permuted by ``rng``, with ``extra`` names carrying NaN."""
    names = list(names) + list(extra)
    qs = list(q) + [float('nan')] * len(extra)
    vs = list(v) + [float('inf')] * len(extra)
    order = rng.permutation(len(names))
    return [names[i] for i in order], [qs[i] for i in order], [vs[i] for i in order]


LAYOUTS = ('model_order', 'no_velocity', 'shuffled', 'extra_name', 'many_extra_names')
EXTRA = {'extra_name': ('gripper_finger_joint',),
         # About 3 kB: more than a ring slot's first buffer (rmw grows it on take).
         'many_extra_names': tuple(f'conveyor_{i:03d}_belt_joint' for i in range(80))}


@pytest.mark.parametrize('layout', LAYOUTS)
def test_compiled_answers_equal_core_and_pinocchio(arm, model, oracle, native_only, layout):
    rng = np.random.default_rng(LAYOUTS.index(layout))
    extra = EXTRA.get(layout, ())
    zero = np.zeros(7)

    def one():
        q, v, _a = random_states(rng, ARM, model.joint_names)
        if layout == 'no_velocity':
            v = zero
        names, qs, vs = NAMES, list(q), list(v)
        if layout not in ('model_order', 'no_velocity'):   # one permutation: one layout
            names, qs, vs = shuffled(np.random.default_rng(1), NAMES, q, v, extra)
        tau = arm.torques(names, qs, [] if layout == 'no_velocity' else vs)
        np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, zero), rtol=0, atol=1e-12)
        assert_close(tau, oracle.inverse_dynamics(q, v, zero), 1e-9, f'{layout} vs pinocchio')
    # Another layout first, so that this one is new to the node whatever ran before.
    arm.torques(NAMES[::-1], Q[::-1])
    first_then_compiled(arm, one, 6)
    answer = arm.answers[max(arm.answers)]
    assert list(answer.name) == NAMES and len(answer.position) == len(answer.velocity) == 0


@pytest.fixture
def held(module_context):
    """Yield a harness whose accelerations and tip wrench are held HELD seconds."""
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          acceleration_timeout=HELD, wrench_timeout=HELD))
    yield h
    h.close()


def accept(h: Harness, topic: str, publisher, msg) -> float:
    """Publish ``msg``, wait for the node to accept it; return the acceptance time [s]."""
    before = h.node.activity.counts[topic]
    publisher.publish(msg)
    h.wait(lambda: h.node.activity.counts[topic] > before, f'the node accepting {topic}')
    return h.node.activity.last[topic]


def test_held_accelerations_and_tip_wrench(held, model, oracle, native_only):
    rng = np.random.default_rng(11)
    h = held
    q, v, a = random_states(rng, ARM, model.joint_names)
    w = rng.normal(0.0, 5.0, 6)
    h.torques(NAMES, Q, [0.0] * 7)   # the layout known: the inputs below change only them
    settle(h)
    t_acc = accept(h, 'desired_accelerations', h.pub_acc, trajectory(NAMES, a))
    t_w = accept(h, 'tip_wrench', h.pub_wrench, wrench_msg(w, TIP))
    settle(h)
    before = compiled(h)
    for k in range(5):
        tau = h.torques(NAMES, q + 0.01 * k, v)
        expected = model.inverse_dynamics(q + 0.01 * k, v, a, w)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12)
    assert_close(tau, oracle.inverse_dynamics(q + 0.04, v, a, TIP, w), 1e-9, 'held vs pin')
    assert time.monotonic() < min(t_acc, t_w) + HELD, 'too slow to test the held inputs'
    h.wait(lambda: compiled(h) == before + 5, 'five compiled answers with held inputs')
    # Past both timeouts: dropped, on the compiled path still.
    sleep_until(max(t_acc, t_w) + HELD + 0.05)
    before = compiled(h)
    tau = h.torques(NAMES, q, v)
    np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, np.zeros(7)), rtol=0,
                               atol=1e-12)
    h.wait(lambda: compiled(h) == before + 1, 'the stale inputs answered compiled')
    # A wrench in link4 is re-expressed at each state's θ, compiled, while it is held.
    t_w = accept(h, 'tip_wrench', h.pub_wrench, wrench_msg(w, 'link4'))
    settle(h)
    before = compiled(h)
    for k in range(3):
        tau = h.torques(NAMES, q + 0.01 * k, v)
        at = q + 0.01 * k
        expected = model.inverse_dynamics(at, v, np.zeros(7), model.wrench_to_tip(at, w, 'link4'))
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-10)
    assert compiled(h) == before + 3, 'a wrench in another frame left to Python'
    sleep_until(t_w + HELD + 0.05)
    first_then_compiled(h, lambda: h.torques(NAMES, Q, v), 3, first=False)


def sleep_until(t: float) -> None:
    """Sleep until time.monotonic() reaches ``t``."""
    time.sleep(max(0.0, t - time.monotonic()))


def test_friction_and_armature_on_the_compiled_path(module_context, tmp_path, native_only):
    path = tmp_path / 'arm7_params.yaml'
    path.write_text(FILE)
    rigid = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    core = rigid.with_parameters(ModelParameters.from_yaml(str(path)))
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          model_parameters_file=str(path),
                                          acceleration_timeout=60.0))
    try:
        rng = np.random.default_rng(12)
        a = rng.normal(0.0, 3.0, 7)
        accept(h, 'desired_accelerations', h.pub_acc, trajectory(NAMES, a))

        def one():
            q, v, _a = random_states(rng, ARM, core.joint_names)
            tau = h.torques(NAMES, q, v)
            np.testing.assert_allclose(tau, core.inverse_dynamics(q, v, a), rtol=0, atol=1e-12)
            extra = tau - rigid.inverse_dynamics(q, v, a)
            assert abs(extra[1]) > 0.1, 'friction and armature missing'
        first_then_compiled(h, one, 5)
        # An overflow in the joint terms: refused, not answered, by either path.
        before = compiled(h)
        h.refused(lambda: h.send_state(NAMES, Q, [1e200] * 7), 'joint_states/overflow',
                  NAMES, Q)
        assert compiled(h) == before
    finally:
        h.close()


def bad_inputs():
    """Return (name, publish(h) -> stamp or None) of every refusal kind of test_node_inputs."""
    cases = []
    for name, (_key, names, q, v) in sorted(inputs.BAD_STATES.items()):
        cases.append((name, lambda h, names=names, q=q, v=v: h.send_state(names, q, v)))
    for name, (buf, _key) in sorted(inputs.MALFORMED_STATES.items()):
        cases.append((name, lambda h, buf=buf: h.pub_js.publish(buf)))
    return cases


def test_every_refusal_still_refused_once_compiled(module_context, monkeypatch, native_only):
    """
    The same messages to a node on the compiled path and one on the Python path.

    Before each bad message the compiled path answers the good layout (NAMES, Q, 7
    velocities, the layout of the NaN, inf and overflow cases): the bad one must be refused
    with the same key and counters as the Python node counts, and never answered.
    """
    fast = Harness(module_context, overrides(robot_description=ARM))
    monkeypatch.setenv('INVDYN_HOT_PATH', 'python')
    slow = Harness(module_context, overrides(robot_description=ARM))
    v0 = [0.0] * 7
    monkeypatch.undo()
    try:
        assert slow.node.native is None and fast.node.native is not None
        for name, publish in bad_inputs():
            for h in (fast, slow):
                h.torques(NAMES, Q, v0)
            settle(fast)
            before = compiled(fast)
            for h in (fast, slow):
                h.torques(NAMES, Q, v0)
            fast.wait(lambda: compiled(fast) == before + 1, f'{name}: a compiled answer first')
            for h in (fast, slow):
                count = sum(h.node.activity.rejected.values())
                bad = publish(h)
                h.wait(lambda: sum(h.node.activity.rejected.values()) > count,
                       f'{name} refused')
                h.torques(NAMES, Q, v0)   # ordered: the bad one was handled before
                assert bad is None or bad not in h.answers, f'{name} answered'
            assert fast.node.activity.rejected == slow.node.activity.rejected, name
        assert set(fast.node.activity.rejected) == {
            f'joint_states/{key}' for key, *_ in inputs.BAD_STATES.values()} | {
            f'joint_states/{key}' for _, key in inputs.MALFORMED_STATES.values()}
        for key in ('joint_states', 'feedforward_torques'):
            js = slow.node.activity.counts[key]
            native = fast.node.native.counts()[0 if key == 'joint_states' else 1]
            assert fast.node.activity.counts[key] + native == js, key
    finally:
        fast.close()
        slow.close()


def test_effort_command_topic_on_the_compiled_path(module_context, model, native_only):
    # Every model joint, in another order (with fewer, the others' values are held for partial
    # states, which only Python does).
    joints = ['joint7', 'joint3', 'joint1', 'joint5', 'joint2', 'joint6', 'joint4']
    topic = 'effort_controller/commands'
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP, joints=joints,
                                          effort_command_topic=topic), command_topic=topic)
    try:
        h.wait(lambda: h.node._cmd_pub.get_subscription_count() > 0, 'the command subscriber')
        rng = np.random.default_rng(13)
        sent = []

        def one():
            q, v, _a = random_states(rng, ARM, model.joint_names)
            full = model.inverse_dynamics(q, v, np.zeros(7))
            expected = [full[model.joint_names.index(j)] for j in joints]
            tau = h.torques(NAMES, q, v)
            np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12)
            assert list(h.answers[max(h.answers)].name) == joints
            sent.append(expected)
        first_then_compiled(h, one, 5)
        h.wait(lambda: len(h.commands) >= len(sent), 'a command per answer')
        assert len(h.commands) == len(sent)
        for got, expected in zip(h.commands, sent):
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    finally:
        h.close()


def test_live_gravity_on_the_compiled_path(module_context, model, native_only):
    from geometry_msgs.msg import Vector3Stamped
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          gravity_topic='imu/gravity'))
    try:
        pub = h.peer.create_publisher(Vector3Stamped, 'imu/gravity', 10)
        h.wait(lambda: pub.get_subscription_count() > 0, 'the gravity subscription')
        rng = np.random.default_rng(14)
        for g in ([0.0, 0.0, -9.81], [1.2, -2.0, -9.5], [-3.0, 0.5, -9.2]):
            msg = Vector3Stamped()
            msg.vector.x, msg.vector.y, msg.vector.z = g
            before = h.node.activity.counts.get('gravity', 0)
            pub.publish(msg)
            h.wait(lambda: h.node.activity.counts.get('gravity', 0) > before, 'gravity taken')
            tilted = model.with_gravity(np.array(g))

            def one():
                q, v, _a = random_states(rng, ARM, model.joint_names)
                tau = h.torques(NAMES, q, v)
                np.testing.assert_allclose(tau, tilted.inverse_dynamics(q, v, np.zeros(7)),
                                           rtol=0, atol=1e-12)
            # A new configuration (its gravity): the first state may be Python's (or the
            # context is carried over to it), the next ones are the compiled path's.
            one()
            first_then_compiled(h, one, 3, first=False)
    finally:
        h.close()


def test_a_subset_of_joints_on_the_compiled_path_holds_the_others(module_context, model,
                                                                  native_only):
    # `joints` leaves joint6 and joint7 out: full states are answered compiled, and their
    # joint6/joint7 values are held for partial states (joints 1-5 only), as Python holds them;
    # the partial states too are answered compiled, after their layout's first.
    joints = NAMES[:5]
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP, joints=joints))
    try:
        rng = np.random.default_rng(15)
        last = {}

        def one():
            q, v, _a = random_states(rng, ARM, model.joint_names)
            tau = h.torques(NAMES, q, v)
            np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, np.zeros(7))[:5],
                                       rtol=0, atol=1e-12)
            last['q'], last['v'] = q, v
        first_then_compiled(h, one, 5)

        def partial():
            q, v, _a = random_states(rng, ARM, model.joint_names)
            q[5:], v[5:] = last['q'][5:], last['v'][5:]   # what the last full state held
            tau = h.torques(joints, q[:5], v[:5])
            np.testing.assert_allclose(tau, model.inverse_dynamics(q, v, np.zeros(7))[:5],
                                       rtol=0, atol=1e-12)
        first_then_compiled(h, partial, 5)
    finally:
        h.close()
