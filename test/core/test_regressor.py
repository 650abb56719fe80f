# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The joint-torque regressor, against the RNEA and against Pinocchio.

τ = Y(q, v, a) π on every bundled robot (mimic joints included), and Y against Pinocchio's
computeJointTorqueRegressor (joints matched by name) on the robots without mimic joints.
"""
import json
import os
from pathlib import Path
import subprocess
import sys

from invdyn_ros import RobotModel, StateError
from invdyn_ros.core import inertial_params as ip
import numpy as np
from pin_oracle import BUNDLED, PinOracle, random_states, urdf_text
import pinocchio as pin
import pytest

GRAVITY = (0.3, 4.9, -8.5)
NO_MIMIC = ('arm7', 'iiwa7', 'ur6')
ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize('name', BUNDLED)
def test_regressor_times_parameters_is_the_rnea(name):
    """Single and batched Y π equal inverse_dynamics to 1e-10 (mimic joints projected too)."""
    xml = urdf_text(name)
    model = RobotModel.from_urdf_string(xml, gravity=GRAVITY)
    q, v, a = random_states(np.random.default_rng(7), xml, model.joint_names, 40)
    Y = model.regressor(q, v, a)
    nb = len(model.body_joints)
    assert Y.shape == (40, model.nq, 10 * nb)
    pi = model.inertial_parameters()
    tau = model.inverse_dynamics(q, v, a)
    scale = max(1.0, float(np.max(np.abs(tau))))
    assert np.max(np.abs(Y @ pi - tau)) <= 1e-10 * scale
    for k in (0, 17, 39):
        np.testing.assert_allclose(model.regressor(q[k], v[k], a[k]), Y[k], rtol=0, atol=1e-12)
        assert np.max(np.abs(model.regressor(q[k], v[k], a[k]) @ pi - tau[k])) <= 1e-10 * scale


@pytest.mark.parametrize('name', NO_MIMIC)
def test_regressor_equals_pinocchio(name):
    """Y and π equal Pinocchio's computeJointTorqueRegressor and toDynamicParameters."""
    xml = urdf_text(name)
    model = RobotModel.from_urdf_string(xml, gravity=GRAVITY)
    oracle = PinOracle(xml, model.joint_names, GRAVITY)
    assert not oracle.has_mimic
    cols = []
    for joint in model.body_joints:
        jid = oracle.model.getJointId(joint)
        cols.extend(range(10 * (jid - 1), 10 * jid))
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v, a = random_states(rng, xml, model.joint_names)
        Y_pin = pin.computeJointTorqueRegressor(oracle.model, oracle.data, oracle.q_pin(q),
                                                oracle.P @ v, oracle.P @ a)
        expect = oracle.P.T @ Y_pin[:, cols]
        ours = model.regressor(q, v, a)
        assert np.max(np.abs(ours - expect)) <= 1e-10 * max(1.0, np.max(np.abs(expect)))
    pi_pin = np.concatenate([oracle.model.inertias[oracle.model.getJointId(j)]
                             .toDynamicParameters() for j in model.body_joints])
    np.testing.assert_allclose(model.inertial_parameters(), pi_pin, rtol=0, atol=1e-12)


def test_columns_of_a_body_are_its_own_parameters():
    """Changing one body's inertial changes τ by exactly that body's columns times the change."""
    xml = urdf_text('arm7')
    base = RobotModel.from_urdf_string(xml, tip_link='tool0')
    load = (0.8, [0.01, -0.02, 0.05], [0.002, 0.0, 0.0, 0.003, 0.0, 0.001])
    loaded = base.with_payload(*load)
    q, v, a = random_states(np.random.default_rng(1), xml, base.joint_names, 20)
    dpi = loaded.inertial_parameters() - base.inertial_parameters()
    body = base.link_frame('tool0')[0]
    assert np.count_nonzero(np.abs(dpi) > 0) <= 10
    assert np.all(dpi[:10 * body] == 0) and np.all(dpi[10 * body + 10:] == 0)
    # The payload's own π in the tool0 frame, moved to the body frame by the 10x10 map.
    I6 = load[2]
    I_com = np.array([[I6[0], I6[1], I6[2]], [I6[1], I6[3], I6[4]], [I6[2], I6[4], I6[5]]])
    X = ip.transform(base.link_frame('tool0')[1])
    np.testing.assert_allclose(dpi[10 * body:10 * body + 10],
                               X @ ip.from_inertial(load[0], load[1], I_com), atol=1e-12)
    Y = base.regressor(q, v, a)
    np.testing.assert_allclose(Y @ dpi, loaded.inverse_dynamics(q, v, a)
                               - base.inverse_dynamics(q, v, a), atol=1e-10)


def test_bad_states_are_refused():
    """Wrong shapes and NaN give StateError naming the argument."""
    model = RobotModel.from_urdf_string(urdf_text('ur6'))
    z = np.zeros(6)
    with pytest.raises(StateError, match='v has shape'):
        model.regressor(z, np.zeros(5), z)
    bad = z.copy()
    bad[2] = np.nan
    with pytest.raises(StateError, match=r'a \(first at row 2\) contains NaN'):
        model.regressor(np.zeros((3, 6)), np.zeros((3, 6)), np.array([z, z, bad]))


def test_link_frame():
    """link_frame gives the body and the fixed transform; base-fixed links have body -1."""
    model = RobotModel.from_urdf_string(urdf_text('arm7'))
    assert model.link_frame('link0')[0] == -1
    body, T = model.link_frame('link3')
    assert model.body_joints[body] == 'joint3' and np.allclose(T, np.eye(4))
    body, T = model.link_frame('tool0')
    assert model.body_joints[body] == 'joint7' and not np.allclose(T, np.eye(4))
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_allclose(model.frame_transform(q, 'link7') @ T,
                               model.frame_transform(q, 'tool0'), atol=1e-12)


def test_interpreted_regressor_gives_the_same_numbers():
    """With NUMBA_DISABLE_JIT=1 the same source runs in the interpreter: same Y."""
    code = ('import json, numpy as np\n'
            'from invdyn_ros import RobotModel\n'
            f'm = RobotModel.from_urdf_file({str(ROOT / "urdf" / "hand.urdf")!r})\n'
            'q, v, a = np.random.default_rng(2).uniform(-1, 1, (3, 3, m.nq))\n'
            'print(json.dumps(m.regressor(q, v, a).tolist()))\n')
    env = dict(os.environ, NUMBA_DISABLE_JIT='1')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, env=env,
                         timeout=300, check=True, cwd=ROOT)
    model = RobotModel.from_urdf_file(ROOT / 'urdf' / 'hand.urdf')
    q, v, a = np.random.default_rng(2).uniform(-1, 1, (3, 3, model.nq))
    np.testing.assert_allclose(np.array(json.loads(out.stdout.splitlines()[-1])),
                               model.regressor(q, v, a), rtol=1e-12, atol=1e-12)
