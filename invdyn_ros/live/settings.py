# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's settings without rclpy: every parameter's default, range and meaning, and validation.

:data:`PARAMETERS` is the one table of the node's parameters (the node builds its descriptors
from it, the bag check takes its defaults from it, config/invdyn.yaml and the manual's table
are generated from it) and :func:`validate` turns a full set of values into a frozen
:class:`Settings` or raises :class:`~invdyn_ros.errors.SettingsError` naming the parameter at
fault. Units are SI: gravity
[m/s²] in the ``base_link`` frame, timeouts [s], payload mass [kg], CoM [m] in the ``tip_link``
frame, inertia [kg m²] about the CoM in ``tip_link`` axes.
"""
from dataclasses import dataclass
import math
import re
import textwrap
from typing import (
    AbstractSet, Any, cast, Dict, List, Mapping, NamedTuple, Optional, Tuple,
)

from invdyn_ros.core.inertia import check_inertia
from invdyn_ros.errors import InertiaError, SettingsError
from invdyn_ros.live.effort_limits import MODES as EFFORT_LIMIT_MODES
from invdyn_ros.live.terms import FRICTION_VELOCITIES, TERMS, terms_problem
import numpy as np

MAX_TIMEOUT = 60.0
"""Largest input timeout [s]: beyond it an input would never count as stale in practice."""
MAX_PAYLOAD_MASS = 1000.0
"""Largest payload [kg]: a guard against unit slips (grams typed as kilograms)."""
MAX_PAYLOAD_COM = 10.0
"""Largest |component| of the payload CoM [m] from the tip_link origin."""
MAX_PAYLOAD_INERTIA = 1e6
"""Largest |component| of the payload inertia [kg m²]."""
DESCRIPTION_UPDATES = ('any', 'same_joints', 'first')
"""description_updates' values: which later robot descriptions replace the running model."""
FEEDFORWARD_STATES = ('measured', 'desired')
"""feedforward_state's values: τ at the joint state's (q, v) or at the trajectory's (q_d, v_d)."""
EXECUTORS = ('auto', 'events', 'single_threaded')
"""executor's values: auto is events where rclpy has the EventsExecutor, else single_threaded."""
HOT_PATHS = ('native', 'python')
"""hot_path's values: the compiled joint-state callback (Python until it is built), or Python."""
DEVELOPER_DEFAULTS = {'executor': 'INVDYN_EXECUTOR', 'hot_path': 'INVDYN_HOT_PATH'}
"""Environment variables that, when set, replace a parameter's default (developer-only: a test
matrix runs every node of a suite one way); a value given as a parameter wins."""

Payload = Tuple[float, Tuple[float, float, float], Tuple[float, ...]]
"""(mass [kg], com (3,) [m] in tip_link, inertia (6,) ixx ixy ixz iyy iyz izz [kg m²])."""

RUNTIME = frozenset({'robot_description', 'acceleration_timeout', 'wrench_timeout',
                     'payload.mass', 'payload.com', 'payload.inertia',
                     'feedforward_state', 'joint_state_hold', 'gravity_timeout',
                     'model_parameters_file', 'friction_velocity', 'feedforward_terms'})
"""The parameters that may change while the node runs; the others are declared read-only."""


@dataclass(frozen=True)
class Settings:
    """A validated parameter set; ``None`` stands for an empty (default) link name."""

    robot_description: str
    base_link: Optional[str]
    tip_link: Optional[str]
    gravity: Tuple[float, float, float]
    joints: Tuple[str, ...]
    effort_command_topic: str
    acceleration_timeout: float
    wrench_timeout: float
    payload: Optional[Payload]
    strict_inertia: bool = True
    feedforward_state: str = 'measured'
    joint_state_hold: float = 0.5
    gravity_topic: str = ''
    gravity_timeout: float = 1.0
    observer_enabled: bool = False
    observer_gain: Tuple[float, ...] = (50.0,)
    """K [1/s]: one for all joints or one per joint in ``joints`` order (checked at load)."""
    observer_threshold: Tuple[float, ...] = (0.0,)
    """Collision thresholds [N m | N], one or per joint as the gain; 0 = off."""
    managed: bool = False
    model_parameters_file: str = ''
    """Path of a model-parameters file ('' = none)."""
    model_parameters_dirs: Tuple[str, ...] = ()
    """Absolute directories a model_parameters_file must lie in (links resolved); () = any."""
    description_updates: str = 'same_joints'
    """Which later descriptions replace the model: any, same_joints or first."""
    effort_limits: str = 'warn'
    """What answers over a joint's URDF effort limit get: off, warn or clamp."""
    use_urdf_dynamics: bool = False
    friction_velocity: str = 'measured'
    feedforward_terms: Tuple[str, ...] = TERMS
    executor: str = 'auto'
    """The rclpy executor that runs the node: auto, events or single_threaded."""
    hot_path: str = 'native'
    """Where joint states are answered: native (the compiled callback) or python."""


