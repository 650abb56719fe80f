# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Mimic chains in a tree: across branches, written out of order, with multipliers ≠ 1, offsets ≠ 0.

A URDF mimic joint m states θ_m = mul_m θ_src + off_m about the joint it names, which may itself
be a mimic joint. The loader resolves each chain to θ_m = mul q[actuated] + off. Where
test_mimic_chains.py follows one chain along one branch, here a mimic follows the end of a
chain on another branch, one is written before the joint it follows, one is continuous, and
the checks are: the direct relations applied joint by joint (a recursion written here),
Pinocchio's frame placements at configurations built from those relations, and Pinocchio's
dynamics (tip wrench, forward dynamics, a batch for the SIMD kernel) through the oracle's
joint-name mapping. Units SI; wrenches (m, f) exerted by the tip on the environment, in the
tip_link frame.
"""
from typing import Dict
import xml.etree.ElementTree as ElementTree

from invdyn_ros import RobotModel
from invdyn_ros.core.model import BATCH_KERNEL_MIN
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states
import pinocchio as pin
import pytest

TOL = 1e-9
GRAVITY = (0.7, -3.1, -9.0)
N_BATCH = BATCH_KERNEL_MIN + 5  # the blocked SIMD kernel, not only the per-sample one


def _link(name: str, mass: float, com: str) -> str:
    return (f'<link name="{name}"><inertial><origin xyz="{com}" rpy="0.2 -0.1 0.4"/>'
            f'<mass value="{mass}"/><inertia ixx="0.011" ixy="0.0012" ixz="-0.0007" '
            'iyy="0.009" iyz="0.0005" izz="0.006"/></inertial></link>')


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str,
           mimic: str = '') -> str:
    limit = '' if kind == 'continuous' else \
        '<limit lower="-2.5" upper="2.5" effort="50" velocity="3"/>'
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0.1 0.2 -0.3"/>'
            f'<axis xyz="{axis}"/>{limit}{mimic}</joint>')


def _mimic(joint: str, mul: float, off: float) -> str:
    return f'<mimic joint="{joint}" multiplier="{mul!r}" offset="{off!r}"/>'


# Two actuated joints (j1, j2). m1 → m2 → m3 is a chain three deep below j1, of mixed joint
# types; m4 (on j2's branch) follows the end of that chain, so its body's parent and its source
# sit on different branches; m5 follows j2 but is written before it in the document.
#   m1 = 1.5 j1 + 0.2;  m2 = -0.7 m1 + 0.3;  m3 = 2.0 m2 - 0.1;  m4 = 0.4 m3 + 0.5
#   so m4 = 0.4 (2.0 (-0.7 (1.5 j1 + 0.2) + 0.3) - 0.1) + 0.5 = -0.84 j1 + 0.588.
CHAIN = ('<robot name="mimic_chains"><link name="base"/>'
         + _joint('m5', 'revolute', 'l6', 'l7', '0.05 0.02 0.1', '0 1 0',
                  _mimic('j2', -1.3, -0.25))
         + _joint('j1', 'revolute', 'base', 'l1', '0 0 0.2', '0 0 1')
         + _link('l1', 2.0, '0.05 0 0.1')
         + _joint('m1', 'revolute', 'l1', 'l2', '0.1 0 0.3', '0 1 0', _mimic('j1', 1.5, 0.2))
         + _link('l2', 1.4, '0.1 0.02 0')
         + _joint('m2', 'prismatic', 'l2', 'l3', '0.25 0 0', '1 0 0', _mimic('m1', -0.7, 0.3))
         + _link('l3', 0.9, '0.03 -0.02 0.05')
         + _joint('m3', 'revolute', 'l3', 'l4', '0.1 0.05 0', '0.48 0.6 0.64',
                  _mimic('m2', 2.0, -0.1))
         + _link('l4', 0.5, '0.02 0.01 0.04')
         + '<joint name="tool_joint" type="fixed"><parent link="l4"/><child link="tool"/>'
         '<origin xyz="0.08 0.01 -0.02" rpy="0.3 0 0.5"/></joint><link name="tool"/>'
         + _joint('j2', 'revolute', 'l2', 'l5', '0 0.1 0.15', '1 0 0')
         + _link('l5', 0.8, '0 0.05 0.02')
         + _joint('m4', 'continuous', 'l5', 'l6', '0 0.12 0', '0 0 1', _mimic('m3', 0.4, 0.5))
         + _link('l6', 0.6, '0.01 0.03 0') + _link('l7', 0.3, '0.02 0 0.02')
         + '</robot>')
TIP = 'tool'


def _direct_relations(xml: str) -> Dict[str, tuple]:
    """Map each mimic joint to (followed joint, multiplier, offset) as written, unresolved."""
    out = {}
    for joint in ElementTree.fromstring(xml).iter('joint'):
        mimic = joint.find('mimic')
        if mimic is not None:
            out[joint.get('name')] = (mimic.get('joint'), float(mimic.get('multiplier')),
                                      float(mimic.get('offset')))
    return out


def _angle(name: str, q: Dict[str, float], relations: Dict[str, tuple]) -> float:
    """θ of joint ``name`` [rad | m]: actuated from q, mimic by its relation, recursively."""
    if name not in relations:
        return q[name]
    src, mul, off = relations[name]
    return mul * _angle(src, q, relations) + off


def _pin_configuration(model: pin.Model, angles: Dict[str, float]) -> np.ndarray:
    """Return Pinocchio's q for joint angles by name (continuous joints as cos, sin)."""
    out = np.zeros(model.nq)
    for jid in range(1, model.njoints):
        iq, theta = model.idx_qs[jid], angles[model.names[jid]]
        if model.nqs[jid] == 2:
            out[iq:iq + 2] = np.cos(theta), np.sin(theta)
        else:
            out[iq] = theta
    return out


