# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The closed loop over real DDS: invdyn_sim and invdyn_node as the console scripts, lock-step.

Each trial starts the processes a user would and publishes one trajectory; lock-step makes the
tracking error the same on any machine, so its bounds are the issue's: full feed-forward at
most 0.01 of PD alone's RMS error and 0.05 of PD + gravity's. The identification loop
(excite → simulate → record → identify) must recover the simulated friction and armature
and improve tracking on a trajectory it never saw.
"""
import json
import os
from pathlib import Path
import subprocess

import numpy as np
import pytest

pytest.importorskip('mujoco', reason='MuJoCo is not installed (pip install invdyn_ros[sim])')
pytest.importorskip('rclpy', reason='rclpy is not importable (no ROS 2 here); CI installs it')
from invdyn_ros.sim import loop  # noqa: E402, I100 - after the skips above

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / 'urdf' / 'arm7.urdf'
JOINTS = [f'joint{k}' for k in range(1, 8)]
Q0 = [0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.5]
DOMAIN = int(os.environ.get('ROS_DOMAIN_ID', '61'))


@pytest.fixture(scope='module')
def trials(tmp_path_factory):
    """Run PD alone, PD + gravity and PD + full feed-forward on one 2 s trajectory."""
    traj = loop.smooth_trajectory(JOINTS, Q0, [0.6, 0.4, 0.5, 0.5, 0.8, 0.6, 1.0], 0.5, 2.0)
    urdf = URDF.read_text(encoding='utf-8')
    work = tmp_path_factory.mktemp('loop')
    return {ff: loop.run_trial(loop.Trial(ff, feedforward=ff), urdf, traj, work, DOMAIN)
            for ff in ('none', 'gravity', 'full')}


def test_every_lock_step_is_answered_by_its_own_state(trials):
    for ff in ('gravity', 'full'):
        counts = trials[ff]['counts']
        assert counts['in_time'] == counts['steps'] > 2500, counts
        assert counts['missed'] == counts['late'] == counts['refused_feedforward'] == 0
    assert trials['none']['counts']['in_time'] == 0   # PD alone waits for nothing


def test_full_feedforward_tracks_far_better_than_pd_alone(trials):
    rms = {ff: loop.overall(rep)['rms'] for ff, rep in trials.items()}
    assert rms['none'] > 1e-3, rms      # PD alone visibly lags: the comparison means something
    assert rms['full'] <= 0.01 * rms['none'], rms
    assert rms['full'] <= 0.05 * rms['gravity'], rms
    for ff, rep in trials.items():
        assert rep['tracking']['steps'] == 2001, ff   # every step the trajectory spans


def test_the_node_drives_the_sim_through_effort_commands(tmp_path):
    """invdyn_node's effort_command_topic with gravity only: the arm floats where it starts."""
    urdf = URDF.read_text(encoding='utf-8')
    env = loop.ros_env(DOMAIN)
    node_file = loop.params_file(tmp_path / 'node.yaml', loop.NODE_NAME, {
        'robot_description': urdf, 'feedforward_terms': ['gravity'],
        'effort_command_topic': '/effort_controller/commands'})
    reports = {}
    for name, with_node in (('floats', True), ('falls', False)):
        report = tmp_path / f'{name}.json'
        sim_file = loop.params_file(tmp_path / f'{name}.sim.yaml', 'invdyn_sim', {
            'robot_description': urdf, 'clock': 'lock_step', 'start_time': 50.0,
            'duration': 1.0, 'controller': 'none', 'feedforward_topic': '',
            'command_topic': '/effort_controller/commands' if with_node else '',
            'initial_positions': Q0, 'report_file': str(report), 'publish_clock': False})
        node = (subprocess.Popen(loop.console('invdyn_node') + [
            '--ros-args', '--params-file', str(node_file)], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) if with_node else None)
        try:
            sim = subprocess.run(loop.console('invdyn_sim') + [
                '--ros-args', '--params-file', str(sim_file)], env=env, capture_output=True,
                text=True, timeout=300)
        finally:
            loop.stop(node, 'invdyn_node')
        assert sim.returncode == 0, sim.stderr
        reports[name] = json.loads(report.read_text())
    assert reports['floats']['counts']['in_time'] == 1001
    drift = {name: float(np.max(np.abs(np.array(rep['final']['positions']) - Q0)))
             for name, rep in reports.items()}
    assert drift['floats'] < 1e-6, drift       # gravity compensated exactly: it stays
    assert drift['falls'] > 0.05, drift        # the same arm without it falls


def test_bad_gains_stop_the_sim_at_start_naming_the_joint(tmp_path):
    sim_file = loop.params_file(tmp_path / 'sim.yaml', 'invdyn_sim', {
        'robot_description': URDF.read_text(encoding='utf-8'), 'controller': 'pd',
        'pd.kp': [1e5], 'pd.kd': [50.0], 'clock': 'lock_step'})
    done = subprocess.run(loop.console('invdyn_sim') + ['--ros-args', '--params-file',
                                                        str(sim_file)],
                          env=loop.ros_env(DOMAIN), capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert 'pd.kp is too high' in done.stderr and "joint '" in done.stderr


def test_identification_loop_recovers_friction_and_armature(tmp_path):
    """
    The whole of ``make sim``: excite, simulate, record, identify, load, track.

    invdyn_identify runs with ``--effort-delay auto --skip-slow`` (the sim's effort is the
    torque of the step before each state; its Coulomb switch at reversals shows in the motion).
    Every Coulomb, viscous and armature value within 5 % of the simulated one (measured: 3 % at
    worst, joint2's armature); the effort delay found within a quarter period of the step's
    (measured 0.80 ms against 1 ms: a quarter of the error is the acceleration fit's, which
    pairs an Euler step's acceleration with the mid-step). Tracking with the identified
    parameters: at most 0.1 of the URDF's error (measured 0.019).
    """
    result = loop.experiment(URDF, tmp_path, DOMAIN, budget=5.0)
    for row in result['parameters']:
        true, found = np.array(row['true']), np.array(row['identified'])
        assert np.all(np.abs(found - true) <= 0.05 * true), row
    assert abs(result['effort_delay'] - 1e-3) <= 0.25e-3, result['effort_delay']
    rms = {name: loop.overall(rep)['rms'] for name, rep in result['trials'].items()}
    assert rms['real: pd+full (identified)'] <= 0.1 * rms['real: pd+full (URDF)'], rms
    assert rms['pd+full'] <= 0.01 * rms['pd'], rms
