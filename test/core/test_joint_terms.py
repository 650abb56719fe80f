# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Joint friction and armature: Pinocchio's model.armature, the friction formula and identities.

Armature is checked against Pinocchio (rnea, crba and aba all honour ``model.armature``);
friction against its formula, evaluated independently here; forward dynamics inverts inverse
dynamics with every term; batches equal single states; friction with zero offset dissipates.
"""
from invdyn_ros import ModelParameters, ParametersError, RobotModel
from invdyn_ros.errors import DynamicsError
import numpy as np
from pin_oracle import assert_close, BUNDLED, PinOracle, random_states, urdf_text
import pinocchio as pin
import pytest

RNG = np.random.default_rng(3)


def _params(model, rng, offset=True, armature=True):
    joints = {}
    for name in model.joint_names:
        joints[name] = {
            'friction': {'coulomb': float(rng.uniform(0.0, 2.0)),
                         'viscous': float(rng.uniform(0.0, 1.0)),
                         'offset': float(rng.uniform(-0.3, 0.3)) if offset else 0.0,
                         'velocity_scale': float(rng.uniform(0.005, 0.2))},
            'armature': float(rng.uniform(0.0, 0.5)) if armature else 0.0}
    return ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': model.robot_name,
                                      'joints': joints}, 'test')


def _friction(params, names, v):
    out = np.zeros_like(v)
    for j, name in enumerate(names):
        f = params.joints[name].friction
        out[..., j] = (f.coulomb * np.tanh(v[..., j] / f.velocity_scale) + f.viscous * v[..., j]
                       + f.offset)
    return out


@pytest.mark.skipif(int(pin.__version__.split('.')[0]) < 3,
                    reason="Pinocchio 2's rnea ignores model.armature (3.0 added it)")
@pytest.mark.parametrize('robot', BUNDLED)
def test_armature_against_pinocchio(robot):
    xml = urdf_text(robot)
    base = RobotModel.from_urdf_string(xml)
    params = _params(base, RNG, offset=False)
    model = base.with_parameters(params)
    no_friction = model.with_parameters(ModelParameters.from_dict({
        'invdyn_model_parameters': 1, 'robot': base.robot_name,
        'joints': {n: {'armature': params.joints[n].armature} for n in base.joint_names}}))
    oracle = PinOracle(xml, base.joint_names)
    oracle.set_armature(no_friction.armature)
    q, v, a = random_states(RNG, xml, base.joint_names, 80)
    assert_close(no_friction.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a),
                 batch=True, what='tau with armature')
    assert_close(no_friction.mass_matrix(q), oracle.mass_matrix(q), batch=True, what='M')
    tau = no_friction.inverse_dynamics(q, v, a)
    assert_close(no_friction.forward_dynamics(q, v, tau), oracle.forward_dynamics(q, v, tau),
                 batch=True, what='forward dynamics with armature')


@pytest.mark.parametrize('robot', BUNDLED)
def test_friction_is_the_formula_and_fd_inverts_id(robot):
    xml = urdf_text(robot)
    base = RobotModel.from_urdf_string(xml)
    params = _params(base, RNG)
    model = base.with_parameters(params)
    q, v, a = random_states(RNG, xml, base.joint_names, 70)
    vf = RNG.normal(0.0, 0.3, v.shape)
    expected = (base.inverse_dynamics(q, v, a) + model.armature * a
                + _friction(params, base.joint_names, vf))
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a, friction_velocity=vf), expected,
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(model.friction_torques(vf), _friction(params, base.joint_names, vf),
                               rtol=1e-13, atol=1e-13)
    tau = model.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(model.forward_dynamics(q, v, tau), a, rtol=1e-8, atol=1e-8)
    # Gravity and Coriolis torques are the rigid body's alone.
    np.testing.assert_array_equal(model.gravity_torques(q), base.gravity_torques(q))
    np.testing.assert_array_equal(model.coriolis_torques(q, v), base.coriolis_torques(q, v))


def test_batch_equals_single_states_with_the_terms():
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    model = model.with_parameters(_params(model, RNG))
    q, v, a = random_states(RNG, xml, model.joint_names, 130)  # the SIMD kernel's size
    w = RNG.normal(size=(130, 6))
    many = model.inverse_dynamics(q, v, a, w)
    for k in range(0, 130, 13):
        np.testing.assert_allclose(model.inverse_dynamics(q[k], v[k], a[k], w[k]), many[k],
                                   rtol=1e-13, atol=1e-12)
    small = model.inverse_dynamics(q[:5], v[:5], a[:5], w[:5])
    np.testing.assert_allclose(small, many[:5], rtol=1e-13, atol=1e-12)


def test_friction_with_zero_offset_dissipates():
    model = RobotModel.from_urdf_string(urdf_text('ur6'))
    model = model.with_parameters(_params(model, RNG, offset=False))
    v = RNG.normal(0.0, 2.0, (500, model.nq))
    assert np.all(v * model.friction_torques(v) >= 0.0)


def test_joint_terms_that_overflow_are_refused():
    # A friction velocity or an acceleration whose terms overflow to inf: DynamicsError, never
    # an inf torque (the finiteness check once ran under fast-math, which folded it to True).
    model = RobotModel.from_urdf_string(urdf_text('ur6'))
    model = model.with_parameters(ModelParameters.from_dict({
        'invdyn_model_parameters': 1, 'robot': model.robot_name,
        'joints': {name: {'friction': {'coulomb': 1.5, 'viscous': 30.0}, 'armature': 0.2}
                   for name in model.joint_names}}, 'test'))
    zero = np.zeros(model.nq)
    huge = np.full(model.nq, 1e308)
    for args in ((zero, zero, zero, None, huge), (zero, zero, huge, None, None)):
        with pytest.raises(DynamicsError):
            model.inverse_dynamics(*args)
    with pytest.raises(DynamicsError):
        model.inverse_dynamics(np.zeros((3, model.nq)), np.zeros((3, model.nq)),
                               np.zeros((3, model.nq)), None, np.full((3, model.nq), 1e308))


def test_a_model_without_parameters_adds_nothing():
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml)
    zero = model.with_parameters(ModelParameters('arm7', {}, {}, 'empty'))
    q, v, a = random_states(RNG, xml, model.joint_names, 1)
    np.testing.assert_array_equal(zero.inverse_dynamics(q[0], v[0], a[0]),
                                  model.inverse_dynamics(q[0], v[0], a[0]))
    assert not model.friction_torques(v[0]).any() and not model.armature.any()


def test_with_parameters_refuses_another_robot_and_unknown_joints():
    model = RobotModel.from_urdf_string(urdf_text('hand'))
    other = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'panda'}, 'f.yaml')
    with pytest.raises(ParametersError, match="f.yaml: robot 'panda' is not this model's robot"):
        model.with_parameters(other)
    for joint, what in (('nope', 'not an actuated joint'), (_mimic(model), 'a mimic joint')):
        bad = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'hand',
                                         'joints': {joint: {'armature': 0.1}}}, 'f.yaml')
        with pytest.raises(ParametersError, match=f'f.yaml: joints.{joint}: {what}'):
            model.with_parameters(bad)


def _mimic(model):
    return next(j for j in model.body_joints if j not in model.joint_names)


def test_payload_keeps_the_joint_terms():
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    model = model.with_parameters(_params(model, RNG))
    loaded = model.with_payload(1.0, [0, 0, 0.05], [1e-3, 0, 0, 1e-3, 0, 1e-3])
    np.testing.assert_array_equal(loaded.armature, model.armature)
    q, v, a = random_states(RNG, xml, model.joint_names, 3)
    np.testing.assert_allclose(loaded.friction_torques(v), model.friction_torques(v), rtol=0)


LINK_XML = ('<inertial><origin xyz="0.02 -0.01 0.05" rpy="0.3 -0.2 0.1"/><mass value="2.5"/>'
            '<inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.025" iyz="0.003" izz="0.02"/>'
            '</inertial>')


def _replace_inertial(xml, link):
    start = xml.index(f'<link name="{link}"')
    a, b = xml.index('<inertial>', start), xml.index('</inertial>', start) + len('</inertial>')
    return xml[:a] + LINK_XML + xml[b:]


@pytest.mark.parametrize('robot, link', [('arm7', 'link5'), ('hand', 'f1_distal'),
                                         ('iiwa7', 'iiwa_flange')])
def test_links_replace_the_urdf_inertial(robot, link):
    """A links: entry gives the model the URDF with that <inertial> would (lumping included)."""
    from scipy.spatial.transform import Rotation
    xml = urdf_text(robot)
    if f'<link name="{link}"' not in xml:
        pytest.skip(f'{robot} has no link {link}')
    edited = _replace_inertial(xml, link)
    R = Rotation.from_euler('xyz', [0.3, -0.2, 0.1]).as_matrix()  # URDF rpy: fixed-axis x-y-z
    I_link = R @ np.array([[0.03, 0.002, -0.001], [0.002, 0.025, 0.003],
                           [-0.001, 0.003, 0.02]]) @ R.T
    inertia = [I_link[0, 0], I_link[0, 1], I_link[0, 2], I_link[1, 1], I_link[1, 2],
               I_link[2, 2]]
    base = RobotModel.from_urdf_string(xml)
    params = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': base.robot_name,
                                        'links': {link: {'mass': 2.5, 'com': [0.02, -0.01, 0.05],
                                                         'inertia': inertia}}}, 'test')
    model = base.with_parameters(params)
    expected = RobotModel.from_urdf_string(edited)
    oracle = PinOracle(edited, base.joint_names)
    q, v, a = random_states(RNG, xml, base.joint_names, 20)
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a),
                               expected.inverse_dynamics(q, v, a), rtol=1e-12, atol=1e-12)
    assert_close(model.inverse_dynamics(q, v, a), oracle.inverse_dynamics(q, v, a), batch=True,
                 what='links replaced, against Pinocchio on the edited URDF')


def test_unknown_link_is_refused():
    model = RobotModel.from_urdf_string(urdf_text('arm7'))
    params = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7',
                                        'links': {'ghost': {'mass': 1.0, 'com': [0, 0, 0],
                                                            'inertia': [1, 0, 0, 1, 0, 1]}}},
                                       'f.yaml')
    with pytest.raises(ParametersError, match='f.yaml: links.ghost: not a modelled link'):
        model.with_parameters(params)


def test_urdf_dynamics_only_when_asked():
    xml = urdf_text('arm7').replace(
        '<joint name="joint2" type="revolute">',
        '<joint name="joint2" type="revolute"><dynamics damping="0.8" friction="0.3"/>', 1)
    assert '<dynamics damping="0.8"' in xml
    plain = RobotModel.from_urdf_string(xml)
    asked = RobotModel.from_urdf_string(xml, urdf_dynamics=True)
    v = np.zeros(plain.nq)
    v[1] = 2.0
    assert not plain.friction_torques(v).any()
    np.testing.assert_allclose(asked.friction_torques(v)[1],
                               0.3 * np.tanh(2.0 / 0.01) + 0.8 * 2.0, rtol=1e-14)


def test_new_parameters_replace_earlier_link_inertials():
    """Parameters naming no link give the URDF's inertials back, whatever the model had."""
    base = RobotModel.from_urdf_string(urdf_text('arm7'))
    heavy = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7',
                                       'links': {'link5': {'mass': 9.0, 'com': [0, 0, 0.05],
                                                           'inertia': [0.1, 0, 0, 0.1, 0,
                                                                       0.1]}}}, 'heavy')
    joints_only = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7',
                                             'joints': {'joint2': {'armature': 0.5}}}, 'j')
    q, v, a = random_states(RNG, urdf_text('arm7'), base.joint_names, 5)
    again = base.with_parameters(heavy).with_parameters(joints_only)
    np.testing.assert_array_equal(again.inverse_dynamics(q, v, a),
                                  base.with_parameters(joints_only).inverse_dynamics(q, v, a))
    assert not np.allclose(base.with_parameters(heavy).gravity_torques(q),
                           base.gravity_torques(q))
