# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check in chunks equals invdyn_check on the whole bag, and holds a bounded part of it.

The bags are made so that chunk edges fall inside every kind of window: the velocity fit's
(+-25 ms: chunks of 1 to 333 joint states at 500 Hz), gaps in the joint states (the fit's
windows grow across them), receive times jittered so that header stamps are out of bag order,
accelerations missing or with stamps that match no joint state (paired by receive time), tip
wrenches with gaps longer than their timeout in three frames, reference messages missing.
"""
from bagfactory import BagMaker, excitation, oracle_torques, URDF_DIR, wrenches
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import BagReader, msgs
from invdyn_ros.bag.check import check, CheckOptions, stream, to_json
import numpy as np
import pytest

ARM = (URDF_DIR / 'arm7.urdf').read_text()
WHOLE = 10 ** 9  # a chunk larger than any test bag: the whole-bag computation
CHUNKS = (1, 7, 50, 333)


@pytest.fixture(scope='module')
def arm():
    """Return the arm7 model with its tip link."""
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


def rough_bag(path, arm, duration=4.0, zero_stamps_after=None, seed=3, states_until=None):
    """
    Write a bag with jitter, gaps and missing partners on every topic; return its path.

    Joint states at 500 Hz (stamps jittered by 30 % of their spacing, receive times by up to
    3 ms more, so stamps are out of bag order), with a 0.3 s gap and a sparse stretch;
    accelerations for 90 % of them (5 % with a stamp of no joint state), none for 0.2 s; tip
    wrenches with every fifth, in '', link5 and tool0 frames, none for 0.4 s; reference
    efforts for 95 %.
    `zero_stamps_after` [s]: joint states after it carry no header stamp. `states_until` [s]:
    no joint states (and references) after it; the other topics go on.
    """
    rng = np.random.default_rng(seed)
    traj = excitation(7, duration=duration, rate=500.0, jitter=0.3, amplitude=0.3, seed=seed)
    keep = ~((traj.t > 1.0) & (traj.t < 1.3))
    keep &= ~((traj.t > 2.0) & (traj.t < 2.2) & (np.arange(len(traj.t)) % 7 != 0))
    w = wrenches(len(traj.t))
    tau = oracle_torques(ARM, arm, traj, w)
    maker = BagMaker(path)
    stamps = BagMaker.T0 + np.round(traj.t * 1e9).astype(np.int64)
    maker.string('/robot_description', int(stamps[0]) - 10 ** 6, ARM)
    frames = ['', 'link5', 'tool0']
    for k in np.flatnonzero(keep):
        stamp = int(stamps[k])
        log = stamp + 200_000 + int(rng.integers(0, 3_000_000))
        header = 0 if zero_stamps_after is not None and traj.t[k] > zero_stamps_after else stamp
        states = states_until is None or traj.t[k] <= states_until
        if states:
            maker.joint_state('/joint_states', log, header, arm.joint_names, traj.q[k],
                              traj.v[k], tau[k])
        if rng.random() < 0.9 and not 3.2 < traj.t[k] < 3.4:
            off = 1 if rng.random() < 0.05 else 0
            maker.trajectory('/desired_accelerations', log + int(rng.integers(-2, 3) * 10 ** 5),
                             stamp + off, arm.joint_names, traj.a[k])
        if k % 5 == 0 and not 2.5 < traj.t[k] < 2.9:
            maker.wrench('/tip_wrench', log - 1000, stamp, frames[(k // 5) % 3], w[k])
        if rng.random() < 0.95 and states:
            maker.joint_state('/reference_torques', log + 500, stamp, arm.joint_names,
                              effort=tau[k])
    return maker.close()


def run(bag, chunk, **options):
    """Check `bag` in chunks of `chunk` joint states (context 0.2 s), keeping the samples."""
    return check(CheckOptions(str(bag), chunk=chunk, context=0.2, keep_samples=True,
                              **options))


def assert_same(chunked, whole):
    """Per-sample inputs and torques equal to 1e-12, statistics to 1e-12 relative."""
    for key in ('q', 'v', 'a', 'wrench', 'compared'):
        a, b = chunked.inputs[key], whole.inputs[key]
        assert (a is None) == (b is None), key
        if a is not None:
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(chunked.all_computed, whole.all_computed, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(chunked.all_stamps, whole.all_stamps)
    np.testing.assert_allclose(chunked.time, whole.time, rtol=0, atol=1e-12)
    a, b = to_json(chunked), to_json(whole)
    for key in ('rms_error', 'max_abs_error', 'correlation', 'reference_rms', 'duration'):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=0, err_msg=key)
    for key in ('samples', 'notes', 'acceleration', 'reference', 'joint_names', 'truncated'):
        assert a[key] == b[key], key


@pytest.fixture(scope='module')
def rough(arm, tmp_path_factory):
    """Return the rough bag of `rough_bag`."""
    return rough_bag(tmp_path_factory.mktemp('rough') / 'rough', arm)


@pytest.mark.parametrize('options', [
    {'tip_link': 'tool0', 'accel_source': 'estimate'},
    {'tip_link': 'tool0'},
    {'tip_link': 'tool0', 'reference_topic': '/reference_torques'},
    {'tip_link': 'tool0', 'accel_source': 'estimate', 'reference_topic': '/reference_torques'},
], ids=['estimate', 'topics', 'reference', 'estimate-reference'])
def test_chunked_equals_whole_bag(rough, options):
    """Any chunk size gives the whole-bag numbers, edges inside windows, gaps and jitter."""
    whole = run(rough, WHOLE, **options)
    with BagReader(rough) as reader:
        states = [s for t, _, s in reader.messages(['/joint_states'])]
    assert whole.all_stamps.size == len(states)
    assert np.any(np.diff(whole.all_stamps) < 0), 'stamps must be out of bag order'
    if 'reference_topic' in options:
        assert 0 < int(np.sum(~whole.inputs['compared'])) < 0.1 * len(states)
    if options.get('accel_source') != 'estimate':
        assert 'by receive time' in whole.acceleration_source
        assert any('zero used' in n for n in whole.notes)
    for chunk in CHUNKS:
        assert_same(run(rough, chunk, **options), whole)


def test_estimate_matches_the_whole_record_fit(rough):
    """The chunked fit is the whole record's fit: estimate_acceleration on all stamps at once."""
    from invdyn_ros.bag.check import estimate_acceleration
    result = run(rough, 7, accel_source='estimate', tip_link='tool0')
    stamps = result.all_stamps
    order = np.argsort(stamps, kind='stable')
    t = (stamps[order] - stamps[0]) * 1e-9
    a = np.empty_like(result.inputs['v'])
    a[order] = estimate_acceleration(t, result.inputs['v'][order])
    np.testing.assert_allclose(result.inputs['a'], a, rtol=0, atol=1e-9)


