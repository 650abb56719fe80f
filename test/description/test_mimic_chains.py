# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Mimic chains against Pinocchio: a mimic of a mimic of a mimic, multipliers ≠ 1, offsets ≠ 0.

θ_b = m_b θ_a + o_b and θ_c = m_c θ_b + o_c give θ_c = m_c m_b θ_a + (m_c o_b + o_c); the chain's
products are written out by hand below (RESOLVED), so that Pinocchio's own ``mimic=True`` model,
which cannot mimic a mimic joint, checks the loader's chain resolution. Units SI; gravity tilted.
"""
from invdyn_ros import RobotModel
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states
import pinocchio as pin
import pytest

TOL = 1e-9
GRAVITY = (0.0, 4.9, -8.5)
LIMIT = '<limit lower="-2" upper="2" effort="10" velocity="3"/>'
# j2 mimics j1, j3 (prismatic) mimics j2, j5 mimics j3; j4 is actuated in between.
CHAIN = {'j2': ('j1', 0.7, 0.2), 'j3': ('j2', -1.3, 0.35), 'j5': ('j3', 2.5, -0.4)}
# By hand: j3 = -1.3 (0.7 j1 + 0.2) + 0.35 = -0.91 j1 + 0.09;
#          j5 = 2.5 (-0.91 j1 + 0.09) - 0.4 = -2.275 j1 - 0.175.
RESOLVED = {'j2': ('j1', 0.7, 0.2), 'j3': ('j1', -0.91, 0.09), 'j5': ('j1', -2.275, -0.175)}


def _robot(mimics) -> str:
    links = '<link name="base"/>' + ''.join(
        f'<link name="l{k}"><inertial><origin xyz="0.0{k} 0.02 0.1" rpy="0.3 -0.2 0.1"/>'
        f'<mass value="{1 + 0.2 * k}"/><inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.018" '
        'iyz="0.0015" izz="0.011"/></inertial></link>' for k in range(1, 6))
    specs = [('j1', 'revolute', '0 0 0.1', '0 0 0.3', '0 0 1'),
             ('j2', 'revolute', '0.1 0 0.2', '0.5 0 0', '0 1 0'),
             ('j3', 'prismatic', '0 0.1 0.2', '0 0.4 0', '1 0 0'),
             ('j4', 'revolute', '0.1 0 0.1', '0 0 0.7', '0 0.6 0.8'),
             ('j5', 'revolute', '0 0 0.15', '0.2 0.1 0', '1 0 0')]
    joints = ''
    for k, (name, kind, xyz, rpy, axis) in enumerate(specs, start=1):
        mimic = ''
        if name in mimics:
            src, mul, off = mimics[name]
            mimic = f'<mimic joint="{src}" multiplier="{mul}" offset="{off}"/>'
        parent = 'base' if k == 1 else f'l{k - 1}'
        joints += (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                   f'<child link="l{k}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                   f'{LIMIT}{mimic}</joint>')
    return f'<robot name="chain">{links}{joints}</robot>'


@pytest.fixture(scope='module')
def chain():
    """Return (model of the chained URDF, q, v, a) on random states."""
    model = RobotModel.from_urdf_string(_robot(CHAIN), gravity=GRAVITY)
    assert model.joint_names == ('j1', 'j4')
    assert model.body_joints == ('j1', 'j2', 'j3', 'j4', 'j5')
    q, v, a = random_states(np.random.default_rng(21), _robot(CHAIN), model.joint_names, 8)
    return model, q, v, a


def test_chain_resolution_in_the_model(chain):
    model = chain[0]
    bodies = model.bodies
    np.testing.assert_allclose(bodies.mul, [1.0, 0.7, -0.91, 1.0, -2.275], rtol=0, atol=1e-15)
    np.testing.assert_allclose(bodies.off, [0.0, 0.2, 0.09, 0.0, -0.175], rtol=0, atol=1e-15)
    assert list(bodies.src) == [0, 0, 0, 1, 0]


def test_chain_against_pinocchio_mimic_true(chain):
    model, q, v, a = chain
    try:
        pm = pin.buildModelFromXML(_robot(RESOLVED), mimic=True)
    except TypeError:  # Boost.Python's ArgumentError: no mimic keyword before Pinocchio 3
        pytest.skip(f'Pinocchio {pin.__version__} has no mimic joints')
    pm.gravity = pin.Motion(np.asarray(GRAVITY), np.zeros(3))
    data = pm.createData()
    assert (pm.nq, pm.nv) == (2, 2)
    iv = {pm.names[j]: pm.idx_vs[j] for j in range(1, pm.njoints) if pm.nvs[j]}
    order = [iv[name] for name in model.joint_names]
    ref = []
    for qk, vk, ak in zip(q, v, a):
        qp, vp, ap = (np.zeros(2) for _ in range(3))
        qp[order], vp[order], ap[order] = qk, vk, ak
        ref.append(pin.rnea(pm, data, qp, vp, ap)[order])
    assert_close(model.inverse_dynamics(q, v, a), np.array(ref), TOL, 'tau', batch=True)


def test_chain_against_pinocchio_with_independent_joints(chain):
    """The mimic-free Pinocchio model, states mapped by the chain (test/support/pin_oracle.py)."""
    model, q, v, a = chain
    oracle = PinOracle(_robot(CHAIN), model.joint_names, GRAVITY)
    assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), TOL,
                 'tau', batch=True)
    assert_close(model.mass_matrix(q), oracle.mass_matrix(q), TOL, 'M', batch=True)


def test_chain_equals_the_chain_resolved_by_hand(chain):
    model, q, v, a = chain
    flat = RobotModel.from_urdf_string(_robot(RESOLVED), gravity=GRAVITY)
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a), flat.inverse_dynamics(q, v, a),
                               rtol=1e-12, atol=1e-12)
