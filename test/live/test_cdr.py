# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""live/cdr against rosbags' CDR serialiser (the oracle), and on hand-built malformed bytes."""
import re
import struct

from invdyn_ros.bag.bagio.bags import ros2_typestore
from invdyn_ros.live import cdr
import numpy as np
import pytest

STORE = ros2_typestore()
T = STORE.types
JS = 'sensor_msgs/msg/JointState'
NAMES = ['joint1', 'ellbow_ü', 'wrist/3']


def header(ns: int = 1_700_000_000_123_456_789, frame: str = ''):
    """Return a rosbags std_msgs/Header with stamp ``ns`` [ns]."""
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=ns // 10 ** 9, nanosec=ns % 10 ** 9), frame_id=frame)


def joint_state(names=NAMES, position=None, velocity=(), effort=(), frame='',
                little_endian=True, ns=1_700_000_000_123_456_789) -> bytes:
    """Return a JointState serialised by rosbags."""
    position = np.arange(len(names)) * 0.25 - 1.0 if position is None else position
    msg = T[JS](header=header(ns, frame), name=list(names),
                position=np.asarray(position, float), velocity=np.asarray(velocity, float),
                effort=np.asarray(effort, float))
    return bytes(STORE.serialize_cdr(msg, JS, little_endian=little_endian))


def values(buf: bytes, layout: cdr.Layout, array: cdr.Array) -> np.ndarray:
    """Read an array the walker located."""
    return np.frombuffer(buf, layout.dtype, array.count, array.offset)


@pytest.mark.parametrize('little_endian', [True, False])
@pytest.mark.parametrize('velocity, effort, frame', [
    ((), (), ''), ((0.5, -0.5, 2.0), (), 'base'), ((1.0, 2.0, 3.0), (4.0, 5.0, 6.0), 'x' * 13)])
def test_joint_state_walk_reads_what_rosbags_wrote(little_endian, velocity, effort, frame):
    buf = joint_state(velocity=velocity, effort=effort, frame=frame,
                      little_endian=little_endian)
    js = cdr.joint_state(buf)
    assert js.names == tuple(NAMES) and js.frame_id == frame
    assert js.layout.order == ('<' if little_endian else '>')
    np.testing.assert_array_equal(values(buf, js.layout, js.arrays['position']),
                                  np.arange(3) * 0.25 - 1.0)
    np.testing.assert_array_equal(values(buf, js.layout, js.arrays['velocity']), velocity)
    np.testing.assert_array_equal(values(buf, js.layout, js.arrays['effort']), effort)
    sec, nsec = struct.unpack('<iI', cdr.stamp(buf, js.layout))
    assert (sec, nsec) == (1_700_000_000, 123_456_789)


def test_layout_matches_same_structure_only():
    base = joint_state()
    layout = cdr.joint_state(base).layout
    assert layout.matches(joint_state(position=[9.0, -9.0, 1e-300], ns=5))  # other numbers
    assert not layout.matches(joint_state(names=['joint1', 'ellbow_ü', 'wrist/4']))
    assert not layout.matches(joint_state(names=NAMES[::-1]))
    assert not layout.matches(joint_state(velocity=[1.0, 2.0, 3.0]))
    assert not layout.matches(joint_state(frame='b'))


def test_joint_trajectory_and_wrench_walks():
    point = T['trajectory_msgs/msg/JointTrajectoryPoint']
    dur = T['builtin_interfaces/msg/Duration'](sec=1, nanosec=2)
    tr = T['trajectory_msgs/msg/JointTrajectory'](
        header=header(), joint_names=['a', 'b'],
        points=[point(positions=np.ones(2), velocities=np.zeros(0),
                      accelerations=np.array([3.0, -4.0]), effort=np.zeros(0),
                      time_from_start=dur),
                point(positions=np.zeros(0), velocities=np.zeros(0),
                      accelerations=np.array([7.0]), effort=np.ones(3), time_from_start=dur)])
    buf = bytes(STORE.serialize_cdr(tr, 'trajectory_msgs/msg/JointTrajectory'))
    found = cdr.joint_trajectory(buf)
    assert found.names == ('a', 'b') and found.points == 2
    np.testing.assert_array_equal(values(buf, found.layout, found.accelerations), [3.0, -4.0])
    empty = T['trajectory_msgs/msg/JointTrajectory'](header=header(), joint_names=['a'],
                                                     points=[])
    none = cdr.joint_trajectory(bytes(STORE.serialize_cdr(
        empty, 'trajectory_msgs/msg/JointTrajectory')))
    assert none.points == 0 and none.accelerations is None
    vec = T['geometry_msgs/msg/Vector3']
    ws = T['geometry_msgs/msg/WrenchStamped'](header=header(frame='tool0'), wrench=T[
        'geometry_msgs/msg/Wrench'](force=vec(1.0, 2.0, 3.0), torque=vec(4.0, 5.0, 6.0)))
    buf = bytes(STORE.serialize_cdr(ws, 'geometry_msgs/msg/WrenchStamped'))
    found = cdr.wrench_stamped(buf)
    assert found.frame_id == 'tool0'
    np.testing.assert_array_equal(np.frombuffer(buf, '<f8', 6, found.offset), [1, 2, 3, 4, 5, 6])


