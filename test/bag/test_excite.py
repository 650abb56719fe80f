# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_excite: the trajectory in the bag and the YAML, checked from the points alone.

Limits are checked with the model's own inverse dynamics on the written points; rest-to-rest and
the derivatives by finite differences of the points; the condition number against random
Fourier trajectories of the same period and harmonics, scaled to the same limits.
"""
import contextlib
import io

from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import BagReader
from invdyn_ros.bag.identify import joint_limits
from invdyn_ros.bag.identify.checks import regressor_base
from invdyn_ros.cli.excite import main
import numpy as np
from pin_oracle import URDF_DIR
import pytest
import yaml

URDF = str(URDF_DIR / 'ur6.urdf')
XML = (URDF_DIR / 'ur6.urdf').read_text()
ARGS = ['--period', '4', '--harmonics', '3', '--rate', '50', '--repeats', '2', '--lead-in',
        '1.5', '--margin', '0.7']


@pytest.fixture(scope='module')
def written(tmp_path_factory):
    """Run invdyn_excite once; return (exit status, stdout, bag path, yaml path)."""
    root = tmp_path_factory.mktemp('excite')
    bag = root / 'excite'
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main(['--urdf', URDF, '-o', str(bag), '--time-budget', '4', *ARGS])
    return rc, out.getvalue(), bag, root / 'excite.yaml'


def _points(bag):
    with BagReader(bag) as reader:
        assert list(reader.topics) == ['/joint_trajectory']
        meta = reader.topics['/joint_trajectory']
        assert meta.msgtype == 'trajectory_msgs/msg/JointTrajectory' and meta.count == 1
        (_, _, raw), = reader.messages()
        msg = reader.deserialize(raw, '/joint_trajectory')
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    q, v, a = (np.array([getattr(p, f) for p in msg.points])
               for f in ('positions', 'velocities', 'accelerations'))
    return list(msg.joint_names), t, q, v, a


def _cond(model, q, v, a):
    """Condition number of the column-normalised base columns, by SVD of the points' rows."""
    base = regressor_base(model, joint_limits(XML, model.joint_names))
    Yb = model.regressor(q, v, a).reshape(len(q) * model.nq, -1)[:, base]
    s = np.linalg.svd(Yb / np.linalg.norm(Yb, axis=0), compute_uv=False)
    return s[0] / s[-1]


def test_points_within_the_limits_and_rest_to_rest(written):
    rc, out, bag, _ = written
    assert rc == 0, out
    model = RobotModel.from_urdf_string(XML)
    names, t, q, v, a = _points(bag)
    assert names == list(model.joint_names)
    assert len(t) == 2 * 4 * 50 + 1
    np.testing.assert_allclose(t, 1.5 + np.arange(len(t)) / 50.0, atol=1e-9)
    lim = joint_limits(XML, names)
    centre, half = 0.5 * (lim.lower + lim.upper), 0.5 * (lim.upper - lim.lower)
    assert np.all(np.abs(q - centre) <= 0.7 * half + 1e-9)
    assert np.all(np.abs(v) <= 0.7 * lim.velocity + 1e-9)
    tau = model.inverse_dynamics(q, v, a)
    assert np.all(np.abs(tau) <= 0.7 * lim.effort + 1e-9)
    # Every joint moves, and it starts and ends (each period) at rest.
    assert np.all(np.ptp(q, axis=0) > 0.05)
    for k in (0, 200, 400):
        np.testing.assert_allclose(v[k], 0.0, atol=1e-9)
        np.testing.assert_allclose(a[k], 0.0, atol=1e-9)
    np.testing.assert_allclose(q[0], q[200], atol=1e-9)   # periodic


def test_velocities_and_accelerations_are_the_derivatives(written):
    _, _, bag, _ = written
    _, t, q, v, a = _points(bag)
    dt = t[1] - t[0]
    # Central differences: error ~ dt² q''' / 6, well below the tolerance at 50 Hz.
    np.testing.assert_allclose((q[2:] - q[:-2]) / (2 * dt), v[1:-1], atol=0.02)
    np.testing.assert_allclose((v[2:] - v[:-2]) / (2 * dt), a[1:-1], atol=0.05)


def test_yaml_has_the_same_points(written):
    _, out, bag, yaml_path = written
    doc = yaml.safe_load(yaml_path.read_text())
    names, t, q, v, a = _points(bag)
    assert doc['joint_names'] == names
    assert len(doc['points']) == len(t)
    for k in (0, 17, len(t) - 1):
        p = doc['points'][k]
        np.testing.assert_allclose(p['positions'], q[k], rtol=1e-12)
        np.testing.assert_allclose(p['velocities'], v[k], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(p['accelerations'], a[k], rtol=1e-12, atol=1e-15)
        stamp = p['time_from_start']
        assert stamp['sec'] + 1e-9 * stamp['nanosec'] == pytest.approx(t[k], abs=1e-9)
    assert 'condition number' in out


def test_condition_number_is_minimised(written, tmp_path, capsys):
    """The reported number is that of the points; the optimiser improves on its random start."""
    _, out, bag, _ = written
    model = RobotModel.from_urdf_string(XML)
    _, _, q, v, a = _points(bag)
    ours = _cond(model, q, v, a)
    reported = float(out.split('condition number ')[1].split()[0])
    assert ours == pytest.approx(reported, rel=0.01)   # two periods, the same rows twice
    # A budget too short for one step leaves the (same-seed) random start itself.
    assert main(['--urdf', URDF, '-o', str(tmp_path / 's'), '--time-budget', '1e-6', *ARGS]) == 0
    capsys.readouterr()
    start = _cond(model, *_points(tmp_path / 's')[2:])
    assert ours < 0.8 * start, (ours, start)


@pytest.mark.parametrize('argv, message', [
    (['--margin', '0'], '--margin must be in (0, 1]'),
    (['--harmonics', '1'], '--harmonics must be >= 2'),
    (['--urdf', '/nonexistent.urdf'], 'nonexistent.urdf'),
])
def test_bad_input_exits_2(tmp_path, capsys, argv, message):
    rc = main(['--urdf', URDF, '-o', str(tmp_path / 'b'), '--time-budget', '1', *argv])
    assert rc == 2
    assert message in capsys.readouterr().err


def test_existing_output_is_kept_without_overwrite(written, capsys):
    _, _, bag, yaml_path = written
    before = yaml_path.read_text()
    rc = main(['--urdf', URDF, '-o', str(bag), '--time-budget', '0.5', *ARGS])
    assert rc == 2 and 'exists already' in capsys.readouterr().err
    assert yaml_path.read_text() == before
    assert main(['--urdf', URDF, '-o', str(bag), '--time-budget', '0.5', '--overwrite',
                 *ARGS]) == 0
    _points(bag)
