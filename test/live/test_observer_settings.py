# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The observer's and the managed node's rows of the settings table, validated without rclpy."""
import re

from invdyn_ros.errors import SettingsError
from invdyn_ros.live import feedforward, observer_path
from invdyn_ros.live.settings import DEFAULTS, PARAMETERS, validate
from pin_oracle import urdf_text
import pytest

ARM = urdf_text('arm7')


def test_defaults_are_off():
    settings = validate({**DEFAULTS, 'robot_description': ARM})
    assert not settings.observer_enabled and not settings.managed
    assert settings.observer_gain == (50.0,) and settings.observer_threshold == (0.0,)
    assert {'observer.enabled', 'observer.gain', 'observer.collision_threshold',
            'managed'} <= set(PARAMETERS)


@pytest.mark.parametrize('name, value, reason', [
    ('observer.gain', [], 'observer.gain must have one value or one per joint'),
    ('observer.gain', [10.0, -1.0], r'observer.gain\[1\] = -1.0: must be finite and > 0'),
    ('observer.gain', [float('inf')], r'observer.gain\[0\] = inf'),
    ('observer.collision_threshold', [1.0, -0.5],
     r'observer.collision_threshold\[1\] = -0.5: must be finite and >= 0'),
    ('observer.enabled', 'yes', 'observer.enabled must be true or false'),
    ('managed', 1, 'managed must be true or false')])
def test_bad_values_are_refused_naming_the_parameter(name, value, reason):
    with pytest.raises(SettingsError) as err:
        validate({**DEFAULTS, name: value})
    assert err.value.parameter == name
    assert re.search(reason, str(err.value)), err.value


def test_per_joint_values_are_checked_against_the_model():
    values = {**DEFAULTS, 'robot_description': ARM, 'observer.enabled': True}
    cfg = feedforward.load(validate({**values, 'observer.gain': [40.0] * 7}))
    assert observer_path.check(cfg) == ''
    cfg = feedforward.load(validate({**values, 'observer.gain': [40.0] * 6}))
    assert 'observer.gain has 6 values: give one, or one per joint (7' in observer_path.check(cfg)
    joints = ['joint7', 'joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6']
    cfg = feedforward.load(validate({**values, 'joints': joints,
                                     'observer.collision_threshold': [7.0, 1, 2, 3, 4, 5, 6]}))
    state = observer_path.State(cfg)
    assert list(state.thresholds) == [1, 2, 3, 4, 5, 6, 7.0]   # model order
