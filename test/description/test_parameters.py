# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The model-parameters file: a round trip, and a message naming file, item and field."""
import math

from invdyn_ros import ModelParameters, ParametersError
from invdyn_ros.description.parameters import Friction, JointParameters, LinkInertial
import numpy as np
import pytest
import yaml

GOOD = {
    'invdyn_model_parameters': 1,
    'robot': 'arm7',
    'joints': {
        'joint7': {'friction': {'coulomb': 0.25, 'viscous': 0.02, 'offset': -0.01,
                                'velocity_scale': 0.05}, 'armature': 0.1},
        'joint1': {'armature': 0.3},
    },
    'links': {'link7': {'mass': 0.73, 'com': [0.01, 0.01, 0.08],
                        'inertia': [0.01, 0.0, 0.0, 0.02, 0.0, 0.015]}},
}


def _write(tmp_path, data, name='p.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_round_trip(tmp_path):
    params = ModelParameters.from_yaml(_write(tmp_path, GOOD))
    assert params.robot == 'arm7'
    assert params.joints['joint7'] == JointParameters(Friction(0.25, 0.02, -0.01, 0.05), 0.1)
    assert params.joints['joint1'] == JointParameters(Friction(), 0.3)
    assert params.links['link7'] == LinkInertial(0.73, (0.01, 0.01, 0.08),
                                                 (0.01, 0.0, 0.0, 0.02, 0.0, 0.015))
    out = tmp_path / 'out.yaml'
    params.to_yaml(out)
    again = ModelParameters.from_yaml(out)
    assert again.joints == params.joints and again.links == params.links
    assert again.robot == params.robot
    assert not list(tmp_path.glob('.*.tmp'))


def test_friction_formula():
    f = Friction(coulomb=0.3, viscous=0.05, offset=0.02, velocity_scale=0.1)
    for v in (-2.0, -0.05, 0.0, 0.07, 1.5):
        assert f.torque(v) == pytest.approx(0.3 * math.tanh(v / 0.1) + 0.05 * v + 0.02,
                                            rel=1e-15, abs=1e-15)
    v = np.linspace(-3, 3, 101)
    np.testing.assert_allclose(f.torque(v), 0.3 * np.tanh(v / 0.1) + 0.05 * v + 0.02,
                               rtol=1e-15, atol=1e-15)


def _with(path, value):
    """Return GOOD with the item at ``path`` (a dotted path) set to ``value`` (None: removed)."""
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    *head, last = path.split('.')
    node = data
    for key in head:
        node = node[key]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return data


@pytest.mark.parametrize('path, value, message', [
    ('invdyn_model_parameters', 2, 'invdyn_model_parameters must be 1'),
    ('robot', '', 'robot must be the URDF robot name'),
    ('colour', 'red', 'unknown key colour'),
    ('joints.joint7.stiffness', 1.0, 'joints.joint7: unknown key stiffness'),
    ('joints.joint7.friction.stiction', 1.0, 'joints.joint7.friction: unknown key stiction'),
    ('joints.joint7.friction.coulomb', -0.1, 'joints.joint7.friction.coulomb: must be >= 0'),
    ('joints.joint7.friction.viscous', -1, 'joints.joint7.friction.viscous: must be >= 0'),
    ('joints.joint7.friction.velocity_scale', 0.0,
     'joints.joint7.friction.velocity_scale: must be > 0'),
    ('joints.joint7.friction.velocity_scale', -0.1,
     'joints.joint7.friction.velocity_scale: must be > 0'),
    ('joints.joint7.friction.offset', 'a lot', 'joints.joint7.friction.offset: must be a number'),
    ('joints.joint7.friction.coulomb', float('nan'), 'joints.joint7.friction.coulomb: must be '
     'finite'),
    ('joints.joint7.armature', -0.2, 'joints.joint7.armature: must be >= 0'),
    ('joints.joint7.armature', True, 'joints.joint7.armature: must be a number'),
    ('joints.joint7', [1, 2], 'joints.joint7: expected a mapping'),
    ('links.link7.mass', 0.0, 'links.link7.mass: must be > 0'),
    ('links.link7.com', [0.0, 0.0], 'links.link7.com: must be a list of 3 numbers'),
    ('links.link7.inertia', [1.0, 0.0, 0.0, -1.0, 0.0, 1.0],
     'links.link7.inertia: <inertia> is not positive semi-definite'),
    ('links.link7.inertia', [0.01, 0.0, 0.0, 0.01, 0.0, 0.03],
     'links.link7.inertia: principal moments 0.01, 0.01, 0.03 kg m^2 break the triangle'),
    ('links.link7.inertia', None, 'links.link7: missing inertia'),
    ('links.link7.density', 2.0, 'links.link7: unknown key density'),
])
def test_bad_field_names_file_item_and_field(tmp_path, path, value, message):
    file = _write(tmp_path, _with(path, value))
    with pytest.raises(ParametersError) as err:
        ModelParameters.from_yaml(file)
    assert str(err.value).startswith(f'{file}: ')
    assert message in str(err.value)


def test_unreadable_and_not_yaml(tmp_path):
    with pytest.raises(ParametersError, match='cannot read'):
        ModelParameters.from_yaml(tmp_path / 'absent.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('invdyn_model_parameters: 1\njoints: [unclosed')
    with pytest.raises(ParametersError, match='not valid YAML'):
        ModelParameters.from_yaml(bad)
    top = _write(tmp_path, [1, 2], 'list.yaml')
    with pytest.raises(ParametersError, match='not a model-parameters file'):
        ModelParameters.from_yaml(top)
    top.write_text('invdyn_model_parameters:\n- 1\n')
    with pytest.raises(ParametersError, match='invdyn_model_parameters must be 1'):
        ModelParameters.from_yaml(top)


DYN_URDF = """<robot name="two" xmlns:drake="http://drake.mit.edu">
  <link name="base"/><link name="l1"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <dynamics damping="0.7" friction="0.2"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <transmission name="t2"><joint name="j2"/>
    <actuator name="m2"><drake:rotor_inertia value="2e-5"/><drake:gear_ratio value="100"/>
    </actuator></transmission>
</robot>"""


def test_urdf_dynamics_and_drake_rotor_tags():
    from invdyn_ros.description.parameters import from_urdf
    params = from_urdf(DYN_URDF)
    assert params.robot == 'two'
    assert params.joints['j1'] == JointParameters(Friction(coulomb=0.2, viscous=0.7), 0.0)
    assert params.joints['j2'].armature == pytest.approx(100 ** 2 * 2e-5, rel=1e-15)
    assert params.joints['j2'].friction == Friction()


@pytest.mark.parametrize('bad, message', [
    ('damping="0.7"', "joint 'j1' <dynamics> damping: must be >= 0"),
    ('friction="0.2"', "joint 'j1' <dynamics> friction: must be a number"),
])
def test_urdf_dynamics_bad_values(bad, message):
    from invdyn_ros.description.parameters import from_urdf
    xml = DYN_URDF.replace(bad, bad.split('=')[0] + ('="-1"' if 'damping' in bad else '="x"'))
    with pytest.raises(ParametersError) as err:
        from_urdf(xml)
    assert message in str(err.value)
