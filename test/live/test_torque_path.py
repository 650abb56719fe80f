# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The node's torque path fed CDR bytes directly (no DDS): answers and every refusal kind.

Inputs are serialised by rosbags, answers deserialised by rosbags; torques are checked against
the core and Pinocchio. test/node feeds the same kinds over DDS, through the node.
"""
from collections import Counter
import struct

from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio.bags import ros2_typestore
from invdyn_ros.live import feedforward
from invdyn_ros.live.settings import DEFAULTS, validate
from invdyn_ros.live.torque_path import TorquePath
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states, urdf_text
import pytest

STORE = ros2_typestore()
T = STORE.types
ARM = urdf_text('arm7')
TIP = 'tool0'


class Activity:
    """The counters the node's diagnostics keep (a plain stand-in: no rclpy here)."""

    def __init__(self) -> None:
        self.counts = Counter()
        self.last = {}


class Path:
    """A TorquePath with its refusals and answers collected."""

    def __init__(self, cfg) -> None:
        self.refused = Counter()
        self.details = []
        self.answers = []
        self.commands = []
        self.path = TorquePath(Activity(), self._reject, self._publish)
        self.path.config = cfg

    def _reject(self, topic, key, detail) -> None:
        self.refused[f'{topic}/{key}'] += 1
        self.details.append(detail)

    def _publish(self, torques, command) -> None:
        self.answers.append(STORE.deserialize_cdr(torques, 'sensor_msgs/msg/JointState'))
        if command is not None:
            self.commands.append(STORE.deserialize_cdr(command,
                                                       'std_msgs/msg/Float64MultiArray'))

    def refuses(self, feed, buf, key) -> None:
        """Check that ``feed(buf)`` is refused under ``key`` and answers nothing."""
        before, answers = self.refused[key], len(self.answers)
        feed(buf)
        assert self.refused[key] == before + 1, (key, self.refused, self.details[-1:])
        assert len(self.answers) == answers


def config(**values):
    """Return a Config for arm7 (tip tool0) with parameter ``values``."""
    settings = validate({**DEFAULTS, 'robot_description': ARM, 'tip_link': TIP, **values})
    cfg = feedforward.load(settings)
    assert not isinstance(cfg, str), cfg
    return cfg


@pytest.fixture(scope='module')
def model():
    """Return the core model of arm7."""
    return RobotModel.from_urdf_string(ARM, tip_link=TIP)


def header(sec=7, nsec=8, frame=''):
    """Return a rosbags Header."""
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=sec, nanosec=nsec), frame_id=frame)


def js(names, q, v=(), sec=7) -> bytes:
    """Return a JointState's CDR bytes."""
    return bytes(STORE.serialize_cdr(T['sensor_msgs/msg/JointState'](
        header=header(sec), name=list(names), position=np.asarray(q, float),
        velocity=np.asarray(v, float), effort=np.zeros(0)), 'sensor_msgs/msg/JointState'))


def trajectory(names, acc, points=1) -> bytes:
    """Return a JointTrajectory's CDR bytes (``points`` copies of one point)."""
    point = T['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=np.zeros(0), velocities=np.zeros(0),
        accelerations=np.ascontiguousarray(acc, float),
        effort=np.zeros(0), time_from_start=T['builtin_interfaces/msg/Duration'](sec=0,
                                                                                 nanosec=0))
    return bytes(STORE.serialize_cdr(T['trajectory_msgs/msg/JointTrajectory'](
        header=header(), joint_names=list(names), points=[point] * points),
        'trajectory_msgs/msg/JointTrajectory'))


def wrench(w, frame='') -> bytes:
    """Return a WrenchStamped's CDR bytes for w = (m, f)."""
    vec = T['geometry_msgs/msg/Vector3']
    return bytes(STORE.serialize_cdr(T['geometry_msgs/msg/WrenchStamped'](
        header=header(frame=frame), wrench=T['geometry_msgs/msg/Wrench'](
            force=vec(*map(float, w[3:])), torque=vec(*map(float, w[:3])))),
        'geometry_msgs/msg/WrenchStamped'))


