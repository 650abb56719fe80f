# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The bags in bags/: offline checks in both acceleration modes, and a live replay into invdyn_node.

The replay compares the node's answers now with the /feedforward_torques recorded when the bag
was made (regression) and with Pinocchio's /reference_torques (correctness).
"""
import json
from pathlib import Path
import signal

from invdyn_ros.bag.bagio import BagReader, match_equal
from invdyn_ros.bag.check import compare, efforts, EffortSeries, judge
from invdyn_ros.cli.check import main as check_main
from live_replay import replay_through_node
import numpy as np
from optional import NO_RCLPY
import pytest

BAGS_DIR = Path(__file__).resolve().parents[2] / 'bags'
# The multi-point trajectory bag is judged by stamp in test_trajectory_bag.py: the checks here
# pair one-point accelerations (bag/explain.py) until the bag check samples trajectories too.
BAGS = sorted(p for p in BAGS_DIR.iterdir() if (p / 'metadata.yaml').is_file()
              and p.name != 'arm7_trajectory')
INPUTS = ['/robot_description', '/joint_states', '/desired_accelerations', '/tip_wrench']


def test_bags_are_bundled():
    """At least the two issue bags are there, each at most 5 MB."""
    names = {p.name for p in BAGS}
    assert {'arm7_excitation', 'hand_tree_mimic'} <= names, names
    for bag in BAGS:
        assert sum(f.stat().st_size for f in bag.iterdir()) <= 5e6, bag


def check_json(capsys, *argv) -> dict:
    """Run invdyn_check --json in-process and return its report (exit status must be 0)."""
    rc = check_main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


@pytest.mark.parametrize('bag', BAGS, ids=[p.name for p in BAGS])
def test_offline_check_both_modes(bag, capsys):
    """Against Pinocchio: round-off with the acceleration topic, small with the estimate."""
    exact = check_json(capsys, bag, '--reference-topic', '/reference_torques')
    assert exact['acceleration'].startswith('/desired_accelerations')
    ref = np.array(exact['reference_rms'])
    assert np.all(np.array(exact['max_abs_error']) <= 1e-8 * np.maximum(1.0, ref))
    estimated = check_json(capsys, bag, '--reference-topic', '/reference_torques',
                           '--accel-source', 'estimate')
    assert estimated['acceleration'].startswith('estimated')
    assert estimated['samples'] == exact['samples']
    rel = np.array(estimated['rms_error']) / np.maximum(ref, 1e-3)
    assert np.all(rel < 0.02), rel
    # Against the node's recorded answers: mispaired ones differ (test below judges them).
    live = check_json(capsys, bag, '--reference-topic', '/feedforward_torques')
    assert live['samples'] >= 0.98 * exact['samples']


def _tip_link(bag: Path) -> str:
    with BagReader(bag) as reader:
        if '/tip_wrench' not in reader.topics:
            return ''
        raw = next(r for _, _, r in reader.messages(['/tip_wrench']))
        return reader.deserialize(raw, '/tip_wrench').header.frame_id


@pytest.mark.parametrize('bag', BAGS, ids=[p.name for p in BAGS])
def test_bag_answers_are_right_or_mispaired(bag):
    """The recorded node answers are the dynamics of the bag's inputs (see explain.py)."""
    verdict = judge(bag)
    assert not verdict.wrong.size, verdict.line()
    assert verdict.answered >= 0.98 * verdict.states, verdict.line()


@pytest.mark.parametrize('bag', BAGS, ids=[p.name for p in BAGS])
def test_replay_into_live_node(bag, tmp_path):
    """
    invdyn_play -> invdyn_node -> invdyn_record, then the answers are judged.

    Regression: answers now equal those recorded in the bag wherever both are right.
    Correctness: right answers equal Pinocchio's /reference_torques. invdyn_node pairs inputs
    by arrival, so a few answers are mispaired (computed with a neighbouring sample's
    acceleration or wrench, see invdyn_ros/bag/check/explain.py); none may be wrong.
    """
    pytest.importorskip('rclpy', reason=NO_RCLPY)  # the node, the player and the recorder
    with BagReader(bag) as reader:
        inputs = [t for t in INPUTS[1:] if t in reader.topics]
    tip = _tip_link(bag)
    rec = tmp_path / 'answers'
    node_rc, node_out = replay_through_node(
        bag, ['--ros-args', '-p', f'tip_link:={tip}'] if tip else [], inputs, rec)
    verdict = judge(bag, answers_bag=rec)
    print(f'{bag.name} replayed: {verdict.line()}')
    assert not verdict.wrong.size, verdict.line()
    # Dropped and mispaired answers grow when the node is starved of CPU (bags/README.md); the
    # bounds only catch a node that stops working, the exact counts are printed above.
    assert verdict.answered >= 0.8 * verdict.states, verdict.line()
    assert verdict.mispaired.size <= 0.2 * verdict.answered, verdict.line()
    answers = efforts(rec, '/feedforward_torques')
    recorded = efforts(bag, '/feedforward_torques', answers.joint_names)
    reference = efforts(bag, '/reference_torques', answers.joint_names)
    scale = max(1.0, float(np.abs(reference.effort).max()))
    right_now = _right(answers, reference, scale)
    right_then = _right(recorded, reference, scale)
    both = EffortSeries(right_now.stamp_ns[np.isin(right_now.stamp_ns, right_then.stamp_ns)],
                        answers.joint_names, None)
    assert both.stamp_ns.size >= 0.6 * len(reference.stamp_ns)
    regression = compare(_subset(right_now, both.stamp_ns), right_then)
    assert float(regression.max_abs.max()) <= 1e-9 * scale, regression.line()
    assert right_now.stamp_ns.size >= verdict.right
    assert node_rc in (0, -signal.SIGINT), node_out


def _right(series: EffortSeries, reference: EffortSeries, scale: float) -> EffortSeries:
    """Keep the answers that equal Pinocchio's reference torques (1e-8 of the largest)."""
    idx = match_equal(reference.stamp_ns, series.stamp_ns)
    have = idx >= 0
    err = np.full(series.stamp_ns.shape, np.inf)
    err[have] = np.abs(series.effort[have] - reference.effort[idx[have]]).max(axis=1)
    keep = err <= 1e-8 * scale
    return EffortSeries(series.stamp_ns[keep], series.joint_names, series.effort[keep])


def _subset(series: EffortSeries, stamps: np.ndarray) -> EffortSeries:
    keep = np.isin(series.stamp_ns, stamps)
    return EffortSeries(series.stamp_ns[keep], series.joint_names, series.effort[keep])
