# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""RobotModel.effort_limits is each joint's URDF <limit effort>, as Pinocchio reads it."""
from pathlib import Path

from invdyn_ros import RobotModel
from invdyn_ros.description.parameters import ModelParameters
import numpy as np
import pytest

pin = pytest.importorskip('pinocchio', reason='Pinocchio (pin) is the test-only oracle')
URDF = Path(__file__).resolve().parents[2] / 'urdf'


@pytest.mark.parametrize('name', sorted(p.stem for p in URDF.glob('*.urdf')))
def test_effort_limits_match_pinocchio(name):
    xml = (URDF / f'{name}.urdf').read_text()
    model = RobotModel.from_urdf_string(xml)
    ref = pin.buildModelFromXML(xml)
    by_name = {ref.names[i]: ref.effortLimit[ref.joints[i].idx_v]
               for i in range(1, ref.njoints) if ref.joints[i].nv == 1}
    expected = np.array([by_name[j] for j in model.joint_names])
    expected[expected <= 0] = np.inf   # none (or 0) in the URDF: no limit
    np.testing.assert_array_equal(model.effort_limits, expected)
    assert np.isfinite(model.effort_limits).any()


def test_no_or_zero_limit_is_none_and_copies_keep_them():
    xml = (URDF / 'arm7.urdf').read_text()
    parts = xml.split('effort="87"')
    xml = parts[0] + 'effort="0"' + parts[1] + 'effort="-3"' + 'effort="87"'.join(parts[2:])
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    assert model.effort_limits[:3].tolist() == [np.inf, np.inf, 87.0]
    loaded = model.with_payload(1.0, [0.0, 0.0, 0.1], [0.0] * 6).with_gravity([0, 0, -9.8])
    loaded = loaded.with_parameters(ModelParameters(robot='arm7'))
    np.testing.assert_array_equal(loaded.effort_limits, model.effort_limits)
