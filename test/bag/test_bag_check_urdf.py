# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check on a vendor's URDF that loads only after fix-ups: --no-strict-inertia, warnings."""
import json
import warnings

from bagfactory import excitation, make_bag, URDF_DIR
from invdyn_ros import RobotModel, URDFWarning
from invdyn_ros.cli.check import main
import pytest

ARM = (URDF_DIR / 'arm7.urdf').read_text()
# arm7 with link5's principal moments made impossible and a <mimic> on the fixed flange joint.
LINK5 = ('ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" '
         'izz="0.008627"')
VENDOR = ARM.replace(LINK5, 'ixx="0.035549" ixy="0" ixz="0" iyy="0.029474" iyz="0" '
                     'izz="-0.008627"').replace(
    '<joint name="flange_joint" type="fixed">',
    '<joint name="flange_joint" type="fixed"><mimic joint="joint7"/>')
# What the fix-ups make of it (the negative moment to zero, the mimic tag dropped): the URDF the
# reference torques are computed from, by Pinocchio.
FIXED = ARM.replace(LINK5, 'ixx="0.035549" ixy="0" ixz="0" iyy="0.029474" iyz="0" izz="0"')


@pytest.fixture(scope='module')
def vendor():
    """Return the model of VENDOR with its inertia replaced (strict_inertia=False)."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', URDFWarning)
        return RobotModel.from_urdf_string(VENDOR, strict_inertia=False)


@pytest.fixture(scope='module')
def bag(tmp_path_factory, vendor):
    """Return a bag recorded with VENDOR as its robot description, efforts from FIXED."""
    traj = excitation(7, duration=1.0, rate=200.0, amplitude=0.3)
    return make_bag(tmp_path_factory.mktemp('vendor') / 'bag', vendor, traj, xml=VENDOR,
                    urdf=FIXED)


def test_default_refuses_the_impossible_inertia(bag, capsys):
    assert main([str(bag), '--json']) == 2
    err = capsys.readouterr().err
    assert "link 'link5': <inertia> is not positive semi-definite" in err


def test_no_strict_inertia_reports_the_warnings(bag, vendor, capsys):
    assert len(vendor.warnings) == 2
    assert main([str(bag), '--json', '--no-strict-inertia']) == 0
    out = capsys.readouterr()
    report = json.loads(out.out)
    assert report['warnings'] == list(vendor.warnings)
    assert max(report['max_abs_error']) < 1e-9
    assert 'URDFWarning' not in out.err  # told once, in the report, not also by Python
    assert main([str(bag), '--no-strict-inertia']) == 0
    table = capsys.readouterr().out
    for text in vendor.warnings:
        assert f'  warning: {text}\n' in table


def test_clean_urdf_has_no_warnings(tmp_path, capsys):
    arm = RobotModel.from_urdf_string(ARM)
    path = make_bag(tmp_path / 'arm', arm, excitation(7, duration=0.5, rate=200.0), xml=ARM)
    assert main([str(path), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['warnings'] == []
