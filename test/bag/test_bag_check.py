# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check on real bags made in tmp_path: formats, both acceleration modes, bad input."""
import json
from pathlib import Path
import shutil
import subprocess
import sys

from bagfactory import excitation, make_bag, oracle_torques, Trajectory, URDF_DIR, wrenches
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import fastcdr, msgs
from invdyn_ros.bag.bagio.bags import BagReader, ros2_typestore
from invdyn_ros.cli.check import main
import numpy as np
import pytest

ARM = (URDF_DIR / 'arm7.urdf').read_text()
HAND = (URDF_DIR / 'hand.urdf').read_text()


@pytest.fixture(scope='module')
def arm():
    """Return the arm7 model with its tip link."""
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


@pytest.fixture(scope='module')
def traj():
    """Return a 3 s, 500 Hz, jittered excitation of seven joints."""
    return excitation(7, duration=3.0, rate=500.0, jitter=0.3, amplitude=0.3)


def run_json(capsys, *argv) -> tuple:
    """Run invdyn_check --json in-process; return (exit status, parsed JSON or None, stderr)."""
    rc = main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    lines = [ln for ln in out.out.splitlines() if ln.strip()]
    assert len(lines) <= 1, f'--json printed more than one line: {out.out}'
    return rc, (json.loads(lines[0]) if lines else None), out.err


def run_refused(capsys, tmp_path, *argv) -> str:
    """
    Run invdyn_check on bad input with --output and --plot; return stderr.

    It must exit 2 and print no report, and neither output (nor a temporary file of either)
    may appear: bad input writes nothing.
    """
    out_dir = tmp_path / 'refused'
    out_dir.mkdir(exist_ok=True)
    rc = main([*map(str, argv), '--output', str(out_dir / 'out'), '--plot',
               str(out_dir / 'check.png')])
    out = capsys.readouterr()
    assert rc == 2, out.err
    assert out.out == '', out.out
    assert not list(out_dir.iterdir()), list(out_dir.iterdir())
    return out.err


@pytest.mark.parametrize('storage,accel_type', [
    ('mcap', 'trajectory'), ('mcap', 'joint_state'), ('sqlite3', 'trajectory'),
    ('ros1', 'trajectory'), ('ros1', 'joint_state')])
def test_formats_and_accel_topic(tmp_path, capsys, arm, traj, storage, accel_type):
    """Effort made by the model is matched to round-off in all three bag formats."""
    path = tmp_path / ('arm.bag' if storage == 'ros1' else 'arm')
    w = wrenches(len(traj.t))
    make_bag(path, arm, traj, xml=ARM, storage=storage, wrench=w, wrench_frame='tool0',
             accel_type=accel_type)
    rc, report, err = run_json(capsys, path)
    assert rc == 0, err
    assert report['samples'] == len(traj.t)
    assert report['joint_names'] == list(arm.joint_names)
    for key in ('rms_error', 'max_abs_error', 'reference_rms', 'correlation'):
        assert len(report[key]) == 7
    assert max(report['max_abs_error']) < 1e-9
    assert report['reference'] == '/joint_states effort'
    assert report['acceleration'].startswith('/desired_accelerations')
    assert min(report['reference_rms']) > 0.01


def test_estimated_accelerations_within_bound(tmp_path, capsys, arm, traj):
    """Without an acceleration topic the velocity fit is used; torque errors stay small."""
    path = make_bag(tmp_path / 'noacc', arm, traj, xml=ARM, accel=False)
    rc, report, err = run_json(capsys, path)
    assert rc == 0, err
    assert report['acceleration'].startswith('estimated')
    rel = np.array(report['rms_error']) / np.array(report['reference_rms'])
    assert np.all(rel < 5e-3), rel
    # Forcing the estimate on a bag that has the topic gives the same answer.
    path2 = make_bag(tmp_path / 'acc', arm, traj, xml=ARM)
    rc, forced, _ = run_json(capsys, path2, '--accel-source', 'estimate')
    assert rc == 0
    np.testing.assert_allclose(forced['rms_error'], report['rms_error'], rtol=1e-9)


