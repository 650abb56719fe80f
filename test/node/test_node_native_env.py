# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node as a process: what keeps the Python hot path, over real DDS.

The ``hot_path`` parameter (``python``), or its developer default ``INVDYN_HOT_PATH=python``,
asks for it; ``NUMBA_DISABLE_JIT=1`` leaves no compiled callback to run. Each way the node says
'hot path: python' and answers; a bad value stops it, naming the parameter.
A callback not built yet (a numba cache without it) is built by a child while the node answers on
the Python path, and the running node switches to it.
"""
import fcntl
import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import sys
import threading
import time

from invdyn_ros.bag.bagio import joint_state_cdr
from invdyn_ros.live.procs import ros_env, VENV_BIN
from invdyn_ros.node import native_build
from node_harness import ARM, NAMES, Q
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from test_node_process import CONFIG, params_file, Peer, start, stop


def first_answer_and_log(ns: str, tmp_path, ros_context, hot_path=None, **env: str):
    """Start the node for arm7 with ``env``; return (its first answer, its log) after a stop."""
    extra = {} if hot_path is None else {'hot_path': hot_path}
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM, **extra),
                 **env)
    peer = Peer(ros_context, ns)
    try:
        answer = peer.first_answer(proc)
    finally:
        peer.close()
        rc, out, err = stop(proc, 2)
    assert rc == 0, err
    return answer, err + out


@pytest.mark.parametrize('env', [{'hot_path': 'python'}, {'INVDYN_HOT_PATH': 'python'},
                                 {'NUMBA_DISABLE_JIT': '1'}],
                         ids=['hot_path', 'INVDYN_HOT_PATH', 'NUMBA_DISABLE_JIT'])
def test_python_hot_path_asked_for(ros_context, tmp_path, model, native_only, env):
    ns = f'/native_env{os.getpid()}_{sorted(env)[0].lower()}'
    answer, log = first_answer_and_log(ns, tmp_path, ros_context, **env)
    np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), rtol=0, atol=1e-12)
    assert list(answer.name) == NAMES
    assert 'hot path: python' in log and 'hot path: native' not in log, log
    if 'NUMBA_DISABLE_JIT' in env:
        assert 'NUMBA_DISABLE_JIT' in log, log   # the reason is given


@pytest.mark.parametrize('name, value, said', [
    ('INVDYN_HOT_PATH', 'compiled', "hot_path must be native or python, got 'compiled'"),
    ('INVDYN_NATIVE_BUILD', 'later', "INVDYN_NATIVE_BUILD='later'")])
def test_bad_environment_value_stops_the_node(name, value, said):
    run = subprocess.run([str(VENV_BIN / 'invdyn_node'), '--ros-args', '-p',
                          'robot_description:=x'], env=ros_env(**{name: value}),
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0
    assert said in run.stderr + run.stdout, run.stderr


def cache_without_callback(cache: Path) -> None:
    """
    Fill ``cache`` (a ``$NUMBA_CACHE_DIR``) with this tree's cached kernels, the callback left out.

    numba names a source directory's cache there ``<dir name>_<sha1 of its absolute path>``. If
    that ever changes, the node compiles its kernels itself: slower, the test the same.
    """
    for source in Path(native_build.KERNEL).parents[1].rglob('__pycache__'):
        directory = source.parent
        target = cache / f'{directory.name}_{hashlib.sha1(str(directory).encode()).hexdigest()}'
        for path in source.iterdir():
            if path.suffix in ('.nbi', '.nbc') and not path.name.startswith('native_kernel'):
                target.mkdir(parents=True, exist_ok=True)
                shutil.copy2(path, target / path.name)


class Lines:
    """The lines a process writes on a pipe, read by a thread (the pipe never fills)."""

    def __init__(self, pipe) -> None:
        self.lines: list = []
        self._thread = threading.Thread(target=self._read, args=(pipe,), daemon=True)
        self._thread.start()

    def _read(self, pipe) -> None:
        for line in pipe:
            self.lines.append(line)

    def has(self, text: str) -> bool:
        return any(text in line for line in list(self.lines))

    def text(self) -> str:
        self._thread.join(timeout=5.0)
        return ''.join(self.lines)


SWITCHED = 'hot path: native (the compiled callback is built'


def test_a_running_node_switches_to_the_callback_once_built(ros_context, tmp_path, model,
                                                            native_only):
    """
    No built callback: Python answers, a child builds it, the running node switches over.

    At 1 kHz from before the build finishes to after the switch, every state (a different θ, θ̇
    each) is answered exactly once, with the torque of its own θ, θ̇.
    """
    cache = tmp_path / 'numba'
    cache_without_callback(cache)
    ns = f'/native_switch{os.getpid()}'
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM),
                 NUMBA_CACHE_DIR=str(cache))
    log, out = Lines(proc.stderr), Lines(proc.stdout)
    node = rclpy.create_node('invdyn_switch_peer', context=ros_context, namespace=ns)
    deep = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
    answers: list = []
    node.create_subscription(JointState, 'feedforward_torques', answers.append, deep, raw=True)
    pub = node.create_publisher(JointState, 'joint_states', deep)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    rng = np.random.default_rng(7)
    try:
        deadline = time.monotonic() + 60.0
        while not answers:   # stamp 0: the first state, answered once the node is up
            assert proc.poll() is None and time.monotonic() < deadline, 'no first answer'
            pub.publish(joint_state_cdr(0, NAMES, Q, np.zeros(len(Q))))
            time.sleep(0.05)
        assert not log.has(SWITCHED), 'switched before the stream: nothing tested'
        sent = {}
        k, start_time, switched_at = 0, time.monotonic(), None
        deadline = start_time + 300.0
        while switched_at is None or k < switched_at + 2000:
            assert time.monotonic() < deadline, 'the callback was never built and switched to'
            k += 1
            q, v = Q + rng.uniform(-0.3, 0.3, len(Q)), rng.uniform(-1.0, 1.0, len(Q))
            sent[k * 1_000_000] = (q, v)
            pub.publish(joint_state_cdr(k * 1_000_000, NAMES, q, v))
            if switched_at is None and log.has(SWITCHED):
                switched_at, switch_time = k, time.monotonic()
            time.sleep(max(0.0, start_time + k * 1e-3 - time.monotonic()))
        settle = time.monotonic() + 10.0
        while len(answers) < len(sent) + 1 and time.monotonic() < settle:
            time.sleep(0.1)
        # Past the 5 s the watcher gives the Python hot thread to end after the switch.
        time.sleep(max(0.0, switch_time + 6.0 - time.monotonic()))
    finally:
        executor.shutdown()
        spinner.join(timeout=5.0)
        node.destroy_node()
        rc, _, _ = stop(proc, 2)
    text = log.text() + out.text()
    assert rc == 0, text
    assert 'hot path: python (the compiled callback is not built yet' in text, text
    assert switched_at > 100, 'the Python path answered too few states before the switch'
    assert 'did not stop' not in text, text   # the Python hot thread ends at the switch
    got = [deserialize_message(raw, JointState) for raw in answers]
    stamps = [a.header.stamp.sec * 1_000_000_000 + a.header.stamp.nanosec for a in got]
    got = [answer for stamp, answer in zip(stamps, got) if stamp]   # not the start's
    stamps = [stamp for stamp in stamps if stamp]
    stamps_sent = sorted(sent)
    assert len(stamps) == len(set(stamps)), 'a state was answered twice'
    missing = sorted(set(stamps_sent) - set(stamps))
    assert not missing, f'{len(missing)} states not answered, first {missing[:5]}'
    for stamp, answer in zip(stamps, got):
        q, v = sent[stamp]
        np.testing.assert_allclose(answer.effort, model.inverse_dynamics(q, v, 0 * q),
                                   rtol=0, atol=1e-9, err_msg=f'state {stamp} ns')
    assert stamps == sorted(stamps), 'states answered out of turn'


def test_a_second_background_build_leaves_it_to_the_first(tmp_path):
    """Two nodes starting unbuilt start one build: the second child finds the lock and leaves."""
    env = ros_env(NUMBA_CACHE_DIR=str(tmp_path))
    lock_path = tmp_path / native_build.marker().with_suffix('.lock').name
    with open(lock_path, 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        run = subprocess.run([sys.executable, '-m', 'invdyn_ros.node.native_build',
                              '--background'], env=env, capture_output=True, text=True,
                             timeout=60)
    assert run.returncode == 0, run.stderr
    assert not (tmp_path / native_build.marker().name).exists()
