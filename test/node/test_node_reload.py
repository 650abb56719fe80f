# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node in-process: payload and model changes at runtime, the topic, start-up refusals."""
import threading
import time

from invdyn_ros import RobotModel
from invdyn_ros.node.node import InverseDynamicsNode, StartupError
from node_harness import ARM, BUILD_TIMEOUT, Harness, NAMES, overrides, Q, unique_namespace
import numpy as np
from pin_oracle import assert_close, PinOracle, urdf_text
import pytest
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

UR = urdf_text('ur6')
HEAVY_HAND = ARM.replace('<mass value="0.73"/>', '<mass value="1.73"/>')
V = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6]
PAYLOAD = {'payload_mass': 2.5, 'payload_com': [0.01, -0.02, 0.08],
           'payload_inertia': [0.01, 0.001, 0.0, 0.012, 0.0, 0.008]}


@pytest.fixture
def arm(module_context):
    """Yield a fresh harness for arm7 with tip tool0 (each test changes its parameters)."""
    h = Harness(module_context, overrides(robot_description=ARM, tip_link='tool0'))
    yield h
    h.close()


def expected(xml: str, payload=None, tip='tool0', names=NAMES, q=Q, v=V) -> np.ndarray:
    """Return the core's τ for arm-like ``xml`` (zero accelerations, no wrench)."""
    model = RobotModel.from_urdf_string(xml, tip_link=tip)
    if payload:
        model = model.with_payload(*payload)
    return model.inverse_dynamics(q, v, np.zeros(len(q)))


def test_payload_set_at_runtime(arm):
    before = arm.torques(NAMES, Q, V)
    np.testing.assert_allclose(before, expected(ARM), atol=1e-12)
    future = arm.params.set_parameters_atomically(overrides(**PAYLOAD))
    arm.wait(future.done, 'the atomic set answer', BUILD_TIMEOUT)
    assert future.result().result.successful, future.result().result.reason
    assert arm.node.config.model.payload is not None
    loaded = arm.torques(NAMES, Q, V)
    payload = (PAYLOAD['payload_mass'], PAYLOAD['payload_com'], PAYLOAD['payload_inertia'])
    np.testing.assert_allclose(loaded, expected(ARM, payload), atol=1e-12)
    oracle = PinOracle(ARM, NAMES)
    oracle.add_payload('tool0', *payload)
    assert_close(loaded, oracle.inverse_dynamics(Q, V, np.zeros(7)), 1e-9, 'payload vs pin')
    # Back to no payload: mass and inertia zero.
    results = arm.set_params(payload_mass=0.0, payload_inertia=[0.0] * 6)
    assert all(r.successful for r in results)
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), before, atol=1e-12)


@pytest.mark.parametrize('bad, reason', [
    ({'payload_inertia': [-0.01, 0.0, 0.0, 0.01, 0.0, 0.01]}, 'payload'),
    ({'payload_inertia': [0.01, 0.0, 0.0]}, 'payload.inertia must have 6 values'),
    ({'payload_com': [0.0, float('nan'), 0.0]}, 'payload.com must be finite'),
    ({'payload_mass': 5000.0}, 'range'),  # out of the descriptor's range: refused by rclpy
    # Finite, but the model would overflow: refused by the bounds, with the reason.
    ({'payload_com': [1e300, 0.0, 0.0]}, 'payload.com must be within'),
    ({'payload_inertia': [1e300, 0.0, 0.0, 1e300, 0.0, 1e300]}, 'payload.inertia'),
])
def test_bad_payload_is_refused_and_old_stays(arm, bad, reason):
    assert all(r.successful for r in arm.set_params(payload_mass=1.0))
    before = arm.torques(NAMES, Q, V)
    (result,) = arm.set_params(**bad)
    assert not result.successful
    assert reason in result.reason
    assert arm.node.config.model.payload[0] == 1.0
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), before, atol=1e-12)


def test_warned_and_logged_refusals_both_keep_the_services(arm):
    """A warning refusal, then an error one (one logger, two severities), then answers."""
    arm.refused(lambda: arm.send_state(NAMES[:6] + NAMES[:1], Q), 'joint_states/duplicate_name',
                NAMES, Q)
    result, = arm.set_params(robot_description='<robot name="x"><link name="a">')
    assert not result.successful and 'while checking' not in result.reason, result.reason
    broken = ARM.replace('<robot name="arm7">', '<robot name="arm7"><oops>')
    result, = arm.set_params(robot_description=broken)
    assert not result.successful and 'while checking' not in result.reason, result.reason
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), expected(ARM), atol=1e-12)


def test_read_only_parameters_are_refused(arm):
    for name, value in (('tip_link', 'link5'), ('joints', ['joint1']),
                        ('gravity', [0.0, 0.0, 9.81]), ('base_link', 'link1'),
                        ('effort_command_topic', 'effort_controller/commands')):
        (result,) = arm.set_params(**{name: value})
        assert not result.successful, name
        assert 'read-only' in result.reason or 'read only' in result.reason, result.reason


