# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Regenerate the bundled bags: live runs of invdyn_node, recorded with invdyn_record.

For each bag a driver (this process, rclpy) publishes /robot_description (transient local),
/joint_states along a smooth excitation (a sum of sines under a quintic fade-in/out, so the
robot starts and ends at rest), /desired_accelerations consistent with it (the analytic second
derivative), a changing /tip_wrench, and /reference_torques computed by Pinocchio at the same
states (test/support/pin_oracle.py). invdyn_node runs as its own process and answers on
/feedforward_torques; invdyn_record writes all six topics. Usage: `make bags`, or
`python -m tools.make_bags [NAME ...] [--domain-id N]`.
"""
import argparse
from dataclasses import dataclass
import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Optional

from invdyn_ros.bag.check import judge
from invdyn_ros.cli.check import main as check_main
from invdyn_ros.live.procs import console, ros_env, stop
import numpy as np
from pin_oracle import PinOracle
from tools import trajectory_bag
from tools.describe import write_readme

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


TOPICS = ('/robot_description', '/joint_states', '/desired_accelerations', '/tip_wrench',
          '/feedforward_torques', '/reference_torques')


@dataclass(frozen=True)
class BagSpec:
    """One bag: robot, tip link (None: no tip wrench), joint state rate [Hz], duration [s]."""

    name: str
    urdf: str
    tip_link: Optional[str]
    rate: float
    duration: float
    amplitude: float
    seed: int


SPECS = (
    BagSpec('arm7_excitation', 'arm7.urdf', 'tool0', 500.0, 10.0, 0.55, 11),
    BagSpec('hand_tree_mimic', 'hand.urdf', None, 500.0, 6.0, 0.5, 12),
)


class Excitation:
    """q(t) = c + e(t) sum_k A_k sin(w_k t + phi_k), e a quintic fade-in/out of 1 s."""

    def __init__(self, xml: str, joint_names, spec: BagSpec) -> None:
        """Centre each joint in its limits; amplitudes are a share of the range."""
        from xml.etree import ElementTree
        limits = {}
        for joint in ElementTree.fromstring(xml).iter('joint'):
            lim = joint.find('limit')
            if lim is not None and joint.get('type') in ('revolute', 'prismatic'):
                limits[joint.get('name')] = (float(lim.get('lower')), float(lim.get('upper')))
        lo = np.array([limits.get(j, (-np.pi, np.pi))[0] for j in joint_names])
        hi = np.array([limits.get(j, (-np.pi, np.pi))[1] for j in joint_names])
        rng = np.random.default_rng(spec.seed)
        n = len(joint_names)
        self.centre = 0.5 * (lo + hi)
        share = spec.amplitude * 0.5 * (hi - lo) / 2.2
        self.amp = share * np.array([[1.0], [0.7], [0.5]]) * (0.7 + 0.6 * rng.random((3, n)))
        self.w = 2 * np.pi * np.array([[0.23], [0.51], [0.97]]) * (0.8 + 0.4 * rng.random((3, n)))
        self.phase = 2 * np.pi * rng.random((3, n))
        self.duration = spec.duration

    def _envelope(self, t: float):
        """Return e, e', e'' of the fade (smoothstep of degree 5 over 1 s at both ends)."""
        ramp = 1.0

        def step(s):
            if s <= 0.0:
                return 0.0, 0.0, 0.0
            if s >= 1.0:
                return 1.0, 0.0, 0.0
            return (s ** 3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2 / ramp,
                    60 * s * (1 - s) * (1 - 2 * s) / ramp ** 2)
        a0, a1, a2 = step(t / ramp)
        b0, b1, b2 = step((self.duration - t) / ramp)
        return a0 * b0, a1 * b0 - a0 * b1, a2 * b0 - 2 * a1 * b1 + a0 * b2

    def __call__(self, t: float):
        """Return q, v, a (n,) at time t [s]."""
        arg = self.w * t + self.phase
        s0 = (self.amp * np.sin(arg)).sum(axis=0)
        s1 = (self.amp * self.w * np.cos(arg)).sum(axis=0)
        s2 = (-self.amp * self.w ** 2 * np.sin(arg)).sum(axis=0)
        e0, e1, e2 = self._envelope(t)
        return self.centre + e0 * s0, e1 * s0 + e0 * s1, e2 * s0 + 2 * e1 * s1 + e0 * s2


