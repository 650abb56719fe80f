# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
bags/arm7_trajectory (multi-point trajectories, tools/trajectory_bag.py): 0 mispaired answers.

Recorded and replayed answers are paired by stamp with the bag's /reference_torques (Pinocchio
at the closed-form state of each stamp); the node samples the trajectory it holds at each joint
state's stamp, so no answer may be another stamp's.
"""
from pathlib import Path
import signal

from invdyn_ros.bag.bagio import BagReader
from live_replay import replay_through_node
from optional import NO_RCLPY
import pytest
from trajectory_answers import NAME, NODE_ARGS, stamp_verdict

BAG = Path(__file__).resolve().parents[2] / 'bags' / NAME


def test_trajectory_bag_is_bundled_with_multi_point_messages():
    assert (BAG / 'metadata.yaml').is_file(), 'make bags writes it'
    assert sum(f.stat().st_size for f in BAG.iterdir()) <= 5e6
    with BagReader(BAG) as reader:
        raw = next(r for _, _, r in reader.messages(['/desired_accelerations']))
        msg = reader.deserialize(raw, '/desired_accelerations')
    assert len(msg.points) > 50 and len(msg.points[1].positions) == 7


def test_recorded_answers_are_all_right():
    verdict = stamp_verdict(BAG)
    assert verdict.mispaired == 0, verdict.line()
    assert verdict.answered >= 0.98 * verdict.states, verdict.line()


def test_replay_into_live_node_has_no_mispaired_answer(tmp_path):
    """invdyn_play -> invdyn_node (feedforward_state desired) -> invdyn_record, judged by stamp."""
    pytest.importorskip('rclpy', reason=NO_RCLPY)

    rec = tmp_path / 'answers'
    inputs = ['/desired_accelerations', '/joint_states']
    node_rc, node_out = replay_through_node(BAG, NODE_ARGS, inputs, rec)
    verdict = stamp_verdict(BAG, answers_bag=rec)
    print(f'{NAME} replayed: {verdict.line()}')
    assert verdict.mispaired == 0, verdict.line()
    # Dropped answers grow when the node is starved of CPU; the bound catches a node that stops.
    assert verdict.answered >= 0.8 * verdict.states, verdict.line()
    assert node_rc in (0, -signal.SIGINT), node_out
