# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_sim's input readers on messages serialised by rclpy itself, good and bad."""
import math

from invdyn_ros.live import cdr
from invdyn_ros.sim.inputs import FeedforwardReader, trajectory_fields
import numpy as np
import pytest

pytest.importorskip('rclpy', reason='rclpy is not importable (no ROS 2 here); CI installs it')
from rclpy.serialization import serialize_message  # noqa: E402, I100 - after the skip
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

JOINTS = ('a', 'b', 'c')


def _answer(names, effort, sec=7, nanosec=5):
    msg = JointState(name=list(names), effort=[float(x) for x in effort])
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    return serialize_message(msg)


def test_feedforward_reader_takes_stamp_and_effort_and_reuses_the_layout():
    reader = FeedforwardReader(JOINTS)
    assert reader.read(_answer(JOINTS, [1.0, -2.0, 3.5])) == (
        7 * 10**9 + 5, pytest.approx([1.0, -2.0, 3.5]))
    stamp, effort = reader.read(_answer(JOINTS, [4.0, 5.0, 6.0], sec=8, nanosec=0))
    assert stamp == 8 * 10**9 and effort.tolist() == [4.0, 5.0, 6.0]
    # The simulation's own encoder writes what rclpy reads back: the two agree on CDR.
    out = cdr.StateTemplate(JOINTS)
    out.effort[:] = [0.5, 0.25, 0.125]
    assert reader.read(out.message(9 * 10**9 + 1)) == (9 * 10**9 + 1,
                                                       pytest.approx([0.5, 0.25, 0.125]))


@pytest.mark.parametrize('buf,why', [
    (_answer(('a', 'c', 'b'), [1.0, 2.0, 3.0]), 'joint names'),
    (_answer(JOINTS, [1.0, 2.0]), '2 efforts for 3 joints'),
    (_answer(JOINTS, [1.0, math.nan, 3.0]), 'NaN'),
    (_answer(JOINTS, [1.0, 2.0, 3.0])[:-9], 'malformed'),
    (b'\x00\x01\x00\x00' + bytes(3), 'malformed'),
])
def test_feedforward_reader_refuses_naming_the_fault(buf, why):
    got = FeedforwardReader(JOINTS).read(buf)
    assert isinstance(got, str) and why in got


def _trajectory(points):
    msg = JointTrajectory(joint_names=['a', 'b'])
    msg.header.stamp.sec = 3
    for k, (pos, vel) in enumerate(points):
        point = JointTrajectoryPoint(positions=pos, velocities=vel)
        point.time_from_start.sec, point.time_from_start.nanosec = k, 500_000_000
        msg.points.append(point)
    return msg


def test_trajectory_fields():
    got = trajectory_fields(_trajectory([([0.0, 1.0], []), ([2.0, 3.0], [])]))
    assert got.stamp_ns == 3 * 10**9 and got.names == ['a', 'b']
    assert got.times == [0.5, 1.5] and got.velocities is None and got.accelerations is None
    assert np.array_equal(got.positions, [[0.0, 1.0], [2.0, 3.0]])
    ragged = trajectory_fields(_trajectory([([0.0, 1.0], [0.0, 0.0]), ([2.0, 3.0], [0.0])]))
    assert ragged == 'velocities: not one value per joint in every point'
