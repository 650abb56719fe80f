# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Bad robot descriptions: every one raises URDFError (a ValueError) that names the culprit.

Also the loader's semantics that are easy to get silently wrong: untrusted XML (external
entities, entity expansion), massless links, fixed-joint lumping (against a merge by hand),
base_link subtrees, fixed-joint tip links and gravity in a tilted base. Units SI; wrenches
(m, f); T_a_b maps coordinates in {b} to {a}. What loads with a URDFWarning instead is in
test_urdf_fixups.py.
"""
import uuid

from invdyn_ros import RobotModel, URDFError
import numpy as np
import pytest

LIMIT = '<limit lower="-3" upper="3" effort="50" velocity="2"/>'
LINKS = {
    'base': '<link name="base"/>',
    'upper': """<link name="upper"><inertial><origin xyz="0.02 0.01 0.15" rpy="0.1 0.2 -0.3"/>
      <mass value="2.0"/><inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0015"
      izz="0.011"/></inertial></link>""",
    'fore': """<link name="fore"><inertial><origin xyz="0.12 0 0.01"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0003" iyy="0.012" iyz="0" izz="0.0115"/></inertial>
      </link>""",
    'hand': """<link name="hand"><inertial><origin xyz="0.03 -0.01 0.02" rpy="-0.4 0.1 0.7"/>
      <mass value="0.6"/><inertia ixx="0.0011" ixy="0.0001" ixz="0" iyy="0.0014" iyz="0.0002"
      izz="0.0009"/></inertial></link>""",
    'tool': """<link name="tool"><inertial><origin xyz="0.01 0.04 0.05" rpy="0.9 -0.3 0.2"/>
      <mass value="0.3"/><inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0004" iyz="0"
      izz="0.0005"/></inertial></link>""",
    'finger': """<link name="finger"><inertial><origin xyz="0 0 0.02"/><mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="2e-5"/></inertial></link>""",
}
JOINTS = {
    'shoulder': f"""<joint name="shoulder" type="revolute"><parent link="base"/>
      <child link="upper"/><origin xyz="0 0 0.3" rpy="0 0 0.2"/><axis xyz="0 0 1"/>{LIMIT}
      </joint>""",
    'elbow': f"""<joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
      <origin xyz="0 0.05 0.3" rpy="1.2 0 0"/><axis xyz="0 0.6 0.8"/>{LIMIT}</joint>""",
    'slide': f"""<joint name="slide" type="prismatic"><parent link="fore"/><child link="hand"/>
      <origin xyz="0.25 0 0" rpy="0 0.3 0"/><axis xyz="1 0 0"/>{LIMIT}</joint>""",
    'tool_joint': """<joint name="tool_joint" type="fixed"><parent link="hand"/>
      <child link="tool"/><origin xyz="0.1 0.02 -0.03" rpy="0.4 -0.5 0.6"/></joint>""",
    'finger_joint': f"""<joint name="finger_joint" type="prismatic"><parent link="hand"/>
      <child link="finger"/><origin xyz="0.05 0 0"/><axis xyz="0 1 0"/>{LIMIT}
      <mimic joint="slide" multiplier="0.5" offset="0.01"/></joint>""",
}
ARM_MASS = 2.0 + 1.2 + 0.6 + 0.3 + 0.1


def _robot(links=LINKS, joints=JOINTS, doctype='', name='arm') -> str:
    return (doctype + f'<robot name="{name}">' + ''.join(links.values())
            + ''.join(joints.values()) + '</robot>')


ARM = _robot()


def _edit(old: str, new: str, xml: str = ARM) -> str:
    assert xml.count(old) == 1, old
    return xml.replace(old, new)


def _states(model, seed=0, count=6):
    rng = np.random.default_rng(seed)
    n = model.nq
    return (rng.uniform(-1.0, 1.0, (count, n)) * 0.09, rng.normal(0, 1.5, (count, n)),
            rng.normal(0, 3.0, (count, n)))


def _same_dynamics(a: RobotModel, b: RobotModel, seed=0, **wrench):
    assert a.joint_names == b.joint_names
    q, v, acc = _states(a, seed)
    np.testing.assert_allclose(a.inverse_dynamics(q, v, acc, **wrench),
                               b.inverse_dynamics(q, v, acc, **wrench), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(a.gravity_torques(q), b.gravity_torques(q), rtol=1e-11,
                               atol=1e-12)


def _raises(xml: str, *culprits: str, **kwargs) -> URDFError:
    with pytest.raises(URDFError) as info:
        RobotModel.from_urdf_string(xml, **kwargs)
    assert isinstance(info.value, ValueError)
    for name in culprits:
        assert name in str(info.value), f'{name!r} not named in: {info.value}'
    return info.value


def test_the_template_loads():
    model = RobotModel.from_urdf_string(ARM)
    assert model.joint_names == ('shoulder', 'elbow', 'slide')
    assert model.total_mass == pytest.approx(ARM_MASS, rel=1e-14)


# ---------------------------------------------------------------- bad values
_MIMIC2 = f"""<joint name="finger2_joint" type="prismatic"><parent link="finger"/>
  <child link="finger2"/><axis xyz="0 1 0"/>{LIMIT}<mimic joint="finger_joint"/></joint>"""
BAD_EDITS = [  # (id, old, new, names that the message must contain)
    ('negative mass', '<mass value="1.2"/>', '<mass value="-1.2"/>', ['fore', 'negative']),
    ('negative inertia', 'ixx="0.002"', 'ixx="-0.002"', ['fore']),
    ('not PSD', 'ixy="0.001"', 'ixy="0.5"', ['upper']),
    ('nan mass', '<mass value="0.6"/>', '<mass value="nan"/>', ['hand']),
    ('inf mass', '<mass value="0.3"/>', '<mass value="inf"/>', ['tool']),
    ('nan inertia', 'iyz="0.0015"', 'iyz="NaN"', ['upper', 'iyz']),
    ('inf inertia', 'izz="0.0009"', 'izz="-inf"', ['hand', 'izz']),
    ('nan joint xyz', 'xyz="0 0.05 0.3"', 'xyz="0 nan 0.3"', ['elbow']),
    ('inf joint rpy', 'rpy="0 0 0.2"', 'rpy="0 0 inf"', ['shoulder']),
    ('nan fixed xyz', 'xyz="0.1 0.02 -0.03"', 'xyz="0.1 nan -0.03"', ['tool_joint']),
    ('nan axis', '<axis xyz="1 0 0"/>', '<axis xyz="nan 0 0"/>', ['slide']),
    ('inf axis', '<axis xyz="0 0.6 0.8"/>', '<axis xyz="0 inf 0.8"/>', ['elbow']),
    ('zero axis', '<axis xyz="0 0.6 0.8"/>', '<axis xyz="0 0 0"/>', ['elbow', 'zero']),
    ('nan inertial xyz', 'xyz="0.12 0 0.01"', 'xyz="0.12 0 nan"', ['fore']),
    ('inf inertial rpy', 'rpy="0.1 0.2 -0.3"', 'rpy="0.1 inf -0.3"', ['upper']),
    ('nan mimic multiplier', 'multiplier="0.5"', 'multiplier="nan"', ['finger_joint']),
    ('inf mimic offset', 'offset="0.01"', 'offset="inf"', ['finger_joint']),
    ('missing parent link', '<parent link="base"/>', '<parent link="ghost"/>',
     ['shoulder', 'ghost']),
    ('missing child link', '<child link="fore"/>', '<child link="nowhere"/>',
     ['elbow', 'nowhere']),
    ('unknown joint type', 'name="elbow" type="revolute"', 'name="elbow" type="hinge"',
     ['elbow', 'hinge']),
    ('planar joint', 'name="slide" type="prismatic"', 'name="slide" type="planar"',
     ['slide', 'planar']),
    ('floating joint', 'name="shoulder" type="revolute"', 'name="shoulder" type="floating"',
     ['shoulder', 'floating']),
    ('mimic of a fixed joint', '<mimic joint="slide"', '<mimic joint="tool_joint"',
     ['finger_joint', 'tool_joint']),
    ('mimic of itself', '<mimic joint="slide"', '<mimic joint="finger_joint"',
     ['finger_joint']),
    ('mimic cycle', '<mimic joint="slide" multiplier="0.5" offset="0.01"/></joint>',
     '<mimic joint="finger2_joint"/></joint><link name="finger2"/>' + _MIMIC2,
     ['finger_joint', 'finger2_joint', 'cycle']),
    ('inertial without mass', '<mass value="0.1"/>', '', ['finger', 'mass']),
    ('mass without value', '<mass value="0.1"/>', '<mass/>', ['finger', 'mass']),
    ('inertial without inertia', '<inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" '
     'izz="2e-5"/>', '', ['finger', 'inertia']),
    ('missing ixx', 'ixx="0.0007" ', '', ['tool', 'ixx']),  # yourdfpy would make it 1.0
    ('missing izz', 'izz="2e-5"', '', ['finger', 'izz']),
    ('link with two parents', '</robot>', '<joint name="extra" type="fixed"><parent link="base"/>'
     '<child link="fore"/></joint></robot>', ['fore', 'elbow', 'extra']),
    ('cycle through the root', '</robot>', '<joint name="loop" type="fixed"><parent link="tool"/>'
     '<child link="base"/></joint></robot>', ['loop', 'cycle']),
    ('detached cycle', '</robot>', '<link name="a"/><link name="b"/><joint name="ab" '
     'type="fixed"><parent link="a"/><child link="b"/></joint><joint name="ba" type="fixed">'
     '<parent link="b"/><child link="a"/></joint></robot>', ["'ab'", "'ba'", 'cycle']),
    ('several root links', '</robot>', '<link name="spare"/></robot>', ['base', 'spare']),
    ('duplicate link', '</robot>', '<link name="hand"/></robot>', ['hand', 'twice']),
    ('duplicate joint', '</robot>', '<link name="x"/><joint name="elbow" type="fixed">'
     '<parent link="tool"/><child link="x"/></joint></robot>', ['elbow', 'twice']),
    ('link without name', '</robot>', '<link/></robot>', ['link', 'name']),
]


@pytest.mark.parametrize('old, new, culprits', [c[1:] for c in BAD_EDITS],
                         ids=[c[0] for c in BAD_EDITS])
def test_bad_urdf_names_the_culprit(old, new, culprits):
    _raises(_edit(old, new), *culprits)


@pytest.mark.parametrize('xml, words', [
    ('', ['empty']), (' \n\t ', ['empty']),
    ('<robot name="r"><link name="a"></robot>', ['well-formed']),
    ('<robot name="r"><link name="a"/>', ['well-formed']),
    ('just text', ['well-formed']),
    ('<sdf version="1.6"><model name="m"/></sdf>', ['sdf', 'robot']),
])
def test_not_a_robot_document(xml, words):
    _raises(xml, *words)


def test_no_movable_joint():
    fixed = ARM
    for joint in ('shoulder', 'elbow', 'slide', 'finger_joint'):
        fixed = fixed.replace(f'name="{joint}" type="revolute"', f'name="{joint}" type="fixed"')
        fixed = fixed.replace(f'name="{joint}" type="prismatic"', f'name="{joint}" type="fixed"')
    _raises(fixed.replace('<mimic joint="slide" multiplier="0.5" offset="0.01"/>', ''),
            'arm', 'base', 'movable')
    _raises(ARM, 'tool', 'movable', base_link='tool')


def test_unknown_base_and_tip_links():
    _raises(ARM, 'nope', base_link='nope')
    _raises(ARM, 'nope', tip_link='nope')
    # A link above the chosen base is not modelled, so it cannot be the tip.
    _raises(ARM, 'base', tip_link='base', base_link='fore')


def test_urdf_file(tmp_path):
    missing = tmp_path / 'no_such_dir' / 'robot.urdf'
    with pytest.raises(URDFError) as info:
        RobotModel.from_urdf_file(missing)
    assert isinstance(info.value, ValueError) and str(missing) in str(info.value)
    path = tmp_path / 'arm.urdf'
    path.write_text(ARM)
    _same_dynamics(RobotModel.from_urdf_file(path), RobotModel.from_urdf_string(ARM))
    _same_dynamics(RobotModel.from_urdf_file(str(path)), RobotModel.from_urdf_string(ARM))


# ---------------------------------------------------------------- untrusted XML
def _secret(tmp_path):
    marker = f'SECRET-{uuid.uuid4().hex}'
    path = tmp_path / 'secret.txt'
    path.write_text(marker)
    return path, marker


@pytest.mark.parametrize('exists', [True, False])
def test_external_entity_is_never_read(tmp_path, exists):
    path, marker = _secret(tmp_path)
    if not exists:
        path = tmp_path / 'does_not_exist.txt'
    doctype = f'<!DOCTYPE robot [<!ENTITY x SYSTEM "file://{path.resolve()}">]>'
    xml = _edit('<link name="tool">', '<link name="tool&x;">', doctype + ARM)
    err = _raises(xml.replace('<child link="tool"/>', '<child link="tool&x;"/>'), "'x'")
    assert marker not in str(err)
    for word in ('No such file', 'Errno', 'cannot read', 'does_not_exist'):
        assert word not in str(err)


def test_external_parameter_entity_is_refused(tmp_path):
    path, marker = _secret(tmp_path)
    err = _raises(f'<!DOCTYPE robot [<!ENTITY % p SYSTEM "file://{path}"> %p;]>' + ARM, "'p'")
    assert marker not in str(err)


def test_entity_of_an_unread_external_dtd_does_not_vanish(tmp_path):
    """
    An entity declared only in an external DTD (never read) cannot be expanded.

    Dropping the reference silently would change names and numbers: ``name="arm&x;"`` would
    load as 'arm', ``value="1&x;5"`` as 15. It must be an error, like an undefined entity in text.
    """
    path, marker = _secret(tmp_path)
    (tmp_path / 'robot.dtd').write_text(f'<!ENTITY x "{marker}">')
    doctype = f'<!DOCTYPE robot SYSTEM "file://{tmp_path / "robot.dtd"}">'
    # Neither loading 'arm' (the reference dropped) nor the marker (the DTD read) is allowed.
    err = _raises(_robot(doctype=doctype, name='arm&x;'), 'robot.dtd')
    assert marker not in str(err)


def test_billion_laughs_fails_fast():
    decl = '<!ENTITY lol0 "lol">' + ''.join(
        f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10))
    xml = _robot(doctype=f'<!DOCTYPE robot [{decl}]>', name='&lol9;')
    # Refused at its declarations, before anything is expanded (10⁹ characters would take GBs).
    _raises(xml, 'expands to more than')


def test_many_references_to_a_large_entity_fail_fast():
    doctype = '<!DOCTYPE robot [<!ENTITY a "' + 'x' * 60000 + '">]>'
    for xml in (_robot(doctype=doctype, name='&a;' * 20000),
                _edit('<link name="base"/>', '<link name="base"><x>' + '&a;' * 2000
                      + '</x></link>', doctype + ARM)):
        # Refused when the DTD ends, before the 1.2e9 / 1.2e8 characters are expanded.
        _raises(xml, 'expand to more than')


def test_harmless_internal_entity_loads():
    doctype = '<!DOCTYPE robot [<!ENTITY len "0.25"> <!ENTITY who "arm">]>'
    xml = _edit('<origin xyz="0.25 0 0" rpy="0 0.3 0"/>',
                '<origin xyz="&len; 0 0" rpy="0 0.3 0"/>', _robot(doctype=doctype, name='&who;'))
    model = RobotModel.from_urdf_string(xml)
    assert model.robot_name == 'arm'
    _same_dynamics(model, RobotModel.from_urdf_string(ARM))


def test_declared_encoding_of_a_text_string():
    """A str is already decoded: its XML declaration must not re-decode (mangle) the names."""
    xml = ('<?xml version="1.0" encoding="ISO-8859-1"?>'
           + ARM.replace('"elbow"', '"coude_\u00e9"'))
    model = RobotModel.from_urdf_string(xml)
    assert model.joint_names == ('shoulder', 'coude_\u00e9', 'slide')
    _same_dynamics(model, RobotModel.from_urdf_string(ARM.replace('"elbow"', '"coude_\u00e9"')))


# ---------------------------------------------------------------- massless links
def test_link_without_inertial_is_massless():
    sensor = '<link name="sensor"/><joint name="sensor_joint" type="fixed">' \
             '<parent link="fore"/><child link="sensor"/><origin xyz="0.3 0 0"/></joint>'
    with_sensor = RobotModel.from_urdf_string(_edit('</robot>', sensor + '</robot>'))
    assert with_sensor.total_mass == pytest.approx(ARM_MASS, rel=1e-14)
    assert 'sensor' in with_sensor.link_names
    _same_dynamics(with_sensor, RobotModel.from_urdf_string(ARM))
    # A massless link moved by a joint: the same as an explicit zero inertial.
    no_inertial = dict(LINKS, upper='<link name="upper"/>')
    zero = dict(LINKS, upper='<link name="upper"><inertial><mass value="0"/><inertia ixx="0" '
                'ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>')
    massless = RobotModel.from_urdf_string(_robot(links=no_inertial))
    assert massless.total_mass == pytest.approx(ARM_MASS - 2.0, rel=1e-14)
    _same_dynamics(massless, RobotModel.from_urdf_string(_robot(links=zero)))


# ---------------------------------------------------------------- fixed joints and frames
def _rpy(r, p, y):
    """Return Rz(y) Ry(p) Rx(r), written out (URDF fixed-axis roll-pitch-yaw)."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _sym(ixx, ixy, ixz, iyy, iyz, izz):
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def test_fixed_joint_is_lumped_into_its_parent():
    """The tool's inertia merged into the hand by hand gives the same dynamics."""
    m_h, c_h = 0.6, np.array([0.03, -0.01, 0.02])
    I_h = _rpy(-0.4, 0.1, 0.7) @ _sym(0.0011, 0.0001, 0, 0.0014, 0.0002, 0.0009) \
        @ _rpy(-0.4, 0.1, 0.7).T
    R_ht, p_ht = _rpy(0.4, -0.5, 0.6), np.array([0.1, 0.02, -0.03])  # tool_joint origin
    R_tool = R_ht @ _rpy(0.9, -0.3, 0.2)
    m_t, c_t = 0.3, p_ht + R_ht @ np.array([0.01, 0.04, 0.05])
    I_t = R_tool @ np.diag([0.0007, 0.0004, 0.0005]) @ R_tool.T
    m = m_h + m_t
    com = (m_h * c_h + m_t * c_t) / m
    merged = np.zeros((3, 3))
    for mi, ci, Ii in ((m_h, c_h, I_h), (m_t, c_t, I_t)):
        d = ci - com
        merged += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))  # Steiner to the common CoM
    values = dict(zip(('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz'), merged[np.triu_indices(3)]))
    xyz = ' '.join(repr(float(x)) for x in com)
    hand = (f'<link name="hand"><inertial><origin xyz="{xyz}"/><mass value="{m!r}"/><inertia '
            + ' '.join(f'{k}="{float(x)!r}"' for k, x in values.items()) + '/></inertial></link>')
    links = dict(LINKS, hand=hand, tool='<link name="tool"/>')
    lumped = RobotModel.from_urdf_string(ARM, gravity=(0.3, -1.2, -9.81))
    by_hand = RobotModel.from_urdf_string(_robot(links=links), gravity=(0.3, -1.2, -9.81))
    assert lumped.total_mass == pytest.approx(by_hand.total_mass, rel=1e-14)
    _same_dynamics(lumped, by_hand, seed=1)


