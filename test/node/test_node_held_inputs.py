# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node over real DDS with its held inputs: trajectories, gripper, live gravity.

Trajectories sampled per joint state (feedforward_state measured and desired), their refusals,
a gripper on its own publisher, gravity_topic. Oracles: closed-form polynomials, Pinocchio.
"""
import math
import time

from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from invdyn_ros import ModelParameters, RobotModel
from native_support import compiled
from node_harness import ARM, Harness, NAMES, overrides, Q
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states, urdf_text
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

NS = 1_000_000_000
START = (2000, 0)
"""The trajectories' header stamp (sec, nanosec); joint states are stamped around it."""


def poly(coeffs, t, d=0):
    """Return the d-th derivative of sum c_i t^i at t (coeffs (deg+1, m))."""
    c = np.asarray(coeffs, float)
    for _ in range(d):
        c = c[1:] * np.arange(1, len(c))[:, None]
    return sum(c[i] * t ** i for i in range(len(c)))


def trajectory(names, times, p=None, v=None, a=None, stamp=START) -> JointTrajectory:
    """Return a JointTrajectory with a point at each of ``times`` [s]."""
    msg = JointTrajectory(joint_names=list(names))
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    for k, t in enumerate(times):
        sec = math.floor(t)
        point = JointTrajectoryPoint(time_from_start=Duration(
            sec=sec, nanosec=int(round((t - sec) * NS))))
        for field, values in (('positions', p), ('velocities', v), ('accelerations', a)):
            if values is not None:
                setattr(point, field, [float(x) for x in values[k]])
        msg.points.append(point)
    return msg