def test_stamps_unset_part_way_restart_the_pass(arm, tmp_path):
    """Joint states without stamps late in the bag: receive times for all, chunked or not."""
    path = rough_bag(tmp_path / 'zeros', arm, zero_stamps_after=3.0)
    whole = run(path, WHOLE, accel_source='estimate', tip_link='tool0')
    assert whole.acceleration_source.endswith('receive times)')
    passes = []

    class Counting(stream.Pass):

        def run(self):
            passes.append(self)
            return super().run()
    original = stream.Pass
    try:
        from invdyn_ros.bag.check import checker as check_module
        check_module.Pass = Counting
        chunked = run(path, 50, accel_source='estimate', tip_link='tool0')
    finally:
        check_module.Pass = original
    assert len(passes) == 2  # the zero stamps were seen after chunks were computed
    assert_same(chunked, whole)


def test_output_bag_is_the_same_for_any_chunk(arm, rough, tmp_path):
    """--output written as the check reads: the same messages in the same order."""
    def messages(path):
        with BagReader(path) as reader:
            return [(t, s, bytes(r)) for t, s, r in reader.messages()]
    check(CheckOptions(str(rough), tip_link='tool0', output=str(tmp_path / 'whole'),
                       chunk=WHOLE))
    check(CheckOptions(str(rough), tip_link='tool0', output=str(tmp_path / 'chunked'),
                       chunk=7, context=0.2))
    whole, chunked = messages(tmp_path / 'whole'), messages(tmp_path / 'chunked')
    assert [m[:2] for m in chunked] == [m[:2] for m in whole]  # topics and log times, in order
    computed = [i for i, m in enumerate(whole) if m[0] == '/computed_torques']
    assert all(chunked[i][2] == whole[i][2] for i in range(len(whole)) if i not in computed)
    # The batched RNEA kernel may round differently in another batch: torques to 1e-12 N m.
    series = [msgs.joint_series([(0, m[i][2]) for i in computed], arm.joint_names, 'out',
                                fields=('effort',)) for m in (chunked, whole)]
    np.testing.assert_array_equal(series[0].stamp_ns, series[1].stamp_ns)
    np.testing.assert_allclose(series[0].values['effort'], series[1].values['effort'],
                               rtol=0, atol=1e-12)
    with BagReader(rough) as reader:
        count = reader.topics['/joint_states'].count
        assert len(whole) == reader.message_count + count
    assert sum(t == '/computed_torques' for t, _, _ in whole) == count


@pytest.mark.parametrize('stop', [None, 2.0], ids=['states-throughout', 'states-stop'])
def test_held_rows_do_not_grow_with_the_bag(arm, tmp_path, stop):
    """
    What a pass holds depends on the chunk and context, not on the bag's length.

    Also when the joint states stop part-way and the other topics go on (`stop` [s]): the
    messages waiting for the output bag and the partners stay bounded too.
    """
    from invdyn_ros.bag.check import OutputBag
    peaks = {}
    for seconds in (4.0, 12.0):
        path = rough_bag(tmp_path / f'b{seconds:g}', arm, duration=seconds, states_until=stop)
        peak = [0, 0]

        class Watching(stream.Pass):

            def _advance(self, last_log, final):
                peak[0] = max(peak[0], *(len(r.log) for r in self.rows.values()),
                              *(len(p) for p in self.pending.values()))
                peak[1] = max(peak[1], len(self.output.queue))
                super()._advance(last_log, final)
        with BagReader(path) as reader:
            from invdyn_ros.bag.check import checker as check_module
            opts = CheckOptions(str(path), tip_link='tool0', chunk=100, context=0.2)
            output = OutputBag(reader, str(tmp_path / f'out{seconds:g}'))
            result = Watching(reader, check_module._plan(opts, reader), output).run()
            output.close()
        assert result.samples > 0.7 * (stop or seconds) * 500
        peaks[seconds] = peak
    # 100 pending + 100 computing + 0.2 s before and after at 500 Hz, whatever the length;
    # the output waits for at most 4 chunks' worth of messages plus the context.
    assert peaks[12.0][0] == pytest.approx(peaks[4.0][0], abs=30), peaks
    assert peaks[12.0][0] < 100 + 100 + 2 * 0.2 * 500 + 50, peaks
    assert peaks[12.0][1] == pytest.approx(peaks[4.0][1], rel=0.2), peaks
    assert peaks[12.0][1] < 4 * 100 * 4 + 0.2 * 500 * 4 * 2, peaks
