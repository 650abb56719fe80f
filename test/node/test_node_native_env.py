# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node as a process: what keeps the Python hot path, over real DDS.

The ``hot_path`` parameter (``python``), or its developer default ``INVDYN_HOT_PATH=python``,
asks for it; ``NUMBA_DISABLE_JIT=1`` leaves no compiled callback to run. Each way the node says
'hot path: python' and answers; a bad value stops it, naming the parameter.
A callback not built yet (an empty numba cache) is built by a child while the node answers on
the Python path; the next start runs it.
"""
import fcntl
import os
import subprocess
import sys
import time

from invdyn_ros.live.procs import ros_env, VENV_BIN
from invdyn_ros.node import native_build
from node_harness import ARM, NAMES, Q
import numpy as np
import pytest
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


def test_unbuilt_callback_is_built_in_the_background(ros_context, tmp_path, model,
                                                     native_only):
    """An empty numba cache: torques at once on the Python path, a child builds the callback."""
    cache = tmp_path / 'numba'
    ns = f'/native_build{os.getpid()}'
    answer, log = first_answer_and_log(ns, tmp_path, ros_context, NUMBA_CACHE_DIR=str(cache))
    np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), rtol=0, atol=1e-12)
    assert 'hot path: python (the compiled callback is not built yet' in log, log
    marker = cache / native_build.marker().name
    deadline = time.monotonic() + 300.0
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert marker.exists(), 'the child never finished building the callback'
    answer, log = first_answer_and_log(ns, tmp_path, ros_context, NUMBA_CACHE_DIR=str(cache))
    np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), rtol=0, atol=1e-12)
    assert 'hot path: native' in log and 'hot path: python' not in log, log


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
