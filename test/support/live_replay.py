# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""A bag replayed into a fresh invdyn_node process while invdyn_record records its answers."""
from pathlib import Path
import subprocess
import sys
from typing import Sequence, Tuple

from invdyn_ros.live.procs import finish, ros_env
from probe import first_joint_state, Probe


def _start(args: Sequence[str]) -> subprocess.Popen:
    return subprocess.Popen(list(args), env=ros_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _play(bag: Path, *topics: str) -> None:
    rc, out = finish(_start([sys.executable, '-m', 'invdyn_ros.cli.play', str(bag), '--topics',
                             *topics, '--wait-for-subscribers', '30', '--quiet']), 120)[:2]
    assert rc == 0, out


def replay_through_node(bag: Path, node_args: Sequence[str], inputs: Sequence[str],
                        answers: Path) -> Tuple[int, str]:
    """
    Play ``bag``'s description, then its ``inputs``, into ``invdyn_node node_args``.

    invdyn_record writes the node's /feedforward_torques to ``answers``. Each step waits for the
    one before it: the node listening before the (latched) description is played, an answer
    before the recorder starts, the recorder matched before the inputs are played. Return the
    node's exit status and output.
    """
    node = _start([sys.executable, '-m', 'invdyn_ros.node.node', *node_args])
    recorder = None
    try:
        with Probe() as probe:
            # The player latches the description only while it runs.
            assert probe.wait_for_subscribers({'/robot_description': 1}, 120.0), \
                f'node never subscribed to /robot_description (exit status {node.poll()})'
            _play(bag, '/robot_description')
            assert probe.wait_for_answer(first_joint_state(bag), 60.0), 'node never answered'
            recorder = _start([sys.executable, '-m', 'invdyn_ros.cli.record', '-o', str(answers),
                               '/feedforward_torques', '--idle-timeout', '3', '--duration',
                               '120'])
            assert probe.wait_for_subscribers({'/feedforward_torques': 1}, 30.0)
        _play(bag, *inputs)
        rc, out = finish(recorder, 60)[:2]
        assert rc == 0, out
    finally:
        if recorder is not None:
            finish(recorder, 10, interrupt=True)
        node_rc, node_out = finish(node, 20, interrupt=True)[:2]
    return node_rc, node_out
