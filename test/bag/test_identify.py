# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_identify on bags made in tmp_path from a robot whose parameters are known.

The true robot is arm7 with every link's inertial changed, random friction and armature, and 1 %
effort noise (test/support/ident_bags.py: its torque is the RNEA of the changed URDF plus the joint
terms). The fit sees one trajectory; validation is a different trajectory.
"""
import json

from ident_bags import (
    make_identification_bag, random_motion, true_robot, TrueRobot, write_joint_states,
)
from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.bag.identify import identify, IdentifyOptions, read_samples
from invdyn_ros.cli.identify import main
from invdyn_ros.core import inertial_params as ip
import numpy as np
from pin_oracle import URDF_DIR
import pytest

URDF = str(URDF_DIR / 'arm7.urdf')
XML = (URDF_DIR / 'arm7.urdf').read_text()
JSON_KEYS = {'joint_names', 'identified', 'fit', 'validation', 'condition_number', 'output',
             'effort_delay'}


@pytest.fixture(scope='module')
def robot():
    """Return the true robot: every inertial changed, friction and armature on each joint."""
    return true_robot(XML, seed=3)


@pytest.fixture(scope='module')
def bags(tmp_path_factory, robot):
    """Return (fit bag, its σ, validation bag, its σ): 20 s and 8 s at 500 Hz, 1 % noise."""
    root = tmp_path_factory.mktemp('ident')
    sigma_fit = make_identification_bag(root / 'fit', XML, robot, duration=20.0, seed=0)
    sigma_val = make_identification_bag(root / 'val', XML, robot, duration=8.0, seed=1)
    return root / 'fit', sigma_fit, root / 'val', sigma_val


@pytest.fixture(scope='module')
def full(bags, tmp_path_factory):
    """Return the identification of friction, armature and inertial, and its file."""
    out = tmp_path_factory.mktemp('out') / 'params.yaml'
    fit, _, val, _ = bags
    result = identify(IdentifyOptions(bags=(str(fit),), urdf=URDF, output=str(out),
                                      validate=(str(val),),
                                      identify=('friction', 'armature', 'inertial')))
    return result, out


def _consistent(params: ModelParameters) -> None:
    for name, link in params.links.items():
        pi = ip.from_inertial(link.mass, link.com, link.matrix())
        eig = np.linalg.eigvalsh(ip.pseudo_inertia(pi))
        assert link.mass > 0 and eig[0] >= -1e-12 * eig[-1], (name, eig)


def test_friction_is_recovered_within_five_percent(full, robot):
    result, path = full
    params = ModelParameters.from_yaml(path)
    for j, name in enumerate(result.joint_names):
        f = params.joints[name].friction
        assert f.coulomb == pytest.approx(robot.coulomb[j], rel=0.05), name
        assert f.viscous == pytest.approx(robot.viscous[j], rel=0.05), name
        assert f.offset == pytest.approx(robot.offset[j], abs=0.05 * robot.coulomb[j]), name
        assert f.velocity_scale == pytest.approx(robot.velocity_scale[j], rel=0.25), name


def test_validation_reaches_the_noise_floor(full, bags):
    result, _ = full
    sigma = bags[3]
    ratio = result.validation.rms_after / sigma
    assert np.all(ratio < 1.15), ratio
    assert np.all(ratio > 0.9), ratio          # nothing can predict the noise itself
    assert np.all(result.validation.rms_before > 5 * sigma)
    assert np.all(result.validation.corr_after > 0.99)


def test_written_parameters_are_physically_consistent(full):
    result, path = full
    params = ModelParameters.from_yaml(path)
    assert params.robot == 'arm7'
    assert list(params.joints) == list(result.joint_names)
    # One entry per moving body, on its heaviest link (link7 outweighs the lumped hand).
    assert sorted(params.links) == sorted(f'link{k}' for k in range(1, 8))
    _consistent(params)


def test_the_file_in_the_model_gives_the_reported_torques(full, bags):
    """The node's model with the written file gives the "after" torques identify reported."""
    result, path = full
    model = RobotModel.from_urdf_file(URDF).with_parameters(ModelParameters.from_yaml(path))
    samples, _ = read_samples(str(bags[2]), model.joint_names)
    tau = model.inverse_dynamics(samples.q, samples.v, samples.a)
    np.testing.assert_allclose(tau, result.validation.after, rtol=1e-9, atol=1e-9)


def test_cli_json_keys_window_and_hold_out(bags, tmp_path, capsys):
    fit = str(bags[0])
    out = tmp_path / 'p.yaml'
    rc = main([fit, '--urdf', URDF, '--start', '2', '--end', '18', '--validate-fraction',
               '0.25', '-o', str(out), '--json', '--identify', 'friction'])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    report = json.loads(captured.out)
    assert set(report) == JSON_KEYS
    keys = {'samples', 'rms_before', 'rms_after'}
    assert set(report['fit']) == set(report['validation']) == keys
    assert report['identified'] == ['friction']
    assert report['output'] == str(out) and out.is_file()
    assert report['joint_names'] == [f'joint{k}' for k in range(1, 8)]
    # 16 s of the 20 s at 500 Hz, the last quarter of it held out.
    total = report['fit']['samples'] + report['validation']['samples']
    assert abs(total - 8001) <= 1 and abs(report['validation']['samples'] - 2000) <= 2
    assert np.all(np.array(report['fit']['rms_after']) < np.array(report['fit']['rms_before']))
    assert report['condition_number'] > 1
    assert set(ModelParameters.from_yaml(out).links) == set()


