# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node's published torques against MuJoCo's mj_inverse, on every bundled serial robot."""
from pathlib import Path
import time

from node_harness import Harness, overrides, trajectory
import numpy as np
import pytest

pytest.importorskip('mujoco', reason='MuJoCo is not installed (pip install invdyn_ros[sim])')
from invdyn_ros.sim.robot import SimRobot  # noqa: E402, I100 - after the skip above

URDF = Path(__file__).resolve().parents[2] / 'urdf'


@pytest.mark.parametrize('robot', ['arm7', 'iiwa7', 'ur6'])
def test_published_torques_match_mj_inverse(module_context, robot):
    xml = (URDF / f'{robot}.urdf').read_text()
    sim = SimRobot(xml)
    names = list(sim.joint_names)
    h = Harness(module_context, overrides(robot_description=xml, acceleration_timeout=60.0))
    try:
        rng = np.random.default_rng(11)
        for _ in range(3):
            q, v, a = rng.uniform(-1.5, 1.5, (3, len(names)))
            h.pub_acc.publish(trajectory(names, a))
            expected = sim.inverse(q, v, a)
            # Topics are not ordered with each other: ask until the acceleration is in.
            deadline = time.monotonic() + 30.0
            while True:
                tau = h.torques(names, q, v)
                if np.max(np.abs(tau - expected)) <= 1e-9 * max(1.0, np.max(np.abs(expected))):
                    break
                assert time.monotonic() < deadline, (robot, tau, expected)
                time.sleep(0.02)
    finally:
        h.close()
