# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Cached kernels are dropped when any kernel module changes, and kept otherwise.

The check runs when the first model is built, not on import: importing touches no cache file.
"""
import os
from pathlib import Path
import shutil
import subprocess
import sys
import threading
import time

import invdyn_ros
from invdyn_ros.core.kernels import jitcache
from invdyn_ros.core.kernels.jitcache import invalidate_stale_cache, STAMP_NAME

PACKAGE = Path(invdyn_ros.__file__).resolve().parent


def test_cache_dropped_only_when_sources_change(tmp_path: Path):
    (tmp_path / 'dynamics.py').write_text('A = 1\n')
    (tmp_path / 'crba.py').write_text('B = 2\n')
    cache = tmp_path / '__pycache__'
    cache.mkdir()
    kernel = cache / 'crba._crba_body-60.py311.nbc'
    index = cache / 'crba._crba_body-60.py311.nbi'
    other = cache / 'model.cpython-311.pyc'
    for path in (kernel, index, other):
        path.write_bytes(b'x')
    assert invalidate_stale_cache(tmp_path)          # first sight: no stamp yet
    assert not kernel.exists() and not index.exists() and other.exists()
    assert (cache / STAMP_NAME).exists()
    kernel.write_bytes(b'x')
    assert not invalidate_stale_cache(tmp_path)      # unchanged sources keep the cache
    assert kernel.exists()
    (tmp_path / 'dynamics.py').write_text('A = 3\n')  # an edit of the helpers' module alone
    assert invalidate_stale_cache(tmp_path)
    assert not kernel.exists() and other.exists()


IMPORT_ALL = ('import invdyn_ros, invdyn_ros.core.model\n'
              'from invdyn_ros.core.kernels import batch, crba, dynamics\n'
              'print(dynamics.__file__)')
TINY_URDF = ('<robot name="r"><link name="b"/><link name="a"><inertial><mass value="1"/>'
             '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
             '<joint name="j" type="revolute"><parent link="b"/><child link="a"/>'
             '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
             '</robot>')


def _snapshot(folder: Path) -> dict:
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns, p.read_bytes())
            for p in folder.iterdir()}


def _run(code: str, root: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env.update(PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE='1')
    return subprocess.run([sys.executable, '-B', '-c', code], cwd=root, env=env, check=True,
                          capture_output=True, text=True, timeout=300).stdout


def test_importing_touches_no_cache_file_until_a_model_is_built(tmp_path: Path):
    # A private copy of the package, whose kernel cache holds 'stale' kernels and no stamp:
    # exactly what the check deletes and writes once it runs.
    shutil.copytree(PACKAGE, tmp_path / 'invdyn_ros',
                    ignore=shutil.ignore_patterns('__pycache__'))
    cache = tmp_path / 'invdyn_ros' / 'core' / 'kernels' / '__pycache__'
    cache.mkdir()
    stale = [cache / 'dynamics.rnea_one-1.py311.nbi', cache / 'crba.crba_one-1.py311.1.nbc']
    for path in stale:
        path.write_bytes(b'stale')
    before = _snapshot(cache)
    out = _run(IMPORT_ALL, tmp_path)
    assert out.strip() == str(cache.parent / 'dynamics.py')    # the copy was imported
    assert _snapshot(cache) == before
    # Building a model (no kernel called yet) is the first need: now the check runs.
    _run(f'from invdyn_ros import RobotModel\nRobotModel.from_urdf_string({TINY_URDF!r})',
         tmp_path)
    assert not any(path.exists() for path in stale)
    assert (cache / STAMP_NAME).exists()


def test_the_check_runs_once_however_many_threads_ask(monkeypatch):
    calls = []

    def slow_check(package_dir: Path) -> bool:
        calls.append(package_dir)
        time.sleep(0.05)
        return False

    monkeypatch.setattr(jitcache, '_checked', False)
    monkeypatch.setattr(jitcache, 'invalidate_stale_cache', slow_check)
    threads = [threading.Thread(target=jitcache.ensure_fresh_cache) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    jitcache.ensure_fresh_cache()
    assert calls == [jitcache.KERNELS_DIR]


WARM_UP_COVERAGE = """
import importlib, pkgutil
import invdyn_ros.core.kernels as kernels
from invdyn_ros.live.feedforward import warm_up_model
from numba.core.registry import CPUDispatcher
warm_up_model().warm_up()
for info in pkgutil.iter_modules(kernels.__path__):
    module = importlib.import_module(f'{kernels.__name__}.{info.name}')
    for name, obj in vars(module).items():
        if (isinstance(obj, CPUDispatcher) and obj.__module__ == module.__name__
                and not name.startswith('_') and not obj.signatures):
            print(f'{info.name}.{name}')
"""
ONLY_IN_THE_CALLBACK = {'momentum.observer_into', 'wrench.wrench_into'}
"""Kernels that only the node's compiled callback calls: its build compiles them. (numba 0.61
also lists a kernel that another one calls once it compiled that one; 0.68 does not.)"""


def test_warm_up_loads_every_public_kernel():
    """
    ``RobotModel.warm_up`` (run by ``make venv`` through ``native_build``) loads every kernel.

    In a process of its own, so that no other test has called a kernel first; a kernel added
    without a call in ``warm_up`` would compile on a user's first call instead.
    """
    run = subprocess.run([sys.executable, '-c', WARM_UP_COVERAGE], capture_output=True,
                         text=True, timeout=900, check=True)
    assert set(run.stdout.split()) <= ONLY_IN_THE_CALLBACK, run.stdout
