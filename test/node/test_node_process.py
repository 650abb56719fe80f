# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The invdyn_node console script as its own process: params files, exit codes, signals."""
import hashlib
import os
from pathlib import Path
import py_compile
import signal
import subprocess
import threading
import time

from invdyn_ros import RobotModel
from invdyn_ros.live.procs import ros_env, VENV_BIN
from node_harness import ARM, NAMES, Q
import numpy as np
from pin_oracle import urdf_text
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
import yaml

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config' / 'arm7.yaml'
DEFAULT_CONFIG = ROOT / 'config' / 'invdyn.yaml'
START_TIMEOUT = 20.0


def params_file(path: Path, **values) -> Path:
    """Write a parameter file for the node (``payload_mass`` style keys: ``payload.mass``)."""
    params = {k.replace('payload_', 'payload.'): v for k, v in values.items()}
    path.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': params}}))
    return path


def start(namespace: str, *files: Path, **env: str) -> subprocess.Popen:
    """Start the console script in ``namespace`` with the given parameter files and ``env``."""
    args = [str(VENV_BIN / 'invdyn_node'), '--ros-args', '-r', f'__ns:={namespace}']
    for f in files:
        args += ['--params-file', str(f)]
    return subprocess.Popen(args, env=ros_env(**env), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


class Peer:
    """A test-side node in ``namespace`` that sends joint states and collects the torques."""

    def __init__(self, context, namespace: str) -> None:
        self.node = rclpy.create_node('invdyn_process_peer', context=context,
                                      namespace=namespace)
        self.answers = []
        self.got = threading.Event()
        self.pub = self.node.create_publisher(JointState, 'joint_states', 10)
        self.desc = self.node.create_publisher(String, 'robot_description', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.node.create_subscription(JointState, 'feedforward_torques', self._on_answer, 10)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_answer(self, msg: JointState) -> None:
        self.answers.append(msg)
        self.got.set()

    def describe(self, proc: subprocess.Popen, xml: str) -> None:
        """Publish ``xml`` on robot_description once the node process subscribes to it."""
        # Published once the node subscribes: a late joiner's copy can take a DDS heartbeat
        # period or two to arrive (the in-process tests cover that path).
        deadline = time.monotonic() + START_TIMEOUT
        while self.desc.get_subscription_count() == 0:
            assert proc.poll() is None and time.monotonic() < deadline, 'node not subscribing'
            time.sleep(0.05)
        self.desc.publish(String(data=xml))

    def first_answer(self, proc: subprocess.Popen, names=NAMES, q=Q) -> JointState:
        """Publish the state ``q`` every 50 ms until the process answers; return the answer."""
        deadline = time.monotonic() + START_TIMEOUT
        while not self.got.wait(0.05):
            assert proc.poll() is None, f'node exited: {proc.communicate()}'
            if time.monotonic() > deadline:
                proc.kill()
                pytest.fail(f'no torque from the node process: {proc.communicate()}')
            self.pub.publish(JointState(name=list(names), position=list(q)))
        return self.answers[0]

    def close(self) -> None:
        """Stop spinning and destroy the node."""
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        self.node.destroy_node()


def stop(proc: subprocess.Popen, sig: int) -> tuple:
    """Send ``sig`` and return (exit code, stdout, stderr)."""
    proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=15.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f'node did not exit on signal {sig}: {err}')
    return proc.returncode, out, err


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_console_script_with_params_files_and_clean_shutdown(ros_context, tmp_path, sig):
    ns = f'/proc{os.getpid()}_{int(sig)}'
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM))
    peer = Peer(ros_context, ns)
    try:
        answer = peer.first_answer(proc)
        maps = Path(f'/proc/{proc.pid}/maps').read_text()
    finally:
        peer.close()
        rc, out, err = stop(proc, sig)
    # The URDF was parsed in a child process: the node never loaded the URDF reader (yourdfpy
    # pulls in lxml and trimesh, whose extension modules would be mapped here).
    for library in ('lxml', 'trimesh', 'shapely'):
        assert f'/{library}' not in maps, library
    model = RobotModel.from_urdf_string(ARM, tip_link='tool0')
    np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), atol=1e-12)
    assert list(answer.name) == NAMES
    assert rc == 0, err
    assert 'Traceback' not in err and 'Traceback' not in out, err
    assert "robot 'arm7': 7 joints" in err + out


