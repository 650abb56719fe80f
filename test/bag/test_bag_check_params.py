# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check --model-params, --use-urdf-dynamics and --start/--end on bags made in tmp_path.

The efforts in the bags come from an independent oracle: Pinocchio's rnea with model.armature,
plus the friction formula τ_f = c tanh(v/s) + b v + o written out here with numpy.
"""
import json
import re

from bagfactory import excitation, make_bag, URDF_DIR, wrenches
from ident_bags import make_identification_bag, true_robot
from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.bag.check import check, CheckOptions, Summary
from invdyn_ros.cli.check import main
from invdyn_ros.cli.identify import main as identify_main
import numpy as np
from pin_oracle import PinOracle
import pinocchio as pin
import pytest
from test_bag_stream import rough_bag

ARM = (URDF_DIR / 'arm7.urdf').read_text()
NAMES = [f'joint{k}' for k in range(1, 8)]
COULOMB = np.array([0.8, 1.2, 0.5, 0.6, 0.3, 0.25, 0.2])
VISCOUS = np.array([0.4, 0.3, 0.2, 0.25, 0.1, 0.05, 0.02])
OFFSET = np.array([0.05, -0.1, 0.0, 0.02, 0.0, -0.01, 0.0])
SCALE = np.array([0.02, 0.01, 0.05, 0.01, 0.02, 0.03, 0.01])
ARMATURE = np.array([0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02])
PIN3 = pytest.mark.skipif(int(pin.__version__.split('.')[0]) < 3,
                          reason="Pinocchio 2's rnea ignores model.armature (3.0 added it)")


@pytest.fixture(scope='module')
def arm():
    """Return the arm7 model with its tip link."""
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


@pytest.fixture(scope='module')
def traj():
    """Return a 3 s, 500 Hz, jittered excitation of seven joints."""
    return excitation(7, duration=3.0, rate=500.0, jitter=0.3, amplitude=0.3)


def write_params(path, robot='arm7', **override):
    """Write the module's friction and armature as a parameters file; return its path."""
    joints = {n: {'friction': {'coulomb': float(COULOMB[j]), 'viscous': float(VISCOUS[j]),
                               'offset': float(OFFSET[j]), 'velocity_scale': float(SCALE[j])},
                  'armature': float(ARMATURE[j])} for j, n in enumerate(NAMES)}
    joints.update(override)
    ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': robot,
                               'joints': joints}).to_yaml(path)
    return path


def oracle(xml, model, traj, wrench=None, coulomb=COULOMB, viscous=VISCOUS, offset=OFFSET,
           scale=SCALE, armature=ARMATURE):
    """Pinocchio's torques with model.armature, plus friction by the formula (model order)."""
    pin_oracle = PinOracle(xml, model.joint_names)
    pin_oracle.set_armature(armature)
    tau = pin_oracle.inverse_dynamics(traj.q, traj.v, traj.a, model.tip_link, wrench)
    return tau + coulomb * np.tanh(traj.v / scale) + viscous * traj.v + offset


def run_json(capsys, *argv):
    """Run invdyn_check --json in-process; return (exit status, JSON or None, stderr)."""
    rc = main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    return rc, (json.loads(out.out) if out.out.strip() else None), out.err


@PIN3
def test_parameters_file_gives_the_oracles_torques(tmp_path, capsys, arm, traj):
    """With the file the check matches Pinocchio + armature + friction; without, it does not."""
    w = wrenches(len(traj.t))
    tau = oracle(ARM, arm, traj, w)
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM, wrench=w, wrench_frame='tool0', tau=tau)
    params = write_params(tmp_path / 'params.yaml')
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--model-params', params)
    assert rc == 0, err
    assert max(report['max_abs_error']) < 1e-9, report['max_abs_error']
    assert report['model_parameters'] == str(params)
    assert main([str(tmp_path / 'bag'), '--model-params', str(params)]) == 0
    assert f'  parameters:    {params}\n' in capsys.readouterr().out
    rc, plain, err = run_json(capsys, tmp_path / 'bag')
    assert rc == 0, err
    assert plain['model_parameters'] is None
    assert min(plain['rms_error']) > 0.05  # the friction and armature are really there


