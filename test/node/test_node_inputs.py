# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node in-process over real DDS: every kind of bad input is refused, counted, survived."""
import struct
import time

from diagnostic_msgs.msg import DiagnosticStatus
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio.bags import ros2_typestore
from invdyn_ros.live.torque_path import MAX_WRENCH
from node_harness import ARM, BUILD_TIMEOUT, Harness, NAMES, overrides, Q, trajectory, wrench_msg
import numpy as np
from pin_oracle import urdf_text
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory


def raw_state(h: Harness, names, position, velocity=()):
    """Return a callable publishing a JointState as given, answering its stamp."""
    return lambda: h.send_state(names, position, velocity)


def with_value(index: int, value: float):
    """Return Q with one value replaced."""
    q = list(Q)
    q[index] = value
    return q


BAD_STATES = {
    'nan_position': ('nonfinite', NAMES, with_value(3, float('nan')), ()),
    'inf_velocity': ('nonfinite', NAMES, Q, with_value(6, float('inf'))),
    'short_position': ('length_mismatch', NAMES, Q[:-1], ()),
    'long_velocity': ('length_mismatch', NAMES, Q, Q + [0.0]),
    'duplicate_name': ('duplicate_name', NAMES + ['joint2'], Q + [0.3], ()),
    'missing_joint': ('missing_joint', NAMES[:-1] + ['gripper'], Q, ()),
    'huge_velocity': ('overflow', NAMES, Q, [1e200] * 7),  # finite, but τ overflows
}


@pytest.mark.parametrize('case', sorted(BAD_STATES))
def test_bad_joint_state(arm, case):
    key, names, q, v = BAD_STATES[case]
    arm.refused(raw_state(arm, names, q, v), f'joint_states/{key}', NAMES, Q)


def test_refusals_warn_once_per_second_naming_the_fault(module_context, capfd):
    h = Harness(module_context, overrides(robot_description=ARM))  # throttle state of its own
    try:
        for _ in range(5):
            raw_state(h, NAMES, with_value(1, float('nan')))()
        h.wait(lambda: h.node.activity.rejected.get('joint_states/nonfinite', 0) == 5,
               'five refusals')
        h.torques(NAMES, Q)
    finally:
        h.close()
    err = capfd.readouterr().err
    warnings = [line for line in err.splitlines()
                if 'refused a joint_states message (nonfinite)' in line]
    assert 1 <= len(warnings) <= 2, err  # throttled; a second may start inside the burst
    assert 'joint2' in warnings[0] and 'NaN' in warnings[0] and 'WARN' in warnings[0]


def patched(buf: bytes, offset: int, value: bytes) -> bytes:
    """Return ``buf`` with ``value`` written at ``offset``."""
    return buf[:offset] + value + buf[offset + len(value):]


def cdr(msgtype: str, **fields) -> bytes:
    """Return a message serialised by rosbags (an independent CDR writer)."""
    store = ros2_typestore()
    types = store.types
    stamp = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=3, nanosec=0),
        frame_id=fields.pop('frame_id', ''))
    return bytes(store.serialize_cdr(types[msgtype](header=stamp, **fields), msgtype))


def joint_state_cdr(position, names=NAMES) -> bytes:
    """Return a JointState's CDR bytes."""
    return cdr('sensor_msgs/msg/JointState', name=list(names), position=np.array(position),
               velocity=np.zeros(0), effort=np.zeros(0))


# A good state, then broken by hand. Offsets: encapsulation (4), stamp (8), frame_id '' (length
# 4 + NUL, padded: 20), name count (4), then each 'jointN' as length (4) + 7 bytes, padded to
# 12; positions count at 108, values from 116.
GOOD = joint_state_cdr(Q)
MALFORMED_STATES = {
    'truncated': (GOOD[:-5], 'malformed'),
    'name_length_past_the_end': (patched(GOOD, 36, struct.pack('<I', 2 ** 30)), 'malformed'),
    'name_not_utf8': (patched(GOOD, 28, b'\xff\xfe'), 'malformed'),
    'names_past_the_end': (patched(GOOD, 20, struct.pack('<I', 10 ** 9)), 'malformed'),
    'positions_past_the_end': (patched(GOOD, 108, struct.pack('<I', 10 ** 6)), 'malformed'),
    'header_only': (GOOD[:12], 'malformed'),
    'not_plain_cdr': (b'\x00\x07' + GOOD[2:], 'malformed'),
    # Well-formed CDR with a sequence longer than the joint count: the length check refuses it.
    'more_positions_than_names': (joint_state_cdr(Q + [0.5]), 'length_mismatch'),
}


@pytest.mark.parametrize('case', sorted(MALFORMED_STATES))
def test_malformed_cdr_joint_state_published_as_bytes(arm, case):
    buf, key = MALFORMED_STATES[case]
    arm.refused(lambda: arm.pub_js.publish(buf), f'joint_states/{key}', NAMES, Q)


