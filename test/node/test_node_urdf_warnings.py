# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node with a vendor's URDF that loads only after fix-ups: strict_inertia and warnings."""
import warnings

from invdyn_ros import RobotModel, URDFWarning
from invdyn_ros.node.node import InverseDynamicsNode, StartupError
from node_harness import ARM, Harness, NAMES, overrides, Q
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType

# arm7 with link5's principal moments made impossible and a <mimic> on the fixed flange joint.
LINK5 = ('ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" '
         'izz="0.008627"')
VENDOR = ARM.replace(LINK5, 'ixx="0.035549" ixy="0" ixz="0" iyy="0.029474" iyz="0" '
                     'izz="-0.008627"').replace(
    '<joint name="flange_joint" type="fixed">',
    '<joint name="flange_joint" type="fixed"><mimic joint="joint7"/>')
V = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6]


def _reference() -> RobotModel:
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', URDFWarning)
        return RobotModel.from_urdf_string(VENDOR, strict_inertia=False)


def test_strict_inertia_default_refuses_the_start(module_context):
    assert VENDOR != ARM and VENDOR.count('<mimic') == 1
    with pytest.raises(StartupError, match="link 'link5': <inertia> is not positive "
                       'semi-definite'):
        InverseDynamicsNode(context=module_context,
                            parameter_overrides=overrides(robot_description=VENDOR))


def test_not_strict_loads_logs_and_reports_the_fixups(module_context, capfd):
    reference = _reference()
    assert len(reference.warnings) == 2
    with pytest.warns(URDFWarning):
        h = Harness(module_context, overrides(robot_description=VENDOR, strict_inertia=False))
    try:
        assert h.node.config.model.warnings == reference.warnings
        np.testing.assert_allclose(h.torques(NAMES, Q, V),
                                   reference.inverse_dynamics(np.array(Q), np.array(V),
                                                              np.zeros(7)), atol=1e-12)

        def listed():
            for diag in h.diagnostics:
                for status in diag.status:
                    values = {kv.key: kv.value for kv in status.values}
                    if values.get('model warnings') == '2':
                        return values
            return None
        h.wait(lambda: listed() is not None, 'diagnostics listing the model warnings',
               timeout=4.0)
        values = listed()
        assert [values['model warning 1'], values['model warning 2']] == list(reference.warnings)
        # A parameter change rebuilds the configuration, not the description: no new log lines.
        assert h.set_params(acceleration_timeout=0.2)[0].successful
        assert h.node.config.settings.acceleration_timeout == 0.2
    finally:
        h.close()
    err = capfd.readouterr().err
    for text in reference.warnings:
        assert err.count(text) == 1, err


def test_strict_inertia_is_a_read_only_bool(module_context):
    h = Harness(module_context, overrides(robot_description=ARM))
    try:
        desc = h.node.describe_parameter('strict_inertia')
        assert desc.type == ParameterType.PARAMETER_BOOL and desc.read_only
        assert h.node.get_parameter('strict_inertia').value is True
        assert h.node.config.model.warnings == ()
    finally:
        h.close()
