# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node's memory savings (node/lean.py): what they leave out, and that numba still works."""
import importlib.util
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import textwrap
import time

from invdyn_ros.node import lean
import numpy as np
import pytest
from sensor_msgs.msg import JointState

SMAPS = textwrap.dedent("""\
    7f00a0000000-7f00a0365000 r--p 00000000 fe:00 55 /x/llvmlite/binding/libllvmlite.so
    Rss:                3476 kB
    Anonymous:             0 kB
    7f00a0365000-7f00a5394000 r-xp 00365000 fe:00 55 /x/llvmlite/binding/libllvmlite.so
    Rss:               52420 kB
    Anonymous:             0 kB
    7f00a5394000-7f00a9677000 r--p 05394000 fe:00 55 /x/llvmlite/binding/libllvmlite.so
    Rss:                1792 kB
    Anonymous:          1792 kB
    7f00a9677000-7f00a96a0000 rw-p 09677000 fe:00 55 /x/llvmlite/binding/libllvmlite.so
    Rss:                 156 kB
    Anonymous:             0 kB
    7f00b0000000-7f00b0100000 r-xp 00000000 fe:00 56 /usr/lib/libc.so.6
    Rss:                1500 kB
    Anonymous:             0 kB
    7f00b0200000-7f00b0300000 rw-p 00000000 00:00 0
    Rss:                 100 kB
    Anonymous:           100 kB
    """)


def test_only_clean_read_only_llvmlite_mappings_are_trimmed():
    """Relocated data (own pages), writable mappings and other libraries are never advised."""
    assert lean._clean_mappings(SMAPS) == [(0x7f00a0000000, 0x7f00a0365000),
                                           (0x7f00a0365000, 0x7f00a5394000)]


CHILD = textwrap.dedent("""\
    import json, sys
    import numpy as np
    from invdyn_ros.node import lean
    lean.import_numba()
    import numba
    from invdyn_ros.live import feedforward
    feedforward.warm_up()        # the node's kernels, loaded from their cache
    out = {'scipy.linalg': 'scipy.linalg' in sys.modules, 'coverage': 'coverage' in sys.modules}

    def llvm_rss():
        total, inside = 0, False
        for line in open('/proc/self/smaps'):
            if line[0] in '0123456789abcdef' and '-' in line.split()[0]:
                inside = 'libllvmlite' in line
            elif inside and line.startswith('Rss:'):
                total += int(line.split()[1])
        return total
    before = llvm_rss()
    out['advised'] = lean.trim_compiler()
    out['rss'] = [before, llvm_rss()]
    rng = np.random.default_rng(3)
    A, b = rng.normal(size=(4, 4)), rng.normal(size=4)

    @numba.njit(cache=False)
    def blas(A, b):       # BLAS and LAPACK through scipy, imported now that they are used
        return np.dot(A, b), np.linalg.solve(A, b)
    y, x = blas(A, b)
    out['dot'] = float(np.abs(y - A @ b).max())
    out['solve'] = float(np.abs(A @ x - b).max())
    feedforward.warm_up()        # the trimmed kernels still run
    out['after'] = 'scipy.linalg' in sys.modules
    print(json.dumps(out))
    """)


def _child(env: dict, prelude: str = '') -> dict:
    run = subprocess.run([sys.executable, '-c', prelude + CHILD], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ, **env))
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_numba_starts_without_scipy_linalg_and_still_compiles_blas():
    """No scipy.linalg or coverage at start; np.dot and np.linalg compile later, correctly."""
    env = dict.fromkeys(('COVERAGE_PROCESS_START', 'COVERAGE_PROCESS_CONFIG'), '')
    out = _child(dict(env, INVDYN_LEAN=''))
    assert out['scipy.linalg'] is False and out['coverage'] is False
    assert out['advised'] > 10_000_000
    assert out['rss'][1] < out['rss'][0] / 4
    assert out['dot'] < 1e-12 and out['solve'] < 1e-9
    assert out['after'] is True


def test_lean_off_keeps_numba_as_it_is():
    """INVDYN_LEAN=0: numba imports scipy.linalg itself and nothing is trimmed."""
    out = _child({'INVDYN_LEAN': '0'})
    assert out['scipy.linalg'] is True
    assert out['advised'] == 0


@pytest.mark.skipif(importlib.util.find_spec('coverage') is None, reason='no coverage')
def test_a_coverage_run_keeps_numba_coverage_support():
    """A coverage module imported before numba (a coverage run) is kept, so numba reports to it."""
    out = _child({'INVDYN_LEAN': ''}, prelude='import coverage\n')
    assert out['coverage'] is True


def _mapped_rss(pid: int, needle: str) -> int:
    """Return the Rss [kB] of the mappings of ``pid`` whose path contains ``needle``."""
    total, inside = 0, False
    for line in Path(f'/proc/{pid}/smaps').read_text().splitlines():
        head = line.split(maxsplit=1)[0]
        if '-' in head and not head.endswith(':'):
            inside = needle in line
        elif inside and line.startswith('Rss:'):
            total += int(line.split()[1])
    return total


def test_the_executable_runs_lean_and_answers(ros_context, tmp_path, model):
    """invdyn_node: no scipy.linalg mapped, LLVM's code out of RSS, the same torques."""
    from test_node_process import ARM, CONFIG, NAMES, params_file, Peer, Q, start, stop
    ns = f'/lean{os.getpid()}'
    proc = start(ns, CONFIG, params_file(tmp_path / 'desc.yaml', robot_description=ARM))
    peer = Peer(ros_context, ns)
    try:
        first = peer.first_answer(proc)
        scipy_linalg = _mapped_rss(proc.pid, '/scipy/linalg/')
        # The trim runs once start-up is over, which may come just after the first answer.
        deadline = time.monotonic() + 15.0
        while (llvm := _mapped_rss(proc.pid, 'libllvmlite')) >= 10_000 \
                and time.monotonic() < deadline:
            time.sleep(0.1)
        peer.got.clear()
        peer.answers.clear()
        peer.pub.publish(JointState(name=NAMES, position=Q, velocity=[0.3] * 7))
        assert peer.got.wait(5.0), 'no answer after the trim'
        moving = peer.answers[0]
    finally:
        peer.close()
        rc, out, err = stop(proc, signal.SIGINT)
    assert rc == 0, err
    assert scipy_linalg == 0
    assert 0 <= llvm < 10_000, f'libllvmlite still has {llvm} kB resident'
    np.testing.assert_allclose(first.effort, model.gravity_torques(Q), atol=1e-12)
    np.testing.assert_allclose(moving.effort, model.inverse_dynamics(Q, [0.3] * 7, [0.0] * 7),
                               atol=1e-12)