def test_malformed_cdr_on_the_other_inputs(arm, model):
    types = ros2_typestore().types
    point = types['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=np.zeros(0), velocities=np.zeros(0), accelerations=np.ones(7),
        effort=np.zeros(0), time_from_start=types['builtin_interfaces/msg/Duration'](
            sec=0, nanosec=0))
    trajectory_bytes = cdr('trajectory_msgs/msg/JointTrajectory', joint_names=NAMES,
                           points=[point])
    vec = types['geometry_msgs/msg/Vector3']
    wrench_bytes = cdr('geometry_msgs/msg/WrenchStamped', frame_id='tool0', wrench=types[
        'geometry_msgs/msg/Wrench'](force=vec(1.0, 2.0, 3.0), torque=vec(0.0, 0.0, 0.0)))
    cases = [(arm.pub_acc, trajectory_bytes[:-6], 'desired_accelerations/malformed'),
             (arm.pub_acc, patched(trajectory_bytes, 108, struct.pack('<I', 10 ** 7)),
              'desired_accelerations/malformed'),
             (arm.pub_wrench, wrench_bytes[:-8], 'tip_wrench/malformed'),
             (arm.pub_wrench, patched(wrench_bytes, 16, b'\xc3\x28'), 'tip_wrench/malformed')]
    for pub, buf, key in cases:
        arm.refused(lambda: pub.publish(buf), key, NAMES, Q)
    good = arm.answers[max(arm.answers)]
    np.testing.assert_allclose(good.effort, model.gravity_torques(Q), atol=1e-12)


def accel_publisher(h: Harness, msg: JointTrajectory):
    """Return a callable publishing ``msg`` on desired_accelerations."""
    def publish():
        h.pub_acc.publish(msg)
    return publish


BAD_ACCELERATIONS = {
    'no_points': ('malformed', JointTrajectory(joint_names=NAMES)),
    'short': ('malformed', trajectory(NAMES, [1.0] * 6)),
    'duplicate': ('malformed', trajectory(NAMES + ['joint1'], [1.0] * 8)),
    'unknown_only': ('malformed', trajectory(['gripper', 'wheel'], [1.0, 2.0])),
    'nan': ('nonfinite', trajectory(NAMES, [1.0] * 6 + [float('nan')])),
    'huge': ('overflow', trajectory(NAMES, [1.0] * 6 + [1e300])),
}


@pytest.mark.parametrize('case', sorted(BAD_ACCELERATIONS))
def test_bad_accelerations(arm, model, case):
    key, msg = BAD_ACCELERATIONS[case]
    arm.refused(accel_publisher(arm, msg), f'desired_accelerations/{key}', NAMES, Q)
    # The refused accelerations were not used: the answer is gravity compensation.
    good = arm.answers[max(arm.answers)]
    np.testing.assert_allclose(good.effort, model.gravity_torques(Q), atol=1e-12)


BAD_WRENCHES = {
    'nan': ('nonfinite', wrench_msg([0, 0, float('nan'), 1, 2, 3])),
    'unknown_frame': ('unknown_frame', wrench_msg([0, 0, 0, 1, 2, 3], 'world_frame')),
    # Refused on arrival by the input bound, before any re-expression (for that path see
    # test_wrench_whose_re_expression_overflows).
    'beyond_bound': ('overflow', wrench_msg([0, 0, 0, 1, 2 * MAX_WRENCH, 3], 'link0')),
}


@pytest.mark.parametrize('case', sorted(BAD_WRENCHES))
def test_bad_wrench(arm, model, case):
    key, msg = BAD_WRENCHES[case]
    arm.refused(lambda: arm.pub_wrench.publish(msg), f'tip_wrench/{key}', NAMES, Q)
    good = arm.answers[max(arm.answers)]
    np.testing.assert_allclose(good.effort, model.gravity_torques(Q), atol=1e-12)


