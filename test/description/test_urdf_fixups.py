# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Real-world URDF faults the loader accepts, and how: one test per row of doc/urdfs.md's table.

Each test writes a small URDF with one fault taken from a vendor's file (iCub, TIAGo, TALOS, a hand
with a typo, a humanoid's body, a quadrotor) and checks the exact warning (URDFWarning, kept in
``model.warnings``) or error, and the dynamics against a description written without the fault.
Inertias [kg m^2] about the CoM; the references are closed forms, not our output.
"""
import warnings

from invdyn_ros import InvdynWarning, ModelParameters, RobotModel, URDFError, URDFWarning
import numpy as np
import pytest

LIMIT = '<limit lower="-2" upper="2" effort="10" velocity="3"/>'
ARM_I = 'ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.018" iyz="0.0015" izz="0.011"'


def _inertia_attrs(inertia: np.ndarray) -> str:
    keys = (('ixx', 0, 0), ('ixy', 0, 1), ('ixz', 0, 2), ('iyy', 1, 1), ('iyz', 1, 2),
            ('izz', 2, 2))
    return ' '.join(f'{k}="{float(inertia[r, c])!r}"' for k, r, c in keys)


def _robot(link2: str = f'<inertia {ARM_I}/>', mass2: str = '0.8', extra: str = '') -> str:
    """Two revolute joints; link 'body' (the second) carries the inertia under test at its CoM."""
    return (
        '<robot name="r"><link name="base_link"/>'
        '<link name="upper"><inertial><origin xyz="0.02 0.01 0.1" rpy="0.1 0.2 0.3"/>'
        f'<mass value="1.5"/><inertia {ARM_I}/></inertial></link>'
        f'<link name="body"><inertial><mass value="{mass2}"/>{link2}</inertial></link>'
        '<joint name="shoulder" type="revolute"><parent link="base_link"/><child link="upper"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{LIMIT}</joint>'
        '<joint name="elbow" type="revolute"><parent link="upper"/><child link="body"/>'
        f'<origin xyz="0.05 0 0.3" rpy="0.4 0 0"/><axis xyz="0 1 0"/>{LIMIT}</joint>'
        f'{extra}</robot>')


def _silent(xml: str, **kwargs) -> RobotModel:
    """Load and assert that no warning at all is issued."""
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        model = RobotModel.from_urdf_string(xml, **kwargs)
    assert model.warnings == ()
    return model


def _warned(xml: str, expected, **kwargs) -> RobotModel:
    """Load and assert exactly the ``expected`` URDFWarnings, in order, also in model.warnings."""
    with pytest.warns(URDFWarning) as record:
        model = RobotModel.from_urdf_string(xml, **kwargs)
    assert [str(w.message) for w in record] == list(expected)
    assert model.warnings == tuple(expected)
    # stacklevel: the warning points at the caller of from_urdf_string (this file).
    assert all(w.filename == __file__ for w in record)
    return model


def _same_dynamics(a: RobotModel, b: RobotModel) -> None:
    assert a.joint_names == b.joint_names
    rng = np.random.default_rng(5)
    q, v, acc = (rng.uniform(-1, 1, (5, a.nq)) for _ in range(3))
    np.testing.assert_allclose(a.inverse_dynamics(q, v, acc), b.inverse_dynamics(q, v, acc),
                               rtol=1e-12, atol=1e-13)


def _body_inertia(model: RobotModel) -> np.ndarray:
    """Rotational inertia of body 'elbow' about its origin (= the CoM of link 'body' here)."""
    return model.bodies.G[1][:3, :3]


# ---------------------------------------------------------------- 1. rounding is not an error
@pytest.mark.parametrize('inertia', [
    # iCub's l_ankle_2: zero written as float noise, eigenvalues +-1.36e-20.
    'ixx="0" ixy="0" ixz="1.35525e-20" iyy="0" iyz="0" izz="0"',
    # iCub's r_hip_2: negative diagonal noise, largest principal moment 0.
    'ixx="-5.42101e-20" ixy="0" ixz="0" iyy="-5.42101e-20" iyz="0" izz="0"',
    # TIAGo's 1 mg antenna placeholder: smallest eigenvalue -3.53e-8.
    'ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" '
    'iyz="0.00000000774" izz="0.00000003849"',
    # A thin rod whose zero moment was rounded to -0.9e-3 of the largest (within 1e-3).
    'ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="-0.000045"',
], ids=['icub-ankle', 'icub-hip', 'tiago-antenna', 'rounded-rod'])
def test_rounding_level_psd_violation_is_accepted_as_is(inertia):
    mass = '0.000001' if '0.00000002371' in inertia else '0.5'
    model = _silent(_robot(f'<inertia {inertia}/>', mass))
    values = dict(kv.split('=') for kv in inertia.split())
    i = {k: float(v.strip('"')) for k, v in values.items()}
    written = np.array([[i['ixx'], i['ixy'], i['ixz']], [i['ixy'], i['iyy'], i['iyz']],
                        [i['ixz'], i['iyz'], i['izz']]])
    np.testing.assert_array_equal(_body_inertia(model), written)  # as is: not projected


def test_psd_tolerance_is_relative_to_the_largest_moment_with_a_floor():
    # 1e-3 of the largest principal moment 0.05 is 5e-5: -4.9e-5 passes, -5.1e-5 does not.
    _silent(_robot('<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="-4.9e-05"/>'))
    with pytest.raises(URDFError) as info:
        RobotModel.from_urdf_string(
            _robot('<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="-5.1e-05"/>'))
    assert str(info.value) == ("link 'body': <inertia> is not positive semi-definite "
                               '(smallest eigenvalue -5.1e-05)')
    # Below 1e-7 kg m^2 nothing is refused, whatever the largest moment.
    _silent(_robot('<inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="-9.9e-08"/>'))
    with pytest.raises(URDFError, match=r'smallest eigenvalue -1\.01e-07'):
        RobotModel.from_urdf_string(
            _robot('<inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="-1.01e-07"/>'))


# ---------------------------------------------------------------- 2. <mimic> on a fixed joint
def test_mimic_on_a_fixed_joint_is_ignored_with_a_warning():
    # TALOS's gripper: a fixed joint that carries <mimic>.
    cap = ('<link name="cap"><inertial><origin xyz="0 0 0.02"/><mass value="0.1"/>'
           '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="2e-4"/></inertial></link>'
           '<joint name="cap_joint" type="fixed"><parent link="body"/><child link="cap"/>'
           '<origin xyz="0.1 0 0"/>{}</joint>')
    model = _warned(_robot(extra=cap.format('<mimic joint="elbow" multiplier="-1"/>')),
                    ["joint 'cap_joint': <mimic> on a fixed joint is ignored"])
    assert model.joint_names == ('shoulder', 'elbow')
    _same_dynamics(model, _silent(_robot(extra=cap.format(''))))


# ---------------------------------------------------------------- 3. <mimic> of a missing joint
def test_mimic_of_a_missing_joint_makes_the_joint_independent():
    # A hand URDF's typo: 'index_q1' for 'Left_index_q1'.
    finger = ('<link name="finger"><inertial><origin xyz="0 0.01 0.02"/><mass value="0.05"/>'
              '<inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="1e-5"/></inertial>'
              '</link><joint name="Left_index_q2" type="revolute"><parent link="body"/>'
              f'<child link="finger"/><origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>{LIMIT}{{}}'
              '</joint>')
    model = _warned(
        _robot(extra=finger.format('<mimic joint="index_q1" multiplier="1" offset="0"/>')),
        ["joint 'Left_index_q2': <mimic> names joint 'index_q1', which does not exist; "
         "'Left_index_q2' is an independent (actuated) joint"])
    assert model.joint_names == ('shoulder', 'elbow', 'Left_index_q2')
    _same_dynamics(model, _silent(_robot(extra=finger.format(''))))


# ---------------------------------------------------------------- 4. an impossible inertia
# A humanoid's body: principal moments (0.1, 0.08, -0.02) about axes rotated by R (closed form).
_R = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])
_BAD = _R @ np.diag([0.1, 0.08, -0.02]) @ _R.T
_FIXED = _R @ np.diag([0.1, 0.08, 0.0]) @ _R.T


def test_impossible_inertia_is_an_error_by_default():
    with pytest.raises(URDFError) as info:
        RobotModel.from_urdf_string(_robot(f'<inertia {_inertia_attrs(_BAD)}/>'))
    assert str(info.value) == ("link 'body': <inertia> is not positive semi-definite "
                               '(smallest eigenvalue -0.02)')
    with pytest.raises(URDFError, match="link 'body'"):
        RobotModel.from_urdf_string(_robot(f'<inertia {_inertia_attrs(_BAD)}/>'),
                                    strict_inertia=True)


def test_impossible_inertia_is_projected_when_not_strict(tmp_path):
    xml = _robot(f'<inertia {_inertia_attrs(_BAD)}/>')
    expected = ["link 'body': <inertia> is not positive semi-definite (smallest eigenvalue "
                '-0.02): replaced by the nearest valid inertia (negative principal moments set '
                'to zero), a change of 0.02 kg m^2 (20 % of its largest principal moment)']
    model = _warned(xml, expected, strict_inertia=False)
    np.testing.assert_allclose(_body_inertia(model), _FIXED, rtol=0, atol=1e-15)
    _same_dynamics(model, _silent(_robot(f'<inertia {_inertia_attrs(_FIXED)}/>')))
    path = tmp_path / 'r.urdf'
    path.write_text(xml)
    with pytest.warns(URDFWarning) as record:
        assert RobotModel.from_urdf_file(path, strict_inertia=False).warnings == tuple(expected)
    assert [w.filename for w in record] == [__file__]
    with pytest.raises(URDFError, match="link 'body'"):
        RobotModel.from_urdf_file(path)


def test_all_negative_inertia_becomes_a_point_mass_when_not_strict():
    model = _warned(_robot('<inertia ixx="-0.01" ixy="0" ixz="0" iyy="-0.01" iyz="0" '
                           'izz="-0.01"/>'),
                    ["link 'body': <inertia> is not positive semi-definite (smallest eigenvalue "
                     '-0.01): replaced by the nearest valid inertia (negative principal moments '
                     'set to zero), a change of 0.0173 kg m^2 (it is now zero)'],
                    strict_inertia=False)
    np.testing.assert_array_equal(_body_inertia(model), np.zeros((3, 3)))


def test_not_strict_still_refuses_what_no_body_can_have():
    for bad, words in [('<mass value="-1"/>', 'negative'), ('<mass value="nan"/>', 'mass'),
                       ('<mass value="1e9"/>', 'out of range')]:
        xml = _robot().replace('<mass value="0.8"/>', bad)
        with pytest.raises(URDFError, match=words):
            RobotModel.from_urdf_string(xml, strict_inertia=False)


# ---------------------------------------------------------------- 5. no movable joint
def test_no_movable_joint_is_still_refused():
    quad = ('<robot name="quadrotor"><link name="base_link"><inertial><mass value="1.4"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial>'
            '</link><link name="camera"/><joint name="camera_joint" type="fixed">'
            '<parent link="base_link"/><child link="camera"/></joint></robot>')
    for strict in (True, False):
        with pytest.raises(URDFError) as info:
            RobotModel.from_urdf_string(quad, strict_inertia=strict)
        assert str(info.value) == ("robot 'quadrotor': no movable joint below base link "
                                   "'base_link'")


# ---------------------------------------------------------------- the warnings themselves
def test_warnings_are_the_packages_own_and_stay_with_the_model():
    assert issubclass(URDFWarning, InvdynWarning) and issubclass(InvdynWarning, UserWarning)
    xml = _robot(f'<inertia {_inertia_attrs(_BAD)}/>', extra=(
        '<link name="cap"/><joint name="cap_joint" type="fixed"><parent link="body"/>'
        '<child link="cap"/><mimic joint="elbow"/></joint>'))
    with warnings.catch_warnings():
        warnings.simplefilter('error', InvdynWarning)  # a user who wants clean files only
        with pytest.raises(URDFWarning, match="joint 'cap_joint'"):
            RobotModel.from_urdf_string(xml, strict_inertia=False)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', URDFWarning)
        model = RobotModel.from_urdf_string(xml, tip_link='cap', strict_inertia=False)
    # Mimic fix-ups first (they come before yourdfpy reads the file), then the inertias.
    assert [w.split(':')[0] for w in model.warnings] == ["joint 'cap_joint'", "link 'body'"]
    assert model.with_payload(0.5, (0, 0, 0.1), (1e-3, 0, 0, 1e-3, 0, 1e-3)).warnings \
        == model.warnings
    friction = ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'r',
                                          'joints': {'elbow': {'friction': {'viscous': 0.1}}}})
    assert model.with_parameters(friction).warnings == model.warnings
    # A model built without fix-ups issues nothing and keeps nothing.
    _silent(_robot())
