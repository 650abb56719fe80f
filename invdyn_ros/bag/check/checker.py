# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check: recompute joint torques from a bag's joint states and compare with a reference.

Offline and without ROS: reads the bag with rosbags and never imports rclpy. This module checks
the bag's topics against the options, finds the robot description and the tip link, and runs
the chunked pass of `stream` (bounded memory for any bag length). Bad input (missing, corrupt
bag, missing topic, joint names that do not match the URDF) raises BagError; a cut-short bag is
reported on, with `problem` saying where it stopped.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Optional

from invdyn_ros.bag.bagio import fastcdr, msgs
from invdyn_ros.bag.bagio.bags import BagReader
from invdyn_ros.bag.check.accel import check_window, DEFAULT_HALF_WINDOW
from invdyn_ros.bag.check.desired import FEEDFORWARD_STATES
from invdyn_ros.bag.check.observe import DEFAULT_GAIN, TOPIC as OBSERVER_TOPIC
from invdyn_ros.bag.check.result import CheckResult
from invdyn_ros.bag.check.stream import CHUNK, CONTEXT_S, Pass, Plan, Restart
from invdyn_ros.errors import BagError, InvdynError
from invdyn_ros.live.settings import DEFAULTS


@dataclass(frozen=True)
class CheckOptions:
    """
    What to check and how: the bag, the model's source, the topics and the pairing rules.

    Timeouts [s] and the acceleration fit's half window [s] follow invdyn_node's defaults.
    ``compare=False`` computes the torques without looking for a reference (judging answers).
    ``strict_inertia=False`` replaces impossible URDF inertias instead of refusing the URDF.
    New options get defaults, so that callers naming fields keep working.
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
    keep_samples: bool = False
    """Keep every sample's inputs and torques in the result (judge() needs them; memory grows
    with the bag). Without it the result holds statistics and the samples shown by --plot."""
    chunk: int = CHUNK
    """Joint states computed at a time; any size gives the same numbers (tests use tiny ones)."""
    context: float = CONTEXT_S
    """[s] of messages held before and read after a chunk to pair and fit its samples."""
    model_params: Optional[str] = None
    """Model-parameters file (friction, armature, link inertials) applied to the URDF's model."""
    use_urdf_dynamics: bool = False
    """Take friction and armature from the URDF's <dynamics> and Drake tags (the file wins)."""
    start: Optional[float] = None
    """[s] from the first joint state: compare the samples at start <= t < end only (None:
    open). Their accelerations and partners come from the messages around them as for the
    whole bag, so a window's numbers are the whole-bag ones restricted to it."""
    end: Optional[float] = None
    identify_friction: bool = False
    """Many bags (fleet tasks): also identify each bag's joint friction (--trend-identify)."""
    feedforward_state: str = 'measured'
    """'measured' or 'desired': the state τ is computed at (invdyn_node's feedforward_state)."""
    observer: bool = False
    """Run invdyn_node's momentum observer over the joint states (needs their effort)."""
    observer_gain: Any = DEFAULT_GAIN
    """K [1/s], one value or one per model joint (the node's observer.gain)."""
    collision_threshold: Any = 0.0
    """The ``|r|`` [N m | N] flagged as a collision, one value or one per joint; 0 = off."""
    external_topic: str = OBSERVER_TOPIC


def _robot_xml(args, reader: BagReader) -> tuple[str, str]:
    """Return the URDF (--urdf, else the last robot description in the bag) and its source."""
    if args.urdf:
        try:  # bytes: the loader decodes them as their XML declaration says
            return Path(args.urdf).read_bytes(), args.urdf
        except OSError as err:
            raise BagError(f'--urdf {args.urdf}: {err.strerror}') from None
    topic = args.robot_description_topic
    last = None
    if topic in reader.topics:  # read on its own: indexed bags skip the chunks without it
        for _, _, raw in reader.messages([topic]):
            last = raw
    if last is None:
        raise BagError(f'bag {reader.path}: no message on {topic} and no --urdf given '
                       f'({reader.describe()})')
    return reader.deserialize(last, topic).data, topic


def _tip_link(args, reader: BagReader, topic: Optional[str]) -> Optional[str]:
    """Return --tip-link, else the first frame that a tip wrench names (None without one)."""
    if args.tip_link or topic is None:
        return args.tip_link
    # Read until the first named frame, usually the first message; the pass refuses a second.
    for _, _, raw in reader.messages([topic]):
        layout = fastcdr.wrench_stamped_layout(raw) if reader.kind != 'rosbag1' else None
        frame = layout.frame_id if layout else reader.deserialize(raw, topic).header.frame_id
        if frame:
            return frame
    return None


def _require_type(reader: BagReader, topic: Optional[str], option: str, msgtype: str) -> None:
    """Refuse a topic (when the bag has it) whose messages are not of the type it must be."""
    meta = reader.topics.get(topic) if topic else None
    if meta is not None and meta.msgtype != msgtype:
        raise BagError(f'bag {reader.path}: {option} {topic} carries {meta.msgtype}, '
                       f'not {msgtype}')


