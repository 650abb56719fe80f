# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check --observer on bags of a simulated robot (test/support/simulate.py).

The same runs and numbers as test/live/test_observer.py: arm7 tracking a sine under a PD law,
forward dynamics integrated by RK4, a joint torque step or a tip contact wrench switching on at
0.2 s, K = 40 1/s. The oracle is r*, K/(s + K) of the true external torque, integrated with the
robot (and the step's closed form). Stated error: |r − r*| ≤ 2e-3 N m at 1 kHz, 5e-3 N m with
steps of 0.3..2 ms. The runs are written to bags in tmp_path (joint states with the measured
effort) and the check's r is read back from its result, its JSON report and its output bag.
"""
import json

from bagfactory import BagMaker
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import BagReader, msgs
from invdyn_ros.bag.check import check, CheckOptions
from invdyn_ros.cli.check import main
import numpy as np
from pin_oracle import urdf_text
import pytest
from simulate import even_stamps, NS, simulate, uneven_stamps

K = 40.0
TOL = 2e-3
TOL_UNEVEN = 5e-3
ON = 0.2
STEP = np.array([0.0, 3.0, 0.0, -2.0, 0.0, 0.0, 1.0])
CONTACT = np.array([0.5, -0.3, 0.2, 10.0, -5.0, 8.0])   # (m [N m], f [N]) on the tip
THRESHOLDS = np.array([0.0, 2.0, 0.0, 1.5, 0.0, 0.0, 0.0])   # joint 6's 1 N m step: off
ARM = urdf_text('arm7')


@pytest.fixture(scope='module')
def arm():
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


def write_bag(path, model, run):
    """Write /robot_description and /joint_states (q, v, measured effort) of a run."""
    maker = BagMaker(path)
    maker.string('/robot_description', int(run.stamps_ns[0]) - 1000, ARM)
    for k, stamp in enumerate(run.stamps_ns):
        maker.joint_state('/joint_states', int(stamp) + 200_000, int(stamp), model.joint_names,
                          run.q[k], run.v[k], run.tau[k])
    return maker.close()


def observed(path, **options):
    """Check with the observer; return (r (N, n), the JSON observer object, the result)."""
    options.setdefault('observer_gain', K)
    result = check(CheckOptions(str(path), observer=True, keep_samples=True, **options))
    return result.inputs['external_torques'], result.extra['observer'], result


@pytest.fixture(scope='module')
def step_bag(arm, tmp_path_factory):
    run = simulate(arm, even_stamps(0.6), K, joint_step=STEP, on_after=ON)
    return write_bag(tmp_path_factory.mktemp('step') / 'bag', arm, run), run


def test_without_contact_r_stays_near_zero(arm, tmp_path):
    run = simulate(arm, even_stamps(0.6), K, on_after=10.0)
    r, report, _ = observed(write_bag(tmp_path / 'free', arm, run))
    assert np.isnan(r[0]).all() and not np.isnan(r[1:]).any()
    assert np.abs(run.v).max() > 0.1, 'the robot must move for this to mean anything'
    assert np.abs(r[1:]).max() < TOL
    assert max(report['peak']) < TOL and report['crossings'] == []
    assert report['samples'] == len(run.stamps_ns) - 1 and report['restarts'] == 0


def test_a_joint_torque_step_is_followed_at_k_over_s_plus_k(step_bag):
    path, run = step_bag
    r, report, _ = observed(path)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    t = run.t
    closed = np.where((t >= ON)[:, None], STEP * (1 - np.exp(-K * (t - ON)))[:, None], 0.0)
    np.testing.assert_allclose(r[1:], closed[1:], atol=TOL, rtol=0)
    # The report's statistics are those of r* (to the stated error).
    ideal = run.r_ideal[1:]
    np.testing.assert_allclose(report['rms'], np.sqrt(np.mean(ideal ** 2, axis=0)), atol=TOL)
    np.testing.assert_allclose(report['peak'], np.abs(ideal).max(axis=0), atol=TOL)
    assert report['gain'] == [K] * 7


def test_a_contact_wrench_at_the_tip(arm, tmp_path):
    run = simulate(arm, even_stamps(0.6), K, contact=CONTACT, on_after=ON)
    r, _, _ = observed(write_bag(tmp_path / 'contact', arm, run))
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL, rtol=0)
    assert np.abs(r[1:][run.t[1:] < ON]).max() < TOL
    assert np.abs(run.r_ideal[-1]).max() > 1.0, 'the contact must show in r'


def test_uneven_stamps_and_a_gain_per_joint(arm, tmp_path):
    gains = np.linspace(10.0, 80.0, arm.nq)
    run = simulate(arm, uneven_stamps(0.6, 0.3e-3, 2e-3, seed=2), gains, joint_step=STEP,
                   on_after=ON)
    r, report, _ = observed(write_bag(tmp_path / 'uneven', arm, run), observer_gain=gains)
    np.testing.assert_allclose(r[1:], run.r_ideal[1:], atol=TOL_UNEVEN, rtol=0)
    assert report['gain'] == gains.tolist()


def test_crossings_are_flagged_when_the_first_order_response_says(arm, step_bag, capsys):
    path, run = step_bag
    _, report, _ = observed(path, collision_threshold=THRESHOLDS)
    found = report['crossings']
    assert sorted(c['joint'] for c in found) == [arm.joint_names[1], arm.joint_names[3]]
    for c in found:
        j = arm.joint_names.index(c['joint'])
        predicted = ON - np.log(1 - THRESHOLDS[j] / abs(STEP[j])) / K
        assert predicted - 1e-4 <= c['time'] <= predicted + 1e-3 + 1e-4
        assert abs(c['value']) > THRESHOLDS[j]
        assert c['time'] == pytest.approx((c['stamp_ns'] - run.stamps_ns[0]) / NS, abs=1e-12)
    # The command line: per-joint thresholds, the JSON keys, the text report.
    text = ','.join(f'{x:g}' for x in THRESHOLDS)
    rc = main([str(path), '--observer', '--observer-gain', '40', '--collision-threshold', text,
               '--json'])
    out = capsys.readouterr()
    assert rc == 0, out.err
    cli = json.loads(out.out)['observer']
    assert cli['crossings'] == found and cli['collision_threshold'] == THRESHOLDS.tolist()
    assert set(cli) >= {'gain', 'rms', 'peak', 'crossings'}
    assert main([str(path), '--observer', '--collision-threshold', text]) == 0
    table = capsys.readouterr().out
    assert 'observer: external torque r' in table
    assert f'collision: {arm.joint_names[1]} at t = ' in table


def test_noise_below_the_threshold_never_crosses(arm, tmp_path):
    run = simulate(arm, even_stamps(1.5), K, noise=0.3, seed=4, on_after=10.0)
    r, report, _ = observed(write_bag(tmp_path / 'noise', arm, run), collision_threshold=0.5)
    assert np.nanstd(r) > 0.01, 'the noise must show in r'
    assert report['crossings'] == []
    step = simulate(arm, even_stamps(0.5), K, joint_step=np.full(arm.nq, 1.0), noise=0.3,
                    seed=4, on_after=ON)
    _, report, _ = observed(write_bag(tmp_path / 'noisy_step', arm, step),
                            collision_threshold=0.5)
    assert {c['joint'] for c in report['crossings']} == set(arm.joint_names)


@pytest.mark.parametrize('chunk', [1, 7, 64])
def test_chunks_carry_the_observer(step_bag, chunk):
    """The observer state carries across chunks: r and the crossings equal one pass."""
    path, _ = step_bag
    whole, rep_whole, _ = observed(path, collision_threshold=THRESHOLDS, context=0.05)
    part, rep_part, _ = observed(path, collision_threshold=THRESHOLDS, chunk=chunk,
                                 context=0.05)
    np.testing.assert_array_equal(part, whole)
    assert rep_part['crossings'] == rep_whole['crossings']
    np.testing.assert_allclose(rep_part['rms'], rep_whole['rms'], rtol=1e-12)
    assert rep_part['peak'] == rep_whole['peak']


def test_plot_and_output_bag_carry_external_torques(arm, step_bag, tmp_path, capsys):
    path, run = step_bag
    out, png = tmp_path / 'out', tmp_path / 'check.png'
    r, _, _ = observed(path)
    assert main([str(path), '--observer', '--output', str(out), '--plot', str(png),
                 '--chunk', '50']) == 0
    capsys.readouterr()
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    with BagReader(out) as reader:
        assert reader.topics['/external_torques'].msgtype == msgs.JOINT_STATE
        items = [(t, raw) for _, t, raw in reader.messages(['/external_torques'])]
        logs = [t for _, t, _ in reader.messages()]
        ext = msgs.joint_series(items, arm.joint_names, 'out', fields=('effort',),
                                decode=lambda raw: reader.deserialize(raw, '/external_torques'))
    assert logs == sorted(logs), 'the output bag is in log-time order'
    np.testing.assert_array_equal(ext.stamp_ns, run.stamps_ns[1:])   # the inputs' stamps
    np.testing.assert_array_equal(ext.values['effort'], r[1:])
    # Checking the output again replaces its /external_torques rather than doubling it.
    again = tmp_path / 'again'
    assert main([str(out), '--observer', '--output', str(again)]) == 0
    with BagReader(again) as reader:
        assert reader.topics['/external_torques'].count == len(run.stamps_ns) - 1


def test_bad_observer_input_is_named(arm, tmp_path, capsys):
    run = simulate(arm, even_stamps(0.05), K)
    path = write_bag(tmp_path / 'short', arm, run)
    assert main([str(path), '--observer', '--observer-gain', '1,2']) == 2
    assert '--observer-gain: gain must be one number or 7' in capsys.readouterr().err
    assert main([str(path), '--observer', '--collision-threshold', '-1']) == 2
    assert '--collision-threshold: collision_threshold[0] = -1.0' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([str(path), '--observer', '--observer-gain', 'fast'])
    assert "'fast' is not a number" in capsys.readouterr().err
    maker = BagMaker(tmp_path / 'no_effort')
    maker.string('/robot_description', int(run.stamps_ns[0]) - 1000, ARM)
    for k, stamp in enumerate(run.stamps_ns):
        maker.joint_state('/joint_states', int(stamp) + 1, int(stamp), arm.joint_names,
                          run.q[k], run.v[k])
    path = maker.close()
    assert main([str(path), '--observer']) == 2
    assert '--observer needs the measured effort' in capsys.readouterr().err
