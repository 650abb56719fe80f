# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Closed-loop trials: invdyn_sim tracking a trajectory with invdyn_node's feed-forward.

One trial starts the processes a user would (``invdyn_node``, ``invdyn_sim``, optionally
``invdyn_record``), publishes one JointTrajectory on ``desired_accelerations`` (read by the
node and by the simulation's PD controller alike) stamped on the simulation clock, and returns
the simulation's report: tracking error per joint and the step counts. :func:`main` (``make
sim``) runs the table of the manual: PD alone, PD + gravity, PD + full feed-forward on the
exact model; then, on a simulated robot with friction, armature and a payload the URDF lacks,
feed-forward from the URDF against feed-forward from parameters identified by the whole loop
(``invdyn_excite`` → simulation → ``invdyn_record`` → ``invdyn_identify``), on a trajectory
the fit never saw.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional, Sequence

from invdyn_ros.live.procs import console, ros_env, stop
from invdyn_ros.live.trajectory import NS
import numpy as np
import yaml

START_TIME = 100.0
"""Simulation time of the first state [s]: any fixed value makes every trial the same."""
STAMP_OFFSET = 0.5
"""Time from the first state to the trajectory's header stamp [s] (the points then add their
lead-in): the trajectory reaches the node and the simulation well before its first point."""
NODE_NAME = 'inverse_dynamics'
TRUE_ROBOT_PAYLOAD = ('tool0', 1.2, (0.0, 0.02, 0.06), (0.004, 0.0, 0.0, 0.004, 0.0, 0.002))
"""The payload of the 'real' simulated arm: link, mass [kg], CoM [m], inertia [kg m²]."""


@dataclass
class Trial:
    """One closed-loop run: what the node feeds forward and what the simulated robot is."""

    name: str
    feedforward: str = 'none'
    """'none' (PD alone), 'gravity' (feedforward_terms [gravity]) or 'full' (every term)."""
    node_parameters_file: str = ''
    """The node's model_parameters_file (e.g. identified parameters); '' for the URDF."""
    sim: Dict[str, Any] = field(default_factory=dict)
    """Parameters of invdyn_sim on top of the trial's (the 'true' robot, gains)."""
    record: str = ''
    """A bag directory to record joint_states to; '' for none."""


def pd_gains(urdf: str, q0: Sequence[float], frequency: float = 8.0,
             damping: float = 1.0) -> Dict[str, List[float]]:
    """
    Return PD gains giving each joint ``frequency`` [Hz] and ``damping`` at ``q0``.

    kp = ω² m_j, kd = 2ζω m_j with m_j = 1 / (M⁻¹)_jj the inertia a joint feels with the others
    free (URDF model): the same bandwidth on a heavy shoulder and a light wrist, where one gain
    for all would be too soft for the one or too stiff for the other.
    """
    from invdyn_ros.core.model import RobotModel
    mass = RobotModel.from_urdf_string(urdf).mass_matrix(np.asarray(q0, dtype=float))
    m = 1.0 / np.diag(np.linalg.inv(mass))
    omega = 2.0 * np.pi * frequency
    return {'pd.kp': (omega * omega * m).tolist(), 'pd.kd': (2.0 * damping * omega * m).tolist()}


def params_file(path: Path, node: str, values: Dict[str, Any]) -> Path:
    """Write ``values`` as a ROS 2 parameters file for node name ``node``; return ``path``."""
    path.write_text(yaml.safe_dump({f'/**/{node}': {'ros__parameters': values}}),
                    encoding='utf-8')
    return path


def trajectory_points(path: Path) -> Dict[str, Any]:
    """Return a JointTrajectory YAML (as invdyn_excite writes it) as a mapping."""
    data = yaml.safe_load(path.read_text(encoding='utf-8'))
    if not isinstance(data, dict) or 'points' not in data or 'joint_names' not in data:
        raise ValueError(f'{path}: not a JointTrajectory YAML (joint_names and points)')
    return data


