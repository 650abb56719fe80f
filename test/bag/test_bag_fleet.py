# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check on many bags: expansion, one table / JSON list, failures, --trend, --ray."""
import json
from pathlib import Path
import shutil
import subprocess
import sys

from bagfactory import nightly_bag, URDF_DIR
from invdyn_ros import RobotModel
from invdyn_ros.bag.fleet import runs as fleet
from invdyn_ros.cli.check import main
import numpy as np
import pytest
import ray_local

ARM = (URDF_DIR / 'arm7.urdf').read_text()
FRICTION = 0.5
"""[N m s/rad] more viscous friction on joint2 each night: the drift the trend must show."""


@pytest.fixture(scope='module')
def arm():
    """Return the arm7 model."""
    return RobotModel.from_urdf_string(ARM)


def night(path: Path, arm, day: int) -> Path:
    """Write night `day`: 2 s at 500 Hz, Pinocchio efforts plus joint2's growing friction."""
    return nightly_bag(path, arm, ARM, day, friction=FRICTION)


@pytest.fixture(scope='module')
def logs(arm, tmp_path_factory):
    """
    Return a fleet's log folder.

    robot_a/ holds two bag directories; robot_b/ a bag, two loose .mcap files and broken/, a
    bag whose MCAP file is garbage.
    """
    root = tmp_path_factory.mktemp('logs')
    night(root / 'robot_a' / 'day0', arm, 0)
    night(root / 'robot_a' / 'day1', arm, 1)
    night(root / 'robot_b' / 'day2', arm, 2)
    for day in (3, 4):
        bag = night(root / f'tmp{day}', arm, day)
        shutil.move(str(bag / f'tmp{day}.mcap'), root / 'robot_b' / f'loose{day}.mcap')
        shutil.rmtree(bag)
    broken = shutil.copytree(root / 'robot_a' / 'day0', root / 'robot_b' / 'broken')
    (broken / 'day0.mcap').write_bytes(np.random.default_rng(0).bytes(30000))
    return root


def run_json(capsys, *argv):
    """Run invdyn_check --json in-process; return (status, parsed output, stderr)."""
    rc = main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    return rc, (json.loads(out.out) if out.out.strip() else None), out.err


def assert_same(a, b, rtol=1e-12):
    """
    Assert two JSON reports equal: every string, count and key exactly, floats to ``rtol``.

    Not bit for bit: a process that compiled the kernels and one that loaded them from numba's
    disk cache can differ in the last bit of a torque (seen on fresh CI clones).
    """
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), (a.keys(), b.keys())
        for key in a:
            assert_same(a[key], b[key], rtol)
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), (a, b)
        for x, y in zip(a, b):
            assert_same(x, y, rtol)
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=rtol, abs=1e-15), (a, b)
    else:
        assert a == b, (a, b)


def test_expansion_of_directories_and_globs(logs):
    """Directories of bags are searched, globs matched, duplicates dropped, order kept."""
    a, b = logs / 'robot_a', logs / 'robot_b'
    everything = [str(a / 'day0'), str(a / 'day1'), str(b / 'broken'), str(b / 'day2'),
                  str(b / 'loose3.mcap'), str(b / 'loose4.mcap')]
    assert fleet.expand([str(logs)]) == (everything, False)
    assert fleet.expand([str(logs / '*' / 'day*')]) == (
        [str(a / 'day0'), str(a / 'day1'), str(b / 'day2')], False)
    assert fleet.expand([str(b / '*.mcap'), str(a), str(a / 'day0')]) == (
        [str(b / 'loose3.mcap'), str(b / 'loose4.mcap'), str(a / 'day0'), str(a / 'day1')],
        False)
    # One bag named itself is reported on its own; a glob is a list even for one match.
    assert fleet.expand([str(a / 'day0')]) == ([str(a / 'day0')], True)
    assert fleet.expand([str(b / 'loose3.mcap')]) == ([str(b / 'loose3.mcap')], True)
    assert fleet.expand([str(logs / 'nope')]) == ([str(logs / 'nope')], True)
    assert fleet.expand([str(a / 'day0*')]) == ([str(a / 'day0')], False)
    assert fleet.expand([str(logs / 'none*')]) == ([str(logs / 'none*')], False)


def test_split_recording_is_one_bag(tmp_path):
    """A directory of rosbag2's split files <name>_<N>.mcap (no metadata) is one recording."""
    rec = tmp_path / 'rec'
    rec.mkdir()
    for name in ('rec_0.mcap', 'rec_1.mcap'):
        (rec / name).write_bytes(b'')
    assert fleet.is_bag(rec)
    (rec / 'other.mcap').write_bytes(b'')
    assert not fleet.is_bag(rec)