def test_base_link_models_only_the_subtree():
    sub = dict(LINKS)
    del sub['base']
    joints = dict(JOINTS)
    del joints['shoulder']
    gravity = (1.0, 2.0, -9.0)
    inner = RobotModel.from_urdf_string(ARM, base_link='upper', gravity=gravity)
    assert inner.joint_names == ('elbow', 'slide')
    assert 'base' not in inner.link_names and inner.base_link == 'upper'
    assert inner.total_mass == pytest.approx(ARM_MASS - 2.0, rel=1e-14)
    _same_dynamics(inner, RobotModel.from_urdf_string(_robot(sub, joints), gravity=gravity))
    tipped = RobotModel.from_urdf_string(ARM, base_link='upper', tip_link='tool')
    alone = RobotModel.from_urdf_string(_robot(sub, joints), tip_link='tool')
    _same_dynamics(tipped, alone, tip_wrench=[0.1, -0.2, 0.3, 4.0, -5.0, 6.0])


def test_tip_link_on_a_fixed_joint():
    """A wrench at the fixed 'tool' equals, moved to 'hand' by hand: (R m + p × R f, R f)."""
    R, p = _rpy(0.4, -0.5, 0.6), np.array([0.1, 0.02, -0.03])  # T_hand_tool
    at_tool = RobotModel.from_urdf_string(ARM, tip_link='tool')
    at_hand = RobotModel.from_urdf_string(ARM, tip_link='hand')
    rng = np.random.default_rng(5)
    q, v, a = _states(at_tool, 6)
    for qk, vk, ak in zip(q, v, a):
        m, f = rng.normal(0, 2.0, 3), rng.normal(0, 20.0, 3)
        moved = np.concatenate([R @ m + np.cross(p, R @ f), R @ f])
        np.testing.assert_allclose(at_tool.inverse_dynamics(qk, vk, ak, np.concatenate([m, f])),
                                   at_hand.inverse_dynamics(qk, vk, ak, moved), rtol=1e-11,
                                   atol=1e-11)
    on_base = RobotModel.from_urdf_string(ARM, tip_link='base')
    np.testing.assert_allclose(on_base.inverse_dynamics(q, v, a, tip_wrench=np.ones(6)),
                               on_base.inverse_dynamics(q, v, a), rtol=0, atol=0)