def test_wrench_whose_re_expression_overflows(module_context, capfd):
    """
    A wrench within the input bound whose re-expression at the tip is not finite.

    With |components| <= MAX_WRENCH, (Rᵀ(m − p × f), Rᵀf) stays finite on a robot of revolute
    joints: |p| is bounded by its link offsets (each <= 1e6 m in a URDF that loads). A prismatic
    joint between the wrench's frame and the tip makes |p| its joint position, and a JointState
    position has no bound but being finite: the hand's thumb slide at 1e300 m puts thumb_tip
    1e300 m from the palm and p × f overflows. The wrench is accepted on arrival; the joint
    state that meets it is refused under tip_wrench/overflow (the wrench's fault, as the node
    says) and not answered, and the next sane state is answered with the wrench.
    """
    hand = urdf_text('hand')
    model = RobotModel.from_urdf_string(hand, tip_link='thumb_tip')
    names = list(model.joint_names)
    q = [0.2, -0.3, 0.4, 0.5, 0.01, 0.3, 0.6]
    w = [0.0, 0.0, 0.0, MAX_WRENCH, -MAX_WRENCH, MAX_WRENCH]  # at the bound, not beyond
    # The wrench held for a minute: the default 0.1 s can expire on a loaded machine.
    h = Harness(module_context, overrides(robot_description=hand, tip_link='thumb_tip',
                                          wrench_timeout=60.0))
    try:
        accepted = h.node.activity.counts['tip_wrench']
        h.pub_wrench.publish(wrench_msg(w, 'palm'))
        h.wait(lambda: h.node.activity.counts['tip_wrench'] > accepted, 'the wrench accepted')
        assert h.node.activity.rejected == {}
        far = list(q)
        far[names.index('thumb_slide_joint')] = 1e300
        h.refused(lambda: h.send_state(names, far), 'tip_wrench/overflow', names, q)
        assert set(h.node.activity.rejected) == {'tip_wrench/overflow'}
        good = h.answers[max(h.answers)]
        expected = model.inverse_dynamics(q, np.zeros(7), np.zeros(7),
                                          model.wrench_to_tip(q, w, 'palm'))
        assert np.abs(expected).max() > 1e6  # the wrench is in the answer
        np.testing.assert_allclose(good.effort, expected, rtol=1e-12, atol=0)
    finally:
        h.close()
    assert 're-expressed at the tip is not finite' in capfd.readouterr().err


def test_nan_acceleration_of_a_non_model_joint_is_ignored(held, model):
    names = NAMES + ['gripper']
    acc = [0.0] * 6 + [2.0, float('nan')]
    before = held.node.activity.counts['desired_accelerations']
    held.pub_acc.publish(trajectory(names, acc))
    held.wait(lambda: held.node.activity.counts['desired_accelerations'] > before,
              'the trajectory accepted')
    expected = model.inverse_dynamics(Q, np.zeros(7), acc[:7])
    np.testing.assert_allclose(held.torques(NAMES, Q), expected, atol=1e-10)


def test_incompatible_publisher_is_reported(module_context, capfd):
    # The QoS-event handler of joint_states runs wherever the executor puts the hot inputs.
    h = Harness(module_context, overrides(robot_description=ARM))
    try:
        h.peer.create_publisher(JointState, 'joint_states', QoSProfile(
            depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
        seen = ''
        deadline = time.monotonic() + 10.0
        while 'offering incompatible QoS' not in seen and time.monotonic() < deadline:
            time.sleep(0.1)
            seen += capfd.readouterr().err
        assert "topic 'joint_states', offering incompatible QoS" in seen, seen
    finally:
        h.close()


def test_hot_subscription_made_while_spinning_is_served(arm):
    # What a managed node does on activation: the executor must pick the new entity up.
    from std_msgs.msg import String
    got = []
    sub = arm.node.create_subscription(String, 'late_input', lambda m: got.append(m.data), 10,
                                       callback_group=arm.node.hot_group)
    pub = arm.peer.create_publisher(String, 'late_input', 10)
    try:
        arm.wait(lambda: pub.get_subscription_count() > 0, 'the late subscription')
        deadline = time.monotonic() + 10.0
        while not got and time.monotonic() < deadline:
            pub.publish(String(data='hello'))
            time.sleep(0.05)
        assert got and got[0] == 'hello'
    finally:
        arm.peer.destroy_publisher(pub)
        arm.node.destroy_subscription(sub)
    arm.torques(NAMES, Q)  # and the node goes on


def test_wrench_without_tip_link(module_context):
    h = Harness(module_context, overrides(robot_description=ARM))
    try:
        h.refused(lambda: h.pub_wrench.publish(wrench_msg([0, 0, 0, 1, 2, 3])),
                  'tip_wrench/no_tip_link', NAMES, Q)
    finally:
        h.close()


def test_state_before_any_model_is_refused(module_context):
    h = Harness(module_context, overrides())  # waits for the robot_description topic
    try:
        before = h.node.activity.rejected.get('joint_states/no_model', 0)
        stamp = h.send_state(NAMES, Q)
        h.wait(lambda: h.node.activity.rejected.get('joint_states/no_model', 0) > before,
               'a refusal')
        h.wait(lambda: any(status.level == DiagnosticStatus.ERROR
                           and status.hardware_id == '' and 'no robot model' in status.message
                           for diag in h.diagnostics for status in diag.status),
               'an ERROR status without a model')
        h.publish_description(ARM)
        h.wait(lambda: h.node.config is not None, 'the model from the topic', BUILD_TIMEOUT)
        h.torques(NAMES, Q)
        assert stamp not in h.answers
    finally:
        h.close()