def test_torques_by_name_against_core_and_pinocchio(model):
    p = Path(config())
    oracle = PinOracle(ARM, model.joint_names)
    rng = np.random.default_rng(21)
    names = list(model.joint_names) + ['gripper', 'wheel']
    for k in range(6):
        q, v, a = random_states(rng, ARM, model.joint_names)
        w = rng.normal(0.0, 4.0, 6)
        p.path.accelerations(trajectory(list(reversed(model.joint_names)), a[::-1]))
        p.path.wrench(wrench(w))
        order = rng.permutation(len(names))
        qs = np.concatenate([q, [np.nan, 1.0]])[order]
        vs = np.concatenate([v, [np.inf, 2.0]])[order]
        p.path.joint_state(js([names[i] for i in order], qs, vs, sec=100 + k))
        answer = p.answers[-1]
        assert answer.header.stamp.sec == 100 + k and answer.header.stamp.nanosec == 8
        assert list(answer.name) == list(model.joint_names)
        np.testing.assert_allclose(answer.effort, model.inverse_dynamics(q, v, a, w),
                                   rtol=0, atol=1e-11)
        assert_close(answer.effort, oracle.inverse_dynamics(q, v, a, tip_link=TIP,
                                                            tip_wrench=w), 1e-9, 'raw path')
    assert not p.refused
    # A model joint missing from the list: refused, not answered with a guess.
    p.refuses(p.path.joint_state, js(names[1:], np.zeros(8)), 'joint_states/missing_joint')


def test_outputs_in_joints_order_with_command(model):
    joints = ['joint7', 'joint2']
    p = Path(config(joints=joints, effort_command_topic='effort_controller/commands'))
    q = np.linspace(-1.0, 1.0, 7)
    p.path.joint_state(js(model.joint_names, q))
    full = model.inverse_dynamics(q, np.zeros(7), np.zeros(7))
    expected = [full[model.joint_names.index(j)] for j in joints]
    assert list(p.answers[-1].name) == joints
    np.testing.assert_allclose(p.answers[-1].effort, expected, atol=1e-12)
    np.testing.assert_allclose(p.commands[-1].data, expected, atol=1e-12)
    assert p.commands[-1].layout.dim[0].label == 'joints'


def test_big_endian_input_is_answered(model):
    p = Path(config())
    q = np.linspace(0.1, 0.7, 7)
    msg = T['sensor_msgs/msg/JointState'](header=header(9, 10), name=list(model.joint_names),
                                          position=q, velocity=np.zeros(0), effort=np.zeros(0))
    p.path.joint_state(bytes(STORE.serialize_cdr(msg, 'sensor_msgs/msg/JointState',
                                                 little_endian=False)))
    assert (p.answers[-1].header.stamp.sec, p.answers[-1].header.stamp.nanosec) == (9, 10)
    np.testing.assert_allclose(p.answers[-1].effort, model.gravity_torques(q), atol=1e-12)


NAMES = [f'joint{i}' for i in range(1, 8)]
Q = [0.1, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7]
GOOD = js(NAMES, Q)


def bad_joint_states():
    """Return {case: (CDR bytes, refusal key)} for joint_states."""
    nan_q = list(Q)
    nan_q[3] = float('nan')
    return {
        'nan': (js(NAMES, nan_q), 'nonfinite'),
        'inf_velocity': (js(NAMES, Q, [0.0] * 6 + [float('inf')]), 'nonfinite'),
        'short_position': (js(NAMES, Q[:-1]), 'length_mismatch'),
        'long_velocity': (js(NAMES, Q, Q + [0.0]), 'length_mismatch'),
        'duplicate': (js(NAMES + ['joint2'], Q + [0.3]), 'duplicate_name'),
        'missing': (js(NAMES[:-1] + ['gripper'], Q), 'missing_joint'),
        'overflow': (js(NAMES, Q, [1e200] * 7), 'overflow'),
        'truncated': (GOOD[:-3], 'malformed'),
        'length_past_end': (GOOD[:24] + struct.pack('<I', 2 ** 31) + GOOD[28:], 'malformed'),
        'not_utf8': (GOOD[:28] + b'\xc3\x28' + GOOD[30:], 'malformed'),
        'names_past_end': (GOOD[:20] + struct.pack('<I', 10 ** 8) + GOOD[24:], 'malformed'),
    }


@pytest.mark.parametrize('case', sorted(bad_joint_states()))
def test_bad_joint_state_refused(case):
    p = Path(config())
    buf, key = bad_joint_states()[case]
    p.refuses(p.path.joint_state, buf, f'joint_states/{key}')
    p.refuses(p.path.joint_state, buf, f'joint_states/{key}')  # cached layout: same refusal
    p.path.joint_state(GOOD)
    assert len(p.answers) == 1


