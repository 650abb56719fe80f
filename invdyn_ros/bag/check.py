# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check: recompute joint torques from a bag's joint states and compare with a reference.

Offline and without ROS: reads the bag with rosbags and never imports rclpy. Exit status 0 for a
finished check, 2 for bad input (missing, corrupt or cut-short bag, missing topic, joint names
that do not match the URDF); a cut-short bag is still reported on, then exits 2.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import gc
from pathlib import Path
import sys
from typing import Optional, Sequence

from invdyn_ros.bag import align, msgs
from invdyn_ros.bag.accel import DEFAULT_HALF_WINDOW, estimate_acceleration
from invdyn_ros.bag.bagio import BagReader
from invdyn_ros.bag.result import CheckResult
from invdyn_ros.errors import BagError, InvdynError
from invdyn_ros.live.settings import DEFAULTS
import numpy as np

PROGRESS_MIN_MESSAGES = 20000
"""Bags with fewer messages than this finish too fast for a progress bar to help."""


@dataclass(frozen=True)
class CheckOptions:
    """
    What to check and how: the bag, the model's source, the topics and the pairing rules.

    Timeouts [s] and the acceleration fit's half window [s] follow invdyn_node's defaults.
    ``compare=False`` computes the torques without looking for a reference (judging answers).
    ``strict_inertia=False`` replaces impossible URDF inertias instead of refusing the URDF.
    """

    bag: str
    urdf: Optional[str] = None
    robot_description_topic: str = '/robot_description'
    base_link: Optional[str] = None
    tip_link: Optional[str] = None
    joint_states_topic: str = '/joint_states'
    accel_topic: str = '/desired_accelerations'
    accel_source: str = 'auto'
    accel_field: str = 'auto'
    accel_window: float = DEFAULT_HALF_WINDOW
    accel_timeout: float = DEFAULTS['acceleration_timeout']
    wrench_topic: str = '/tip_wrench'
    wrench_timeout: float = DEFAULTS['wrench_timeout']
    reference_topic: Optional[str] = None
    compare: bool = True
    output: Optional[str] = None
    computed_topic: str = '/computed_torques'
    strict_inertia: bool = DEFAULTS['strict_inertia']


def _collect(reader: BagReader, topics: Sequence[str]) -> dict[str, list]:
    """Decode every message of `topics` in one pass: {topic: [(log_ns, msg)]}."""
    out: dict[str, list] = {t: [] for t in topics}
    # rosbags reads a whole bag faster than a subset of its connections (index seeks and a
    # merge per connection), so every message is read and the unwanted ones skipped here.
    stream = reader.messages()
    if reader.message_count >= PROGRESS_MIN_MESSAGES and sys.stdout.isatty():
        from tqdm import tqdm
        stream = tqdm(stream, total=reader.message_count, unit='msg', desc='reading',
                      file=sys.stderr, leave=False)
    deserialize = reader.deserialize
    # JointState and WrenchStamped stay CDR bytes here: msgs decodes them in bulk.
    bulk = {t for t in topics if reader.kind != 'rosbag1'
            and reader.topics[t].msgtype in (msgs.JOINT_STATE, msgs.WRENCH_STAMPED)}
    # Tens of thousands of new message objects would trigger the cyclic garbage collector over
    # and over for nothing (they hold no cycles).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for topic, stamp, raw in stream:
            bucket = out.get(topic)
            if bucket is not None:
                bucket.append((stamp, raw if topic in bulk else deserialize(raw, topic)))
    finally:
        if gc_was_enabled:
            gc.enable()
    return out


def _robot_xml(args, reader: BagReader, items: dict) -> tuple[str, str]:
    if args.urdf:
        try:  # bytes: the loader decodes them as their XML declaration says
            return Path(args.urdf).read_bytes(), args.urdf
        except OSError as err:
            raise BagError(f'--urdf {args.urdf}: {err.strerror}') from None
    found = items.get(args.robot_description_topic)
    if not found:
        raise BagError(f'bag {reader.path}: no message on {args.robot_description_topic} and no '
                       f'--urdf given ({reader.describe()})')
    return found[-1][1].data, args.robot_description_topic


def _tip_link(args, wrenches: Optional[msgs.WrenchSeries], where: str) -> Optional[str]:
    if args.tip_link or wrenches is None:
        return args.tip_link
    frames = sorted(set(wrenches.frames) - {''})
    if len(frames) == 1:
        return frames[0]
    raise BagError(f'{where}: {len(wrenches.frames)} tip wrenches in frames {frames}: pass '
                   '--tip-link')


