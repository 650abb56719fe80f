# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The child-process model builder answers exactly what RobotModel.from_urdf_string answers."""
import json

from invdyn_ros import RobotModel, URDFError
from invdyn_ros.live import builder as builder_mod, model_cache
from invdyn_ros.live.builder import ModelBuilder
import numpy as np
from pin_oracle import BUNDLED, random_states, urdf_text
import pytest

TIPS = {'arm7': 'tool0', 'iiwa7': 'tool0', 'ur6': 'tool0', 'hand': 'f1_tip',
        'dual_arm': 'left_tool0'}


@pytest.fixture
def builder(monkeypatch):
    """Return a builder whose every build runs a child (no model cache)."""
    monkeypatch.setenv(model_cache.ENV, '')
    b = ModelBuilder()
    yield b
    b.close()


def assert_same_model(ours: RobotModel, ref: RobotModel, xml: str) -> None:
    """Check two models bit for bit: description, body arrays, torques."""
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


@pytest.mark.parametrize('robot', BUNDLED)
def test_same_model_as_in_process(builder, robot):
    xml = urdf_text(robot)
    kwargs = {'tip_link': TIPS.get(robot), 'gravity': (0.1, -0.2, -9.7)}
    ours, ref = builder(xml, **kwargs), RobotModel.from_urdf_string(xml, **kwargs)
    assert not builder.in_process
    assert_same_model(ours, ref, xml)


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


def test_model_cache_hit_is_the_same_model_without_a_child(tmp_path, monkeypatch):
    monkeypatch.setenv(model_cache.ENV, str(tmp_path))
    xml = urdf_text('hand')
    kwargs = {'tip_link': 'f1_tip', 'gravity': (0.0, 0.0, -9.81)}
    first = ModelBuilder()(xml, **kwargs)
    (entry,) = tmp_path.glob('*.json')
    children = []
    real = builder_mod._Build

    def counted(*args, **kw):
        children.append(args)
        return real(*args, **kw)
    monkeypatch.setattr(builder_mod, '_Build', counted)
    again = ModelBuilder()(xml, **kwargs)
    assert not children, 'a cached model was parsed again'
    assert_same_model(again, first, xml)
    assert_same_model(again, RobotModel.from_urdf_string(xml, **kwargs), xml)
    # Other arguments are another entry; a damaged entry is a miss, rebuilt by a child.
    ModelBuilder()(xml, tip_link='f2_tip', gravity=(0.0, 0.0, -9.81))
    assert len(children) == 1 and len(list(tmp_path.glob('*.json'))) == 2
    entry.write_text(json.dumps({'kwargs': {'robot_name': 'x'}}))
    assert_same_model(ModelBuilder()(xml, **kwargs), first, xml)
    assert len(children) == 2


def test_refused_urdf_is_not_cached(tmp_path, monkeypatch):
    monkeypatch.setenv(model_cache.ENV, str(tmp_path))
    with pytest.raises(URDFError):
        ModelBuilder()('<robot name="x"><link name="a">')
    assert not list(tmp_path.glob('*.json'))


def test_spare_child_builds_the_first_model(builder):
    builder_mod.start_spare()
    spare = builder_mod._spare
    assert spare is not None and spare.poll() is None
    xml = urdf_text('arm7')
    ours = builder(xml, tip_link='tool0')
    assert builder_mod._spare is None and spare.returncode == 0, 'the spare was not the builder'
    assert_same_model(ours, RobotModel.from_urdf_string(xml, tip_link='tool0'), xml)
    # A URDF the spare refuses gives the loader's message, as a fresh child's does.
    builder_mod.start_spare()
    bad = xml.replace('<mass value="0.73"/>', '<mass value="-0.73"/>')
    with pytest.raises(URDFError) as ref:
        RobotModel.from_urdf_string(bad)
    with pytest.raises(URDFError) as got:
        builder(bad)
    assert str(got.value) == str(ref.value) and builder_mod._spare is None


def test_spare_is_stopped_by_a_cached_model_and_replaced_when_dead(tmp_path, monkeypatch):
    monkeypatch.setenv(model_cache.ENV, str(tmp_path))
    xml = urdf_text('ur6')
    ModelBuilder()(xml)  # fills the cache
    builder_mod.start_spare()
    spare = builder_mod._spare
    assert ModelBuilder()(xml).robot_name == 'ur6'
    assert builder_mod._spare is None and spare.wait(10.0) != 0, 'the spare was left running'
    # A spare that died before use is not asked: a new child builds.
    builder_mod.start_spare()
    builder_mod._spare.kill()
    builder_mod._spare.wait()
    monkeypatch.setenv(model_cache.ENV, '')
    assert ModelBuilder()(xml, tip_link='tool0').tip_link == 'tool0'
    assert builder_mod._spare is None