def test_no_model_refuses_every_input():
    p = Path(None)
    p.refuses(p.path.joint_state, GOOD, 'joint_states/no_model')
    p.refuses(p.path.accelerations, trajectory(NAMES, [0.0] * 7), 'desired_accelerations/no_model')
    p.refuses(p.path.wrench, wrench(np.zeros(6)), 'tip_wrench/no_model')


BAD_ACCELERATIONS = {
    'no_points': (trajectory(NAMES, [], points=0), 'malformed'),
    'short': (trajectory(NAMES, [1.0] * 6), 'malformed'),
    'duplicate': (trajectory(NAMES + ['joint1'], [1.0] * 8), 'malformed'),
    'unknown_only': (trajectory(['gripper', 'wheel'], [1.0, 2.0]), 'malformed'),
    'nan': (trajectory(NAMES, [1.0] * 6 + [float('nan')]), 'nonfinite'),
    'huge': (trajectory(NAMES, [1.0] * 6 + [1e300]), 'overflow'),
    'truncated': (trajectory(NAMES, [1.0] * 7)[:-20], 'malformed'),
    # The points count (after header 20 bytes, 7 names of 12 bytes and their count) too large.
    'points_past_end': (trajectory(NAMES, [1.0] * 7)[:108] + struct.pack('<I', 10 ** 6)
                        + trajectory(NAMES, [1.0] * 7)[112:], 'malformed'),
}


@pytest.mark.parametrize('case', sorted(BAD_ACCELERATIONS))
def test_bad_accelerations_refused_and_old_kept(model, case):
    p = Path(config())
    good = [0.5 * k for k in range(7)]
    p.path.accelerations(trajectory(NAMES, good))
    buf, key = BAD_ACCELERATIONS[case]
    p.refuses(p.path.accelerations, buf, f'desired_accelerations/{key}')
    p.path.joint_state(GOOD)
    np.testing.assert_allclose(p.answers[-1].effort,
                               model.inverse_dynamics(Q, np.zeros(7), good), atol=1e-11)


BAD_WRENCHES = {
    'nan': (wrench([0, 0, float('nan'), 1, 2, 3]), 'nonfinite'),
    'huge': (wrench([0, 0, 2e9, 1, 2, 3]), 'overflow'),
    'unknown_frame': (wrench([0, 0, 0, 1, 2, 3], 'world_frame'), 'unknown_frame'),
    'truncated': (wrench([0, 0, 0, 1, 2, 3])[:-8], 'malformed'),
    'frame_not_utf8': (wrench([0] * 6, 'ab')[:16] + b'\xff' + wrench([0] * 6, 'ab')[17:],
                       'malformed'),
}


@pytest.mark.parametrize('case', sorted(BAD_WRENCHES))
def test_bad_wrench_refused_and_old_kept(model, case):
    p = Path(config())
    w = np.array([0.1, -0.2, 0.3, 4.0, -5.0, 6.0])
    p.path.wrench(wrench(w))
    buf, key = BAD_WRENCHES[case]
    p.refuses(p.path.wrench, buf, f'tip_wrench/{key}')
    p.path.joint_state(GOOD)
    np.testing.assert_allclose(p.answers[-1].effort,
                               model.inverse_dynamics(Q, np.zeros(7), np.zeros(7), w),
                               atol=1e-11)


def test_wrench_without_tip_link():
    settings = validate({**DEFAULTS, 'robot_description': ARM})
    p = Path(feedforward.load(settings))
    p.refuses(p.path.wrench, wrench([0, 0, 0, 1, 2, 3]), 'tip_wrench/no_tip_link')


def test_held_inputs_follow_the_base_model(model):
    """A payload change keeps the held θ̈_d; a model from a new URDF drops it."""
    acc = np.full(7, 1.0)
    cfg = config()
    p = Path(cfg)
    p.path.accelerations(trajectory(NAMES, acc))
    payload = (1.0, [0.0, 0.0, 0.05], [0.0] * 6)
    loaded = feedforward.load(validate({**DEFAULTS, 'robot_description': ARM, 'tip_link': TIP,
                                        'payload.mass': 1.0, 'payload.com': payload[1]}),
                              cfg.base_model)
    p.path.config = loaded
    p.path.joint_state(GOOD)
    np.testing.assert_allclose(p.answers[-1].effort, model.with_payload(*payload)
                               .inverse_dynamics(Q, np.zeros(7), acc), atol=1e-11)
    p.path.config = config()
    p.path.joint_state(GOOD)
    np.testing.assert_allclose(p.answers[-1].effort, model.gravity_torques(Q), atol=1e-11)