class Spec(NamedTuple):
    """One parameter: its default (None: unset), type, meaning and bounds."""

    default: Any
    kind: str
    """One of 'string', 'double', 'double_array', 'string_array', 'bool'."""
    description: str
    fp_range: Optional[Tuple[float, float]] = None
    """[lo, hi] of a double: the descriptor's range and the bound validation checks."""
    constraints: str = ''
    example: Any = None
    """A robot-specific value the generated parameter file shows, commented out."""
    choices: Tuple[str, ...] = ()
    """The values a string may take: in the descriptor and the docs, and checked."""

    def rules(self) -> str:
        """Return the constraints as text: the choices (``a or b``), else ``constraints``."""
        return ' or '.join(self.choices) if self.choices else self.constraints

    def meaning(self, read_only: bool) -> str:
        """Return the description with its rules and range, as the docs and the files show it."""
        text = self.description + (f' ({self.rules()})' if self.rules() else '')
        if self.fp_range is not None:
            text += f' Range [{self.fp_range[0]:g}, {self.fp_range[1]:g}].'
        return text + (' Read-only.' if read_only else '')


_TIMEOUT = (0.0, MAX_TIMEOUT)

# `joints` and `model_parameters_dirs` have no default value (rcl parses no empty list):
# unset means the model's order, and any directory.
PARAMETERS: Dict[str, Spec] = {
    'robot_description': Spec(
        '', 'string',
        'URDF text of the robot. Empty: wait for the robot_description topic (std_msgs/String, '
        'transient local). A new value is built off the torque path and swapped in; one that '
        'does not load is refused (the set fails with the reason) and the running model stays. '
        "Set and emptied again, the parameter's model stays until the topic publishes a new "
        'description.'),
    'base_link': Spec(
        '', 'string',
        'Link whose frame is the fixed base: gravity is expressed in it and only the subtree '
        'below it is modelled. Empty: the URDF root link.', example='link0'),
    'description_updates': Spec(
        'same_joints', 'string',
        'Which later robot descriptions (topic or parameter) replace the running model: any; '
        'same_joints (the default): only one with the same joint names, types and order (a new '
        'tool, payload or inertia), others refused; first: none, the first model stays for the '
        "node's life, as ros2_control's controller manager does. A refusal is counted "
        '(robot_description/not_allowed), logged as an error and shown in /diagnostics, and a '
        'refused set fails with the reason; every model installed is logged with its source '
        "and the description's sha256.",
        choices=DESCRIPTION_UPDATES),
    'effort_limits': Spec(
        'warn', 'string',
        "Published torques against each joint's URDF <limit effort> (none or 0: no limit): "
        'off; warn (the default): answers over a limit are counted per joint in /diagnostics '
        '(WARN) and logged at most once a second; clamp: also saturated at the limit (the '
        'effort command too; the observer works on the measured effort, untouched). The counts '
        'start over with each model installed.',
        choices=EFFORT_LIMIT_MODES),
    'strict_inertia': Spec(
        True, 'bool',
        'true: a URDF inertia that is not positive semi-definite beyond rounding is refused. '
        'false: it is replaced by the nearest valid inertia (negative principal moments set to '
        'zero), with a warning naming the link (doc/urdfs.md).'),
    'tip_link': Spec(
        '', 'string',
        'Link the tip wrench acts on and the payload is fixed to. Empty: none (tip_wrench '
        'messages are then refused).', example='tool0'),
    'gravity': Spec(
        [0.0, 0.0, -9.81], 'double_array',
        'Gravitational acceleration [m/s^2] in the base_link frame.',
        constraints='3 finite numbers'),
    'joints': Spec(
        None, 'string_array',
        'Order of the joints in the outputs (feedforward_torques, effort commands); every name '
        'must be a model joint; a subset of them is allowed. Unset or empty: the model joint '
        'order.',
        constraints='no duplicates', example=[f'joint{k}' for k in range(1, 8)]),
    'effort_command_topic': Spec(
        '', 'string',
        'When set, also publish the torques as std_msgs/Float64MultiArray on this topic in '
        '`joints` order, e.g. /effort_controller/commands of a JointGroupEffortController.',
        example='/effort_controller/commands'),
    'acceleration_timeout': Spec(
        0.1, 'double',
        'Desired accelerations older than this [s] (since receipt) count as absent (zero).',
        fp_range=_TIMEOUT),
    'wrench_timeout': Spec(
        0.1, 'double',
        'A tip wrench older than this [s] (since receipt) counts as absent (zero).',
        fp_range=_TIMEOUT),
    'payload.mass': Spec(
        0.0, 'double',
        'Mass [kg] of a load rigidly attached to tip_link; 0 with zero inertia: no payload.',
        fp_range=(0.0, MAX_PAYLOAD_MASS)),
    'payload.com': Spec(
        [0.0, 0.0, 0.0], 'double_array',
        'Centre of mass [m] of the payload in the tip_link frame.',
        constraints=f'3 finite numbers, each within +-{MAX_PAYLOAD_COM:g} m'),
    'payload.inertia': Spec(
        [0.0] * 6, 'double_array',
        'Payload inertia [kg m^2] ixx ixy ixz iyy iyz izz about its CoM, tip_link axes. A bad '
        'set is refused with the reason and the old payload stays; set mass, com and inertia '
        'together with set_parameters_atomically.',
        constraints=f'6 finite numbers within +-{MAX_PAYLOAD_INERTIA:g}, symmetric positive '
                    'semi-definite'),
    'feedforward_state': Spec(
        'measured', 'string',
        "State the torques are computed at: 'measured' (the joint state's q, v with the "
        "desired accelerations) or 'desired' (q_d, v_d, a_d of the trajectory on "
        'desired_accelerations, sampled at the joint state stamp; the measured state where the '
        'trajectory has no positions and velocities, and /diagnostics says so).',
        choices=FEEDFORWARD_STATES),
    'joint_state_hold': Spec(
        0.5, 'double',
        'Model joints outside `joints` that a joint_states message lacks take the latest value '
        'seen on joint_states within this [s] (velocity zero when none was given); older or '
        'never seen: the message is refused (missing_joint).', fp_range=_TIMEOUT),
    'gravity_topic': Spec(
        '', 'string',
        'When set, gravity [m/s^2] is taken from geometry_msgs/Vector3Stamped on this topic '
        '(frame_id base_link or a link fixed to it, "" = base_link) instead of the gravity '
        'parameter, from its first accepted message on. Empty: off.', example='/imu/gravity'),
    'gravity_timeout': Spec(
        1.0, 'double',
        'A gravity_topic silent for longer than this [s] is reported stale (diagnostics WARN); '
        'the last accepted vector stays in use. 0: never reported stale.', fp_range=_TIMEOUT),
    'observer.enabled': Spec(
        False, 'bool',
        'true: run the momentum observer on the measured effort of joint_states and publish '
        'external_torques (and external_wrench with a tip_link) and collision events.'),
    'observer.gain': Spec(
        [50.0], 'double_array',
        'Observer gain K [1/s]: one value for every joint or one per joint in `joints` order '
        '(then `joints` must name every model joint, or the start, or the reload, is refused '
        'naming the parameter). The estimate is the external torque '
        'through K/(s + K): time constant 1/K.',
        constraints='1 or one per joint, finite, > 0'),
    'observer.collision_threshold': Spec(
        [0.0], 'double_array',
        'Collision threshold [N m | N] on |external torque|, one value for every joint or one '
        'per joint in `joints` order; 0 = no collision detection for that joint.',
        constraints='1 or one per joint, finite, >= 0'),
    'executor': Spec(
        'auto', 'string',
        'The rclpy executor that runs the node: events (rclpy.experimental.EventsExecutor, '
        'about a third of the CPU per message), single_threaded, or auto: events where this '
        'rclpy has it. $INVDYN_EXECUTOR, when set, replaces the default (developer-only).',
        choices=EXECUTORS),
    'hot_path': Spec(
        'native', 'string',
        'Where joint states are answered: native, the compiled callback rcl calls on the DDS '
        'thread (the Python path answers until it is built, and whatever it leaves: see '
        'doc/how_it_runs.md); python, the rclpy subscription and the Python torque path (for '
        'comparison and debugging). $INVDYN_HOT_PATH, when set, replaces the default '
        '(developer-only).',
        choices=HOT_PATHS),
    'managed': Spec(
        False, 'bool',
        'true: run invdyn_node as a managed (lifecycle) node: no subscriptions until configured '
        'and activated through the lifecycle services. Read at start only.'),
    'model_parameters_file': Spec(
        '', 'string',
        'Path of a model-parameters file (invdyn_model_parameters: 1): joint friction, armature '
        'and link inertials, applied to the model. Empty: none. A new value (or the same one '
        'set again) is read and applied off the torque path; a file that does not load is '
        'refused (the set fails with the reason) and the running model stays. Other parameter '
        'changes reuse the file as read.', example='/path/to/robot_params.yaml'),
    'model_parameters_dirs': Spec(
        None, 'string_array',
        'Directories (absolute paths) a model_parameters_file must lie in, symbolic links '
        'resolved; unset: any. Read at start only, so that whoever may set parameters cannot '
        'widen it. Whatever the setting, only a regular file of at most 1 MiB that has a '
        'top-level invdyn_model_parameters line is read, on a thread of its own for at most 2 '
        's, and a refusal quotes nothing of it.',
        constraints='absolute paths', example=['/opt/robot/params']),
    'use_urdf_dynamics': Spec(
        False, 'bool',
        'true: take joint friction from the URDF <dynamics damping friction> and armature from '
        "Drake's rotor tags; model_parameters_file overrides them joint by joint."),
    'friction_velocity': Spec(
        'measured', 'string',
        'Velocity the friction is evaluated at: measured (the joint state) or desired (the '
        'sampled trajectory, while a multi-point one with positions and velocities is active '
        'and not stale; otherwise the measured one). Independent of feedforward_state.',
        choices=FRICTION_VELOCITIES),
    'feedforward_terms': Spec(
        list(TERMS), 'string_array',
        'What the published torque sums: inertial (M a, armature included), coriolis, gravity, '
        'tip_wrench, friction. [gravity]: gravity compensation; [gravity, friction]: a '
        'transparent arm. An unknown or repeated name, or none, is refused at start (exit 1) '
        'and on set (the old terms stay).',
        constraints=f'a non-empty subset of {", ".join(TERMS)}, no duplicates'),
}
DEFAULTS: Dict[str, Any] = {name: spec.default for name, spec in PARAMETERS.items()}
"""Each parameter's default value (None for ``joints``: the model's order)."""

