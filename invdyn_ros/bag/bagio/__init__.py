# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Bags and messages without ROS: read and write bags, decode messages to arrays, pair by stamp.

:class:`BagReader` reads rosbag2 (MCAP, sqlite3), ROS 1 and cut-short MCAP bags;
:class:`BagWriter` writes rosbag2 MCAP. Joint states, accelerations and wrenches become arrays
in a given joint order (``joint_series``, ``accel_series``, ``wrench_series``; in bulk from
their CDR bytes with ``decode_joint_states``), and CDR messages are built for tests and
players (``joint_state_cdr``). Stamps are integer nanoseconds. The rclpy side (``ros``,
``player``, ``recorder``) is not imported here.
"""
from invdyn_ros.bag.bagio.align import hold_last, match_equal
from invdyn_ros.bag.bagio.bags import BagReader, BagWriter, ros2_typestore, TopicMeta
from invdyn_ros.bag.bagio.fastcdr import decode_joint_states, decode_wrenches
from invdyn_ros.bag.bagio.msgs import (
    accel_series, joint_series, joint_state_cdr, joint_state_cdrs, joint_trajectory_cdr,
    JointSeries, stamp_ns, wrench_series, WrenchSeries,
)

__all__ = [
    'BagReader', 'BagWriter', 'JointSeries', 'TopicMeta', 'WrenchSeries', 'accel_series',
    'decode_joint_states', 'decode_wrenches', 'hold_last', 'joint_series', 'joint_state_cdr',
    'joint_state_cdrs', 'joint_trajectory_cdr', 'match_equal', 'ros2_typestore', 'stamp_ns',
    'wrench_series',
]