def test_table_and_plot(full, bags, tmp_path, capsys):
    fit, _, val, _ = bags
    png = tmp_path / 'ident.png'
    rc = main([str(fit), '--urdf', URDF, '--validate', str(val), '-o', str(tmp_path / 'p.yaml'),
               '--plot', str(png), '--identify', 'friction,armature'])
    out = capsys.readouterr().out
    assert rc == 0
    assert 'validation:' in out and 'corr_after' in out and 'joint7' in out
    assert png.stat().st_size > 10000


def test_bag_without_effort_exits_2(tmp_path, capsys):
    model = RobotModel.from_urdf_string(XML)
    t, q, v, _ = random_motion(model, XML, 2.0, 200.0)
    write_joint_states(tmp_path / 'noeffort', model.joint_names, t, q, v,
                       np.zeros((len(t), 0)))
    rc = main([str(tmp_path / 'noeffort'), '--urdf', URDF, '-o', str(tmp_path / 'p.yaml')])
    err = capsys.readouterr().err
    assert rc == 2
    assert 'noeffort /joint_states' in err and 'effort' in err
    assert not (tmp_path / 'p.yaml').exists()


def test_weak_excitation_is_reported_and_inertias_stay_consistent(tmp_path, robot, capsys):
    """Two joints held still, 3 s of small motion: warnings name them; links stay bodies."""
    make_identification_bag(tmp_path / 'weak', XML, robot, duration=3.0, rate=200.0, seed=4,
                            still=('joint5', 'joint7'), use=0.2)
    out = tmp_path / 'p.yaml'
    rc = main([str(tmp_path / 'weak'), '--urdf', URDF, '-o', str(out), '--identify',
               'friction,armature,inertial'])
    text = capsys.readouterr().out
    assert rc == 0
    warnings = [ln for ln in text.splitlines() if ln.startswith('WARNING')]
    for joint in ('joint5', 'joint7'):
        assert any(f"joint '{joint}' barely moves" in w for w in warnings), warnings
    assert not any("'joint1'" in w for w in warnings)
    assert any('condition number' in w or 'left at the prior' in w for w in warnings)
    params = ModelParameters.from_yaml(out)
    assert 'joint5' not in params.joints and 'joint1' in params.joints
    _consistent(params)


def test_payload_on_the_tip(tmp_path):
    """A 1.2 kg tool on tool0, the arm as in the URDF: the load is found and written there."""
    load = (1.2, np.array([0.02, -0.01, 0.06]), np.diag([0.004, 0.005, 0.003]))
    model = RobotModel.from_urdf_string(XML, tip_link='tool0')
    truth = model.with_payload(load[0], load[1], [0.004, 0, 0, 0.005, 0, 0.003])
    t, q, v, a = random_motion(model, XML, 12.0, 500.0, seed=2)
    tau = truth.inverse_dynamics(q, v, a)
    sigma = 0.01 * np.sqrt(np.mean(tau ** 2, axis=0))
    noisy = tau + sigma * np.random.default_rng(0).normal(size=tau.shape)
    write_joint_states(tmp_path / 'tool', model.joint_names, t, q, v, noisy)
    result = identify(IdentifyOptions(bags=(str(tmp_path / 'tool'),), urdf=URDF,
                                      output=str(tmp_path / 'p.yaml'), tip_link='tool0',
                                      identify=('payload',)))
    mass, com, _ = result.payload
    assert mass == pytest.approx(load[0], rel=0.03)
    assert np.linalg.norm(com - load[1]) < 0.005
    link = ModelParameters.from_yaml(tmp_path / 'p.yaml').links['tool0']   # massless in the URDF
    assert link.mass == pytest.approx(mass, rel=1e-9)
    assert np.all(result.fit.rms_after < 1.1 * sigma)


@pytest.mark.parametrize('argv, message', [
    (['--identify', 'inertial,payload', '--tip-link', 'tool0'], 'cannot be told apart'),
    (['--identify', 'payload'], 'needs --tip-link'),
    (['--identify', 'friction,mass'], "unknown ['mass']"),
    (['--validate-fraction', '1.5'], 'must be in (0, 1)'),
    (['--start', '5', '--end', '4'], 'must be after --start'),
    (['--tip-link', 'link0', '--identify', 'payload'], 'fixed to the base'),
])
def test_bad_options_exit_2(bags, tmp_path, capsys, argv, message):
    rc = main([str(bags[0]), '--urdf', URDF, '-o', str(tmp_path / 'p.yaml'), *argv])
    assert rc == 2
    assert message in capsys.readouterr().err


