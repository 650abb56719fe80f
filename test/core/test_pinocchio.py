# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_ros against Pinocchio on every bundled URDF, joint by joint (mapped by name).

Relative errors are |ours - pin| / max(1, |pin|) <= 1e-9, per state, in SI units. Gravity is
tilted (expressed in the base_link frame) so that no axis is special; wrenches are (m, f) in
the tip_link frame, exerted by the tip on the environment. Batches hold more states than
BATCH_KERNEL_MIN, so the blocked SIMD kernel (not only the per-sample one) meets Pinocchio.
"""
from invdyn_ros import RobotModel
from invdyn_ros.core.model import BATCH_KERNEL_MIN
import numpy as np
from pin_oracle import (
    assert_close, BUNDLED, is_tree, joint_types, mimic_table, PinOracle, random_states,
    urdf_text,
)
import pytest

TOL = 1e-9
GRAVITY = (0.0, 4.9, -8.5)
N_BATCH = BATCH_KERNEL_MIN + 3
N_SMALL = 5  # below BATCH_KERNEL_MIN: the per-sample batch kernel

# The default tip for each bundled robot (any other bundled file is checked without a tip).
DEFAULT_TIP = {'arm7': 'tool0', 'ur6': 'tool0', 'iiwa7': 'tool0', 'hand': 'f1_tip',
               'dual_arm': 'left_tool0'}

# Sub-models (base_link = an intermediate link) and tips on fixed-joint / mimic-joint links.
EXTRA_CASES = [
    ('arm7', 'link3', 'hand'),
    ('arm7', None, 'flange'),
    ('ur6', 'upper_arm_link', 'flange'),
    ('iiwa7', 'iiwa_link_2', 'iiwa_flange'),
    ('hand', 'palm', 'thumb_tip'),
    ('hand', None, 'palm_center'),
    ('hand', 'wrist_roll_link', 'f2_knuckle'),
    ('dual_arm', 'chest', 'right_finger_b'),
    ('dual_arm', 'left_upper_arm', 'left_tool0'),
]
CASES = [(name, None, DEFAULT_TIP.get(name)) for name in BUNDLED] + EXTRA_CASES


def _case_id(case) -> str:
    name, base, tip = case
    return f'{name}:{base or "root"}:{tip or "-"}'


@pytest.fixture(params=CASES, ids=_case_id)
def pair(request):
    """Return (model, oracle, xml, tip) for one case, with the tilted gravity."""
    name, base, tip = request.param
    xml = urdf_text(name)
    model = RobotModel.from_urdf_string(xml, base_link=base, tip_link=tip, gravity=GRAVITY)
    return model, PinOracle(xml, model.joint_names, GRAVITY, base), xml, tip


def _states(xml, model, seed, size=None):
    return random_states(np.random.default_rng(seed), xml, model.joint_names, size)


def _wrench(seed, size=None):
    rng = np.random.default_rng(seed)
    shape = (6,) if size is None else (size, 6)
    return rng.normal(0.0, 1.0, shape) * np.array([2.0, 2.0, 2.0, 20.0, 20.0, 20.0])


def test_bundled_robots_cover_the_features():
    """The bundled set holds real arms, a tree with mimic joints and a continuous joint."""
    assert {'arm7', 'ur6', 'iiwa7', 'hand'} <= set(BUNDLED)
    xmls = {name: urdf_text(name) for name in BUNDLED}
    assert any(is_tree(x) and mimic_table(x) for x in xmls.values())
    assert any('continuous' in joint_types(x).values() for x in xmls.values())
    assert any('prismatic' in joint_types(x).values() for x in xmls.values())
    assert set(DEFAULT_TIP) <= set(BUNDLED)


def test_joint_mapping_is_complete(pair):
    """Every Pinocchio joint maps onto our joints: actuated 1:1, mimic joints through P."""
    model, oracle, xml, _ = pair
    mimics = mimic_table(xml)
    assert not set(model.joint_names) & set(mimics)
    assert np.linalg.matrix_rank(oracle.P) == model.nq
    assert oracle.P.shape == (model.nq + len(oracle.mimic_joints), model.nq)


def test_inverse_dynamics_single(pair):
    model, oracle, xml, tip = pair
    for seed in range(5):
        q, v, a = _states(xml, model, seed)
        assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a),
                     TOL, f'tau seed {seed}')
        if tip is not None:
            w = _wrench(100 + seed)
            assert_close(model.inverse_dynamics(q, v, a, tip_wrench=w),
                         oracle.inverse_dynamics(q, v, a, tip, w), TOL, f'tau(F) seed {seed}')


@pytest.mark.parametrize('size', [N_SMALL, N_BATCH])
def test_inverse_dynamics_batch(pair, size):
    model, oracle, xml, tip = pair
    q, v, a = _states(xml, model, 7, size)
    assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), TOL,
                 'tau batch', batch=True)
    if tip is not None:
        w = _wrench(8, size)
        assert_close(model.inverse_dynamics(q, v, a, tip_wrench=w),
                     oracle.inverse_dynamics(q, v, a, tip, w), TOL, 'tau(F) batch', batch=True)
        w1 = _wrench(9)
        assert_close(model.inverse_dynamics(q, v, a, tip_wrench=w1),
                     oracle.inverse_dynamics(q, v, a, tip, w1), TOL, 'tau(F (6,)) batch',
                     batch=True)


def test_gravity_torques(pair):
    model, oracle, xml, _ = pair
    q, _, _ = _states(xml, model, 11)
    assert_close(model.gravity_torques(q), oracle.gravity_torques(q), TOL, 'g')
    qs, _, _ = _states(xml, model, 12, N_BATCH)
    assert_close(model.gravity_torques(qs), oracle.gravity_torques(qs), TOL, 'g batch',
                 batch=True)


def test_coriolis_torques(pair):
    model, oracle, xml, _ = pair
    q, v, _ = _states(xml, model, 13)
    assert_close(model.coriolis_torques(q, v), oracle.coriolis_torques(q, v), TOL, 'c')
    qs, vs, _ = _states(xml, model, 14, N_BATCH)
    assert_close(model.coriolis_torques(qs, vs), oracle.coriolis_torques(qs, vs), TOL,
                 'c batch', batch=True)


def test_mass_matrix(pair):
    model, oracle, xml, _ = pair
    q, _, _ = _states(xml, model, 15)
    assert_close(model.mass_matrix(q), oracle.mass_matrix(q), TOL, 'M')
    qs, _, _ = _states(xml, model, 16, N_BATCH)
    assert_close(model.mass_matrix(qs), oracle.mass_matrix(qs), TOL, 'M batch', batch=True)


def test_forward_dynamics(pair):
    model, oracle, xml, tip = pair
    q, v, tau = _states(xml, model, 17)
    assert_close(model.forward_dynamics(q, v, tau), oracle.forward_dynamics(q, v, tau), TOL,
                 'a')
    qs, vs, taus = _states(xml, model, 18, N_BATCH)
    assert_close(model.forward_dynamics(qs, vs, taus), oracle.forward_dynamics(qs, vs, taus),
                 TOL, 'a batch', batch=True)
    if tip is not None:
        w = _wrench(19)
        assert_close(model.forward_dynamics(q, v, tau, tip_wrench=w),
                     oracle.forward_dynamics(q, v, tau, tip, w), TOL, 'a(F)')
        ws = _wrench(20, N_BATCH)
        assert_close(model.forward_dynamics(qs, vs, taus, tip_wrench=ws),
                     oracle.forward_dynamics(qs, vs, taus, tip, ws), TOL, 'a(F) batch',
                     batch=True)


def test_frame_transforms(pair):
    """Every modelled link (fixed-joint links included) sits where Pinocchio puts it."""
    model, oracle, xml, _ = pair
    q, _, _ = _states(xml, model, 21)
    for link in model.link_names:
        assert_close(model.frame_transform(q, link), oracle.frame_transform(q, link), TOL,
                     f'T_base_{link}')


@pytest.mark.parametrize('name', [n for n in BUNDLED if n in DEFAULT_TIP])
def test_default_gravity_and_payload(name):
    """Default gravity (0, 0, -9.81) and a payload on the tip agree with Pinocchio."""
    xml = urdf_text(name)
    tip = DEFAULT_TIP[name]
    model = RobotModel.from_urdf_string(xml, tip_link=tip)
    oracle = PinOracle(xml, model.joint_names)
    np.testing.assert_array_equal(model.gravity, [0.0, 0.0, -9.81])
    q, v, a = _states(xml, model, 22, N_BATCH)
    assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), TOL,
                 'tau', batch=True)
    load = (0.8, (0.01, -0.02, 0.05), (2e-3, 1e-4, -2e-4, 3e-3, 1.5e-4, 1e-3))
    loaded = model.with_payload(*load)
    oracle.add_payload(tip, *load)
    assert_close(loaded.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), TOL,
                 'tau with payload', batch=True)
    assert_close(loaded.mass_matrix(q), oracle.mass_matrix(q), TOL, 'M with payload',
                 batch=True)
    # The payload must matter (else the comparison above proves nothing).
    assert not np.allclose(loaded.gravity_torques(q[0]), model.gravity_torques(q[0]))