@PIN3
def test_urdf_dynamics_only_when_asked_and_the_file_overrides(tmp_path, capsys, arm, traj):
    """<dynamics damping friction> counts with --use-urdf-dynamics; a file joint replaces it."""
    xml = ARM
    for j, name in enumerate(NAMES):
        xml = re.sub(rf'(<joint name="{name}"[^>]*>)',
                     rf'\1<dynamics damping="{VISCOUS[j]}" friction="{COULOMB[j]}"/>', xml, 1)
    assert xml.count('<dynamics') == 7
    zero = np.zeros(7)
    # joint3 from the file: its own friction and armature; the others the URDF's (scale 0.01).
    c, b, o = COULOMB.copy(), VISCOUS.copy(), zero.copy()
    s, armature = np.full(7, 0.01), zero.copy()
    c[2], b[2], o[2], s[2], armature[2] = 2.0, 0.7, 0.1, 0.05, 0.4
    tau = oracle(xml, arm, traj, coulomb=c, viscous=b, offset=o, scale=s, armature=armature)
    make_bag(tmp_path / 'bag', arm, traj, xml=xml, tau=tau)
    params = write_params(tmp_path / 'p.yaml')
    ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7', 'joints': {
        'joint3': {'friction': {'coulomb': 2.0, 'viscous': 0.7, 'offset': 0.1,
                                'velocity_scale': 0.05}, 'armature': 0.4}}}).to_yaml(params)
    rc, both, err = run_json(capsys, tmp_path / 'bag', '--use-urdf-dynamics',
                             '--model-params', params)
    assert rc == 0, err
    assert max(both['max_abs_error']) < 1e-9
    rc, urdf_only, err = run_json(capsys, tmp_path / 'bag', '--use-urdf-dynamics')
    assert rc == 0, err
    rms = np.array(urdf_only['rms_error'])
    assert rms[2] > 0.1 and np.max(np.delete(rms, 2)) < 1e-9
    rc, plain, err = run_json(capsys, tmp_path / 'bag')
    assert rc == 0 and min(plain['rms_error']) > 0.01  # not read unless asked


@pytest.mark.parametrize('content,message', [
    ('invdyn_model_parameters: 1\nrobot: arm7\njoints:\n  joint2:\n    friction: '
     '{coulomb: -1}\n', 'joints.joint2.friction.coulomb: must be >= 0'),
    ('invdyn_model_parameters: 1\nrobot: arm7\njoints:\n  joint2:\n    friction: '
     '{velocity_scale: 0}\n', 'joints.joint2.friction.velocity_scale: must be > 0'),
    ('invdyn_model_parameters: 1\nrobot: arm7\njoints:\n  joint2: {damping: 1}\n',
     'joints.joint2: unknown key damping'),
    ('robot: arm7\n', 'not a model-parameters file'),
])
def test_bad_parameters_file_exits_2_naming_it(tmp_path, capsys, arm, traj, content, message):
    """A bad file is refused before any bag is read: exit 2, the file and the field named."""
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM)
    bad = tmp_path / 'bad.yaml'
    bad.write_text(content)
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--model-params', bad)
    assert rc == 2 and report is None
    assert str(bad) in err and message in err, err


def test_file_for_another_robot_or_joint_exits_2(tmp_path, capsys, arm, traj):
    """A file naming another robot, or a joint the model lacks, is refused naming both."""
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM)
    rc, _, err = run_json(capsys, tmp_path / 'bag', '--model-params',
                          write_params(tmp_path / 'other.yaml', robot='panda'))
    assert rc == 2 and "'panda'" in err and "'arm7'" in err and 'other.yaml' in err, err
    extra = write_params(tmp_path / 'extra.yaml', joint9={'armature': 0.1})
    rc, _, err = run_json(capsys, tmp_path / 'bag', '--model-params', extra)
    assert rc == 2 and 'joints.joint9' in err and 'extra.yaml' in err, err


@pytest.mark.parametrize('accel', ['topic', 'estimate'])
def test_window_is_the_whole_bag_restricted_to_it(tmp_path, arm, accel):
    """--start/--end give the whole-bag samples with start <= t < end, to 1e-12."""
    rough_bag(tmp_path / 'bag', arm)  # jitter, gaps, missing partners on every topic
    base = CheckOptions(bag=str(tmp_path / 'bag'), accel_source=accel, chunk=97,
                        tip_link='tool0', reference_topic='/reference_torques')
    whole = check(CheckOptions(**{**base.__dict__, 'keep_samples': True}))
    # context 0.2 s: a window from 1.3 s starts reading after the bag's start and stops early.
    for start, end, context in ((1.3, 2.1, 0.2), (None, 0.7, 5.0), (2.5, None, 0.2),
                                (0.9, 1.6, 5.0), (2.95, 3.4, 0.2)):
        part = check(CheckOptions(**{**base.__dict__, 'start': start, 'end': end,
                                     'context': context}))
        t = whole.time
        keep = (t >= (start if start is not None else -np.inf)) & (
            t < (end if end is not None else np.inf))
        want = Summary.of(t[keep], whole.computed[keep], whole.reference[keep]).statistics()
        got = part.summary.statistics()
        assert part.samples == int(keep.sum())
        for key, value in want.items():
            np.testing.assert_allclose(got[key], value, rtol=1e-12, atol=1e-15, err_msg=key)
        assert part.window == (float(t[keep].min()), float(t[keep].max()))
        count = re.compile(r'\d+ by receive')  # that count is the window's
        assert count.sub('', part.acceleration_source) == count.sub('', whole.acceleration_source)


