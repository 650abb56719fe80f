# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Importing the library leaves its process's environment alone; the executables quiet OpenMP."""
import json
import os
import subprocess
import sys

PROBE = """
import json, os
before = dict(os.environ)
import invdyn_ros
from invdyn_ros import ModelParameters, RobotModel
import invdyn_ros.bag.check.checker, invdyn_ros.core.kernels.batch, invdyn_ros.live.settings
changed = sorted(k for k in set(before) | set(os.environ) if before.get(k) != os.environ.get(k))
print(json.dumps(changed))
"""


def test_importing_the_library_changes_no_environment_variable():
    env = {k: v for k, v in os.environ.items() if k != 'OMP_WAIT_POLICY'}
    done = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                          env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []


def test_the_executables_ask_idle_openmp_threads_to_sleep():
    from invdyn_ros.core.kernels import quiet_idle_threads
    saved = os.environ.pop('OMP_WAIT_POLICY', None)
    try:
        quiet_idle_threads()
        assert os.environ['OMP_WAIT_POLICY'] == 'PASSIVE'
        os.environ['OMP_WAIT_POLICY'] = 'ACTIVE'
        quiet_idle_threads()   # a value the user set wins
        assert os.environ['OMP_WAIT_POLICY'] == 'ACTIVE'
    finally:
        os.environ.pop('OMP_WAIT_POLICY', None)
        if saved is not None:
            os.environ['OMP_WAIT_POLICY'] = saved