_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*|\{[A-Za-z_][A-Za-z0-9_]*\}')


def markdown_table(table: Mapping[str, Spec], runtime: AbstractSet[str]) -> str:
    """
    Return a parameter table as Markdown (name, type, default, meaning), as docs show it.

    Generated, so that the manual cannot drift from the declaration: a test compares the
    manual's copy with this.
    """
    rows = ['| parameter | type | default | meaning |', '|---|---|---|---|']
    for name, spec in table.items():
        default = 'unset' if spec.default is None else _yaml_value(spec.default)
        meaning = spec.meaning(read_only=name not in runtime)
        rows.append(f'| `{name}` | {spec.kind} | `{default}` | {meaning.replace("|", "/")} |')
    return '\n'.join(rows)


def parameter_file(table: Mapping[str, Spec], runtime: AbstractSet[str], node: str,
                   header: Tuple[str, ...], commented: AbstractSet[str] = frozenset(),
                   width: int = 99) -> str:
    """
    Return a ROS 2 parameter file of ``table``'s defaults for ``node``, each described.

    Dotted names nest (``payload.mass`` under ``payload:``). A parameter without a default, or
    in ``commented``, is written commented out; a Spec's ``example`` follows, commented out.
    Generated, so that the file cannot drift from the declaration (a test compares them).
    """
    lines = [f'# {h}'.rstrip() for h in header]
    lines += [f'/**/{node}:', '  ros__parameters:']
    groups: Dict[str, List[str]] = {}   # in the order of each group's first parameter
    for name in table:
        groups.setdefault(name.split('.')[0], []).append(name)
    for group, names in groups.items():
        lines.append('')
        if names == [group]:
            lines += _parameter_lines(group, group, table[group], runtime, commented, '    ',
                                      width)
            continue
        lines.append(f'    {group}:')
        for member in names:
            lines += _parameter_lines(member, member.split('.', 1)[1], table[member], runtime,
                                      commented, '      ', width)
    return '\n'.join(lines) + '\n'


