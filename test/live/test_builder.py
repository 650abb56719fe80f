# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The child-process model builder answers exactly what RobotModel.from_urdf_string answers."""
from invdyn_ros import RobotModel, URDFError
from invdyn_ros.live.builder import ModelBuilder
import numpy as np
import pytest
from tools.pin_oracle import BUNDLED, random_states, urdf_text

TIPS = {'arm7': 'tool0', 'iiwa7': 'tool0', 'ur6': 'tool0', 'hand': 'f1_tip',
        'dual_arm': 'left_tool0'}


@pytest.fixture(scope='module')
def builder():
    """Return one builder for the module."""
    b = ModelBuilder()
    yield b
    b.close()


@pytest.mark.parametrize('robot', BUNDLED)
def test_same_model_as_in_process(builder, robot):
    xml = urdf_text(robot)
    kwargs = {'tip_link': TIPS.get(robot), 'gravity': (0.1, -0.2, -9.7)}
    ours, ref = builder(xml, **kwargs), RobotModel.from_urdf_string(xml, **kwargs)
    assert not builder.in_process
    assert ours.summary() == ref.summary()
    assert ours.joint_names == ref.joint_names and ours.link_names == ref.link_names
    assert ours.body_joints == ref.body_joints
    for field, value in ref.bodies._asdict().items():
        np.testing.assert_array_equal(getattr(ours.bodies, field), value, err_msg=field)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, v, a = random_states(rng, xml, ref.joint_names)
        w = rng.normal(size=6)
        np.testing.assert_array_equal(ours.inverse_dynamics(q, v, a, w),
                                      ref.inverse_dynamics(q, v, a, w))


@pytest.mark.parametrize('xml, kwargs', [
    (urdf_text('arm7').replace('<parent link="link2"/>', '<parent link="link_two"/>'), {}),
    (urdf_text('arm7'), {'tip_link': 'no_such_tip'}),
    ('<robot name="x"><link name="a">', {}),
    (urdf_text('arm7').replace('<mass value="0.73"/>', '<mass value="-0.73"/>'), {}),
])
def test_same_refusal_as_in_process(builder, xml, kwargs):
    with pytest.raises(URDFError) as ref:
        RobotModel.from_urdf_string(xml, **kwargs)
    with pytest.raises(URDFError) as ours:
        builder(xml, **kwargs)
    assert str(ours.value) == str(ref.value)


def test_prefetch_is_taken_or_replaced(builder):
    arm, ur = urdf_text('arm7'), urdf_text('ur6')
    builder.prefetch(arm, tip_link='tool0')
    assert builder(arm, tip_link='tool0').robot_name == 'arm7'
    builder.prefetch(arm, tip_link='tool0')
    assert builder(ur).robot_name == 'ur6'  # other arguments: the prefetched build is dropped
    builder.prefetch(ur)
    builder.close()
    assert builder(ur, tip_link='tool0').tip_link == 'tool0'