def test_joint_axes_need_not_be_unit_vectors():
    """An axis is a direction: (0, 1.2, 1.6) is (0, 0.6, 0.8), for revolute and prismatic."""
    scaled = _edit('<axis xyz="0 0.6 0.8"/>', '<axis xyz="0 1.2 1.6"/>')     # elbow
    scaled = _edit('<axis xyz="1 0 0"/>', '<axis xyz="0.25 0 0"/>', scaled)  # slide
    _same_dynamics(RobotModel.from_urdf_string(scaled, tip_link='tool'),
                   RobotModel.from_urdf_string(ARM, tip_link='tool'),
                   tip_wrench=[0.1, -0.2, 0.3, 4.0, -5.0, 6.0])


def test_ceiling_mount_negates_gravity_torques():
    floor = RobotModel.from_urdf_string(ARM)
    ceiling = RobotModel.from_urdf_string(ARM, gravity=(0.0, 0.0, 9.81))
    q, v, a = _states(floor, 7)
    g = floor.gravity_torques(q)
    assert np.abs(g).max() > 1.0
    np.testing.assert_allclose(ceiling.gravity_torques(q), -g, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ceiling.inverse_dynamics(q, v, a),
                               floor.inverse_dynamics(q, v, a) - 2 * g, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('rpy', [(np.pi, 0.0, 0.0), (np.pi / 2, 0.0, 0.0), (0.3, -0.7, 1.1)])
def test_base_rotated_by_a_fixed_joint_above_it(rpy):
    """World gravity g_w; in the base frame it is R_world_baseᵀ g_w."""
    mount = ('<link name="world"/><joint name="mount" type="fixed"><parent link="world"/>'
             '<child link="base"/><origin xyz="0.5 -0.2 2.0" rpy="{} {} {}"/></joint>'
             .format(*map(repr, rpy)))
    mounted = _edit('</robot>', mount + '</robot>')
    g_w = np.array([0.0, 0.0, -9.81])
    g_base = _rpy(*rpy).T @ g_w
    from_world = RobotModel.from_urdf_string(mounted, gravity=g_w, tip_link='tool')
    from_base = RobotModel.from_urdf_string(mounted, base_link='base', gravity=g_base,
                                            tip_link='tool')
    plain = RobotModel.from_urdf_string(ARM, gravity=g_base, tip_link='tool')
    assert from_world.base_link == 'world'
    wrench = {'tip_wrench': [0.5, 0.0, -0.5, 3.0, 2.0, 1.0]}
    _same_dynamics(from_world, from_base, seed=8, **wrench)
    _same_dynamics(from_world, plain, seed=9, **wrench)
    if rpy[0] == np.pi:  # upside down: the ceiling mount
        q = _states(plain, 10)[0]
        np.testing.assert_allclose(from_world.gravity_torques(q),
                                   -RobotModel.from_urdf_string(ARM).gravity_torques(q),
                                   rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- malformed edge cases
def test_digit_separators_are_not_numbers():
    _raises(_edit('<mass value="2.0"/>', '<mass value="2_0"/>', ARM), 'mass')


@pytest.mark.parametrize('mimic, field', [
    ('<mimic joint="elbow" multiplier="nan"/>', 'multiplier'),
    ('<mimic joint="elbow" offset="1e9"/>', 'offset'),
])
def test_ignored_mimic_of_a_fixed_joint_still_holds_no_bad_number(mimic, field):
    # The tag is ignored (test_urdf_fixups), but a NaN or absurd number is refused anywhere.
    fixed = ('<link name="cap"/><joint name="cap_joint" type="fixed"><parent link="fore"/>'
             f'<child link="cap"/>{mimic}</joint></robot>')
    _raises(_edit('</robot>', fixed, ARM), 'cap_joint', field)


def test_links_above_base_link_are_checked_too():
    bad = _edit('<mass value="2.0"/>', '<mass value="-2.0"/>', ARM)
    _raises(bad, 'upper', 'negative', base_link='fore')


def test_base_link_on_a_cycle_is_refused_not_looped():
    cycle = ('<robot name="c"><link name="world"/><link name="a"/><link name="b"/>'
             '<joint name="ab" type="revolute"><parent link="a"/><child link="b"/>'
             f'<axis xyz="0 0 1"/>{LIMIT}</joint><joint name="ba" type="revolute">'
             f'<parent link="b"/><child link="a"/><axis xyz="0 0 1"/>{LIMIT}</joint></robot>')
    _raises(cycle, 'cycle', base_link='a')


def test_attlist_and_element_declarations_are_refused():
    for decl in ('<!ATTLIST x y CDATA "aaaaaaaaaa">', '<!ELEMENT robot ANY>'):
        _raises(_robot(doctype=f'<!DOCTYPE robot [{decl}]>'), 'declaration')


def test_deep_nesting_is_refused():
    deep = '<gazebo>' + '<a>' * 200 + '</a>' * 200 + '</gazebo></robot>'
    _raises(_edit('</robot>', deep, ARM), 'nest deeper')


def test_robot_without_links_or_name():
    _raises('<robot name="x"/>', "'x'", '<link>')
    _raises(ARM.replace('<robot name="arm"', '<robot', 1), 'name')


def test_non_ascii_entity_names_are_bounded_too():
    decl = '<!ENTITY \u00e90 "lol">' + ''.join(
        f'<!ENTITY \u00e9{i} "{f"&{chr(233)}{i - 1};" * 10}">'
        for i in range(1, 10))
    _raises(_robot(doctype=f'<!DOCTYPE robot [{decl}]>', name='&\u00e99;'), 'expands to more')


def test_absurd_magnitudes_name_the_element():
    _raises(_edit('<mass value="2.0"/>', '<mass value="1e300"/>', ARM), 'upper', 'out of range')


def test_latin1_file_is_decoded_by_its_declaration(tmp_path):
    text = ('<?xml version="1.0" encoding="ISO-8859-1"?>'
            + ARM.replace('"elbow"', '"coude_\u00e9"'))
    path = tmp_path / 'latin1.urdf'
    path.write_bytes(text.encode('latin-1'))
    assert RobotModel.from_urdf_file(path).joint_names[1] == 'coude_\u00e9'
    assert RobotModel.from_urdf_string(text.encode('latin-1')).joint_names[1] == 'coude_\u00e9'
