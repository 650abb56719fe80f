# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The chunked pass of invdyn_check: read, pair, estimate, compute and summarise in bounded memory.

Joint states are taken in chunks of `CheckOptions.chunk` messages (bag order). A chunk is
computed once the messages logged up to `context` (CONTEXT_S) seconds after its last joint state
have been read, and those logged as long before its first one are still held: its accelerations
(topic partners, or the velocity fit's windows), tip wrenches and references are paired from
that context exactly as from the whole bag, so every sample's inputs are bit for bit the
whole-bag ones (its torque and the statistics differ by round-off: the batched kernel and the
sums round by batch). What is held is the chunk and its context, whatever the bag's length.

Two facts about the whole bag decide how the samples are paired: whether a topic's header
stamps are all set (else receive times are used), and the tip link. The tip link is found
before the pass; the stamps are taken to be set until a message shows one that is not, and if
that happens after chunks were computed the pass starts again (`Restart`) with the corrected
assumption, so the answer is always the whole-bag one.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import gc
import sys
from typing import Any, Optional

from invdyn_ros.bag import extras
from invdyn_ros.bag.bagio import align, msgs
from invdyn_ros.bag.bagio.bags import BagReader
from invdyn_ros.bag.check import desired, observe
from invdyn_ros.bag.check.accel import local_fit
from invdyn_ros.bag.check.result import CheckResult
from invdyn_ros.bag.check.stats import Summary
from invdyn_ros.errors import BagError, InvdynError
import numpy as np

CHUNK = 10_000
"""Joint states per chunk by default (10 s at 1 kHz): memory is a few chunks' worth."""
CONTEXT_S = 5.0
"""[s] of messages held before and read after a chunk; a partner logged further away from its
joint state than this is not found (real bags log them within milliseconds)."""
MIN_POINTS = 5
"""The velocity fit's smallest window (as `estimate_acceleration`'s default)."""
PROGRESS_MIN_MESSAGES = 20000
"""Bags with fewer messages than this finish too fast for a progress bar to help."""
EMPTY_WINDOW = 'holds no joint state'
"""The end of the error of a --start/--end window without samples (a time range's task may)."""
PLOT_POINTS = 20000
"""At most this many compared samples are kept for --plot (every k-th one)."""


class Restart(Exception):
    """A topic's stamps turned out unset after chunks were computed: pass again."""

    def __init__(self, by_stamp: dict[str, bool]) -> None:
        """Carry the corrected stamp flags."""
        super().__init__('restart')
        self.by_stamp = by_stamp


@dataclass
class Plan:
    """What a pass needs, decided before it starts (only `by_stamp` changes on a restart)."""

    args: Any
    """The CheckOptions."""
    model: Any
    joint_topic: str
    accel_topic: Optional[str]
    wrench_topic: Optional[str]
    reference_topic: Optional[str]
    by_stamp: dict[str, bool] = field(default_factory=dict)

    @property
    def topics(self) -> list[str]:
        """Return the topics read, joint states first."""
        return [t for t in (self.joint_topic, self.accel_topic, self.wrench_topic,
                            self.reference_topic) if t]


class _Rows:
    """The decoded messages of one topic that are held: log, stamp [ns], named value arrays."""

    def __init__(self, width: int) -> None:
        self.width = width  # joint values per row
        self.first = 0  # index in the topic of row 0
        self.log = np.zeros(0, dtype=np.int64)
        self.stamp = np.zeros(0, dtype=np.int64)
        self.values: dict[str, np.ndarray] = {}

    @property
    def end(self) -> int:
        return self.first + int(self.log.shape[0])

    def extend(self, log: np.ndarray, stamp: np.ndarray, values: dict) -> None:
        self.log = np.concatenate([self.log, log])
        self.stamp = np.concatenate([self.stamp, stamp])
        for key, rows in values.items():
            old = self.values.get(key)
            self.values[key] = rows if old is None else np.concatenate([old, rows])

    def take(self, key: str, idx: np.ndarray) -> np.ndarray:
        """Return rows `idx` of values `key`; placeholders while none is held (all stale)."""
        values = self.values.get(key)
        if values is not None and values.shape[0]:
            return values[idx]
        if key == 'frame':
            return np.full(idx.shape, '', dtype=object)
        return np.zeros((idx.size, 6 if key == 'wrench' else self.width))

    def keep_from(self, row: int) -> None:
        """Drop the rows before topic index `row`."""
        cut = max(0, row - self.first)
        if cut:
            self.first += cut
            self.log, self.stamp = self.log[cut:], self.stamp[cut:]
            self.values = {k: v[cut:] for k, v in self.values.items()}


class Pass:
    """One pass over a bag; `run` returns the CheckResult."""

    def __init__(self, reader: BagReader, plan: Plan, output=None) -> None:
        """Prepare to read `reader` as `plan` says, writing to an OutputBag `output` if any."""
        self.reader, self.plan, self.output = reader, plan, output
        args = plan.args
        self.where = f'bag {reader.path}'
        self.names = plan.model.joint_names
        self.chunk = max(1, int(args.chunk))
        self.context_ns = int(max(args.context, 4 * args.accel_window) * 1e9)
        for topic in plan.topics:
            plan.by_stamp.setdefault(topic, True)
        self.rows = {t: _Rows(len(self.names)) for t in plan.topics}
        self.pending: dict[str, list] = {t: [] for t in plan.topics}
        self.next_row = 0  # first joint state not computed yet
        self.chunks_done = 0
        self.t0: Optional[int] = None
        self.summary = Summary.empty(len(self.names))
        self.counts = dict.fromkeys(('states', 'accel_stale', 'accel_by_log', 'wrench_stale',
                                     'skipped'), 0)
        self.accel_field: set = set()
        self.frames: set = set()
        self.distinct: set = set()  # up to three distinct fit times (the fit needs three)
        total = reader.topics[plan.joint_topic].count
        self.stride = max(1, total // PLOT_POINTS)
        self.shown: list = []
        self.kept: Optional[list] = [] if args.keep_samples else None
        # --start/--end [s]: compared samples start <= t < end; without --output the pass
        # reads from just before the window to just after it (`_bounds`).
        self.start = getattr(args, 'start', None)
        self.end = getattr(args, 'end', None)
        self.first_js: Optional[tuple] = None  # (stamp, log) [ns] of the first joint state
        self.desired: Optional[desired.Tracker] = None  # a JointTrajectory topic's
        if plan.accel_topic and reader.topics[plan.accel_topic].msgtype == msgs.JOINT_TRAJECTORY:
            self.desired = desired.Tracker(self.names, plan.accel_topic, args.accel_timeout,
                                           args.feedforward_state)
        self.observer: Optional[observe.Observation] = None  # --observer
        if args.observer:
            self.observer = observe.Observation(plan.model, args.observer_gain,
                                                args.collision_threshold,
                                                keep=args.keep_samples)

    # -- reading -------------------------------------------------------------------------------
    def run(self) -> CheckResult:
        """Read the bag once, computing chunk by chunk; raise BagError or Restart."""
        reader, plan = self.reader, self.plan
        seek, stop = self._bounds()
        stream = reader.messages(start_ns=seek)
        progress = (extras.maybe('tqdm') if reader.message_count >= PROGRESS_MIN_MESSAGES
                    and sys.stdout.isatty() else None)
        if progress is not None:
            stream = progress.tqdm(stream, total=reader.message_count, unit='msg',
                                   desc='reading', file=sys.stderr, leave=False)
        pending = self.pending
        joints = pending[plan.joint_topic]
        queue = self.output.queue.append if self.output is not None else None
        log = since = 0
        # Every chunk of joint states, and every few chunks' worth of messages: a bag whose
        # joint states stop while other topics go on is still read in bounded memory.
        every = 4 * self.chunk
        # Tens of thousands of new tuples per chunk would trigger the cyclic garbage collector
        # over and over for nothing (they hold no cycles).
        gc_was_enabled = gc.isenabled()
        gc.disable()
        try:
            for topic, log, raw in stream:
                if stop is not None and log > stop:
                    break
                if queue is not None:
                    queue((topic, log, raw))
                bucket = pending.get(topic)
                since += 1
                if bucket is not None:
                    bucket.append((log, raw))
                    if bucket is joints and len(joints) >= self.chunk:
                        since = every
                if since >= every:
                    self._advance(log, final=False)
                    since = 0
            self._advance(log, final=True)
        finally:
            if gc_was_enabled:
                gc.enable()
        return self._result()

    def _bounds(self) -> tuple[Optional[int], Optional[int]]:
        """
        Return the log times [ns] to read from and to for --start/--end (None: the bag's ends).

        The window's times count from the first joint state, read on its own first. Reading
        starts 1.5 contexts before the window's first joint state would be logged and stops 1.5
        contexts after its last one (the 0.5 covers log and header times of messages differing
        by other amounts than the first one's, far less in real bags), so every fit window and
        partner of the window's samples is read as in a whole-bag pass: a partner further away
        than a context is not taken in a whole-bag pass either, nor older than its timeout.
        """
        js = self.plan.joint_topic
        if self.output is not None or self.observer is not None or (
                self.start is None and self.end is None):
            return None, None
        found = self.reader.messages([js])
        first = next(found, None)
        found.close()
        if first is None:
            return None, None
        _, log, raw = first
        try:
            stamp = self.reader.deserialize(raw, js).header.stamp
        except Exception:  # noqa: B902 - a bad first message: read it all, the pass names it
            return None, None
        stamp_ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
        log = int(log)
        self.first_js = (stamp_ns, log)
        if stamp_ns <= 0:  # one unset stamp: the joint states pair by receive time
            self.plan.by_stamp[js] = False
        margin = self.context_ns * 3 // 2
        seek = None if self.start is None else log + int(self.start * 1e9) - margin
        stop = None if self.end is None else log + int(self.end * 1e9) + margin
        return (seek if seek is not None and seek > log else None), stop

    def _decode(self) -> None:
        """Decode the pending messages of each topic into its held rows."""
        plan, reader = self.plan, self.reader
        flipped = False
        for topic, bucket in self.pending.items():
            if not bucket:
                continue
            items = bucket.copy()
            bucket.clear()  # in place: the reading loop holds these lists
            if reader.kind == 'rosbag1' or topic == plan.accel_topic:
                items = [(t, reader.deserialize(raw, topic)) for t, raw in items]
            log, stamp, values = self._series(topic, items)
            if plan.by_stamp.get(topic, True) and not np.all(stamp > 0):
                plan.by_stamp[topic] = False
                flipped = True
            self.rows[topic].extend(log, stamp, values)
        if flipped and self.chunks_done:
            raise Restart(dict(self.plan.by_stamp))

    def _series(self, topic: str, items: list) -> tuple:
        plan, args = self.plan, self.plan.args
        where = f'{self.where} {topic}'
        count = self.reader.topics[topic].count

        def decode(raw):
            return self.reader.deserialize(raw, topic)
        if topic == plan.joint_topic:
            effort = (plan.reference_topic is None and args.compare) or args.observer
            need = ('position', 'velocity') + (('effort',) if effort else ())
            js = msgs.joint_series(items, self.names, where, fields=need, decode=decode)
            if js.values['position'] is None or js.values['velocity'] is None:
                raise BagError(f'{where}: {count} joint states, but not all carry positions and '
                               'velocities for every joint')
            if 'effort' in need and js.values['effort'] is None:
                raise BagError(f'{where}: {count} joint states without a complete effort field: '
                               + ('--observer needs the measured effort of every joint'
                                  if args.observer else 'give --reference-topic'))
            return js.log_ns, js.stamp_ns, js.values
        if topic == plan.accel_topic and self.desired is not None:
            return self.desired.series(items, where)
        if topic == plan.accel_topic:
            acc = msgs.accel_series(items, self.reader.topics[topic].msgtype, self.names, where,
                                    args.accel_field, decode)
            self.accel_field |= acc.filled
            if len(self.accel_field) > 1:
                raise BagError(f'{where}: accelerations in JointState fields '
                               f'{sorted(self.accel_field)}: pass --accel-field')
            return acc.log_ns, acc.stamp_ns, acc.values
        if topic == plan.wrench_topic:
            w = msgs.wrench_series(items, decode)
            named = set(w.frames) - {''}
            if not args.tip_link and named - self.frames:
                self.frames |= named
                if len(self.frames) > 1:
                    raise BagError(f'{where}: {count} tip wrenches in frames '
                                   f'{sorted(self.frames)}: pass --tip-link')
            return w.log_ns, w.stamp_ns, {'wrench': w.wrench,
                                          'frame': np.array(w.frames, dtype=object)}
        ref = msgs.joint_series(items, self.names, where, fields=('effort',), decode=decode)
        if ref.values['effort'] is None:
            raise BagError(f'{where}: {count} messages, but not all carry an effort for every '
                           'joint')
        return ref.log_ns, ref.stamp_ns, ref.values

    def _advance(self, last_log: int, final: bool) -> None:
        """Decode, compute every chunk whose context has been read, drop what is not needed."""
        self._decode()
        js = self.rows[self.plan.joint_topic]
        margin = MIN_POINTS + 1
        while self.next_row < js.end:
            a = self.next_row
            b = min(a + self.chunk, js.end)
            # Ready once the context after it has been read: later messages are logged later.
            # (A short chunk: the joint states paused for longer than the context.)
            if not final and last_log <= js.log[b - 1 - js.first] + self.context_ns:
                break
            self._chunk(a, b)
            self.next_row = b
            self.chunks_done += 1
        if self.next_row < js.end:
            cut = int(js.log[self.next_row - js.first])
        else:
            cut = last_log
        for topic, rows in self.rows.items():
            keep = int(np.searchsorted(rows.log, cut - self.context_ns, side='left'))
            if topic == self.plan.joint_topic:
                keep = min(keep, self.next_row - js.first - margin)
            else:
                keep -= 1  # the latest older message: a receive-time hold may still need it
            rows.keep_from(rows.first + max(keep, 0))
        if self.output is not None:
            self.output.flush(None if final else cut)

    # -- computing -----------------------------------------------------------------------------
    def _chunk(self, a: int, b: int) -> None:
        """Compute and summarise joint states [a, b) (topic indices)."""
        plan, args, model = self.plan, self.plan.args, self.plan.model
        js = self.rows[plan.joint_topic]
        i0, i1 = a - js.first, b - js.first
        stamp, log = js.stamp[i0:i1], js.log[i0:i1]
        q, v = js.values['position'][i0:i1], js.values['velocity'][i0:i1]
        js_stamped = plan.by_stamp[plan.joint_topic]
        base = stamp if js_stamped else log
        if self.t0 is None:
            self.t0 = int(base[0]) if self.first_js is None else \
                self.first_js[0 if js_stamped else 1]
        time = (base - self.t0) * 1e-9
        inside = np.ones(b - a, dtype=bool)
        if self.start is not None:
            inside &= time >= self.start
        if self.end is not None:
            inside &= time < self.end
        if not inside.any() and self.observer is None:  # the observer integrates every state
            return
        if plan.accel_topic and self.desired is not None and not inside.all():
            # A window's edge chunk: pair (and count) its window's joint states only.
            accel, q, v = np.zeros_like(q), q.copy(), v.copy()
            accel[inside], q[inside], v[inside], stale, by_log = self.desired.pair(
                self.rows[plan.accel_topic], stamp[inside], log[inside], q[inside], v[inside],
                plan.by_stamp[plan.accel_topic] and js_stamped)
            self.counts['accel_stale'] += stale
            self.counts['accel_by_log'] += by_log
        elif plan.accel_topic and self.desired is not None:
            accel, q, v, stale, by_log = self.desired.pair(
                self.rows[plan.accel_topic], stamp, log, q, v,
                plan.by_stamp[plan.accel_topic] and js_stamped)
            self.counts['accel_stale'] += stale
            self.counts['accel_by_log'] += by_log
        elif plan.accel_topic:
            acc_rows, fresh = self._partner(plan.accel_topic, stamp, log, exact=True,
                                            timeout=args.accel_timeout, inside=inside)
            acc = self.rows[plan.accel_topic].take('acceleration', acc_rows)
            accel = np.where(fresh[:, None], acc, 0.0)
            self.counts['accel_stale'] += int(np.sum(~fresh & inside))
        else:
            accel = self._estimate(i0, i1)
        wrench = None
        if plan.wrench_topic:
            w_rows, fresh = self._partner(plan.wrench_topic, stamp, log, exact=False,
                                          timeout=args.wrench_timeout)
            held = self.rows[plan.wrench_topic]
            wrench = np.where(fresh[:, None], held.take('wrench', w_rows), 0.0)
            frames = held.take('frame', w_rows)
            self.counts['wrench_stale'] += int(np.sum(~fresh & inside))
            for frame in set(frames) - {'', model.tip_link}:
                rows = np.flatnonzero((frames == frame) & fresh)
                try:
                    wrench[rows] = model.wrench_to_tip(q[rows], wrench[rows], frame)
                except InvdynError as err:
                    raise BagError(f'{self.where} {plan.wrench_topic}: frame {frame!r}: '
                                   f'{err}') from None
        try:
            computed = model.inverse_dynamics(q, v, accel, wrench)
        except InvdynError as err:
            raise BagError(f'{self.where}: {err}') from None
        reference, compared = self._reference(i0, i1, stamp, log)
        r = None
        if self.observer is not None:  # on the measured state, whatever feedforward_state
            r = self.observer.chunk(base, time, js.values['position'][i0:i1],
                                    js.values['velocity'][i0:i1], js.values['effort'][i0:i1],
                                    a, self.stride)
        self.counts['states'] += int(np.sum(inside))
        self.counts['skipped'] += int(np.sum(~compared & inside))
        compared = compared & inside
        rows = np.flatnonzero(compared)
        done = self.summary.count
        self.summary = self.summary.merge(Summary.of(time[rows], computed[rows],
                                                     reference[rows]))
        show = rows[(done + np.arange(rows.size)) % self.stride == 0]
        self.shown.append((time[show], computed[show], reference[show]))
        if self.kept is not None:
            self.kept.append((stamp, log, computed, q, v, accel, wrench, compared, reference,
                              time))
        if self.output is not None:
            ok = np.flatnonzero(np.all(np.isfinite(computed), axis=1) & inside)
            cdrs = msgs.joint_state_cdrs(stamp[ok], self.names, computed[ok])
            self.output.computed(log[ok], cdrs)
            if r is not None:
                self.observer.output(self.output, stamp, log, r)

    def _partner(self, topic: str, stamp, log, exact: bool, timeout: float,
                 inside=None) -> tuple:
        """Pair joint states with the held rows of `topic`: (row indices, fresh mask)."""
        held = self.rows[topic]
        by_stamp = self.plan.by_stamp[topic] and self.plan.by_stamp[self.plan.joint_topic]
        idx, age, fallback = align.pair_rows(held.stamp, held.log, stamp, log, exact, by_stamp)
        if exact:
            if inside is not None and not inside.all():  # counted on the window's samples
                fallback = align.pair_rows(held.stamp, held.log, stamp[inside], log[inside],
                                           exact, by_stamp)[2]
            self.counts['accel_by_log'] += fallback
        fresh = (idx >= 0) & (age <= timeout * 1e9)
        return np.maximum(idx, 0), fresh

    def _estimate(self, i0: int, i1: int) -> np.ndarray:
        """Fit accelerations at held joint states [i0, i1) on a slice holding their windows."""
        js = self.rows[self.plan.joint_topic]
        base = js.stamp if self.plan.by_stamp[self.plan.joint_topic] else js.log
        order = np.argsort(base, kind='stable')
        t = (base[order] - self.t0) * 1e-9
        where = np.empty(order.size, dtype=np.intp)
        where[order] = np.arange(order.size)
        mine = where[i0:i1]
        h = self.plan.args.accel_window
        lo = int(np.searchsorted(t, t[mine.min()] - h, side='left')) - MIN_POINTS
        hi = int(np.searchsorted(t, t[mine.max()] + h, side='right')) + MIN_POINTS
        lo, hi = max(lo, 0), min(hi, t.size)
        if len(self.distinct) < 3:
            self.distinct |= set(np.unique(t[lo:hi])[:3].tolist())
        slopes = local_fit(t[lo:hi], js.values['velocity'][order[lo:hi]], h, MIN_POINTS)
        return slopes[mine - lo]

    def _reference(self, i0: int, i1: int, stamp, log) -> tuple:
        """Return the reference torques of joint states [i0, i1) and which of them have one."""
        plan = self.plan
        count = i1 - i0
        if not plan.args.compare:
            return np.zeros((count, len(self.names))), np.ones(count, dtype=bool)
        if plan.reference_topic is None:
            return self.rows[plan.joint_topic].values['effort'][i0:i1], np.ones(count, bool)
        held = self.rows[plan.reference_topic]
        if plan.by_stamp[plan.reference_topic] and plan.by_stamp[plan.joint_topic]:
            idx = align.match_equal(held.stamp, stamp)
        else:
            idx = align.hold_last(held.log, log)
        return held.take('effort', np.maximum(idx, 0)), idx >= 0

    # -- the answer ----------------------------------------------------------------------------
    def _result(self) -> CheckResult:
        plan, args, counts = self.plan, self.plan.args, self.counts
        total = counts['states']
        notes = []
        if not total and (self.start is not None or self.end is not None):
            raise BagError(f'{self.where}: the window --start {self.start} --end {self.end} '
                           f'[s from the first joint state] {EMPTY_WINDOW}')
        if plan.accel_topic:
            how = align.pairing(True, plan.by_stamp[plan.accel_topic]
                                and plan.by_stamp[plan.joint_topic], counts['accel_by_log'])
            accel_source = f'{plan.accel_topic} ({how})'
            if counts['accel_stale']:
                notes.append(f'{counts["accel_stale"]} joint states without an acceleration from '
                             f'the last {args.accel_timeout:g} s: zero used, as invdyn_node does')
        else:
            if len(self.distinct) < 3:
                raise BagError(f'cannot estimate accelerations from {total} joint states: need '
                               f'samples at three distinct times at least, got '
                               f'{len(self.distinct)}')
            base = 'header stamps' if plan.by_stamp[plan.joint_topic] else 'receive times'
            accel_source = (f'estimated from velocities (local quadratic fit, '
                            f'+-{args.accel_window * 1e3:g} ms, {base})')
        if plan.wrench_topic:
            how = align.pairing(False, plan.by_stamp[plan.wrench_topic]
                                and plan.by_stamp[plan.joint_topic], 0)
            notes.append(f'tip wrench from {plan.wrench_topic} on {plan.model.tip_link} ({how}; '
                         f'zero for {counts["wrench_stale"]} joint states without one from the '
                         f'last {args.wrench_timeout:g} s)')
        ref_source = ('none' if not args.compare else plan.reference_topic
                      or f'{plan.joint_topic} effort')
        if not self.summary.count:
            raise BagError(f'{self.where}: none of the {total} joint states has a reference '
                           f'({ref_source})')
        if counts['skipped']:
            notes.append(f'{counts["skipped"]} of {total} joint states skipped (no reference)')
        if self.desired is not None:
            extra, more = self.desired.report(), self.desired.notes(total)
        else:
            extra, more = desired.untracked(args.feedforward_state, total)
        notes += more
        extra['observer'] = self.observer.report() if self.observer is not None else None
        shown = [np.concatenate(parts) for parts in zip(*self.shown)]
        fields = {
            'bag': str(self.reader.path), 'joint_names': self.names, 'time': None,
            'computed': None, 'reference': None, 'reference_source': ref_source,
            'acceleration_source': accel_source, 'robot': plan.model.robot_name,
            'problem': self.reader.problem, 'notes': tuple(notes),
            'warnings': plan.model.warnings, 'summary': self.summary,
            'start_ns': self.reader.start_ns, 'extra': extra,
            'model_parameters': getattr(args, 'model_params', None),
            'window': (self.summary.t_min, self.summary.t_max),
            'shown': dict(zip(('time', 'computed', 'reference'), shown))}
        if self.kept is not None:
            fields.update(_samples(self.kept, plan.model, plan.wrench_topic is not None))
        if self.observer is not None:
            fields['shown'].update(self.observer.plotted())
            if self.observer.kept is not None:
                fields['inputs']['external_torques'] = np.concatenate(self.observer.kept)
        return CheckResult(**fields)


def _samples(kept: list, model, has_wrench: bool) -> dict:
    """Return the CheckResult fields of every sample, from the chunks kept."""
    (stamp, log, computed, q, v, accel, wrench, compared, reference,
     time) = (np.concatenate(x) if x[0] is not None else None for x in zip(*kept))
    return {'time': time[compared], 'computed': computed[compared],
            'reference': reference[compared], 'all_stamps': stamp, 'all_log': log,
            'all_computed': computed,
            'inputs': {'model': model, 'q': q, 'v': v, 'a': accel,
                       'wrench': wrench if has_wrench else None, 'compared': compared}}