def _parameter_lines(name: str, key: str, spec: Spec, runtime: AbstractSet[str],
                     commented: AbstractSet[str], indent: str, width: int) -> List[str]:
    out = textwrap.wrap(spec.meaning(read_only=name not in runtime), width - len(indent) - 2,
                        break_on_hyphens=False)
    lines = [f'{indent}# {line}' for line in out]
    if spec.default is not None:
        value = f'{key}: {_yaml_value(spec.default)}'
        lines.append(f'{indent}# {value}' if name in commented else f'{indent}{value}')
    if spec.example is not None or spec.default is None:
        lines.append(f'{indent}# {key}: {_yaml_value(spec.example or [])}')
    return lines


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return repr(value) if value else "''"
    if isinstance(value, list):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    return repr(value)


def topic_name_problem(name: str) -> str:
    """Return why ``name`` is not a valid ROS 2 topic name (relative, absolute or ~), or ''."""
    if not name:
        return 'it is empty'
    body = name[1:] if name[0] == '/' else name
    if name[0] == '~':
        body = name[2:] if name.startswith('~/') else name[1:]
    if name.endswith('/') and name != '/':
        return 'it ends with /'
    for token in body.split('/') if body else ():
        if not token:
            return 'it has an empty token (//)'
        if not _TOKEN.fullmatch(token):
            return (f'token {token!r} must be letters, digits and _, and not start with a '
                    'digit')
    return ''