def send_at(h: Harness, names, q, v, stamp_ns: int):
    """Publish a JointState stamped ``stamp_ns`` and return its (sec, nanosec)."""
    stamp = (stamp_ns // NS, stamp_ns % NS)
    msg = JointState(name=list(names), position=[float(x) for x in q],
                     velocity=[float(x) for x in v])
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    h.pub_js.publish(msg)
    return stamp


@pytest.fixture(scope='module')
def model():
    """Return the core model of arm7."""
    return RobotModel.from_urdf_string(ARM)


def compiled_since(h: Harness, hot_path: str):
    """Return a function: how many torques the compiled callback published since this call."""
    if hot_path != 'native':
        return lambda: None
    before = compiled(h)
    return lambda: compiled(h) - before


@pytest.mark.parametrize('state', ['measured', 'desired'])
def test_trajectory_sampled_at_each_stamp_against_pinocchio(module_context, model, state,
                                                            hot_path):
    """On the native pass the compiled callback samples it (all but a layout's first state)."""
    h = Harness(module_context, overrides(robot_description=ARM, feedforward_state=state))
    try:
        oracle = PinOracle(ARM, model.joint_names)
        rng = np.random.default_rng(4 if state == 'desired' else 5)
        coeffs = rng.normal(0.0, 0.4, (6, 7))
        times = np.linspace(0.2, 1.2, 6)
        order = rng.permutation(7)
        msg = trajectory([NAMES[i] for i in order], times,
                         p=poly(coeffs, times[:, None])[:, order],
                         v=poly(coeffs, times[:, None], 1)[:, order],
                         a=poly(coeffs, times[:, None], 2)[:, order])
        before = h.node.activity.counts['desired_accelerations']
        h.pub_acc.publish(msg)
        h.wait(lambda: h.node.activity.counts['desired_accelerations'] > before,
               'the trajectory accepted')
        start = START[0] * NS
        sent = []
        since = compiled_since(h, hot_path)
        for _ in range(25):  # random stamps, in random order, inside the trajectory
            stamp_ns = start + int(rng.integers(int(0.2 * NS), int(1.2 * NS)))
            q, v, _ = random_states(rng, ARM, model.joint_names)
            stamp = send_at(h, NAMES, q, v, stamp_ns)
            h.wait(lambda: stamp in h.answers, f'the answer to {stamp}')
            sent.append((stamp, stamp_ns, q, v))
        for stamp, stamp_ns, q, v in sent:
            t = (stamp_ns - start) / NS
            qd, vd, ad = (poly(coeffs, t, d) for d in range(3))
            ref = (oracle.inverse_dynamics(qd, vd, ad) if state == 'desired'
                   else oracle.inverse_dynamics(q, v, ad))
            assert_close(np.array(h.answers[stamp].effort), ref, 1e-8, f'{state}, t={t:.3f}')
        assert not h.node.activity.rejected
        assert since() in (None, len(sent) - 1, len(sent)), since()
        if state == 'desired':
            # Accelerations only: the measured state, and the diagnostics say so.
            h.pub_acc.publish(trajectory(NAMES, [0.0, 1.0], a=[np.zeros(7), np.ones(7)]))
            h.wait(lambda: 'no positions' in h.node.path.state_note, 'the fallback noted')
            h.wait(lambda: any(kv.key == 'feedforward state' and 'measured' in kv.value
                               for d in h.diagnostics for s in d.status for kv in s.values),
                   'the fallback in /diagnostics', 3.0)
            stamp = send_at(h, NAMES, Q, [0.0] * 7, start + NS // 2)
            h.wait(lambda: stamp in h.answers, 'the answer')
            ref = oracle.inverse_dynamics(np.array(Q), np.zeros(7), np.full(7, 0.5))
            assert_close(np.array(h.answers[stamp].effort), ref, 1e-8, 'fallback')
    finally:
        h.close()


def test_trajectory_refusals_counted_and_never_answered(module_context, model):
    h = Harness(module_context, overrides(robot_description=ARM, acceleration_timeout=60.0))
    try:
        good = trajectory(NAMES, [0.0], a=[np.full(7, 2.0)])
        h.pub_acc.publish(good)
        h.wait(lambda: h.node.activity.counts['desired_accelerations'] > 0, 'accepted')
        z = np.zeros(7)
        bad = {
            'not_increasing': trajectory(NAMES, [0.0, 0.4, 0.3], a=[z, z, z]),
            'ragged': trajectory(NAMES, [0.0, 0.5], p=[z, z], v=[z, z[:5]]),
            'nonfinite': trajectory(NAMES, [0.0, 0.5], p=[z, np.full(7, np.inf)]),
            'too_many_points': trajectory(NAMES, np.arange(10_001) * 1e-3,
                                          a=np.zeros((10_001, 7))),
        }
        expected = model.inverse_dynamics(np.array(Q), np.zeros(7), np.full(7, 2.0))
        for key, msg in bad.items():
            h.refused(lambda: h.pub_acc.publish(msg), f'desired_accelerations/{key}', NAMES, Q)
            last = max(h.answers)
            np.testing.assert_allclose(h.answers[last].effort, expected, atol=1e-9,
                                       err_msg=f'{key}: the previous input stays')
    finally:
        h.close()


DUAL = urdf_text('dual_arm')
FINGERS = ['left_finger_a_joint', 'right_finger_a_joint']
"""dual_arm's gripper joints (each finger_b mimics its finger_a)."""


def test_arm_and_gripper_on_two_publishers(module_context, hot_path):
    """The arm's partial states take the gripper's held values; on the native pass compiled."""
    dual = RobotModel.from_urdf_string(DUAL)
    arm = [j for j in dual.joint_names if j not in FINGERS]
    h = Harness(module_context, overrides(robot_description=DUAL, joints=arm,
                                          joint_state_hold=0.5))
    try:
        oracle = PinOracle(DUAL, dual.joint_names)
        gripper = h.peer.create_publisher(JointState, 'joint_states',
                                          QoSProfile(depth=50,
                                                     reliability=ReliabilityPolicy.RELIABLE))
        h.wait(lambda: gripper.get_subscription_count() > 0, 'the gripper publisher matched')
        rng = np.random.default_rng(8)
        # Before any gripper message: refused, naming the fingers.
        h.refused(lambda: h.send_state(arm, np.zeros(len(arm))), 'joint_states/missing_joint',
                  arm + FINGERS, np.zeros(len(arm) + 2))
        grip_q = rng.uniform(0.0, 0.02, 2)
        grip = JointState(name=FINGERS, position=[float(x) for x in grip_q])  # no velocity
        received = h.node.activity.counts['joint_states']
        answered = len(h.answers)
        gripper.publish(grip)
        h.wait(lambda: h.node.activity.counts['joint_states'] > received, 'the gripper state')
        time.sleep(0.1)
        assert len(h.answers) == answered, 'a gripper-only message was answered'
        index = [dual.joint_names.index(j) for j in arm]
        since = compiled_since(h, hot_path)
        for _ in range(5):
            q, v = rng.uniform(-1, 1, len(arm)), rng.normal(0, 1, len(arm))
            stamp = h.send_state(arm, q, v)
            h.wait(lambda: stamp in h.answers, 'the arm answer')
            qm, vm = np.zeros(dual.nq), np.zeros(dual.nq)
            qm[index], vm[index] = q, v
            qm[[dual.joint_names.index(j) for j in FINGERS]] = grip_q
            ref = oracle.inverse_dynamics(qm, vm, np.zeros(dual.nq))[index]
            assert_close(np.array(h.answers[stamp].effort), ref, 1e-9, 'held gripper')
        assert list(h.answers[stamp].name) == arm
        assert since() in (None, 4, 5), since()   # the arm layout's first state is Python's
        # The gripper goes quiet past joint_state_hold: refused again (the callback leaves it
        # to Python, which refuses it).
        time.sleep(0.7)
        h.refused(lambda: h.send_state(arm, np.zeros(len(arm))), 'joint_states/missing_joint',
                  arm + FINGERS, np.zeros(len(arm) + 2))
    finally:
        h.close()


def tilt(rx, ry):
    """Return R = Rx(rx) Ry(ry)."""
    cx, sx, cy, sy = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry)
    return np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ np.array(
        [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])


def test_live_gravity_tilted_bad_and_quiet(module_context, model):
    h = Harness(module_context, overrides(robot_description=ARM, gravity_topic='imu/gravity',
                                          gravity_timeout=0.5))
    try:
        pub = h.peer.create_publisher(Vector3Stamped, 'imu/gravity', 10)
        h.wait(lambda: pub.get_subscription_count() > 0, 'the gravity subscription')
        g = tilt(0.25, 0.4) @ np.array([0.0, 0.0, -9.81])
        oracle = PinOracle(ARM, model.joint_names, gravity=g)

        def send(vec, frame=''):
            msg = Vector3Stamped()
            msg.header.frame_id = frame
            msg.vector.x, msg.vector.y, msg.vector.z = (float(x) for x in vec)
            pub.publish(msg)

        send(g)
        h.wait(lambda: h.node.activity.counts.get('gravity', 0) > 0, 'gravity accepted')
        q, v, _ = random_states(np.random.default_rng(2), ARM, model.joint_names)
        assert_close(h.torques(NAMES, q, v), oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                     'tilted base')
        for vec, frame, key in (([np.nan, 0.0, -9.8], '', 'nonfinite'),
                                ([0.0, 0.0, -1.0], '', 'out_of_range'),
                                (g, 'link4', 'moving_frame'),
                                (g, 'no_such_link', 'unknown_frame')):
            h.refused(lambda: send(vec, frame), f'imu/gravity/{key}', NAMES, q)
        # Quiet past gravity_timeout: the last vector stays, and the diagnostics WARN.
        time.sleep(0.6)
        assert_close(h.torques(NAMES, q, v), oracle.inverse_dynamics(q, v, np.zeros(7)), 1e-9,
                     'quiet topic: last vector kept')
        n = len(h.diagnostics)
        h.wait(lambda: any(s.level == DiagnosticStatus.WARN
                           and 'gravity stale since' in s.message
                           for d in h.diagnostics[n:] for s in d.status), 'the stale WARN', 4.0)
    finally:
        h.close()


FRICTION_FILE = """invdyn_model_parameters: 1
robot: arm7
joints:
  joint2: {friction: {coulomb: 1.5, viscous: 0.3, offset: 0.2, velocity_scale: 0.05}}
  joint5: {friction: {coulomb: 0.8, viscous: 0.6, velocity_scale: 0.1}}
"""


@pytest.mark.parametrize('state, friction', [('measured', 'desired'), ('desired', 'measured'),
                                             ('desired', 'desired')])
def test_friction_velocity_of_a_sampled_trajectory(module_context, tmp_path, state, friction,
                                                   hot_path):
    """friction_velocity picks v_d or the measured v, whatever feedforward_state uses."""
    path = tmp_path / 'friction.yaml'
    path.write_text(FRICTION_FILE)
    h = Harness(module_context, overrides(robot_description=ARM, feedforward_state=state,
                                          friction_velocity=friction,
                                          model_parameters_file=str(path)))
    try:
        core = RobotModel.from_urdf_string(ARM).with_parameters(ModelParameters.from_yaml(path))
        rng = np.random.default_rng(11)
        coeffs = rng.normal(0.0, 0.4, (4, 7))
        times = np.linspace(0.0, 1.0, 5)
        msg = trajectory(NAMES, times, p=poly(coeffs, times[:, None]),
                         v=poly(coeffs, times[:, None], 1), a=poly(coeffs, times[:, None], 2))
        before = h.node.activity.counts['desired_accelerations']
        h.pub_acc.publish(msg)
        h.wait(lambda: h.node.activity.counts['desired_accelerations'] > before,
               'the trajectory accepted')
        start = START[0] * NS
        since = compiled_since(h, hot_path)
        for k in range(5):
            stamp_ns = start + int(rng.integers(0, NS))
            q, v, _ = random_states(rng, ARM, core.joint_names)
            stamp = send_at(h, NAMES, q, v, stamp_ns)
            h.wait(lambda: stamp in h.answers, f'the answer to {stamp}')
            t = (stamp_ns - start) / NS
            qd, vd, ad = (poly(coeffs, t, d) for d in range(3))
            qs, vs = (qd, vd) if state == 'desired' else (q, v)
            vf = vd if friction == 'desired' else v
            ref = core.inverse_dynamics(qs, vs, ad, friction_velocity=vf)
            assert_close(np.array(h.answers[stamp].effort), ref, 1e-9, f'{state}/{friction}')
            # The other velocity gives another torque: the test tells the two apart.
            other = core.inverse_dynamics(qs, vs, ad, friction_velocity=v if vf is vd else vd)
            assert np.abs(other - ref).max() > 1e-3
        assert since() in (None, 4, 5), since()
    finally:
        h.close()


def test_a_zero_stamp_samples_the_trajectory_at_receipt(module_context, model, hot_path):
    """
    A joint state stamped 0 is sampled at its receipt (the system clock), on either path.

    The trajectory began 50 s ago and its accelerations ramp 0 → 1 over 100 s: sampled now they
    are 0.5 (± the test's own delays), where a stamp read as 1970 would give the first point's 0.
    """
    h = Harness(module_context, overrides(robot_description=ARM))
    try:
        begun = time.time_ns() - 50 * NS
        msg = trajectory(NAMES, [0.0, 100.0], a=[np.zeros(7), np.ones(7)],
                         stamp=(begun // NS, begun % NS))
        before = h.node.activity.counts['desired_accelerations']
        h.pub_acc.publish(msg)
        h.wait(lambda: h.node.activity.counts['desired_accelerations'] > before,
               'the trajectory accepted')
        since = compiled_since(h, hot_path)
        for _ in range(5):
            h.answers.pop((0, 0), None)
            sent = time.time_ns()
            send_at(h, NAMES, Q, np.zeros(7), 0)
            h.wait(lambda: (0, 0) in h.answers, 'the answer to a zero stamp')
            ramp = (sent - begun) / (100 * NS)
            low = model.inverse_dynamics(np.array(Q), np.zeros(7), np.full(7, ramp))
            high = model.inverse_dynamics(np.array(Q), np.zeros(7), np.full(7, ramp + 0.01))
            got = np.array(h.answers[(0, 0)].effort)
            assert np.all((got - np.minimum(low, high) >= -1e-9)
                          & (got - np.maximum(low, high) <= 1e-9)), (got, low, high)
        assert since() in (None, 4, 5), since()
    finally:
        h.close()