def test_description_parameter_hot_reload_good_and_bad(arm):
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), expected(ARM), atol=1e-12)
    (result,) = arm.set_params(robot_description=HEAVY_HAND)
    assert result.successful, result.reason
    heavy = arm.torques(NAMES, Q, V)
    np.testing.assert_allclose(heavy, expected(HEAVY_HAND), atol=1e-12)
    assert not np.allclose(heavy, expected(ARM))
    broken = HEAVY_HAND.replace('<child link="link3"/>', '<child link="no_such_link"/>')
    assert broken != HEAVY_HAND
    (result,) = arm.set_params(robot_description=broken)
    assert not result.successful
    assert 'no_such_link' in result.reason
    (result,) = arm.set_params(robot_description='<robot name="x"><link name="a"/>')
    assert not result.successful and result.reason
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), heavy, atol=1e-12)
    assert arm.node.activity.rejected['robot_description/invalid'] == 2


def test_torques_keep_flowing_through_reloads(arm):
    # Reloads run on the worker: every state sent meanwhile is answered, by the old model or
    # the new one, whole (never a mix).
    old, new = expected(ARM), expected(HEAVY_HAND)
    stamps, stop = [], threading.Event()

    def stream():
        while not stop.is_set():
            stamps.append(arm.send_state(NAMES, Q, V))
            time.sleep(0.002)
    sender = threading.Thread(target=stream)
    sender.start()
    try:
        for xml in (HEAVY_HAND, ARM, HEAVY_HAND):
            (result,) = arm.set_params(robot_description=xml)
            assert result.successful, result.reason
    finally:
        stop.set()
        sender.join()
    arm.wait(lambda: all(s in arm.answers for s in stamps), 'answers to every streamed state')
    kinds = set()
    for s in stamps:
        tau = np.array(arm.answers[s].effort)
        kinds.add('old' if np.allclose(tau, old, atol=1e-12) else 'new')
        assert np.allclose(tau, old, atol=1e-12) or np.allclose(tau, new, atol=1e-12)
    assert kinds == {'old', 'new'}


def test_a_pending_parameter_set_does_not_block_torques(arm):
    # Deterministic, no timing: an extra set-parameters callback holds the worker until the
    # state sent meanwhile is answered. Run inline, the set would hold up the answer forever.
    release = threading.Event()

    def hold(_params):
        release.wait(timeout=30.0)
        return SetParametersResult(successful=True)
    arm.node.add_on_set_parameters_callback(hold)
    try:
        assert arm.params.wait_for_services(timeout_sec=5.0)
        future = arm.params.set_parameters(overrides(payload_mass=1.0))
        stamp = arm.send_state(NAMES, Q, V)
        arm.wait(lambda: stamp in arm.answers, 'the answer while a parameter set is pending')
        assert not future.done()
    finally:
        release.set()
        arm.node.remove_on_set_parameters_callback(hold)
    arm.wait(future.done, 'the set_parameters answer', BUILD_TIMEOUT)
    assert future.result().results[0].successful


def test_description_from_topic_and_hot_reload(module_context):
    """With description_updates any, the topic may swap in another robot altogether."""
    h = Harness(module_context, overrides(tip_link='tool0', description_updates='any'))
    try:
        assert h.node.config is None
        h.publish_description(ARM)
        h.wait(lambda: h.node.config is not None, 'the model from the topic', BUILD_TIMEOUT)
        np.testing.assert_allclose(h.torques(NAMES, Q, V), expected(ARM), atol=1e-12)
        # A bad description is refused; the running model stays.
        h.publish_description(ARM.replace('<robot name="arm7">', '<robot name="arm7"><oops>'))
        h.wait(lambda: h.node.activity.rejected.get('robot_description/invalid', 0) == 1,
               'the refusal of the bad description', BUILD_TIMEOUT)
        np.testing.assert_allclose(h.torques(NAMES, Q, V), expected(ARM), atol=1e-12)
        # Another robot: the outputs follow its joints (the joints parameter is unset).
        cfg = h.node.config
        h.publish_description(UR)
        h.wait(lambda: h.node.config is not cfg, 'the swap to ur6', BUILD_TIMEOUT)
        ur = RobotModel.from_urdf_string(UR, tip_link='tool0')
        q6 = [0.2, -1.0, 1.2, -0.3, 0.4, 2.5]
        tau = h.torques(ur.joint_names, q6, [0.0] * 6)
        np.testing.assert_allclose(tau, ur.gravity_torques(q6), atol=1e-12)
        assert list(h.answers[max(h.answers)].name) == list(ur.joint_names)
    finally:
        h.close()


def _refused_updates(h: Harness) -> int:
    return h.node.activity.rejected.get('robot_description/not_allowed', 0)