def test_reference_topic_urdf_file_table_plot_output(tmp_path, capsys, arm, traj):
    """--reference-topic, --urdf, the table, --plot and --output (readable, with the new topic)."""
    path = make_bag(tmp_path / 'ref', arm, traj, urdf=ARM, effort=False,
                    reference_topic='/reference', wrench=wrenches(len(traj.t)),
                    wrench_frame='tool0')
    png, out = tmp_path / 'check.png', tmp_path / 'out'
    rc = main([str(path), '--urdf', str(URDF_DIR / 'arm7.urdf'), '--reference-topic',
               '/reference', '--plot', str(png), '--output', str(out)])
    text = capsys.readouterr().out
    assert rc == 0
    assert 'joint7' in text and 'rms_error' in text and f'{len(traj.t)} samples' in text
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    with BagReader(out) as reader:
        assert reader.kind == 'rosbag2' and reader.problem is None
        assert reader.topics['/computed_torques'].count == len(traj.t)
        assert reader.topics['/joint_states'].count == len(traj.t)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith('.out.')]
    # The output bag checks against its own computed topic.
    rc, report, _ = run_json(capsys, out, '--urdf', URDF_DIR / 'arm7.urdf', '--reference-topic',
                             '/computed_torques')
    assert rc == 0 and max(report['max_abs_error']) == 0.0


@pytest.mark.parametrize('frame', ['link5', 'link0', 'hand'])
def test_tip_wrench_in_another_links_frame(tmp_path, capsys, arm, traj, frame):
    """
    Wrenches in a non-tip link's frame are moved to the tip before J^T F is added.

    The efforts are Pinocchio's, with the wrench re-expressed by Pinocchio's kinematics; a
    model that added the wrench as if it were given in the tip frame fails by newtons.
    """
    w = wrenches(len(traj.t))
    path = make_bag(tmp_path / 'arm', arm, traj, xml=ARM, wrench=w, wrench_frame=frame)
    rc, report, err = run_json(capsys, path, '--tip-link', 'tool0')
    assert rc == 0, err
    assert max(report['max_abs_error']) < 1e-9
    assert any(n.startswith('tip wrench from /tip_wrench on tool0') for n in report['notes'])
    wrong = oracle_torques(ARM, arm, traj, w) - oracle_torques(ARM, arm, traj, w, frame)
    assert np.max(np.abs(wrong)) > 0.1  # the frame matters: the test can fail


def test_tree_robot_with_mimic_joints(tmp_path, capsys):
    """The hand (tree with mimic joints) checks like a chain."""
    hand = RobotModel.from_urdf_string(HAND)
    tr = excitation(hand.nq, duration=1.0, rate=500.0, amplitude=0.2)
    tr.q += 0.5
    path = make_bag(tmp_path / 'hand', hand, tr, xml=HAND)
    rc, report, err = run_json(capsys, path)
    assert rc == 0, err
    assert report['joint_names'] == list(hand.joint_names)
    assert max(report['max_abs_error']) < 1e-9


def test_truncated_mcap_reports_what_it_read(tmp_path, capsys, arm):
    """A cut-short MCAP file: report on the messages before the cut, then exit 2."""
    # rosbags writes 1 MiB chunks: 8 s make several, so a cut keeps whole chunks before it.
    traj = excitation(7, duration=8.0, rate=500.0, jitter=0.3, amplitude=0.3)
    src = make_bag(tmp_path / 'full', arm, traj, xml=ARM)
    for keep_metadata in (True, False):
        dst = tmp_path / f'cut{keep_metadata}'
        shutil.copytree(src, dst)
        mcap = dst / 'full.mcap'
        data = mcap.read_bytes()
        mcap.write_bytes(data[:int(len(data) * 0.7)])
        if not keep_metadata:
            (dst / 'metadata.yaml').unlink()
        rc, report, err = run_json(capsys, dst)
        assert rc == 2
        assert 0 < report['samples'] < len(traj.t)
        assert report['truncated'] and 'damaged' in err
        assert max(report['max_abs_error']) < 1e-9


