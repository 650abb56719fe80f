# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The node's configuration with model_parameters_file and use_urdf_dynamics (no rclpy).

Loaded through the builder's child process as the node does, compared with the core's
``with_parameters`` / ``from_urdf_string(urdf_dynamics=True)`` models; bad files are refused
with a reason naming the file, the joint and the field.
"""
from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.live import feedforward
from invdyn_ros.live.builder import ModelBuilder
from invdyn_ros.live.settings import DEFAULTS, validate
import numpy as np
from pin_oracle import urdf_text
import pytest

ARM = urdf_text('arm7')
TIP = 'tool0'
# joint2 and joint4 carry URDF <dynamics>; joint4 also a Drake rotor.
DYN_ARM = ARM.replace('<robot name="arm7">', '<robot name="arm7" '
                      'xmlns:drake="http://drake.mit.edu">', 1)
for _j, _tag in (('joint2', '<dynamics damping="0.7" friction="0.4"/>'),
                 ('joint4', '<dynamics damping="0.2" friction="1.1"/>')):
    _at = DYN_ARM.index(f'<joint name="{_j}"')
    _end = DYN_ARM.index('</joint>', _at)
    DYN_ARM = DYN_ARM[:_end] + _tag + DYN_ARM[_end:]
DYN_ARM = DYN_ARM.replace('</robot>', '<transmission name="t4"><joint name="joint4"/><actuator '
                          'name="m4"><drake:rotor_inertia value="2e-5"/><drake:gear_ratio '
                          'value="100"/></actuator></transmission></robot>')
FILE = """invdyn_model_parameters: 1
robot: arm7
joints:
  joint4:
    friction: {coulomb: 0.5, viscous: 0.1, offset: 0.05, velocity_scale: 0.02}
    armature: 0.3
  joint7:
    friction: {coulomb: 0.25, viscous: 0.02}
    armature: 0.01
"""
Q = np.array([0.1, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7])
V = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6])
A = np.array([1.0, -0.5, 0.3, 2.0, -1.0, 0.4, 3.0])


def settings(**values):
    """Return validated settings for arm7 (tip tool0) with ``values``."""
    return validate({**DEFAULTS, 'robot_description': ARM, 'tip_link': TIP, **values})


@pytest.fixture(scope='module')
def builder():
    """Yield a ModelBuilder (child processes), closed at the end."""
    b = ModelBuilder()
    yield b
    b.close()


def test_file_gives_the_cores_numbers(tmp_path, builder):
    path = tmp_path / 'arm7_params.yaml'
    path.write_text(FILE)
    cfg = feedforward.load(settings(model_parameters_file=str(path)), build=builder)
    assert not isinstance(cfg, str), cfg
    core = RobotModel.from_urdf_string(ARM, tip_link=TIP).with_parameters(
        ModelParameters.from_yaml(path))
    np.testing.assert_allclose(cfg.model.inverse_dynamics(Q, V, A),
                               core.inverse_dynamics(Q, V, A), rtol=0, atol=1e-12)
    assert cfg.model.armature[3] == 0.3 and cfg.model.parameters.source == str(path)
    assert cfg.file_parameters.source == str(path)
    # The base model stays the URDF's: a payload change reuses it, and the file as read.
    path.write_text(FILE.replace('armature: 0.3', 'armature: 0.9'))
    again = feedforward.load(settings(model_parameters_file=str(path)), cfg.base_model,
                             file_parameters=cfg.file_parameters)
    assert again.model.armature[3] == 0.3
    assert cfg.base_model.parameters is None
    reread = feedforward.load(settings(model_parameters_file=str(path)), cfg.base_model)
    assert reread.model.armature[3] == 0.9
    none = feedforward.load(settings(), cfg.base_model)
    assert none.model.parameters is None and none.file_parameters is None


def test_urdf_dynamics_only_when_asked_and_the_file_overrides(tmp_path, builder):
    off = feedforward.load(validate({**DEFAULTS, 'robot_description': DYN_ARM}), build=builder)
    assert not isinstance(off, str), off
    assert off.model.parameters is None
    np.testing.assert_array_equal(off.model.friction_torques(V), np.zeros(7))
    on = feedforward.load(validate({**DEFAULTS, 'robot_description': DYN_ARM,
                                    'use_urdf_dynamics': True}), build=builder)
    assert not isinstance(on, str), on
    core = RobotModel.from_urdf_string(DYN_ARM, urdf_dynamics=True)
    np.testing.assert_allclose(on.model.inverse_dynamics(Q, V, A),
                               core.inverse_dynamics(Q, V, A), rtol=0, atol=1e-12)
    # The tags by their formula: viscous = damping, coulomb = friction, armature = r² J.
    tau_f = on.model.friction_torques(V)
    assert tau_f[1] == pytest.approx(0.4 * np.tanh(V[1] / 0.01) + 0.7 * V[1], abs=1e-12)
    assert on.model.armature[3] == pytest.approx(100.0 ** 2 * 2e-5)
    # A file over the tags: its joints win (joint4), the URDF's others stay (joint2).
    path = tmp_path / 'p.yaml'
    path.write_text(FILE)
    both = feedforward.load(validate({**DEFAULTS, 'robot_description': DYN_ARM,
                                      'use_urdf_dynamics': True,
                                      'model_parameters_file': str(path)}), on.base_model)
    assert not isinstance(both, str), both
    tau_f = both.model.friction_torques(V)
    assert tau_f[1] == pytest.approx(0.4 * np.tanh(V[1] / 0.01) + 0.7 * V[1], abs=1e-12)
    assert tau_f[3] == pytest.approx(0.5 * np.tanh(V[3] / 0.02) + 0.1 * V[3] + 0.05, abs=1e-12)
    assert both.model.armature[3] == 0.3


@pytest.mark.parametrize('text, culprits', [
    (None, ['cannot read']),
    ('invdyn_model_parameters: 1\nrobot: arm7\njoints: [oops', ['not valid YAML']),
    (FILE.replace('joint7:', 'elbow:'), ['joints.elbow', 'not an actuated joint']),
    (FILE.replace('robot: arm7', 'robot: panda'), ["robot 'panda'", "'arm7'"]),
    (FILE.replace('coulomb: 0.25', 'coulomb: -0.25'), ['joints.joint7.friction.coulomb',
                                                       '>= 0']),
    (FILE.replace('velocity_scale: 0.02', 'velocity_scale: 0'),
     ['joints.joint4.friction.velocity_scale', '> 0']),
    (FILE.replace('armature: 0.01', 'armatur: 0.01'), ['joints.joint7', 'unknown key armatur']),
    (FILE + 'links:\n  link3: {mass: 1.0, com: [0, 0, 0], inertia: [1, 0, 0, -1, 0, 1]}\n',
     ['links.link3']),
])
def test_bad_file_is_refused_naming_it(tmp_path, text, culprits):
    path = tmp_path / 'bad.yaml'
    if text is not None:
        path.write_text(text)
    base = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    out = feedforward.load(settings(model_parameters_file=str(path)), base)
    assert isinstance(out, str)
    assert out.startswith(f'{feedforward.PARAMETERS_FILE}: {path}'), out
    for culprit in culprits:
        assert culprit in out, out