def _require_type(reader: BagReader, topic: Optional[str], option: str, msgtype: str) -> None:
    """Refuse a topic (when the bag has it) whose messages are not of the type it must be."""
    meta = reader.topics.get(topic) if topic else None
    if meta is not None and meta.msgtype != msgtype:
        raise BagError(f'bag {reader.path}: {option} {topic} carries {meta.msgtype}, '
                       f'not {msgtype}')


def check(args: CheckOptions) -> CheckResult:
    """Run the check that ``args`` describe; raise BagError for bad input."""
    from invdyn_ros.core.model import RobotModel
    if args.output and Path(args.output).resolve() in (Path(args.bag).resolve(),
                                                       Path(args.bag).resolve().parent):
        raise BagError(f'--output {args.output} would overwrite the bag being read')
    with BagReader(args.bag) as reader:
        js_topic = args.joint_states_topic
        if js_topic not in reader.topics or not reader.topics[js_topic].count:
            raise BagError(f'bag {reader.path}: no messages on {js_topic} ({reader.describe()})'
                           + (f'; {reader.problem}' if reader.problem else ''))
        have_accel = args.accel_topic in reader.topics and reader.topics[args.accel_topic].count
        if args.accel_source == 'topic' and not have_accel:
            raise BagError(f'bag {reader.path}: --accel-source topic but no messages on '
                           f'{args.accel_topic} ({reader.describe()})')
        use_topic = bool(have_accel) and args.accel_source != 'estimate'
        ref_topic = args.reference_topic
        if ref_topic and ref_topic not in reader.topics:
            raise BagError(f'bag {reader.path}: no reference topic {ref_topic} '
                           f'({reader.describe()})')
        _require_type(reader, js_topic, '--joint-states-topic', msgs.JOINT_STATE)
        _require_type(reader, ref_topic, '--reference-topic', msgs.JOINT_STATE)
        _require_type(reader, args.wrench_topic, '--wrench-topic', msgs.WRENCH_STAMPED)
        if not args.urdf:
            _require_type(reader, args.robot_description_topic, '--robot-description-topic',
                          'std_msgs/msg/String')
        wanted = [js_topic] + ([args.accel_topic] if use_topic else []) + (
            [ref_topic] if ref_topic else [])
        for extra in (args.wrench_topic, None if args.urdf else args.robot_description_topic):
            if extra in reader.topics:
                wanted.append(extra)
        items = _collect(reader, list(dict.fromkeys(wanted)))
        problem = reader.problem
        result = replace(_evaluate(args, reader, items, RobotModel), problem=problem)
        if args.output:
            from invdyn_ros.bag.report import write_output_bag
            try:
                write_output_bag(reader, result, args.output, args.computed_topic)
            except OSError as err:
                raise BagError(f'--output {args.output}: {err}') from None
    return result


