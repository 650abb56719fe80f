# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""RobotModel's contract: shapes, errors that name the argument, immutability, payload, frames."""
from pathlib import Path

from invdyn_ros import DynamicsError, InertiaError, RobotModel, StateError
import numpy as np
import pytest

ARM = Path(__file__).resolve().parents[2] / 'urdf' / 'arm7.urdf'
PAYLOAD = (1.7, (0.01, -0.02, 0.08), (0.004, 0.0002, -0.0001, 0.005, 0.0003, 0.003))


@pytest.fixture(scope='module')
def arm():
    return RobotModel.from_urdf_file(ARM, tip_link='tool0')


def _payload_urdf(mass, com, inertia) -> str:
    """arm7 with the payload written as a link fixed to tool0: the independent way to model it."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    extra = (f'<link name="load"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/>'
             f'<mass value="{mass}"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" '
             f'iyz="{iyz}" izz="{izz}"/></inertial></link><joint name="load_joint" type="fixed">'
             '<parent link="tool0"/><child link="load"/></joint></robot>')
    return ARM.read_text().replace('</robot>', extra)


def test_api_shapes(arm):
    n = arm.nq
    assert n == 7 and len(arm.joint_names) == n and isinstance(arm.joint_names, tuple)
    q = np.zeros(n)
    Q = np.zeros((4, n))
    assert arm.inverse_dynamics(q, q, q).shape == (n,)
    assert arm.inverse_dynamics(Q, Q, Q).shape == (4, n)
    assert arm.inverse_dynamics(Q, Q, Q, tip_wrench=np.ones((4, 6))).shape == (4, n)
    assert arm.gravity_torques(Q).shape == (4, n) and arm.coriolis_torques(q, q).shape == (n,)
    assert arm.mass_matrix(q).shape == (n, n) and arm.mass_matrix(Q).shape == (4, n, n)
    assert arm.forward_dynamics(Q, Q, Q).shape == (4, n)
    # Plain lists are accepted like arrays.
    np.testing.assert_array_equal(arm.gravity_torques(list(q)), arm.gravity_torques(q))


@pytest.mark.parametrize('bad', [
    np.zeros(6), np.zeros((2, 8)), np.zeros((2, 3, 7)), 'abc', [[1.0, 2.0], [3.0]],
    np.zeros(7, dtype=complex), np.zeros((0, 7))])
def test_bad_arrays_name_the_argument(arm, bad):
    q = np.zeros(7)
    for name, args in (('v', (q, bad, q)), ('a', (q, q, bad))):
        with pytest.raises(StateError, match=f'^{name} '):
            arm.inverse_dynamics(*args)
    with pytest.raises(StateError, match='^v '):
        arm.coriolis_torques(q, bad)
    with pytest.raises(StateError, match='^tau '):
        arm.forward_dynamics(q, q, bad)


def test_batch_shapes_must_agree(arm):
    with pytest.raises(StateError, match='v has shape'):
        arm.inverse_dynamics(np.zeros((3, 7)), np.zeros((2, 7)), np.zeros((3, 7)))
    with pytest.raises(StateError, match='tip_wrench'):
        arm.inverse_dynamics(np.zeros((3, 7)), np.zeros((3, 7)), np.zeros((3, 7)),
                             tip_wrench=np.zeros((2, 6)))


@pytest.mark.parametrize('which', ['q', 'v', 'a', 'tip_wrench'])
@pytest.mark.parametrize('value', [np.nan, np.inf])
def test_nonfinite_input_is_named_never_nan_out(arm, which, value):
    args = {'q': np.zeros(7), 'v': np.zeros(7), 'a': np.zeros(7), 'tip_wrench': np.zeros(6)}
    args[which][2] = value
    with pytest.raises(StateError, match=f'{which} contains NaN or inf'):
        arm.inverse_dynamics(**args)
    batch = {k: np.zeros((3, x.shape[0])) for k, x in args.items()}
    batch[which][1, 2] = value
    with pytest.raises(StateError, match=f'{which} \\(first at row 1\\) contains NaN'):
        arm.inverse_dynamics(**batch)


def test_tip_wrench_needs_a_tip():
    model = RobotModel.from_urdf_file(ARM)
    with pytest.raises(StateError, match='no tip_link'):
        model.inverse_dynamics(np.zeros(7), np.zeros(7), np.zeros(7), tip_wrench=np.ones(6))


def test_model_is_immutable(arm):
    with pytest.raises(ValueError):
        arm.gravity[2] = 0.0
    with pytest.raises(ValueError):
        arm.bodies.G[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        arm.joint_names = ('x',)


def test_payload_equals_a_fixed_link_in_the_urdf(arm):
    loaded = arm.with_payload(*PAYLOAD)
    reference = RobotModel.from_urdf_string(_payload_urdf(*PAYLOAD), tip_link='tool0')
    rng = np.random.default_rng(11)
    q, v, a = rng.uniform(-2, 2, size=(3, 10, 7))
    # Two routes to the same numbers (moved in the model vs lumped by the loader): round-off.
    np.testing.assert_allclose(loaded.inverse_dynamics(q, v, a),
                               reference.inverse_dynamics(q, v, a), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(loaded.mass_matrix(q), reference.mass_matrix(q), rtol=1e-12,
                               atol=1e-12)
    assert loaded.total_mass == pytest.approx(arm.total_mass + PAYLOAD[0])
    assert loaded.payload[0] == PAYLOAD[0] and arm.payload is None
    # A new payload replaces the old one instead of adding to it; the original is untouched.
    twice = loaded.with_payload(*PAYLOAD)
    np.testing.assert_array_equal(twice.inverse_dynamics(q, v, a),
                                  loaded.inverse_dynamics(q, v, a))
    assert not np.allclose(arm.inverse_dynamics(q, v, a), loaded.inverse_dynamics(q, v, a))


@pytest.mark.parametrize('mass, com, inertia, message', [
    (-1.0, (0, 0, 0), (1, 0, 0, 1, 0, 1), 'negative'),
    (1.0, (0, np.nan, 0), (1, 0, 0, 1, 0, 1), 'com'),
    (1.0, (0, 0, 0), (1, 0, 0, -1, 0, 1), 'positive semi-definite'),
    (np.inf, (0, 0, 0), (1, 0, 0, 1, 0, 1), 'not finite'),
    (1.0, (0, 0, 0), (1, 1, 1), 'inertia must be 6 numbers'),
    ('heavy', (0, 0, 0), (1, 0, 0, 1, 0, 1), 'must be numbers'),
])
def test_bad_payload_refused_with_reason(arm, mass, com, inertia, message):
    with pytest.raises(InertiaError, match=message):
        arm.with_payload(mass, com, inertia)


def test_wrench_to_tip_is_the_same_physical_wrench(arm):
    """A wrench given at another frame's origin is moved to the tip origin by moment transfer."""
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.5, 1.5, 7)
    w_link4 = rng.normal(size=6)
    w_tip = arm.wrench_to_tip(q, w_link4, 'link4')
    # By hand: the tip origin sits at p in link4 coordinates, so the moment about it is m − p × f;
    # then both vectors rotate into tip coordinates.
    T_link4_tip = np.linalg.inv(arm.frame_transform(q, 'link4')) @ arm.frame_transform(q, 'tool0')
    R, p = T_link4_tip[:3, :3], T_link4_tip[:3, 3]
    m, f = w_link4[:3], w_link4[3:]
    expected = np.concatenate([R.T @ (m - np.cross(p, f)), R.T @ f])
    np.testing.assert_allclose(w_tip, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(arm.wrench_to_tip(q, w_link4, 'tool0'), w_link4, rtol=1e-12,
                               atol=1e-12)
    batch = arm.wrench_to_tip(np.tile(q, (2, 1)), np.tile(w_link4, (2, 1)), 'link4')
    np.testing.assert_allclose(batch, [w_tip, w_tip], rtol=1e-12, atol=1e-12)
    with pytest.raises(StateError, match="unknown link 'nowhere'"):
        arm.wrench_to_tip(q, w_link4, 'nowhere')


def test_base_fixed_frames_and_summary(arm):
    np.testing.assert_array_equal(arm.frame_transform(np.zeros(7), arm.base_link), np.eye(4))
    assert arm.base_link == 'link0' and arm.tip_link == 'tool0'
    text = arm.summary()
    assert '7 joints' in text and "tip 'tool0'" in text and 'kg' in text


def test_forward_dynamics_of_a_massless_joint_is_an_error():
    xml = ('<robot name="m"><link name="b"/><link name="c"/><joint name="j" type="revolute">'
           '<parent link="b"/><child link="c"/><axis xyz="0 0 1"/>'
           '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    model = RobotModel.from_urdf_string(xml)
    assert model.inverse_dynamics([0.3], [1.0], [2.0]) == pytest.approx([0.0])
    with pytest.raises(DynamicsError, match='not positive definite'):
        model.forward_dynamics([0.0], [0.0], [1.0])


def test_nan_q_refused_on_every_path(arm):
    q = np.full(7, np.nan)
    with pytest.raises(StateError, match='NaN'):
        arm.frame_transform(q, arm.base_link)
    with pytest.raises(StateError, match='NaN'):
        arm.wrench_to_tip(q, np.zeros(6), 'tool0')


def test_read_only_and_strided_inputs_give_the_same_numbers(arm):
    rng = np.random.default_rng(2)
    Q = rng.normal(size=(5, 14))
    frozen = Q[:, ::2].copy()
    frozen.setflags(write=False)
    strided = Q[:, ::2]
    assert np.array_equal(arm.inverse_dynamics(frozen, frozen, frozen),
                          arm.inverse_dynamics(strided, strided, strided))
    assert np.array_equal(arm.inverse_dynamics(frozen[0], frozen[0], frozen[0]),
                          arm.inverse_dynamics(strided[0], strided[0], strided[0]))


def test_payload_arrays_are_read_only(arm):
    loaded = arm.with_payload(*PAYLOAD)
    with pytest.raises(ValueError):
        loaded.payload[1][0] = 5.0


def test_forward_dynamics_across_units_and_decades():
    """A 1000 kg carriage with a 1e-10 kg m² wheel: M = diag(~1000, 1e-10) is regular."""
    xml = ('<robot name="cart"><link name="rail"/>'
           '<link name="carriage"><inertial><mass value="1000"/><inertia ixx="1" ixy="0" '
           'ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
           '<link name="wheel"><inertial><mass value="0.001"/><inertia ixx="1e-10" ixy="0" '
           'ixz="0" iyy="1e-10" iyz="0" izz="1e-10"/></inertial></link>'
           '<joint name="slide" type="prismatic"><parent link="rail"/><child link="carriage"/>'
           '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
           '<joint name="spin" type="continuous"><parent link="carriage"/><child link="wheel"/>'
           '<axis xyz="1 0 0"/></joint></robot>')
    model = RobotModel.from_urdf_string(xml, gravity=(0, 0, 0))
    a = np.array([1.0, 2.0])
    tau = model.inverse_dynamics(np.zeros(2), np.zeros(2), a)
    np.testing.assert_allclose(model.forward_dynamics(np.zeros(2), np.zeros(2), tau), a,
                               rtol=1e-9)
