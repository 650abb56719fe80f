# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_check --range-seconds: a long bag as time-range tasks, merged = the unsplit run."""
import json
import re
import sys

from bagfactory import nightly_bag, URDF_DIR
from invdyn_ros import RobotModel
from invdyn_ros.bag.check import CheckOptions
from invdyn_ros.bag.fleet import ranges, runs as fleet
from invdyn_ros.cli.check import main
import pytest
import ray_local
from test_bag_fleet import assert_same
from test_bag_stream import rough_bag

ARM = (URDF_DIR / 'arm7.urdf').read_text()


@pytest.fixture(scope='module')
def arm():
    """Return the arm7 model with its tip link."""
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


@pytest.fixture(scope='module')
def long_bags(arm, tmp_path_factory):
    """Return two 6 s nights at 500 Hz (jittered stamps, accelerations to be estimated)."""
    root = tmp_path_factory.mktemp('long')
    for day in (0, 1):
        nightly_bag(root / f'night{day}', arm, ARM, day, seconds=6.0, friction=0.5)
    return root


def run_json(capsys, *argv):
    """Run invdyn_check --json in-process; return (status, parsed output, stderr)."""
    rc = main([*map(str, argv), '--json'])
    out = capsys.readouterr()
    return rc, (json.loads(out.out) if out.out.strip() else None), out.err


def test_windows_cover_the_bag_once(long_bags):
    """Windows are consecutive, the first open below and the last open above."""
    got = ranges.windows(str(long_bags / 'night0'), 1.5)
    assert got == [(None, 1.5), (1.5, 3.0), (3.0, 4.5), (4.5, None)]
    assert ranges.windows(str(long_bags / 'night0'), 100.0) == [(None, None)]
    assert ranges.windows(str(long_bags / 'night0'), 2.0, 1.0, 4.0) == [(1.0, 3.0), (3.0, 4.0)]


def test_local_split_equals_unsplit(long_bags, capsys):
    """Two bags in 1.5 s ranges on two processes: the unsplit JSON list, to 1e-12."""
    rc, whole, err = run_json(capsys, long_bags, '--jobs', '1')
    assert rc == 0, err
    rc, split, err = run_json(capsys, long_bags, '--jobs', '2', '--range-seconds', '1.5')
    assert rc == 0, err
    assert_same(split, whole)
    rc, one, err = run_json(capsys, long_bags / 'night1', '--range-seconds', '0.7')
    assert rc == 0, err
    assert_same(one, {k: v for k, v in whole[1].items() if k != 'error'})


@pytest.mark.parametrize('options', [
    {'accel_source': 'estimate'}, {'reference_topic': '/reference_torques'}],
    ids=['estimate', 'topics-reference'])
def test_split_on_a_rough_bag(arm, tmp_path, options):
    """
    Jitter, gaps, missing partners, small chunks and contexts (ranges read from a seek point).

    The 0.25 s ranges put edges inside fit windows and wrench gaps, and one range, [1.0, 1.25),
    inside the joint states' gap (no sample: left out of the merge). Counts in notes add up.
    """
    bag = str(rough_bag(tmp_path / 'rough', arm))
    opts = CheckOptions(bag=bag, tip_link='tool0', chunk=61, context=0.2, **options)
    work = fleet.tasks([bag], opts, None, True)
    whole = fleet.run_local(work, 1)
    parts, groups = ranges.split(work, 0.25)
    assert groups == [len(parts)] and len(parts) >= 16
    items = fleet.run_local(parts, 1)
    empty = [i['error'] for i in items if i['error']]  # [1.0, 1.25) in the gap, after 4 s
    assert empty and all(e.endswith('holds no joint state') for e in empty), empty
    split = ranges.merge(items, groups)
    assert len([n for n in whole[0]['notes'] if re.search(r'\b[1-9]\d* joint states', n)]) >= 1
    assert_same(split, whole)


def test_a_failed_range_fails_the_bag(long_bags, tmp_path, capsys):
    """A bag that cannot be read is one failed row, not one per range."""
    (tmp_path / 'bad.mcap').write_bytes(b'not a bag' * 100)
    rc, items, err = run_json(capsys, long_bags / 'night0', tmp_path / 'bad.mcap',
                              '--range-seconds', '1.5', '--jobs', '1')
    assert rc == 2 and len(items) == 2
    assert items[0]['error'] is None and items[1]['error'] and 'bad.mcap' in items[1]['error']
    assert '_summary' not in items[0]
    rc, _, err = run_json(capsys, long_bags, '--range-seconds', '0')
    assert rc == 2 and '--range-seconds must be > 0' in err


def test_ray_split_equals_local_split(long_bags, capsys):
    """Range tasks on a local Ray cluster (loopback only) give the local split's JSON."""
    pytest.importorskip('ray', reason='Ray is an optional extra: pip install "invdyn_ros[ray]"')
    rc, local, err = run_json(capsys, long_bags, '--jobs', '1', '--range-seconds', '1.5')
    assert rc == 0, err
    done = ray_local.run(2, [sys.executable, '-m', 'invdyn_ros.cli.check', str(long_bags),
                             '--json', '--ray', '{address}', '--range-seconds', '1.5'])
    assert done.returncode == 0, done.stderr
    assert_same(json.loads(done.stdout), local)