def _evaluate(args, reader: BagReader, items: dict, RobotModel) -> CheckResult:
    xml, xml_source = _robot_xml(args, reader, items)
    wrench_items = items.get(args.wrench_topic) or []
    wrenches = msgs.wrench_series(wrench_items, _decoder(reader, args.wrench_topic)) \
        if wrench_items else None
    where = f'bag {reader.path}'
    tip = _tip_link(args, wrenches, f'{where} {args.wrench_topic}')
    try:
        model = RobotModel.from_urdf_string(xml, base_link=args.base_link, tip_link=tip,
                                            strict_inertia=args.strict_inertia)
    except InvdynError as err:
        raise BagError(f'robot description from {xml_source}: {err}') from None
    names = model.joint_names
    js = msgs.joint_series(items[args.joint_states_topic], names,
                           f'{where} {args.joint_states_topic}',
                           decode=_decoder(reader, args.joint_states_topic))
    q, v = js.values['position'], js.values['velocity']
    if q is None or v is None:
        raise BagError(f'{where} {args.joint_states_topic}: {len(js)} joint states, but not all '
                       'carry positions and velocities for every joint')
    notes = []
    accel_topic = args.accel_topic if args.accel_topic in items else None
    if accel_topic:
        acc = _accel_series(args, reader, items[accel_topic], names, f'{where} {accel_topic}')
        idx, how, age = align.pair(acc.stamp_ns, acc.log_ns, js.stamp_ns, js.log_ns, exact=True)
        fresh = _fresh(idx, age, args.accel_timeout)
        a = np.where(fresh[:, None], acc.values['acceleration'][np.maximum(idx, 0)], 0.0)
        accel_source = f'{accel_topic} ({how})'
        if not np.all(fresh):
            notes.append(f'{int(np.sum(~fresh))} joint states without an acceleration from the '
                         f'last {args.accel_timeout:g} s: zero used, as invdyn_node does')
    else:
        a, accel_source = _estimated(js, v, args.accel_window)
    wrench = None
    if wrenches is not None:
        idx, how, age = align.pair(wrenches.stamp_ns, wrenches.log_ns, js.stamp_ns, js.log_ns,
                                   exact=False)
        fresh = _fresh(idx, age, args.wrench_timeout)
        wrench = np.where(fresh[:, None], wrenches.wrench[np.maximum(idx, 0)], 0.0)
        frames = np.array(wrenches.frames, dtype=object)[np.maximum(idx, 0)]
        for frame in set(frames) - {'', model.tip_link}:
            rows = np.flatnonzero((frames == frame) & fresh)
            try:
                wrench[rows] = model.wrench_to_tip(q[rows], wrench[rows], frame)
            except InvdynError as err:
                raise BagError(f'{where} {args.wrench_topic}: frame {frame!r}: {err}') from None
        notes.append(f'tip wrench from {args.wrench_topic} on {model.tip_link} ({how}; zero for '
                     f'{int(np.sum(~fresh))} joint states without one from the last '
                     f'{args.wrench_timeout:g} s)')
    try:
        computed = model.inverse_dynamics(q, v, a, wrench)
    except InvdynError as err:
        raise BagError(f'{where}: {err}') from None
    reference, ref_source, has_ref = _reference(args, reader, items, js, names, where)
    rows = has_ref
    if not np.any(rows):
        raise BagError(f'{where}: none of the {len(js)} joint states has a reference '
                       f'({ref_source})')
    if np.sum(~rows):
        notes.append(f'{int(np.sum(~rows))} of {len(js)} joint states skipped (no reference)')
    t0 = js.stamp_ns[0] if align.stamps_usable(js.stamp_ns) else js.log_ns[0]
    times = ((js.stamp_ns if align.stamps_usable(js.stamp_ns) else js.log_ns) - t0) * 1e-9
    return CheckResult(bag=str(reader.path), joint_names=names, time=times[rows],
                       computed=computed[rows], reference=reference[rows],
                       reference_source=ref_source, acceleration_source=accel_source,
                       robot=model.robot_name, notes=tuple(notes), warnings=model.warnings,
                       all_stamps=js.stamp_ns,
                       all_log=js.log_ns, all_computed=computed,
                       inputs={'model': model, 'q': q, 'v': v, 'a': a, 'wrench': wrench,
                               'compared': rows})


def _fresh(idx: np.ndarray, age_ns: np.ndarray, timeout: float) -> np.ndarray:
    """Return which samples have a partner no older than `timeout` [s]."""
    return (idx >= 0) & (age_ns <= timeout * 1e9)


def _decoder(reader: BagReader, topic: str):
    return lambda raw: reader.deserialize(raw, topic)


def _accel_series(args, reader, items, names, where) -> msgs.JointSeries:
    return msgs.accel_series(items, reader.topics[args.accel_topic].msgtype, names, where,
                             args.accel_field, _decoder(reader, args.accel_topic))


def _estimated(js: msgs.JointSeries, v: np.ndarray, half_window: float):
    stamps = js.stamp_ns if align.stamps_usable(js.stamp_ns) else js.log_ns
    base = 'header stamps' if stamps is js.stamp_ns else 'receive times'
    order = np.argsort(stamps, kind='stable')
    t = (stamps[order] - stamps[order[0]]) * 1e-9
    try:
        a_sorted = estimate_acceleration(t, v[order], half_window)
    except ValueError as err:
        raise BagError(f'cannot estimate accelerations from {len(t)} joint states: {err}')
    a = np.empty_like(a_sorted)
    a[order] = a_sorted
    return a, (f'estimated from velocities (local quadratic fit, +-{half_window * 1e3:g} ms, '
               f'{base})')


def _reference(args, reader, items, js, names, where):
    if not args.compare:
        return np.zeros((len(js), len(names))), 'none', np.ones(len(js), dtype=bool)
    if args.reference_topic:
        topic = args.reference_topic
        ref = msgs.joint_series(items[topic], names, f'{where} {topic}', fields=('effort',),
                                decode=_decoder(reader, topic))
        if ref.values['effort'] is None:
            raise BagError(f'{where} {topic}: {len(ref)} messages, but not all carry an effort '
                           'for every joint')
        if align.stamps_usable(ref.stamp_ns) and align.stamps_usable(js.stamp_ns):
            idx = align.match_equal(ref.stamp_ns, js.stamp_ns)
        else:
            idx = align.hold_last(ref.log_ns, js.log_ns)
        values = ref.values['effort'][np.maximum(idx, 0)]
        return values, topic, idx >= 0
    effort = js.values['effort']
    if effort is None:
        raise BagError(f'{where} {args.joint_states_topic}: {len(js)} joint states without a '
                       'complete effort field: give --reference-topic')
    return effort, f'{args.joint_states_topic} effort', np.ones(len(js), dtype=bool)