def test_corrupt_and_missing_bags(tmp_path, capsys, arm, traj):
    """Garbage, missing paths and truncated sqlite3 files exit 2 with a message naming them."""
    rc, _, err = run_json(capsys, tmp_path / 'nope')
    assert rc == 2 and 'no such file' in err
    assert 'no such file' in run_refused(capsys, tmp_path, tmp_path / 'nope')
    garbage = tmp_path / 'garbage'
    shutil.copytree(make_bag(tmp_path / 'g', arm, traj, xml=ARM), garbage)
    (garbage / 'g.mcap').write_bytes(np.random.default_rng(0).bytes(50000))
    rc, _, err = run_json(capsys, garbage)
    assert rc == 2 and str(garbage) in err
    assert str(garbage) in run_refused(capsys, tmp_path, garbage)
    sq = make_bag(tmp_path / 'sq', arm, traj, xml=ARM, storage='sqlite3')
    db = next(sq.glob('*.db3'))
    db.write_bytes(db.read_bytes()[:len(db.read_bytes()) // 3])
    rc, report, err = run_json(capsys, sq)
    assert rc == 2 and str(sq) in err
    assert report is None or report['samples'] < len(traj.t)


def test_missing_topic_and_wrong_joint_names(tmp_path, capsys, arm, traj):
    """No joint states topic, no description, or names that are not the URDF's: exit 2."""
    path = make_bag(tmp_path / 'b', arm, traj, xml=ARM)
    rc, _, err = run_json(capsys, path, '--joint-states-topic', '/other')
    assert rc == 2 and '/other' in err and '/joint_states' in err
    rc, _, err = run_json(capsys, path, '--reference-topic', '/missing')
    assert rc == 2 and '/missing' in err
    names = [f'arm_{n}' for n in arm.joint_names]
    bad = make_bag(tmp_path / 'names', arm, traj, xml=ARM, names=names)
    rc, _, err = run_json(capsys, bad)
    assert rc == 2 and 'do not match the URDF' in err and 'joint1' in err
    nodesc = make_bag(tmp_path / 'nodesc', arm, traj, urdf=ARM)
    rc, _, err = run_json(capsys, nodesc)
    assert rc == 2 and '/robot_description' in err and '--urdf' in err
    # The same refusals in table mode, asked to write a bag and a plot: nothing is written.
    assert '/other' in run_refused(capsys, tmp_path, path, '--joint-states-topic', '/other')
    assert '/missing' in run_refused(capsys, tmp_path, path, '--reference-topic', '/missing')
    assert 'do not match the URDF' in run_refused(capsys, tmp_path, bad)
    assert '--urdf' in run_refused(capsys, tmp_path, nodesc)


def test_never_imports_rclpy(tmp_path, arm, traj):
    """The check runs in a fresh interpreter without rclpy ever being imported."""
    path = make_bag(tmp_path / 'b', arm, traj, xml=ARM)
    code = ('import sys\nfrom invdyn_ros.cli.check import main\n'
            f'rc = main([{str(path)!r}, "--json"])\n'
            'assert rc == 0, rc\n'
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rpyutils"))\n'
            'assert not bad, bad\nprint("no rclpy")\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).parent)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith('no rclpy')


def test_bulk_decoding_matches_rosbags():
    """Bulk decoding (fastcdr) reads mixed layouts exactly as rosbags decodes them."""
    store = ros2_typestore()
    types = store.types

    def header(ns, frame):
        stamp = types['builtin_interfaces/msg/Time'](sec=ns // 10 ** 9, nanosec=ns % 10 ** 9)
        return types['std_msgs/msg/Header'](stamp=stamp, frame_id=frame)

    rng = np.random.default_rng(7)
    names = ['a', 'bb', 'ccc']
    raws, objs = [], []
    for k in range(60):
        order = list(rng.permutation(names)) if k % 3 else names
        frame = 'base' if k % 4 else ''
        js = types[msgs.JOINT_STATE](
            header=header(10 ** 9 * k + 17, frame), name=order,
            position=rng.normal(size=3), velocity=rng.normal(size=3),
            effort=rng.normal(size=3) if k % 5 else np.zeros(0))
        raws.append(bytes(store.serialize_cdr(js, msgs.JOINT_STATE)))
        objs.append(js)
    items_raw = [(k, r) for k, r in enumerate(raws)]
    items_obj = [(k, o) for k, o in enumerate(objs)]
    fast = msgs.joint_series(items_raw, names, 'here', fields=('position', 'velocity'))
    slow = msgs.joint_series(items_obj, names, 'here', fields=('position', 'velocity'))
    np.testing.assert_array_equal(fast.stamp_ns, slow.stamp_ns)
    for f in ('position', 'velocity'):
        np.testing.assert_array_equal(fast.values[f], slow.values[f])
    assert msgs.joint_series(items_raw, names, 'here').values['effort'] is None
    vec = types['geometry_msgs/msg/Vector3']
    wraw, wobj = [], []
    for k in range(20):
        w = rng.normal(size=6)
        msg = types[msgs.WRENCH_STAMPED](
            header=header(k, 'tool' * (k % 3)),
            wrench=types['geometry_msgs/msg/Wrench'](force=vec(*w[3:]), torque=vec(*w[:3])))
        wraw.append((k, bytes(store.serialize_cdr(msg, msgs.WRENCH_STAMPED))))
        wobj.append((k, msg))
    a, b = msgs.wrench_series(wraw), msgs.wrench_series(wobj)
    np.testing.assert_array_equal(a.wrench, b.wrench)
    assert a.frames == b.frames
    np.testing.assert_array_equal(a.stamp_ns, b.stamp_ns)
    assert fastcdr.joint_state_layout(b'\x00\x00' + raws[0][2:]) is None  # big-endian flag


def test_sparse_partial_accelerations_follow_the_node(tmp_path, capsys, arm, traj):
    """
    Held accelerations expire after --accel-timeout; unnamed joints get zero (as the node).

    Accelerations for joints 1-4 only arrive at 4 Hz with their own stamps, so most joint states
    pair with the latest one, and those more than 0.1 s after it with zero.
    """
    from bagfactory import BagMaker
    maker = BagMaker(tmp_path / 'sparse')
    stamps = BagMaker.T0 + np.round(traj.t * 1e9).astype(np.int64)
    maker.string('/robot_description', int(stamps[0]) - 1, ARM)
    named = list(arm.joint_names[:4])
    held, expected_a = None, np.zeros_like(traj.a)
    for k, stamp in enumerate(stamps):
        if k % 125 == 3:
            held = (int(stamp), traj.a[k, :4].copy())
            maker.trajectory('/desired_accelerations', int(stamp) + 10, int(stamp), named,
                             held[1])
        if held is not None and stamp - held[0] <= 0.1e9:
            expected_a[k, :4] = held[1]
    tau = oracle_torques(ARM, arm, Trajectory(traj.t, traj.q, traj.v, expected_a))
    for k, stamp in enumerate(stamps):
        maker.joint_state('/joint_states', int(stamp) + 20, int(stamp), arm.joint_names,
                          traj.q[k], traj.v[k], tau[k])
    path = maker.close()
    rc, report, err = run_json(capsys, path)
    assert rc == 0, err
    assert max(report['max_abs_error']) < 1e-9
    assert report['acceleration'].endswith('(equal stamps (1488 by receive time))')
    assert any('zero used' in n for n in report['notes'])


def test_judge_sorts_answers(tmp_path, arm, traj):
    """explain.judge: right, mispaired (neighbour's or zero acceleration/wrench) and wrong."""
    from bagfactory import BagMaker
    from invdyn_ros.bag.check import judge
    w = wrenches(len(traj.t))
    path = make_bag(tmp_path / 'inputs', arm, traj, xml=ARM, wrench=w, wrench_frame='tool0')
    answers = oracle_torques(ARM, arm, traj, w)

    def at(k, a, wrench):  # Pinocchio's torque of sample k with another input
        one = Trajectory(traj.t[k:k + 1], traj.q[k:k + 1], traj.v[k:k + 1], a[None])
        return oracle_torques(ARM, arm, one, wrench[None])[0]
    answers[10] = at(10, traj.a[9], w[10])
    answers[20] = at(20, traj.a[23], w[18])
    answers[30] = at(30, np.zeros(7), w[30])
    answers[40] = at(40, traj.a[40], np.zeros(6))
    answers[50] *= 1.001
    # A player catching up after a stall: the acceleration 120 samples (0.24 s) behind.
    answers[300] = at(300, traj.a[180], w[300])
    answers[400] = at(400, traj.a[1000], w[400])   # 600 samples away: beyond MAX_LAG
    maker = BagMaker(tmp_path / 'answers')
    stamps = BagMaker.T0 + np.round(traj.t * 1e9).astype(np.int64)
    for k in range(len(traj.t)):
        if k != 60:  # one joint state goes unanswered
            maker.joint_state('/feedforward_torques', int(stamps[k]) + 5, int(stamps[k]),
                              arm.joint_names, effort=answers[k])
    verdict = judge(path, answers_bag=maker.close())
    assert (verdict.states, verdict.answered) == (len(traj.t), len(traj.t) - 1)
    assert list(verdict.mispaired) == [10, 20, 30, 40, 299]   # indices among the answered
    assert list(verdict.wrong) == [50, 399]
    assert verdict.right == len(traj.t) - 8
    assert 'WRONG' in verdict.line()


@pytest.mark.parametrize('option,topic', [
    ('--wrench-topic', '/joint_states'), ('--reference-topic', '/robot_description'),
    ('--joint-states-topic', '/robot_description'),
    ('--robot-description-topic', '/joint_states')])
def test_topic_of_the_wrong_type_is_refused(tmp_path, capsys, arm, traj, option, topic):
    """A topic of another message type is bad input (exit 2), never decoded as if it fitted."""
    path = tmp_path / 'arm'
    make_bag(path, arm, traj, xml=ARM)
    rc, report, err = run_json(capsys, path, option, topic, '--tip-link', 'tool0')
    assert rc == 2 and report is None
    assert option in err and topic in err and 'carries' in err
    err = run_refused(capsys, tmp_path, path, option, topic, '--tip-link', 'tool0')
    assert option in err and topic in err


def test_output_of_an_output_replaces_the_computed_topic(tmp_path, capsys, arm, traj):
    path = tmp_path / 'arm'
    make_bag(path, arm, traj, xml=ARM, wrench=wrenches(len(traj.t)), wrench_frame='tool0')
    first, second = tmp_path / 'first', tmp_path / 'second'
    assert run_json(capsys, path, '--output', first)[0] == 0
    assert run_json(capsys, first, '--accel-source', 'estimate', '--output', second)[0] == 0
    with BagReader(second) as reader:
        assert reader.topics['/computed_torques'].count == len(traj.t)


def test_unwritable_output_and_plot_exit_2(tmp_path, capsys, arm, traj):
    path = tmp_path / 'arm'
    make_bag(path, arm, traj, xml=ARM)
    (tmp_path / 'file').write_text('x')  # a path under a regular file: unwritable, even as root
    before = sorted(tmp_path.iterdir())
    rc, _, err = run_json(capsys, path, '--output', tmp_path / 'file' / 'out')
    assert rc == 2 and '--output' in err
    rc = main([str(path), '--plot', str(tmp_path / 'file' / 'p.png')])
    assert rc == 2 and '--plot' in capsys.readouterr().err
    assert sorted(tmp_path.iterdir()) == before  # no temporary output left beside them
    assert (tmp_path / 'file').read_text() == 'x'