def name_length_at(buf: bytes, index: int) -> int:
    """Return the offset of the length field of name[index] in a JointState with frame ''."""
    offset = 24  # header (4) + stamp (8) + frame_id '' (4 + 1, padded to 20) + name count (4)
    for _ in range(index):
        (length,) = struct.unpack_from('<I', buf, offset)
        offset = offset + 4 + length
        offset += (-(offset - 4)) % 4
    return offset


def patched(buf: bytes, offset: int, value: bytes) -> bytes:
    """Return ``buf`` with ``value`` written at ``offset``."""
    return buf[:offset] + value + buf[offset + len(value):]


GOOD = joint_state(velocity=(1.0, 2.0, 3.0))
MALFORMED = {
    'length_past_the_end': (patched(GOOD, name_length_at(GOOD, 1), struct.pack('<I', 10 ** 6)),
                            'name[1] needs bytes'),
    'name_not_utf8': (patched(GOOD, name_length_at(GOOD, 0) + 4, b'\xff\xfe'), 'not UTF-8'),
    'no_nul': (patched(GOOD, name_length_at(GOOD, 0) + 4 + 6, b'x'), 'NUL'),
    'more_names_than_bytes': (patched(GOOD, 20, struct.pack('<I', 2 ** 32 - 1)),
                              'claims 4294967295 strings'),
    'more_positions_than_bytes': (patched(GOOD, name_length_at(GOOD, 3),
                                          struct.pack('<I', 50)), 'position (50 values)'),
    'truncated': (GOOD[:-9], 'velocity'),
    'header_only': (GOOD[:10], 'header.stamp'),
    'empty': (b'', 'shorter than the CDR header'),
    'xcdr2': (b'\x00\x07' + GOOD[2:], 'not plain CDR'),
}


@pytest.mark.parametrize('case', sorted(MALFORMED))
def test_malformed_joint_state_is_refused_naming_why(case):
    buf, why = MALFORMED[case]
    with pytest.raises(cdr.CdrError, match=re.escape(why)):
        cdr.joint_state(buf)


def test_no_prefix_of_a_message_decodes():
    """Every truncation of a JointState is refused, never read past its end."""
    for end in range(len(GOOD)):
        with pytest.raises(cdr.CdrError):
            cdr.joint_state(GOOD[:end])


def test_random_corruption_is_refused_or_stays_inside_the_buffer():
    rng = np.random.default_rng(11)
    for _ in range(3000):
        buf = bytearray(GOOD)
        for at in rng.integers(0, len(buf), size=rng.integers(1, 4)):
            buf[at] = rng.integers(0, 256)
        try:
            js = cdr.joint_state(bytes(buf))
        except cdr.CdrError:
            continue
        for array in js.arrays.values():
            assert array.offset + 8 * array.count <= len(buf)
        assert all(end <= len(buf) for _, end, _ in js.layout.spans)


@pytest.mark.parametrize('names', [['j'], NAMES, [f'joint_{k}' for k in range(23)]])
def test_templates_are_what_rosbags_serialises(names):
    tau = np.linspace(-3.0, 4.0, len(names))
    template = cdr.joint_state_template(names)
    template.values[:] = tau
    stamp = struct.pack('<iI', 12, 345)
    msg = T[JS](header=T['std_msgs/msg/Header'](
        stamp=T['builtin_interfaces/msg/Time'](sec=12, nanosec=345), frame_id=''),
        name=list(names), position=np.zeros(0), velocity=np.zeros(0), effort=tau)
    assert template.message(stamp) == bytes(STORE.serialize_cdr(msg, JS))
    command = cdr.float64_multiarray_template(len(names), 'joints')
    command.values[:] = tau
    dim = T['std_msgs/msg/MultiArrayDimension'](label='joints', size=len(names),
                                                stride=len(names))
    arr = T['std_msgs/msg/Float64MultiArray'](
        layout=T['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0), data=tau)
    assert command.message() == bytes(STORE.serialize_cdr(arr, 'std_msgs/msg/Float64MultiArray'))


@pytest.mark.parametrize('frame', ['tool0', '', 'a_longer_frame_name'])
def test_wrench_template_is_what_rosbags_serialises(frame):
    template = cdr.wrench_stamped_template(frame)
    template.values[:] = [1.0, -2.0, 3.5, 0.25, -0.5, 7.0]   # force, torque
    V = T['geometry_msgs/msg/Vector3']
    msg = T['geometry_msgs/msg/WrenchStamped'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
            sec=-3, nanosec=999), frame_id=frame),
        wrench=T['geometry_msgs/msg/Wrench'](force=V(x=1.0, y=-2.0, z=3.5),
                                             torque=V(x=0.25, y=-0.5, z=7.0)))
    expected = bytes(STORE.serialize_cdr(msg, 'geometry_msgs/msg/WrenchStamped'))
    assert template.message(struct.pack('<iI', -3, 999)) == expected