def smooth_trajectory(joints: Sequence[str], q0: Sequence[float], amplitude: Sequence[float],
                      frequency: float, duration: float, lead_in: float = 0.5,
                      rate: float = 100.0) -> Dict[str, Any]:
    """
    Return a JointTrajectory mapping: q0 + A u² per joint, u = (1 − cos 2πft) / 2, v and a.

    It starts at rest at ``q0`` with zero acceleration, so that the first point, which holds
    before the trajectory starts, asks for no motion, and is sampled at ``rate`` points per
    second, from ``lead_in`` [s] after its stamp for ``duration`` [s].
    """
    w = 2.0 * np.pi * frequency
    amp = np.asarray(amplitude, dtype=float)
    points = []
    for t in np.arange(0.0, duration + 0.5 / rate, 1.0 / rate):
        ns = int(round((lead_in + t) * NS))
        u = (1.0 - np.cos(w * t)) / 2.0
        du, ddu = w * np.sin(w * t) / 2.0, w * w * np.cos(w * t) / 2.0
        points.append({
            'positions': (np.asarray(q0) + amp * u * u).tolist(),
            'velocities': (amp * 2.0 * u * du).tolist(),
            'accelerations': (amp * 2.0 * (du * du + u * ddu)).tolist(),
            'time_from_start': {'sec': ns // NS, 'nanosec': ns % NS}})
    return {'joint_names': list(joints), 'points': points}


def span(traj: Dict[str, Any]) -> float:
    """Return the time of the trajectory's last point from its stamp [s]."""
    last = traj['points'][-1]['time_from_start']
    return float(last['sec']) + float(last['nanosec']) / NS


def publish_trajectory(traj: Dict[str, Any], stamp: float, subscribers: int, domain_id: int,
                       until: subprocess.Popen, timeout: float = 60.0) -> None:
    """Publish ``traj`` stamped ``stamp`` [s] once ``subscribers`` match; spin until ``until``."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node('invdyn_sim_trial', context=context)
    try:
        pub = node.create_publisher(JointTrajectory, 'desired_accelerations',
                                    QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + timeout
        while pub.get_subscription_count() < subscribers:
            if time.monotonic() > deadline or until.poll() is not None:
                raise RuntimeError('the node and the simulation did not subscribe to '
                                   'desired_accelerations')
            time.sleep(0.05)
        msg = JointTrajectory(joint_names=list(traj['joint_names']))
        ns = int(round(stamp * NS))
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns // NS, ns % NS
        for p in traj['points']:
            point = JointTrajectoryPoint()
            for name in ('positions', 'velocities', 'accelerations'):
                setattr(point, name, [float(x) for x in p.get(name) or ()])
            point.time_from_start.sec = int(p['time_from_start']['sec'])
            point.time_from_start.nanosec = int(p['time_from_start']['nanosec'])
            msg.points.append(point)
        pub.publish(msg)
        while until.poll() is None:   # reliable delivery needs the writer alive
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def run_trial(trial: Trial, urdf: str, traj: Dict[str, Any], workdir: Path, domain_id: int,
              timeout: float = 600.0) -> Dict[str, Any]:
    """
    Run one trial over the whole of ``traj`` (lock step unless ``trial.sim`` sets ``clock``).

    Return invdyn_sim's report (``report_file``): counts, answer delays, tracking error.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    env = ros_env(domain_id)
    report = workdir / f'{trial.name}.json'
    first = [float(x) for x in traj['points'][0]['positions']]
    sim_values: Dict[str, Any] = {
        'robot_description': urdf, 'clock': 'lock_step', 'rate': 1000.0,
        'start_time': START_TIME, 'duration': STAMP_OFFSET + span(traj) + 0.5,
        'controller': 'pd', 'joints': list(traj['joint_names']), 'initial_positions': first,
        'feedforward_topic': '' if trial.feedforward == 'none' else 'feedforward_torques',
        'command_topic': '', 'publish_clock': False, 'report_file': str(report),
        'wait_for_trajectory': True,
        **pd_gains(urdf, first)}
    sim_values.update(trial.sim)
    procs: List[subprocess.Popen] = []
    log = (workdir / f'{trial.name}.log').open('w', encoding='utf-8')
    try:
        if trial.record:
            procs.append(subprocess.Popen(
                console('invdyn_record') + ['/joint_states', '-o', trial.record, '--overwrite',
                                            '--quiet'], env=env, stdout=log, stderr=log))
        if trial.feedforward != 'none':
            node_values: Dict[str, Any] = {
                'robot_description': urdf, 'feedforward_state': 'desired',
                'joints': list(traj['joint_names'])}
            if trial.feedforward == 'gravity':
                node_values['feedforward_terms'] = ['gravity']
            if trial.node_parameters_file:
                node_values['model_parameters_file'] = trial.node_parameters_file
            node_file = params_file(workdir / f'{trial.name}.node.yaml', NODE_NAME, node_values)
            procs.append(subprocess.Popen(
                console('invdyn_node') + ['--ros-args', '--params-file', str(node_file)],
                env=env, stdout=log, stderr=log))
        sim_file = params_file(workdir / f'{trial.name}.sim.yaml', 'invdyn_sim', sim_values)
        sim = subprocess.Popen(console('invdyn_sim') + ['--ros-args', '--params-file',
                                                        str(sim_file)],
                               env=env, stdout=log, stderr=log)
        procs.append(sim)
        publish_trajectory(traj, START_TIME + STAMP_OFFSET,
                           1 + (trial.feedforward != 'none'), domain_id, sim, timeout)
        sim.wait(timeout)
        if sim.returncode != 0 or not report.exists():
            raise RuntimeError(f'trial {trial.name}: invdyn_sim failed (see {log.name})')
    finally:
        for proc in reversed(procs):
            stop(proc, Path(proc.args[0]).name)
        log.close()
    result: Dict[str, Any] = json.loads(report.read_text(encoding='utf-8'))
    return result


TRUE_FRICTION = {   # joint: (coulomb [N m], viscous [N m s/rad], armature [kg m²])
    'joint1': (1.5, 0.40, 0.15), 'joint2': (1.5, 0.40, 0.15), 'joint3': (1.0, 0.30, 0.10),
    'joint4': (1.0, 0.30, 0.10), 'joint5': (0.5, 0.10, 0.05), 'joint6': (0.5, 0.10, 0.05),
    'joint7': (0.3, 0.05, 0.03)}
"""The 'real' arm's joint terms, which the URDF does not have (a Panda-like drive train)."""


def true_robot(workdir: Path, robot: str) -> Dict[str, Any]:
    """Write the 'real' arm's model-parameters file; return invdyn_sim's parameters for it."""
    path = workdir / 'true_robot.yaml'
    joints = {name: {'friction': {'coulomb': c, 'viscous': v, 'offset': 0.0,
                                  'velocity_scale': 0.01}, 'armature': a}
              for name, (c, v, a) in TRUE_FRICTION.items()}
    path.write_text(yaml.safe_dump({'invdyn_model_parameters': 1, 'robot': robot,
                                    'joints': joints}), encoding='utf-8')
    link, mass, com, inertia = TRUE_ROBOT_PAYLOAD
    return {'model_parameters_file': str(path), 'payload.link': link, 'payload.mass': mass,
            'payload.com': list(com), 'payload.inertia': list(inertia)}


def _run(cmd: List[str], what: str, workdir: Path, stdout: Optional[Path] = None) -> None:
    """Run ``cmd``; its output (or only its stderr, with ``stdout`` set) goes to a log."""
    log = workdir / f'{what}.log'
    with log.open('w', encoding='utf-8') as out:
        if stdout is None:
            done = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, timeout=900)
        else:
            with stdout.open('w', encoding='utf-8') as answer:
                done = subprocess.run(cmd, stdout=answer, stderr=out, timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f'{what} failed (exit {done.returncode}); see {log}')


def excitation(urdf_path: Path, out: Path, period: float, seed: int, budget: float,
               repeats: int = 1) -> Path:
    """Design an excitation trajectory with invdyn_excite; return its YAML."""
    _run(console('invdyn_excite') + [
        '--urdf', str(urdf_path), '-o', str(out), '--period', f'{period:g}', '--seed', str(seed),
        '--repeats', str(repeats), '--time-budget', f'{budget:g}', '--lead-in', '1.0',
        '--overwrite'],
        f'excite_{out.name}', out.parent)
    return out.with_suffix('.yaml')


def overall(report: Dict[str, Any]) -> Dict[str, float]:
    """Return a report's RMS over every joint and step, worst joint's RMS and max [rad]."""
    rms = np.array(report['tracking']['rms'])
    return {'rms': float(np.sqrt(np.mean(rms * rms))), 'worst_rms': float(rms.max()),
            'max': float(max(report['tracking']['max']))}


def compare_parameters(identified: Path) -> List[Dict[str, Any]]:
    """Return per joint the simulated and the identified friction and armature."""
    from invdyn_ros.description.parameters import ModelParameters
    found = ModelParameters.from_yaml(identified)
    rows = []
    for name, (c, v, a) in TRUE_FRICTION.items():
        jp = found.joints.get(name)
        got = (jp.friction.coulomb, jp.friction.viscous, jp.armature) if jp else (0.0,) * 3
        rows.append({'joint': name, 'true': [c, v, a], 'identified': list(got)})
    return rows


def experiment(urdf_path: Path, workdir: Path, domain_id: int,
               budget: float = 10.0) -> Dict[str, Any]:
    """Run every trial of ``make sim``; return the rows of its tables."""
    urdf = urdf_path.read_text(encoding='utf-8')
    from invdyn_ros.core.model import RobotModel
    robot = RobotModel.from_urdf_string(urdf).robot_name
    check = trajectory_points(excitation(urdf_path, workdir / 'validation', 6.0, 7, budget))
    fit = trajectory_points(excitation(urdf_path, workdir / 'excitation', 10.0, 1, budget,
                                       repeats=3))
    real = true_robot(workdir, robot)
    rows: Dict[str, Dict[str, Any]] = {}
    for trial, traj in (
            (Trial('pd'), check), (Trial('pd+gravity', 'gravity'), check),
            (Trial('pd+full', 'full'), check),
            (Trial('real: pd+full (URDF)', 'full', sim=real), check),
            (Trial('real: excitation', 'full', sim=real, record=str(workdir / 'excitation_bag')),
             fit)):
        rows[trial.name] = run_trial(_named(trial), urdf, traj, workdir, domain_id)
    identified = workdir / 'identified.yaml'
    _run(console('invdyn_identify') + [
        '--urdf', str(urdf_path), '--identify', 'friction,armature,payload', '--tip-link',
        TRUE_ROBOT_PAYLOAD[0], '--start', '2.0', '--effort-delay', 'auto', '--skip-slow',
        '-o', str(identified), '--json',
        str(workdir / 'excitation_bag')], 'identify', workdir, stdout=workdir / 'identify.json')
    trial = Trial('real: pd+full (identified)', 'full', node_parameters_file=str(identified),
                  sim=real)
    rows[trial.name] = run_trial(_named(trial), urdf, check, workdir, domain_id)
    return {'trials': rows, 'parameters': compare_parameters(identified),
            'identified': str(identified),
            'effort_delay': json.loads((workdir / 'identify.json').read_text(
                encoding='utf-8'))['effort_delay']}


def _named(trial: Trial) -> Trial:
    """Return ``trial`` with a file-safe name for its logs and reports, its title kept apart."""
    safe = ''.join(ch if ch.isalnum() or ch in '+-' else '_' for ch in trial.name)
    return Trial(safe, trial.feedforward, trial.node_parameters_file, trial.sim, trial.record)


def table(result: Dict[str, Any]) -> str:
    """Return the tracking and identification tables of :func:`experiment` as text."""
    trials = result['trials']
    lines = [f'{"trial":32} {"RMS [mrad]":>11} {"worst joint":>12} {"max [mrad]":>11} '
             f'{"answered":>9}   ratio']
    refs = {'pd': 'pd', 'pd+gravity': 'pd', 'pd+full': 'pd', 'real: pd+full (URDF)': None,
            'real: pd+full (identified)': 'real: pd+full (URDF)'}
    for name, ref in refs.items():
        rep = trials[name]
        o = overall(rep)
        counts = rep['counts']
        answered = f'{counts["in_time"]}/{counts["steps"]}' if counts['in_time'] else '-'
        ratio = ''
        if ref and ref != name:
            ratio = f'{o["rms"] / overall(trials[ref])["rms"]:.4f} x {ref}'
        lines.append(f'{name:32} {o["rms"] * 1e3:11.4f} {o["worst_rms"] * 1e3:12.4f} '
                     f'{o["max"] * 1e3:11.4f} {answered:>9}   {ratio}')
    lines.append(f'{"pd+full vs pd+gravity":32} {"":11} {"":12} {"":11} {"":9}   '
                 f'{overall(trials["pd+full"])["rms"] / overall(trials["pd+gravity"])["rms"]:.4f}')
    lines.append('')
    lines.append(f'{"joint":8} {"coulomb true/identified [N m]":>32} '
                 f'{"viscous [N m s/rad]":>24} {"armature [kg m^2]":>24}')
    for row in result['parameters']:
        cells = []
        for t, i in zip(row['true'], row['identified']):
            cells.append(f'{t:.3f}/{i:.3f} ({(i - t) / t * 100:+.1f}%)')
        lines.append(f'{row["joint"]:8} {cells[0]:>32} {cells[1]:>24} {cells[2]:>24}')
    lines.append(f'effort delay found: {result["effort_delay"] * 1e3:.3g} ms (the sim reports '
                 'as effort the torque of the step before each state)')
    return '\n'.join(lines)


def plot(result: Dict[str, Any], path: Path) -> None:
    """Plot |q_d − q| over time (every joint's norm) for each trial to ``path`` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for name, rep in result['trials'].items():
        series = np.array(rep['tracking']['series'])
        if series.size == 0 or name == 'real: excitation':
            continue
        ax.semilogy(series[:, 0] - series[0, 0], np.linalg.norm(series[:, 1:], axis=1) * 1e3,
                    label=name, linewidth=0.9)
    ax.set_xlabel('time from the first point [s]')
    ax.set_ylabel('|q_d - q| [mrad]')
    ax.set_title('invdyn_sim: tracking error of a PD controller with and without feed-forward')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``make sim``: print the tables, write the plot; 1 when a trial fails."""
    p = argparse.ArgumentParser(prog='python -m invdyn_ros.sim.loop', description=__doc__
                                .split('\n\n')[0].strip())
    root = Path(__file__).resolve().parents[2]
    p.add_argument('--urdf', type=Path, default=root / 'urdf' / 'arm7.urdf')
    p.add_argument('--workdir', type=Path, help='keep the trials here (default: a temporary '
                   'directory)')
    p.add_argument('--plot', type=Path, help='write the tracking-error plot here (PNG)')
    p.add_argument('--json', type=Path, help='write every report here')
    p.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 62)))
    p.add_argument('--time-budget', type=float, default=10.0,
                   help="invdyn_excite's optimisation budget per trajectory [s]")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix='invdyn_sim_') as tmp:
        workdir = args.workdir or Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        try:
            result = experiment(args.urdf, workdir, args.domain_id, args.time_budget)
        except (RuntimeError, ValueError, subprocess.TimeoutExpired) as err:
            print(f'invdyn_sim loop: {err}', file=sys.stderr)
            return 1
        print(table(result))
        if args.plot:
            args.plot.parent.mkdir(parents=True, exist_ok=True)
            plot(result, args.plot)
            print(f'plot: {args.plot}')
        if args.json:
            args.json.write_text(json.dumps(result), encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main())