def test_window_json_and_bad_windows(tmp_path, capsys, arm, traj):
    """JSON `window` is the span checked; an empty or reversed window exits 2 and says so."""
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM)
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--start', 1.0, '--end', 2.0)
    assert rc == 0, err
    lo, hi = report['window']
    assert 1.0 <= lo < 1.01 and 1.98 < hi < 2.0
    assert report['samples'] == 500 and report['model_parameters'] is None
    rc, whole, err = run_json(capsys, tmp_path / 'bag')
    assert whole['window'][0] == 0.0 and whole['window'][1] == pytest.approx(2.998, abs=2e-3)
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--start', 2.0, '--end', 1.0)
    assert rc == 2 and report is None and '--end 1 must be after --start 2' in err, err
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--start', 50)
    assert rc == 2 and 'holds no joint state' in err and '--start 50' in err, err


def test_identified_file_lowers_the_residual_on_a_bag_the_fit_never_saw(tmp_path, capsys):
    """Identification: invdyn_identify writes a file, invdyn_check --model-params loads it."""
    robot = true_robot(ARM, seed=3)
    make_identification_bag(tmp_path / 'run1', ARM, robot, duration=12.0, seed=0)
    make_identification_bag(tmp_path / 'run3', ARM, robot, duration=6.0, seed=2)
    urdf = str(URDF_DIR / 'arm7.urdf')
    params = tmp_path / 'robot_params.yaml'
    assert identify_main([str(tmp_path / 'run1'), '--urdf', urdf, '-o', str(params),
                          '--json']) == 0
    capsys.readouterr()
    rc, before, err = run_json(capsys, tmp_path / 'run3', '--urdf', urdf)
    assert rc == 0, err
    rc, after, err = run_json(capsys, tmp_path / 'run3', '--urdf', urdf, '--model-params',
                              params)
    assert rc == 0, err
    ratio = np.array(after['rms_error']) / np.array(before['rms_error'])
    assert np.all(ratio < 0.5), ratio  # friction dominates the URDF model's residual here
    assert after['model_parameters'] == str(params)


@PIN3
def test_link_inertials_of_the_file_replace_the_urdfs(tmp_path, capsys, arm, traj):
    """A file's `links:` entry is the oracle's URDF with that <inertial> rewritten."""
    old = re.search(r'<link name="link3">\s*<inertial>.*?</inertial>', ARM, re.S).group(0)
    new = ('<link name="link3"><inertial><origin xyz="0.01 0.05 -0.08" rpy="0 0 0"/>'
           '<mass value="4.1"/><inertia ixx="0.05" ixy="-0.002" ixz="-0.01" iyy="0.04" '
           'iyz="-0.01" izz="0.02"/></inertial>')
    heavier = ARM.replace(old, new)
    assert heavier != ARM
    tau = oracle(heavier, arm, traj)
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM, tau=tau)
    params = write_params(tmp_path / 'p.yaml')
    data = ModelParameters.from_yaml(params).to_dict()
    data['links'] = {'link3': {'mass': 4.1, 'com': [0.01, 0.05, -0.08],
                               'inertia': [0.05, -0.002, -0.01, 0.04, -0.01, 0.02]}}
    ModelParameters.from_dict(data).to_yaml(params)
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--model-params', params)
    assert rc == 0, err
    assert max(report['max_abs_error']) < 1e-9, report['max_abs_error']


@pytest.mark.parametrize('path, message', [('/dev/zero', 'not a regular file'),
                                           ('/proc/self/environ', 'a kernel pseudo-file')])
def test_model_params_read_with_the_node_bounds(tmp_path, capsys, arm, traj, path, message):
    """--model-params is read as the node reads model_parameters_file: no device, no /proc."""
    make_bag(tmp_path / 'bag', arm, traj, xml=ARM)
    rc, report, err = run_json(capsys, tmp_path / 'bag', '--model-params', path)
    assert rc == 2 and report is None and f'{path}: refused: {message}' in err, err