def _floats(value: Any, n: int, name: str) -> Tuple[float, ...]:
    try:
        out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise SettingsError(name, f'{name} must be {n} numbers, got {value!r}') from None
    if len(out) != n:
        raise SettingsError(name, f'{name} must have {n} values, got {len(out)}')
    if not all(math.isfinite(x) for x in out):
        raise SettingsError(name, f'{name} must be finite, got {list(out)}')
    return out


def _timeout(values: Mapping[str, Any], name: str) -> float:
    lo, hi = cast(Tuple[float, float], PARAMETERS[name].fp_range)
    value = values[name]
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise SettingsError(name, f'{name} must be a number of seconds, got {value!r}') from None
    if not lo <= out <= hi:
        raise SettingsError(name, f'{name} must be in [{lo:g}, {hi:g}] s, got {out:g}')
    return out


def _flag(values: Mapping[str, Any], name: str) -> bool:
    value = values[name]
    if not isinstance(value, bool):
        raise SettingsError(name, f'{name} must be true or false, got {value!r}')
    return value


def _choice(values: Mapping[str, Any], name: str) -> str:
    allowed = PARAMETERS[name].choices
    value = values[name]
    if value not in allowed:
        hint = ''
        if name in DEVELOPER_DEFAULTS:
            hint = f' (its default comes from ${DEVELOPER_DEFAULTS[name]} when that is set)'
        raise SettingsError(name, f'{name} must be {" or ".join(allowed)}, got {value!r}{hint}')
    return cast(str, value)


def _topic(values: Mapping[str, Any], name: str) -> str:
    topic = values[name] or ''
    problem = topic_name_problem(topic) if topic else ''
    if problem:
        raise SettingsError(name, f'{name} {topic!r} is not a valid topic name: {problem}')
    return cast(str, topic)


def _payload(values: Mapping[str, Any], tip: Optional[str]) -> Optional[Payload]:
    com = _floats(values['payload.com'], 3, 'payload.com')
    inertia = _floats(values['payload.inertia'], 6, 'payload.inertia')
    # Finite but absurd numbers would overflow in the model instead of being refused here.
    if max(abs(x) for x in com) > MAX_PAYLOAD_COM:
        raise SettingsError('payload.com', f'payload.com must be within {MAX_PAYLOAD_COM:g} m '
                            f'of the tip_link origin in each axis, got {list(com)}')
    if max(abs(x) for x in inertia) > MAX_PAYLOAD_INERTIA:
        raise SettingsError('payload.inertia', 'payload.inertia components must be in the '
                            f'range [-{MAX_PAYLOAD_INERTIA:g}, {MAX_PAYLOAD_INERTIA:g}] kg m^2, '
                            f'got {list(inertia)}')
    try:
        mass = float(values['payload.mass'])
    except (TypeError, ValueError):
        raise SettingsError('payload.mass', 'payload.mass must be a number of kg, got '
                            f"{values['payload.mass']!r}") from None
    if not (math.isfinite(mass) and 0.0 <= mass <= MAX_PAYLOAD_MASS):
        raise SettingsError('payload.mass', f'payload.mass must be in [0, '
                            f'{MAX_PAYLOAD_MASS:g}] kg, got {mass:g}')
    if mass == 0.0 and not any(inertia):
        return None
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    try:
        check_inertia(mass, np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]),
                      'payload: ')
    except InertiaError as err:
        raise SettingsError('payload.inertia', str(err)) from None
    if tip is None:
        raise SettingsError('tip_link', 'a payload needs tip_link, and tip_link is empty')
    return mass, cast(Tuple[float, float, float], com), inertia


