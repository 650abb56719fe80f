# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check --trend with friction per bag: identified (recovering a drift) or the file's."""
import json

from bagfactory import nightly_bag, URDF_DIR
from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.cli.check import main
import matplotlib.image
import numpy as np
import pytest

ARM = (URDF_DIR / 'arm7.urdf').read_text()
VISCOUS = 0.5
"""[N m s/rad] more viscous friction on joint2 each night."""
COULOMB = 0.3
"""[N m] more Coulomb friction on joint4 each night."""
NIGHTS = 4


@pytest.fixture(scope='module')
def logs(tmp_path_factory):
    """Return four nights of logs whose joint2 viscous and joint4 Coulomb friction drift."""
    root = tmp_path_factory.mktemp('trend')
    model = RobotModel.from_urdf_string(ARM)
    for night in range(NIGHTS):
        nightly_bag(root / f'night{night}', model, ARM, night, friction=VISCOUS,
                    coulomb=COULOMB)
    return root


def run_json(capsys, *argv):
    """Run invdyn_check --json in-process; return (status, parsed output, stderr)."""
    rc = main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    return rc, (json.loads(out.out) if out.out.strip() else None), out.err


def test_identified_friction_recovers_the_drift(logs, tmp_path, capsys):
    """Each bag's identified friction follows the nights' drift; the plot gets its column."""
    png = tmp_path / 'trend.png'
    rc, items, err = run_json(capsys, logs, '--trend', png, '--trend-identify', '--jobs', '2')
    assert rc == 0, err
    assert [i['friction_source'] for i in items] == ['identified'] * NIGHTS
    for night, item in enumerate(items):
        friction = item['friction']
        assert list(friction) == item['joint_names']
        assert friction['joint2']['viscous'] == pytest.approx(VISCOUS * night, rel=0.05,
                                                              abs=0.02), (night, friction)
        assert friction['joint4']['coulomb'] == pytest.approx(COULOMB * night, rel=0.05,
                                                              abs=0.02), (night, friction)
        for name in ('joint1', 'joint3', 'joint5', 'joint6', 'joint7'):
            assert friction[name]['coulomb'] < 0.02 and friction[name]['viscous'] < 0.02, name
    image = matplotlib.image.imread(png)
    assert image.shape[1] > 1200  # two columns: residual and friction


def test_model_parameters_friction_per_bag(logs, tmp_path, capsys):
    """With --model-params (no identification) each bag reports the file's friction."""
    params = tmp_path / 'p.yaml'
    ModelParameters.from_dict({'invdyn_model_parameters': 1, 'robot': 'arm7', 'joints': {
        'joint2': {'friction': {'viscous': 0.75}}}}).to_yaml(params)
    png = tmp_path / 'trend.png'
    rc, items, err = run_json(capsys, logs, '--model-params', params, '--trend', png,
                              '--jobs', '1')
    assert rc == 0, err
    for item in items:
        assert item['friction_source'] == str(params)
        assert item['friction']['joint2'] == {'coulomb': 0.0, 'viscous': 0.75, 'offset': 0.0,
                                              'velocity_scale': 0.01}
        assert item['friction']['joint1']['viscous'] == 0.0
    # The file's joint2 viscous matches night 1.5: the residual dips there and grows again.
    rms = np.array([i['rms_error'][1] for i in items])
    assert rms[1] < rms[0] and rms[2] < rms[3]
    rc, plain, err = run_json(capsys, logs, '--jobs', '1')
    assert all(i['friction'] is None and i['friction_source'] is None for i in plain)


def test_identification_that_cannot_run_is_a_note(tmp_path, capsys):
    """A bag whose joints barely move still reports; the friction is null with the reason."""
    model = RobotModel.from_urdf_string(ARM)
    from bagfactory import excitation, fast_joint_state_bag
    traj = excitation(7, duration=2.0, rate=500.0, amplitude=1e-4)
    fast_joint_state_bag(tmp_path / 'still', model, traj, xml=ARM)
    rc, items, err = run_json(capsys, tmp_path, '--trend-identify', '--jobs', '1')
    assert rc == 0, err
    assert items[0]['friction'] is None and items[0]['error'] is None
    assert any(n.startswith('friction not identified: nothing to identify')
               for n in items[0]['notes']), items[0]['notes']
