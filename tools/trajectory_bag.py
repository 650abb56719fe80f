# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The bundled bag with multi-point trajectories, recorded from a live invdyn_node.

The desired motion is one quintic polynomial per joint over the whole run, q(t) = c + Σ b_i
(t/D)^i, so that every quintic segment of any window of it reproduces it exactly: whichever
trajectory message the node holds, its sample at a joint state's stamp is the closed form
there. The driver publishes, every WINDOW_PERIOD s, a JointTrajectory of the motion's knots
(positions, velocities, accelerations every KNOT s) over [t - 0.75 s, t + 1.25 s], stamped with the
window's start; the joint states (at the polynomial, stamped on a jittered grid) and
/reference_torques (Pinocchio at q(t), v(t), a(t) of the stamp) as tools/driver.py does. The
node runs with feedforward_state desired. An answer is right when it equals the reference of
its own stamp (1e-9 relative); anything else would be an answer paired with another sample's
input: test/support/trajectory_answers.py counts them, and the bag's replay test wants none.
"""
from pathlib import Path
import subprocess
import sys
import time
from typing import Optional, Tuple

from invdyn_ros.live.procs import console, ros_env, stop
import numpy as np
from pin_oracle import PinOracle
from trajectory_answers import NAME, NODE_ARGS, stamp_verdict

URDF = 'arm7.urdf'
RATE = 500.0
"""Joint states per second [Hz]."""
DURATION = 6.0
"""Seconds of motion."""
KNOT = 0.02
"""Seconds between two trajectory points."""
WINDOW_PERIOD = 0.25
"""Seconds between two trajectory messages (each replaces the one before)."""
NS = 1_000_000_000
TOPICS = ('/robot_description', '/joint_states', '/desired_accelerations',
          '/feedforward_torques', '/reference_torques')


class Quintic:
    """q(t) = c + Σ_{i=1..5} b_i (t/D)^i per joint, centred in the joint limits."""

    def __init__(self, joint_names, seed: int = 21) -> None:
        rng = np.random.default_rng(seed)
        self.c = rng.uniform(-0.3, 0.3, len(joint_names))
        self.b = rng.uniform(-0.6, 0.6, (5, len(joint_names)))

    def __call__(self, t) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return q, v, a at t [s] (scalar: (n,); (K,): (K, n))."""
        s = np.asarray(t, dtype=float)[..., None] / DURATION
        i = np.arange(1, 6)[:, None]
        q = self.c + np.sum(self.b * s[..., None, :] ** i, axis=-2)
        v = np.sum(self.b * i * s[..., None, :] ** (i - 1), axis=-2) / DURATION
        a = np.sum(self.b * i * (i - 1) * s[..., None, :] ** np.maximum(i - 2, 0),
                   axis=-2) / DURATION ** 2
        return q, v, a


def _trajectory(names, motion: Quintic, start: float, stamp0: int):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    knots = start + KNOT * np.arange(int(round(2.0 / KNOT)) + 1)
    P, V, A = motion(knots)
    msg = JointTrajectory(joint_names=list(names))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp0 + int(round(start * NS)),
                                                            NS)
    for k in range(knots.size):
        offset = int(round(KNOT * k * NS))
        msg.points.append(JointTrajectoryPoint(
            positions=P[k].tolist(), velocities=V[k].tolist(), accelerations=A[k].tolist(),
            time_from_start=Duration(sec=offset // NS, nanosec=offset % NS)))
    return msg


def stream(driver, motion: Quintic, oracle: PinOracle, seed: int = 9) -> int:
    """Publish the windows, joint states and references for DURATION s; return the states."""
    from invdyn_ros.bag.bagio import joint_state_cdr
    period = 1.0 / RATE
    count = int(DURATION * RATE)
    jitter = 0.3 * period * (np.random.default_rng(seed).random(count) - 0.5)
    stamp0 = time.time_ns() + 300_000_000
    start_wall = time.monotonic() + 0.3
    next_window = -WINDOW_PERIOD
    for k in range(count):
        stamp = stamp0 + int(round((k * period + jitter[k]) * NS))
        t = (stamp - stamp0) / NS
        while next_window <= t:  # the window holding t - 1 s .. t + 1 s, sent ahead of t
            driver.pub_acc.publish(_trajectory(driver.names, motion, next_window - 0.75,
                                               stamp0))
            next_window += WINDOW_PERIOD
        q, v, a = motion(t)
        delay = start_wall + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        driver.pub_js.publish(joint_state_cdr(stamp, driver.names, q, v))
        driver.pub_ref.publish(joint_state_cdr(stamp, driver.names, q, v,
                                               oracle.inverse_dynamics(q, v, a)))
    return count


def make_bag(out_dir: Path, domain_id: int) -> Path:
    """Record the bag into out_dir/NAME (replacing it); return its path."""
    from invdyn_ros import RobotModel
    from tools.driver import Driver
    root = Path(__file__).resolve().parent.parent
    xml = (root / 'urdf' / URDF).read_text()
    model = RobotModel.from_urdf_string(xml)
    oracle = PinOracle(xml, model.joint_names)
    motion = Quintic(model.joint_names)
    path = out_dir / NAME
    env = ros_env(domain_id)
    node = subprocess.Popen(console('invdyn_node') + NODE_ARGS, env=env)
    recorder: Optional[subprocess.Popen] = None
    try:
        with Driver(domain_id, xml, model.joint_names, with_wrench=False) as driver:
            driver.warm_up(lambda t: motion(0.0), timeout=90.0)
            recorder = subprocess.Popen(console('invdyn_record') + [
                '-o', str(path), '--overwrite', *TOPICS], env=env)
            driver.wait_for_recorder(timeout=30.0)
            sent = stream(driver, motion, oracle)
            time.sleep(1.0)
        print(f'make_bags: {NAME}: sent {sent} joint states', file=sys.stderr)
    finally:
        if recorder is not None:
            stop(recorder, 'invdyn_record')
        stop(node, 'invdyn_node')
    return path


README = """
## `arm7_trajectory` (multi-point trajectories)

Made by `tools/trajectory_bag.py` (`make bags`): `urdf/arm7.urdf`, no tip wrench, invdyn_node
with `feedforward_state:=desired`. The desired motion is one quintic polynomial per joint over
the 6 s run; every 0.25 s the driver publishes on `/desired_accelerations` a JointTrajectory of
101 points (positions, velocities, accelerations every 20 ms) over the 2 s around that time,
stamped with its first point, each replacing the one before. Joint states at 500 Hz (jittered
stamps) carry the polynomial at their stamp, `/reference_torques` Pinocchio's inverse dynamics
there. The node samples the trajectory it holds at each joint state's stamp, so each answer is
the reference of its own stamp whichever trajectory message it holds.

- invdyn_node answers, paired by stamp with `/reference_torques`: {line}
"""


def readme_section(path: Path) -> str:
    """Return the bags/README.md section of the bag at ``path``."""
    return README.format(line=stamp_verdict(path).line())