def test_start_file(bags, robot, tmp_path, capsys):
    """--model-params is the "before" model; links it holds are kept; a wrong robot is refused."""
    start = tmp_path / 'start.yaml'
    names = [f'joint{k}' for k in range(1, 8)]
    friction = {n: {'friction': {'coulomb': float(robot.coulomb[j]),
                                 'viscous': float(robot.viscous[j]),
                                 'offset': float(robot.offset[j]), 'velocity_scale': 0.02}}
                for j, n in enumerate(names)}
    link = {'mass': 0.5, 'com': [0.0, 0.0, 0.05], 'inertia': [1e-3, 0, 0, 1e-3, 0, 1e-3]}
    ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7',
                               'joints': friction, 'links': {'hand': link}}).to_yaml(start)
    fit = str(bags[0])
    rc = main([fit, '--urdf', URDF, '-o', str(tmp_path / 'a.yaml'), '--json',
               '--identify', 'friction'])
    plain = json.loads(capsys.readouterr().out)
    rc = main([fit, '--urdf', URDF, '-o', str(tmp_path / 'b.yaml'), '--json',
               '--identify', 'friction', '--model-params', str(start)])
    started = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert np.all(np.array(started['fit']['rms_before']) < np.array(plain['fit']['rms_before']))
    assert ModelParameters.from_yaml(tmp_path / 'b.yaml').links['hand'].mass == 0.5
    bad = tmp_path / 'other.yaml'
    bad.write_text(start.read_text().replace('robot: arm7', 'robot: ur6'))
    rc = main([fit, '--urdf', URDF, '-o', str(tmp_path / 'c.yaml'), '--model-params', str(bad)])
    assert rc == 2 and "robot 'ur6'" in capsys.readouterr().err


def test_true_robot_torque_is_independent_of_the_regressor():
    """The bag maker's torque is the RNEA of the changed URDF plus the joint terms."""
    robot = TrueRobot(XML, *(np.zeros(7),) * 3, np.full(7, 0.02), np.zeros(7))
    model = RobotModel.from_urdf_string(XML)
    t, q, v, a = random_motion(model, XML, 1.0, 100.0)
    np.testing.assert_allclose(robot.torque(model, q, v, a), model.inverse_dynamics(q, v, a))


def test_several_bags_are_stacked(bags, robot, tmp_path):
    """Two fit bags: every sample of both is fitted; friction is still found within 5 %."""
    fit, _, val, _ = bags
    both = identify(IdentifyOptions(bags=(str(fit), str(val)), urdf=URDF,
                                    output=str(tmp_path / 'p.yaml'),
                                    identify=('friction', 'armature', 'inertial')))
    assert both.fit.samples == 10000 + 4000
    assert both.validation is None
    for j, name in enumerate(both.joint_names):
        f = both.parameters.joints[name].friction
        assert f.coulomb == pytest.approx(robot.coulomb[j], rel=0.05), name
        assert f.viscous == pytest.approx(robot.viscous[j], rel=0.05), name


def test_output_never_replaces_an_input(bags, tmp_path, capsys):
    urdf = tmp_path / 'robot.urdf'
    urdf.write_text(XML)
    for out in (urdf, bags[0], bags[0] / 'x.yaml'):
        rc = main([str(bags[0]), '--urdf', str(urdf), '-o', str(out), '--identify', 'friction'])
        assert rc == 2 and 'would overwrite' in capsys.readouterr().err
    assert urdf.read_text() == XML


def test_an_effort_delay_is_estimated_and_taken_out(robot, tmp_path):
    """
    A drive whose effort lags its joint states by 3 ms (1.5 samples at 500 Hz).

    With --effort-delay auto the delay is found within 0.6 ms (measured 0.3 ms: it trades a
    little against the free inertial parameters) and friction and armature are recovered
    within 10 %; with no delay assumed the same fit is worse.
    """
    bag = tmp_path / 'lagging'
    make_identification_bag(bag, XML, robot, duration=20.0, seed=0, effort_delay=0.003)
    worst = {}
    for delay in (None, 0.0):
        out = tmp_path / f'{delay}.yaml'
        result = identify(IdentifyOptions(bags=(str(bag),), urdf=URDF, output=str(out),
                                          identify=('friction', 'armature', 'inertial'),
                                          effort_delay=delay))
        params = ModelParameters.from_yaml(out)
        worst[delay] = max(
            max(abs(params.joints[n].friction.coulomb / robot.coulomb[j] - 1),
                abs(params.joints[n].friction.viscous / robot.viscous[j] - 1),
                abs(params.joints[n].armature / robot.armature[j] - 1))
            for j, n in enumerate(result.joint_names))
        if delay is None:
            assert abs(result.effort_delay - 0.003) <= 0.6e-3, result.effort_delay
            assert any('the effort lags the joint states by' in n for n in result.notes)
    assert worst[None] <= 0.10, worst
    assert worst[None] < worst[0.0], worst


def test_effort_delay_out_of_range_is_refused(bags, tmp_path, capsys):
    rc = main([str(bags[0]), '--urdf', URDF, '-o', str(tmp_path / 'p.yaml'),
               '--effort-delay', '0.02'])
    assert rc == 2
    assert '--effort-delay must be within' in capsys.readouterr().err