def test_sigterm_while_states_stream_exits_cleanly(ros_context, tmp_path):
    # SIGTERM (docker stop, systemd, launch) shuts the context down under the executor's feet
    # while it publishes and rebuilds its wait set: that must still be a clean exit.
    ns = f'/proc{os.getpid()}_stream'
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM))
    peer = Peer(ros_context, ns)
    streaming = threading.Event()

    def stream():
        msg = JointState(name=NAMES, position=Q)
        while not streaming.wait(0.0005):
            peer.pub.publish(msg)
    sender = threading.Thread(target=stream)
    try:
        peer.first_answer(proc)
        sender.start()
        time.sleep(0.2)  # not a timing assertion: lets the stream reach the node's executor
        rc, out, err = stop(proc, signal.SIGTERM)
    finally:
        streaming.set()
        if sender.is_alive():
            sender.join()
        peer.close()
        if proc.poll() is None:
            stop(proc, signal.SIGINT)
    assert rc == 0, err
    assert 'Traceback' not in err and 'Traceback' not in out, err


def test_default_config_fits_another_robot(ros_context, tmp_path):
    # The launch file's default parameter file must not assume the bundled arm.
    ns = f'/proc{os.getpid()}_ur6'
    ur = urdf_text('ur6')
    proc = start(ns, DEFAULT_CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ur))
    peer = Peer(ros_context, ns)
    model = RobotModel.from_urdf_string(ur)
    q6 = [0.2, -1.0, 1.2, -0.3, 0.4, 2.5]
    try:
        answer = peer.first_answer(proc, model.joint_names, q6)
    finally:
        peer.close()
        rc, _out, err = stop(proc, signal.SIGINT)
    np.testing.assert_allclose(answer.effort, model.gravity_torques(q6), atol=1e-12)
    assert list(answer.name) == list(model.joint_names)
    assert rc == 0, err


def test_console_script_description_from_topic(ros_context, tmp_path):
    ns = f'/proc{os.getpid()}_topic'
    proc = start(ns, params_file(tmp_path / 'p.yaml', tip_link='tool0',
                                 payload_mass=1.0, payload_com=[0.0, 0.0, 0.05]))
    peer = Peer(ros_context, ns)
    try:
        peer.describe(proc, ARM)
        answer = peer.first_answer(proc)
    finally:
        peer.close()
        rc, _out, err = stop(proc, signal.SIGINT)
    model = RobotModel.from_urdf_string(ARM, tip_link='tool0').with_payload(
        1.0, [0.0, 0.0, 0.05], [0.0] * 6)
    np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), atol=1e-12)
    assert rc == 0, err
    digest = hashlib.sha256(ARM.encode()).hexdigest()[:16]
    # Who published: the peer, unless the node's graph had not learned its name yet (a node's
    # name arrives after its endpoints, and the description may come in between).
    assert any(f'model from the robot_description topic (published by {who})' in err
               for who in (f'{ns}/invdyn_process_peer', '1 the graph does not name yet')), err
    assert f'robot_description sha256 {digest}' in err, err


BAD_STARTS = {
    'missing_parent': ({'robot_description': ARM.replace('<parent link="link2"/>',
                                                         '<parent link="link_two"/>')},
                       'link_two'),
    'not_xml': ({'robot_description': '<robot name="x"><link name="a">'}, 'robot_description'),
    'tip_link': ({'robot_description': ARM, 'tip_link': 'gripper_tcp'}, 'gripper_tcp'),
    'joints': ({'robot_description': ARM, 'joints': ['joint1', 'finger']}, 'finger'),
    'int_gravity': ({'robot_description': ARM, 'gravity': [0, 0, -10]}, 'gravity'),
    'feedforward_terms': ({'robot_description': ARM, 'feedforward_terms': ['gravity', 'inertia']},
                          "unknown term 'inertia'"),
    'model_parameters_file': ({'robot_description': ARM,
                               'model_parameters_file': '/no/such/arm7_params.yaml'},
                              'model_parameters_file: /no/such/arm7_params.yaml: cannot read'),
}


@pytest.mark.parametrize('case', sorted(BAD_STARTS))
def test_bad_start_exits_nonzero_naming_the_culprit(ros_context, tmp_path, case):
    """The node refuses to start, names why, and answers none of the states sent meanwhile."""
    values, culprit = BAD_STARTS[case]
    ns = f'/proc{os.getpid()}_bad_{case}'
    peer = Peer(ros_context, ns)
    proc = start(ns, params_file(tmp_path / 'bad.yaml', **values))
    deadline = time.monotonic() + START_TIMEOUT
    try:
        while True:
            peer.pub.publish(JointState(name=NAMES, position=Q))
            try:
                out, err = proc.communicate(timeout=0.05)  # retrying loses no output
                break
            except subprocess.TimeoutExpired:
                if time.monotonic() > deadline:
                    proc.kill()
                    pytest.fail(f'{case}: the node kept running: {proc.communicate()}')
    finally:
        peer.close()
    assert proc.returncode != 0
    assert culprit in err, err
    assert 'Traceback' not in err, err
    assert not peer.answers, f'{case}: a node that failed to start published torques'


