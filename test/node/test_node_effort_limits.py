# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
effort_limits: published torques against the URDF's <limit effort>, on both hot paths.

arm7 with joint2's limit lowered to 5 N m (its gravity torque at Q is 15 N m) and joint3's
removed: ``warn`` publishes τ unchanged and counts joint2 in /diagnostics, ``clamp`` saturates
τ_2 at ±5 N m and leaves the other joints exact, ``off`` counts nothing. On the native pass the
later answers come from the compiled callback, which counts into the same array.
"""
from invdyn_ros import RobotModel
from native_support import compiled, settle
from node_harness import ARM, Harness, NAMES, overrides, Q
import numpy as np
import pytest

LIMIT = 5.0
_PARTS = ARM.split('effort="87"')   # joint1 … joint4's <limit>, in document order
LOW = (_PARTS[0] + 'effort="87"' + _PARTS[1] + f'effort="{LIMIT:g}"' + _PARTS[2] + 'effort="0"'
       + 'effort="87"'.join(_PARTS[3:]))
"""arm7 with joint2's effort limit LIMIT and joint3's 0 (no limit)."""


def diagnostics_value(h: Harness, key: str):
    """Return the latest /diagnostics value of ``key`` of the node's status, or None."""
    for diag in reversed(h.diagnostics):
        for status in diag.status:
            for kv in status.values:
                if kv.key == key:
                    return kv.value
    return None


@pytest.fixture(scope='module')
def model():
    """Return the core model of the lowered arm (its gravity torques and limits)."""
    return RobotModel.from_urdf_string(LOW, tip_link='tool0')


def test_the_urdf_limits_reach_the_model(model):
    assert model.effort_limits[:3].tolist() == [87.0, LIMIT, np.inf]
    assert abs(model.gravity_torques(Q)[1]) > 2 * LIMIT


@pytest.mark.parametrize('mode', ['warn', 'clamp', 'off'])
def test_effort_limits(module_context, hot_path, model, mode):
    h = Harness(module_context, overrides(robot_description=LOW, tip_link='tool0',
                                          effort_limits=mode))
    try:
        exact = model.gravity_torques(Q)
        expected = exact.copy()
        if mode == 'clamp':
            expected[1] = np.copysign(LIMIT, exact[1])
        for _ in range(20):
            np.testing.assert_allclose(h.torques(NAMES, Q), expected, atol=1e-9)
        if hot_path == 'native':
            settle(h)
            assert compiled(h) > 0, 'no answer from the compiled path'
        limits = h.node.config.limits
        if mode == 'off':
            assert limits is None
        else:
            assert limits.counts(model.joint_names) == (('joint2', 20),)
            h.wait(lambda: diagnostics_value(h, 'effort limit exceeded joint2') == '20',
                   'the count in /diagnostics')
        h.wait(lambda: diagnostics_value(h, 'effort limits') == mode, 'the mode in /diagnostics')
    finally:
        h.close()