def tip_wrench(t: float, duration: float) -> np.ndarray:
    """Return the tip wrench (m, f) [N m, N] at t: a slow swing plus a contact from 40 % on."""
    swing = np.array([0.3 * np.sin(0.7 * t), 0.2 * np.cos(0.5 * t), 0.1 * np.sin(1.3 * t),
                      4.0 * np.sin(0.9 * t), 3.0 * np.cos(0.6 * t), 2.0 * np.sin(0.4 * t)])
    contact = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -15.0]) if 0.4 * duration <= t < \
        0.75 * duration else np.zeros(6)
    return swing + contact


def make_bag(spec: BagSpec, out_dir: Path, domain_id: int) -> Path:
    """Record one bag into out_dir/spec.name (replacing it); return its path."""
    from tools.driver import Driver
    xml = (ROOT / 'urdf' / spec.urdf).read_text()
    from invdyn_ros import RobotModel
    model = RobotModel.from_urdf_string(xml, tip_link=spec.tip_link)
    oracle = PinOracle(xml, model.joint_names)

    def reference(q, v, a, w):
        return oracle.inverse_dynamics(q, v, a, spec.tip_link, w)
    excitation = Excitation(xml, model.joint_names, spec)
    wrench = (lambda t: tip_wrench(t, spec.duration)) if spec.tip_link else None
    path = out_dir / spec.name
    env = ros_env(domain_id)
    node_args = ['--ros-args', '-p', f'tip_link:={spec.tip_link}'] if spec.tip_link else []
    node = subprocess.Popen(console('invdyn_node') + node_args, env=env)
    recorder = None
    try:
        with Driver(domain_id, xml, model.joint_names, bool(spec.tip_link)) as driver:
            driver.warm_up(excitation, timeout=90.0)
            record = ['-o', str(path), '--overwrite', *TOPICS]
            recorder = subprocess.Popen(console('invdyn_record') + record, env=env)
            driver.wait_for_recorder(timeout=30.0)
            sent = driver.stream(excitation, spec.rate, spec.duration, reference, wrench,
                                 spec.tip_link or '', spec.seed)
            time.sleep(1.0)
        print(f'make_bags: {spec.name}: sent {sent} joint states', file=sys.stderr)
    finally:
        if recorder is not None:
            stop(recorder, 'invdyn_record')
        stop(node, 'invdyn_node')
    return path


def main() -> int:
    """Regenerate the bags named on the command line (default: all); print their checks."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('names', nargs='*', help=f'bags to make (default: '
                        f'{" ".join(s.name for s in SPECS)} {trajectory_bag.NAME})')
    parser.add_argument('--domain-id', type=int,
                        default=int(os.environ.get('ROS_DOMAIN_ID', '61')))
    parser.add_argument('--out-dir', type=Path, default=ROOT / 'bags')
    parser.add_argument('--readme-only', action='store_true',
                        help='only rewrite bags/README.md from the bags already there')
    args = parser.parse_args()
    if args.readme_only:
        print(_readme(args.out_dir))
        return 0
    os.environ.update(ros_env(args.domain_id))
    specs = [s for s in SPECS if not args.names or s.name in args.names]
    for spec in specs:
        path = make_bag(spec, args.out_dir, args.domain_id)
        size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
        print(f'== {path} ({size:.2f} MB)')
        if size > 5.0:
            print(f'make_bags: {path} is larger than 5 MB', file=sys.stderr)
            return 1
        for ref in ('/reference_torques', '/feedforward_torques'):
            if check_main([str(path), '--reference-topic', ref]) != 0:
                return 1
        verdict = judge(path)
        print(f'invdyn_node answers: {verdict.line()}')
        if verdict.wrong.size:
            return 1
    if not args.names or trajectory_bag.NAME in args.names:
        path = trajectory_bag.make_bag(args.out_dir, args.domain_id)
        verdict = trajectory_bag.stamp_verdict(path)
        print(f'== {path}\ninvdyn_node answers: {verdict.line()}')
        if verdict.mispaired or verdict.answered < 0.98 * verdict.states:
            return 1
    _readme(args.out_dir)
    print(f'== wrote {args.out_dir / "README.md"}')
    return 0


def _readme(out_dir: Path) -> str:
    """Write bags/README.md: the excitation bags, then the trajectory bag (if made)."""
    text = write_readme(SPECS, out_dir)
    if (out_dir / trajectory_bag.NAME / 'metadata.yaml').is_file():
        text += trajectory_bag.readme_section(out_dir / trajectory_bag.NAME)
        (out_dir / 'README.md').write_text(text)
    return text


if __name__ == '__main__':
    sys.exit(main())