def test_launch_file_compiles_and_names_the_config():
    launch = ROOT / 'launch' / 'invdyn.launch.py'
    py_compile.compile(str(launch), doraise=True)
    text = launch.read_text()
    assert "executable='invdyn_node'" in text and "'invdyn.yaml'" in text
    assert 'generate_launch_description' in text


def test_colcon_build_installs_executables_config_launch(tmp_path):
    src = tmp_path / 'src' / 'invdyn_ros'
    src.mkdir(parents=True)
    for name in ('setup.py', 'setup.cfg', 'package.xml', 'resource', 'invdyn_ros', 'config',
                 'launch', 'urdf'):
        os.symlink(ROOT / name, src / name)
    env = ros_env(PATH=f'{VENV_BIN}{os.pathsep}{os.environ["PATH"]}')
    done = subprocess.run([str(VENV_BIN / 'colcon'), 'build', '--base-paths', 'src',
                           '--event-handlers', 'console_cohesion-'],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout + done.stderr
    prefix = tmp_path / 'install' / 'invdyn_ros'
    for exe in ('invdyn_node', 'invdyn_check', 'invdyn_play', 'invdyn_record'):
        assert os.access(prefix / 'lib' / 'invdyn_ros' / exe, os.X_OK), exe
    share = prefix / 'share' / 'invdyn_ros'
    for rel in ('package.xml', 'config/invdyn.yaml', 'config/arm7.yaml',
                'config/sros2_policy.xml', 'launch/invdyn.launch.py'):
        assert (share / rel).is_file(), rel
    # The installed script runs: a bad description makes it exit non-zero, naming why.
    bad = params_file(tmp_path / 'bad.yaml', robot_description=ARM.replace(
        '<parent link="link2"/>', '<parent link="link33"/>'))
    run = subprocess.run([str(prefix / 'lib' / 'invdyn_ros' / 'invdyn_node'), '--ros-args',
                          '--params-file', str(bad)], env=env, capture_output=True, text=True,
                         timeout=START_TIMEOUT)
    assert run.returncode == 1 and 'link33' in run.stderr, run.stderr


@pytest.mark.parametrize('how', ['parameter', 'developer default'])
def test_unknown_executor_exits_1_naming_the_parameter(tmp_path, how):
    args = ['-p', 'executor:=threads'] if how == 'parameter' else []
    env = ros_env(**({'INVDYN_EXECUTOR': 'threads'} if how != 'parameter' else {}))
    run = subprocess.run([str(VENV_BIN / 'invdyn_node'), '--ros-args', '--params-file',
                          str(params_file(tmp_path / 'p.yaml', robot_description=ARM)), *args],
                         env=env, capture_output=True, text=True, timeout=START_TIMEOUT)
    out = run.stderr + run.stdout
    assert run.returncode == 1, out
    assert "executor must be auto or events or single_threaded, got 'threads'" in out, out
    assert 'INVDYN_EXECUTOR' in out, out


def test_sigterm_during_a_reload_exits_cleanly(ros_context, tmp_path):
    # The reload's child is stopped: the node neither waits for it nor logs its end as a fault.
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    ns = f'/proc{os.getpid()}_reload'
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM))
    peer = Peer(ros_context, ns)
    try:
        peer.first_answer(proc)
        client = AsyncParameterClient(peer.node, 'inverse_dynamics')
        assert client.wait_for_services(timeout_sec=START_TIMEOUT)
        client.set_parameters([Parameter('robot_description', value=ARM.replace(
            '<mass value="0.73"/>', f'<mass value="{0.5 + os.getpid() % 1000 / 1e4}"/>'))])
        time.sleep(0.3)  # not a timing assertion: lets the set reach the node
        rc, out, err = stop(proc, signal.SIGTERM)
    finally:
        peer.close()
        if proc.poll() is None:
            stop(proc, signal.SIGINT)
    assert rc == 0, err
    assert 'Traceback' not in err and 'model builder process exited' not in err, err