def test_many_bags_one_corrupt(logs, capsys):
    """One table or JSON list; the corrupt bag is reported with its reason, exit status 2."""
    rc, items, err = run_json(capsys, logs, '--jobs', '2')
    assert rc == 2
    assert [Path(i['bag']).name for i in items] == ['day0', 'day1', 'broken', 'day2',
                                                    'loose3.mcap', 'loose4.mcap']
    broken = items[2]
    assert broken['error'] and 'broken' in broken['error'] and broken['start_time'] is None
    assert 'broken' in err
    good = [i for i in items if not i['error']]
    assert [i['start_time'][:10] for i in good] == ['2023-11-14', '2023-11-15', '2023-11-16',
                                                    '2023-11-17', '2023-11-18']
    for item in good:
        rc1, alone, _ = run_json(capsys, item['bag'])
        assert rc1 == 0
        assert_same({**alone, 'error': None}, item)  # the single-bag object plus `error`
        assert item['samples'] == 1000
    # Only joint2's residual grows night by night (the friction); the others stay small.
    rms = np.array([i['rms_error'] for i in good])
    assert np.all(np.diff(rms[:, 1]) > 0) and rms[-1, 1] > 10 * rms[0, 1]
    ref = np.array([i['reference_rms'] for i in good])
    assert np.all(np.delete(rms / ref, 1, axis=1) < 0.01)
    rc, _, _ = run_json(capsys, logs, '--jobs', '1')
    assert rc == 2
    assert main([str(logs)]) == 2
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith('invdyn_check: 6 bags, 5 checked, 1 failed')
    assert table[1].split()[:6] == ['bag', 'start', '(UTC)', 'duration', '[s]', 'samples']
    assert table[1].split()[6:] == list(RobotModel.from_urdf_string(ARM).joint_names)
    rows = {line.split()[0]: line.split() for line in table[2:]}
    assert rows[items[2]['bag']][1] == 'FAILED'
    day0 = rows[items[0]['bag']]
    assert day0[1] == items[0]['start_time'] and int(day0[3]) == 1000
    np.testing.assert_allclose([float(x) for x in day0[4:]], items[0]['rms_error'], rtol=1e-3)
    total = rows['all']
    assert total[1:3] == ['5', 'bags'] and int(total[4]) == 5000
    n = np.array([i['samples'] for i in good])
    rms = np.array([i['rms_error'] for i in good])
    np.testing.assert_allclose([float(x) for x in total[5:]],
                               np.sqrt((n[:, None] * rms ** 2).sum(0) / n.sum()), rtol=1e-3)
    assert any(line.startswith(f'FAILED bag {items[2]["bag"]}: ') for line in table)


def test_per_bag_plots_outputs_and_trend(logs, tmp_path, capsys):
    """--plot and --output name directories for many bags; --trend plots RMS over start."""
    a = logs / 'robot_a'
    rc = main([str(a), '--jobs', '1', '--plot', str(tmp_path / 'plots'), '--output',
               str(tmp_path / 'out'), '--trend', str(tmp_path / 'trend.png')])
    out = capsys.readouterr().out
    assert rc == 0 and f'trend: {tmp_path / "trend.png"}' in out
    assert sorted(p.name for p in (tmp_path / 'plots').iterdir()) == ['day0.png', 'day1.png']
    assert sorted(p.name for p in (tmp_path / 'out').iterdir()) == ['day0', 'day1']
    assert (tmp_path / 'trend.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    rc, items, _ = run_json(capsys, tmp_path / 'out', '--reference-topic', '/computed_torques')
    assert rc == 0 and all(max(i['max_abs_error']) < 1e-12 for i in items)
    from invdyn_ros.bag.fleet import trend
    assert trend(items + [{'bag': 'x', 'start_time': None, 'error': 'bad'}],
                 str(tmp_path / 't2.png')) == 2


def test_ray_missing_exits_2_with_how_to_install(logs):
    """Without Ray importable, --ray exits 2 and says how to install the extra."""
    code = ('import sys\nsys.modules["ray"] = None\nfrom invdyn_ros.cli.check import main\n'
            f'sys.exit(main([{str(logs)!r}, "--ray", "auto"]))\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2, done.stderr
    assert 'pip install "invdyn_ros[ray]"' in done.stderr


def test_ray_equals_local(logs, capsys):
    """The bags as tasks on a local Ray cluster (loopback only): the local run's JSON exactly."""
    pytest.importorskip('ray', reason='Ray is an optional extra: pip install "invdyn_ros[ray]"')
    rc, local, _ = run_json(capsys, logs, '--jobs', '1')
    assert rc == 2
    done = ray_local.run(2, [sys.executable, '-m', 'invdyn_ros.cli.check', str(logs),
                             '--json', '--ray', '{address}'])
    assert done.returncode == 2, done.stderr
    assert_same(json.loads(done.stdout), local)
