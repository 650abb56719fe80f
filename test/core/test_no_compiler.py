# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Without numba (missing, or NUMBA_DISABLE_JIT=1) the same kernels give the same numbers."""
import json
import os
from pathlib import Path
import subprocess
import sys

from invdyn_ros import RobotModel
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
import json, sys
import numpy as np
{prelude}
from invdyn_ros import RobotModel
from invdyn_ros.core.kernels import dynamics
model = RobotModel.from_urdf_file({urdf!r}, tip_link='tool0')
rng = np.random.default_rng(3)
q, v, a = rng.uniform(-1.5, 1.5, size=(3, 4, model.nq))
w = rng.normal(size=6)
print(json.dumps({{
    'compiled': dynamics.HAVE_NUMBA and not {disabled},
    'tau': model.inverse_dynamics(q[0], v[0], a[0], tip_wrench=w).tolist(),
    'tau_batch': model.inverse_dynamics(q, v, a).tolist(),
    'M': model.mass_matrix(q[1]).tolist(),
    'acc': model.forward_dynamics(q, v, a).tolist(),
    'C': model.coriolis_matrix(q, v).tolist(),
    'p_beta': np.stack(model.momentum_terms(q[2], v[2])).tolist(),
    'J': model.tip_jacobian(q).tolist(),
    'F': model.tip_wrench_from_torques(q, a, 0.02, 0.02).tolist(),
    'r': model.observer_run(q, v, a, np.array([0, 1e-3, 2e-3, 1e-3]), np.full(7, 30.0)).tolist(),
}}))
"""
BLOCK_NUMBA = "sys.modules['numba'] = None  # import numba now raises ImportError"


def _run(prelude: str, disabled: bool, env_extra: dict) -> dict:
    code = SCRIPT.format(prelude=prelude, urdf=str(ROOT / 'urdf' / 'arm7.urdf'),
                         disabled=disabled)
    env = dict(os.environ, **env_extra)
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, env=env,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _compiled_answers() -> dict:
    model = RobotModel.from_urdf_file(ROOT / 'urdf' / 'arm7.urdf', tip_link='tool0')
    rng = np.random.default_rng(3)
    q, v, a = rng.uniform(-1.5, 1.5, size=(3, 4, model.nq))
    w = rng.normal(size=6)
    return {'tau': model.inverse_dynamics(q[0], v[0], a[0], tip_wrench=w),
            'tau_batch': model.inverse_dynamics(q, v, a), 'M': model.mass_matrix(q[1]),
            'acc': model.forward_dynamics(q, v, a), 'C': model.coriolis_matrix(q, v),
            'p_beta': np.stack(model.momentum_terms(q[2], v[2])), 'J': model.tip_jacobian(q),
            'F': model.tip_wrench_from_torques(q, a, 0.02, 0.02),
            'r': model.observer_run(q, v, a, np.array([0, 1e-3, 2e-3, 1e-3]), np.full(7, 30.0))}


@pytest.mark.parametrize('prelude, disabled, env', [
    (BLOCK_NUMBA, False, {}),
    ('', True, {'NUMBA_DISABLE_JIT': '1'}),
], ids=['numba-missing', 'jit-disabled'])
def test_interpreted_kernels_give_the_same_numbers(prelude, disabled, env):
    got = _run(prelude, disabled, env)
    assert got['compiled'] is False
    want = _compiled_answers()
    for key, value in want.items():
        np.testing.assert_allclose(np.array(got[key]), value, rtol=1e-12, atol=1e-12,
                                   err_msg=key)