@pytest.fixture(scope='module')
def chain():
    """Return (model, oracle) for the chain robot with its tip, under tilted gravity."""
    model = RobotModel.from_urdf_string(CHAIN, tip_link=TIP, gravity=GRAVITY)
    return model, PinOracle(CHAIN, model.joint_names, GRAVITY)


def _states(model, seed, size=None):
    return random_states(np.random.default_rng(seed), CHAIN, model.joint_names, size)


def test_chains_resolve_to_the_direct_relations(chain):
    """θ_k = mul_k q[src_k] + off_k of every body equals the relations applied one by one."""
    model, _ = chain
    assert model.joint_names == ('j1', 'j2')
    assert set(model.body_joints) == {'j1', 'j2', 'm1', 'm2', 'm3', 'm4', 'm5'}
    b = model.bodies
    k = model.body_joints.index('m4')
    assert model.joint_names[b.src[k]] == 'j1'
    assert b.mul[k] == pytest.approx(-0.84, rel=1e-14)
    assert b.off[k] == pytest.approx(0.588, rel=1e-14)
    relations = _direct_relations(CHAIN)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-2.5, 2.5, model.nq)
        named = dict(zip(model.joint_names, q))
        for k, joint in enumerate(model.body_joints):
            assert b.mul[k] * q[b.src[k]] + b.off[k] == pytest.approx(
                _angle(joint, named, relations), rel=1e-13, abs=1e-13), joint


def test_frames_sit_where_pinocchio_puts_them(chain):
    """Every link's pose against Pinocchio, its mimic joints set by the direct relations."""
    model, oracle = chain
    relations = _direct_relations(CHAIN)
    data = oracle.model.createData()
    for seed in range(4):
        q, _, _ = _states(model, seed)
        named = dict(zip(model.joint_names, q))
        angles = {j: _angle(j, named, relations) for j in model.body_joints}
        qp = _pin_configuration(oracle.model, angles)
        np.testing.assert_allclose(oracle.q_pin(q), qp, rtol=0, atol=1e-14)
        pin.framesForwardKinematics(oracle.model, data, qp)
        for link in model.link_names:
            expect = data.oMf[oracle.model.getFrameId(link, pin.BODY)].homogeneous
            assert_close(model.frame_transform(q, link), expect, TOL, f'T_base_{link}')


@pytest.mark.parametrize('size', [None, 3, N_BATCH])
def test_dynamics_against_pinocchio(chain, size):
    """τ (with a tip wrench), M, g, c and forward dynamics, one state and batches."""
    model, oracle = chain
    batch = size is not None
    q, v, a = _states(model, 10, size)
    w = np.random.default_rng(11).normal(0.0, 5.0, (6,) if size is None else (size, 6))
    assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), TOL,
                 'tau', batch=batch)
    assert_close(model.inverse_dynamics(q, v, a, tip_wrench=w),
                 oracle.inverse_dynamics(q, v, a, TIP, w), TOL, 'tau(F)', batch=batch)
    assert_close(model.mass_matrix(q), oracle.mass_matrix(q), TOL, 'M', batch=batch)
    assert_close(model.gravity_torques(q), oracle.gravity_torques(q), TOL, 'g', batch=batch)
    assert_close(model.coriolis_torques(q, v), oracle.coriolis_torques(q, v), TOL, 'c',
                 batch=batch)
    assert_close(model.forward_dynamics(q, v, a, tip_wrench=w),
                 oracle.forward_dynamics(q, v, a, TIP, w), TOL, 'a(F)', batch=batch)


@pytest.mark.parametrize('joint', ['m1', 'm2', 'm3', 'm4', 'm5'])
def test_every_offset_matters(chain, joint):
    """Each offset moves the torques, so the comparisons above would see one resolved wrong."""
    model, _ = chain
    src, mul, off = _direct_relations(CHAIN)[joint]
    old = _mimic(src, mul, off)
    assert CHAIN.count(old) == 1
    moved = RobotModel.from_urdf_string(CHAIN.replace(old, _mimic(src, mul, off + 0.05)),
                                        tip_link=TIP, gravity=GRAVITY)
    q, v, a = _states(model, 20, 8)
    change = np.abs(moved.inverse_dynamics(q, v, a) - model.inverse_dynamics(q, v, a)).max()
    assert change > 1e-4 * np.abs(model.inverse_dynamics(q, v, a)).max()