def check(args: CheckOptions) -> CheckResult:
    """Run the check that ``args`` describe; raise BagError for bad input."""
    if args.output and Path(args.output).resolve() in (Path(args.bag).resolve(),
                                                       Path(args.bag).resolve().parent):
        raise BagError(f'--output {args.output} would overwrite the bag being read')
    validate_window(args)
    with BagReader(args.bag) as reader:
        plan = _plan(args, reader)
        while True:  # at most once per topic whose stamps turn out unset: see stream.Restart
            output = None
            if args.output:
                from invdyn_ros.bag.check.report import OutputBag
                output = OutputBag(reader, args.output, args.computed_topic,
                                   args.external_topic if args.observer else None)
            try:
                result = Pass(reader, plan, output).run()
            except BaseException as err:
                if output is not None:
                    output.abort()
                if isinstance(err, Restart):
                    continue
                raise
            if output is not None:
                output.close()
            return result


def _plan(args: CheckOptions, reader: BagReader) -> Plan:
    """Check the bag's topics against the options, build the model and say what to read."""
    from invdyn_ros.core.model import RobotModel
    js_topic = args.joint_states_topic
    if args.feedforward_state not in FEEDFORWARD_STATES:
        raise BagError(f'--feedforward-state {args.feedforward_state!r}: use one of '
                       f'{", ".join(FEEDFORWARD_STATES)}')
    if js_topic not in reader.topics or not reader.topics[js_topic].count:
        raise BagError(f'bag {reader.path}: no messages on {js_topic} ({reader.describe()})'
                       + (f'; {reader.problem}' if reader.problem else ''))
    have_accel = args.accel_topic in reader.topics and reader.topics[args.accel_topic].count
    if args.accel_source == 'topic' and not have_accel:
        raise BagError(f'bag {reader.path}: --accel-source topic but no messages on '
                       f'{args.accel_topic} ({reader.describe()})')
    use_topic = bool(have_accel) and args.accel_source != 'estimate'
    if not use_topic:
        try:
            check_window(args.accel_window)
        except ValueError as err:
            raise BagError(f'cannot estimate accelerations: --accel-window: {err}') from None
    ref_topic = args.reference_topic if args.compare else None
    if ref_topic and ref_topic not in reader.topics:
        raise BagError(f'bag {reader.path}: no reference topic {ref_topic} '
                       f'({reader.describe()})')
    _require_type(reader, js_topic, '--joint-states-topic', msgs.JOINT_STATE)
    _require_type(reader, ref_topic, '--reference-topic', msgs.JOINT_STATE)
    _require_type(reader, args.wrench_topic, '--wrench-topic', msgs.WRENCH_STAMPED)
    if not args.urdf:
        _require_type(reader, args.robot_description_topic, '--robot-description-topic',
                      'std_msgs/msg/String')
    if use_topic and reader.topics[args.accel_topic].msgtype not in msgs.ACCEL_TYPES:
        raise BagError(f'bag {reader.path} {args.accel_topic}: accelerations of type '
                       f'{reader.topics[args.accel_topic].msgtype} are not understood (use '
                       f'one of {", ".join(msgs.ACCEL_TYPES)})')
    wrench = args.wrench_topic if args.wrench_topic in reader.topics and \
        reader.topics[args.wrench_topic].count else None
    xml, xml_source = _robot_xml(args, reader)
    tip = _tip_link(args, reader, wrench)
    try:
        model = RobotModel.from_urdf_string(xml, base_link=args.base_link, tip_link=tip,
                                            strict_inertia=args.strict_inertia)
    except InvdynError as err:
        raise BagError(f'robot description from {xml_source}: {err}') from None
    model = _with_parameters(args, model, xml, xml_source)
    return Plan(args, model, js_topic, args.accel_topic if use_topic else None, wrench,
                ref_topic)


def validate_window(args: CheckOptions) -> None:
    """Refuse a window that cannot hold a sample: BagError naming --start/--end."""
    for name in ('start', 'end'):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise BagError(f'--{name} must be a finite number of seconds, got {value}')
    if args.start is not None and args.end is not None and args.end <= args.start:
        raise BagError(f'--end {args.end:g} must be after --start {args.start:g}')


def load_parameters(path: str):
    """Read a model-parameters file; raise ParametersError naming the file, item and field."""
    from invdyn_ros.description.parameters import ModelParameters
    return ModelParameters.from_yaml(path)


def _with_parameters(args: CheckOptions, model, xml, xml_source: str):
    """Apply --model-params (over the URDF's dynamics with --use-urdf-dynamics) to `model`."""
    from invdyn_ros.description.parameters import from_urdf
    try:
        urdf = from_urdf(xml, xml_source) if args.use_urdf_dynamics else None
        if not args.model_params:
            return model.with_parameters(urdf) if urdf is not None else model
        params = load_parameters(args.model_params)
        model.with_parameters(params)  # the file alone: its robot and joints checked
        return model.with_parameters(urdf.merged(params) if urdf is not None else params)
    except InvdynError as err:  # ParametersError: names the file (or URDF), joint and field
        where = f'--model-params {args.model_params}' if args.model_params else xml_source
        text = str(err)
        raise BagError(text if args.model_params and args.model_params in text
                       else f'{where}: {text}') from None