def _observer_values(value: Any, name: str, positive: bool) -> Tuple[float, ...]:
    try:
        out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise SettingsError(name, f'{name} must be a list of numbers, got {value!r}') from None
    if not out:
        raise SettingsError(name, f'{name} must have one value or one per joint, got none')
    for j, x in enumerate(out):
        if not math.isfinite(x) or (x <= 0.0 if positive else x < 0.0):
            raise SettingsError(name, f'{name}[{j}] = {x!r}: must be finite and '
                                + ('> 0' if positive else '>= 0'))
    return out


def validate(values: Mapping[str, Any]) -> Settings:
    """
    Check a full set of parameter values (one per PARAMETERS entry); return :class:`Settings`.

    Raise :class:`~invdyn_ros.errors.SettingsError` naming the first parameter at fault. Only
    what needs no robot model is checked here; that the links and ``joints`` exist in the URDF
    is checked when the model is built (:func:`invdyn_ros.live.feedforward.load`).
    """
    missing = [name for name in PARAMETERS if name not in values]
    if missing:
        raise SettingsError(missing[0], f'no value for {", ".join(missing)}')
    text = values['robot_description']
    if not isinstance(text, str):
        raise SettingsError('robot_description', 'robot_description must be a string')
    tip = values['tip_link'] or None
    joints = tuple(values['joints'] or ())
    if any(not j for j in joints):
        raise SettingsError('joints', 'joints must not contain an empty name')
    dup = sorted({j for j in joints if joints.count(j) > 1})
    if dup:
        raise SettingsError('joints', f'joints lists {", ".join(dup)} more than once')
    dirs = tuple(values['model_parameters_dirs'] or ())
    relative = [d for d in dirs if not (isinstance(d, str) and d.startswith('/'))]
    if relative:
        raise SettingsError('model_parameters_dirs', 'model_parameters_dirs must be absolute '
                            f'paths, got {relative!r}')
    path = values['model_parameters_file']
    if not isinstance(path, str):
        raise SettingsError('model_parameters_file', 'model_parameters_file must be a path (a '
                            f'string), got {path!r}')
    terms = values['feedforward_terms']
    problem = terms_problem(terms)
    if problem:
        raise SettingsError('feedforward_terms', f'feedforward_terms: {problem}')
    return Settings(
        robot_description=text, base_link=values['base_link'] or None, tip_link=tip,
        gravity=cast(Tuple[float, float, float], _floats(values['gravity'], 3, 'gravity')),
        joints=joints, effort_command_topic=_topic(values, 'effort_command_topic'),
        acceleration_timeout=_timeout(values, 'acceleration_timeout'),
        wrench_timeout=_timeout(values, 'wrench_timeout'),
        payload=_payload(values, tip), strict_inertia=_flag(values, 'strict_inertia'),
        feedforward_state=_choice(values, 'feedforward_state'),
        joint_state_hold=_timeout(values, 'joint_state_hold'),
        gravity_topic=_topic(values, 'gravity_topic'),
        gravity_timeout=_timeout(values, 'gravity_timeout'),
        observer_enabled=_flag(values, 'observer.enabled'),
        observer_gain=_observer_values(values['observer.gain'], 'observer.gain', True),
        observer_threshold=_observer_values(values['observer.collision_threshold'],
                                            'observer.collision_threshold', False),
        managed=_flag(values, 'managed'), model_parameters_file=path,
        model_parameters_dirs=dirs,
        description_updates=_choice(values, 'description_updates'),
        effort_limits=_choice(values, 'effort_limits'),
        use_urdf_dynamics=_flag(values, 'use_urdf_dynamics'),
        friction_velocity=_choice(values, 'friction_velocity'),
        feedforward_terms=tuple(terms), executor=_choice(values, 'executor'),
        hot_path=_choice(values, 'hot_path'))