def test_same_joints_takes_a_new_inertia_and_refuses_another_robot(module_context):
    """The default, same_joints: a heavier hand is applied, ur6 (six other joints) refused."""
    h = Harness(module_context, overrides(tip_link='tool0'))
    try:
        h.publish_description(ARM)
        h.wait(lambda: h.node.config is not None, 'the model from the topic', BUILD_TIMEOUT)
        h.publish_description(HEAVY_HAND)
        h.wait(lambda: h.node.config.settings.robot_description == HEAVY_HAND,
               'the heavier hand applied', BUILD_TIMEOUT)
        np.testing.assert_allclose(h.torques(NAMES, Q, V), expected(HEAVY_HAND), atol=1e-12)
        h.publish_description(UR)
        h.wait(lambda: _refused_updates(h) == 1, 'the refusal of ur6', BUILD_TIMEOUT)
        np.testing.assert_allclose(h.torques(NAMES, Q, V), expected(HEAVY_HAND), atol=1e-12)
        result, = h.set_params(robot_description=UR)
        assert not result.successful
        assert result.reason == ("description_updates is 'same_joints': it has 6 joints, the "
                                 'running model 7'), result.reason
        prismatic = ARM.replace('name="joint4" type="revolute"', 'name="joint4" type="prismatic"')
        assert prismatic != ARM
        result, = h.set_params(robot_description=prismatic)
        assert not result.successful and "its joint 4 is 'joint4' (prismatic), the running " \
            "model's 'joint4' (revolute)" in result.reason, result.reason
        assert _refused_updates(h) == 3
        h.wait(lambda: any(kv.key == 'description updates' and kv.value.startswith(
            "same_joints; last refused: description_updates is 'same_joints': its joint 4")
            for d in h.diagnostics for st in d.status for kv in st.values),
            'the refusal in /diagnostics')
    finally:
        h.close()


def test_first_keeps_the_first_model(module_context):
    """description_updates first: no later description is built or applied, however alike."""
    h = Harness(module_context, overrides(tip_link='tool0', description_updates='first'))
    try:
        h.publish_description(ARM)
        h.wait(lambda: h.node.config is not None, 'the model from the topic', BUILD_TIMEOUT)
        first = h.node.config
        h.publish_description(HEAVY_HAND)
        h.wait(lambda: _refused_updates(h) == 1, 'the refusal of the second', BUILD_TIMEOUT)
        result, = h.set_params(robot_description=HEAVY_HAND)
        assert not result.successful and "'first'" in result.reason
        result, = h.set_params(payload_mass=1.0)   # not a description: still settable
        assert result.successful
        h.wait(lambda: h.node.config is not first, 'the payload applied', BUILD_TIMEOUT)
        assert h.node.config.settings.robot_description == ARM
    finally:
        h.close()


def test_description_latched_before_the_node_starts(module_context):
    ns = unique_namespace()
    publisher = rclpy.create_node('robot_state_publisher', context=module_context, namespace=ns)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publisher.create_publisher(String, 'robot_description', latched).publish(String(data=ARM))
    h = Harness(module_context, overrides(tip_link='tool0'), namespace=ns)
    try:
        h.wait(lambda: h.node.config is not None, 'the latched model', BUILD_TIMEOUT)
        np.testing.assert_allclose(h.torques(NAMES, Q, V), expected(ARM), atol=1e-12)
    finally:
        h.close()
        publisher.destroy_node()


def test_payload_set_before_the_model_arrives(module_context):
    h = Harness(module_context, overrides(tip_link='tool0'))
    try:
        assert all(r.successful for r in h.set_params(payload_mass=1.5))
        h.publish_description(ARM)
        h.wait(lambda: h.node.config is not None, 'the model from the topic', BUILD_TIMEOUT)
        assert h.node.config.model.payload[0] == 1.5
        np.testing.assert_allclose(h.torques(NAMES, Q, V),
                                   expected(ARM, (1.5, [0, 0, 0], [0] * 6)), atol=1e-12)
    finally:
        h.close()


@pytest.mark.parametrize('params, culprit', [
    ({'robot_description': ARM.replace('type="revolute"', 'type="planar"', 1)}, 'planar'),
    ({'robot_description': ARM, 'tip_link': 'tool9'}, 'tool9'),
    ({'robot_description': ARM, 'joints': ['joint1', 'elbow']}, 'elbow'),
    ({'robot_description': ARM, 'gravity': [0.0, -9.81]}, 'gravity'),
    ({'robot_description': ARM, 'payload_mass': 1.0}, 'tip_link'),
    ({'robot_description': ARM, 'effort_command_topic': 'bad topic'}, 'bad topic'),
])
def test_bad_start_raises_naming_the_culprit(module_context, params, culprit):
    with pytest.raises(StartupError, match=culprit):
        InverseDynamicsNode(context=module_context, parameter_overrides=overrides(**params))
