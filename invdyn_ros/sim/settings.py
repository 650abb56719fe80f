# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim's parameters without rclpy: one table (defaults, types, meaning) and its validation.

Every parameter is read once, at start (the simulated robot is built then): all are declared
read-only. :func:`validate` turns the values into a frozen :class:`SimSettings` or raises
:class:`~invdyn_ros.errors.SimulationError` naming the parameter. Units: rate [Hz], times [s],
gains [N m/rad, N m s/rad | N/m, N s/m], payload as the node's (kg, m, kg m²).
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Dict, Mapping, Optional, Tuple

from invdyn_ros.errors import SimulationError
from invdyn_ros.live.settings import Spec, topic_name_problem

CLOCKS = ('real_time', 'lock_step')
"""clock's values: steps paced by the wall clock, or each step waiting for its own answer."""
CONTROLLERS = ('none', 'pd')
"""controller's values: torques are the commands and the feed-forward only, or PD added."""
RATE_RANGE = (10.0, 10000.0)
MAX_GAIN = 1e6

PARAMETERS: Dict[str, Spec] = {
    'robot_description': Spec(
        '', 'string',
        'URDF text of the simulated robot. Empty: the first message on the robot_description '
        'topic (std_msgs/String, transient local).'),
    'joints': Spec(
        None, 'string_array',
        'Order of the joints in joint_states, in commands and in the gains; every movable URDF '
        'joint, once. Unset: the order MuJoCo gives them (depth first, as the URDF lists them).'),
    'rate': Spec(
        1000.0, 'double', 'Simulation steps (and joint_states messages) per second [Hz].',
        fp_range=RATE_RANGE),
    'clock': Spec(
        'real_time', 'string',
        'real_time: steps paced by the wall clock; the torque of a step is what arrived by '
        'the end of its period (a late answer is used late or not at all, and counted). '
        'lock_step: each step waits for the answer to its own state (at most '
        'lock_step_timeout): the feed-forward stamped with it when feedforward_topic is set, '
        'else a command received after it. A run is then the same on any machine. In either '
        'clock the first state is held until answered.',
        choices=CLOCKS),
    'lock_step_timeout': Spec(
        1.0, 'double',
        'lock_step: how long a step waits for its answer [s] before it steps without it '
        '(counted as missed).', fp_range=(0.001, 60.0)),
    'start_time': Spec(
        0.0, 'double',
        'Simulation time of the first state [s] (its stamp). 0: the wall clock at start.',
        fp_range=(0.0, 4e9)),
    'duration': Spec(
        0.0, 'double',
        'Simulated seconds after which the node exits (0: run until stopped).',
        fp_range=(0.0, 1e7)),
    'publish_clock': Spec(
        True, 'bool',
        'Publish the simulation time on /clock (rosgraph_msgs/Clock) every step, for nodes '
        'run with use_sim_time (needed with lock_step, whose time runs slower than the wall).'),
    'controller': Spec(
        'none', 'string',
        'none: the applied torque is the effort command plus the feed-forward; pd: a joint PD '
        'controller tracking the trajectory on trajectory_topic is added to them.',
        choices=CONTROLLERS),
    'pd.kp': Spec(
        [100.0], 'double_array',
        'Proportional gains [N m/rad | N/m]: one for every joint or one per joint. kp (q_d - '
        'q) is held over a step: gains the arm cannot take at `rate` (dt^2 M^-1 kp with a '
        'mode above 1) are refused at start, naming the joint.',
        constraints='1 or one per joint, finite, >= 0'),
    'pd.kd': Spec(
        [20.0], 'double_array',
        'Derivative gains [N m s/rad | N s/m]: one for every joint or one per joint. -kd v '
        'acts on the velocity at the end of each step (MuJoCo integrates it as joint damping, '
        'implicitly), so any value is stable.',
        constraints='1 or one per joint, finite, >= 0'),
    'trajectory_topic': Spec(
        'desired_accelerations', 'string',
        "trajectory_msgs/JointTrajectory the PD controller follows, sampled at each state's "
        "stamp by invdyn_node's rules (the node's own input topic by default)."),
    'wait_for_trajectory': Spec(
        False, 'bool',
        'controller pd: hold the first state until a trajectory is accepted, so that a run '
        'starts with its motion (its first point should then lie ahead of the first state).'),
    'feedforward_topic': Spec(
        'feedforward_torques', 'string',
        'sensor_msgs/JointState whose effort is added to the applied torque when its stamp is '
        "the current state's (invdyn_node's answers). Empty: no feed-forward."),
    'command_topic': Spec(
        'effort_controller/commands', 'string',
        'std_msgs/Float64MultiArray of joint torques in `joints` order, held until the next, '
        "as a JointGroupEffortController takes them (invdyn_node's effort_command_topic). "
        'Empty: no commands.'),
    'model_parameters_file': Spec(
        '', 'string',
        "The simulated robot's differences from the URDF, in the node's model-parameters "
        'format: joint friction (viscous as MuJoCo damping, Coulomb and offset as a joint '
        'torque), armature, link inertials. Empty: the URDF as written.'),
    'use_urdf_dynamics': Spec(
        False, 'bool',
        "true: the URDF's <dynamics damping friction> and Drake rotor tags are simulated too "
        '(model_parameters_file overrides them joint by joint).'),
    'payload.link': Spec(
        '', 'string', 'Link a simulated payload is welded to. Empty: no payload.'),
    'payload.mass': Spec(
        0.0, 'double', 'Payload mass [kg].', fp_range=(0.0, 1000.0)),
    'payload.com': Spec(
        [0.0, 0.0, 0.0], 'double_array', 'Payload centre of mass [m] in the link frame.',
        constraints='3 finite numbers'),
    'payload.inertia': Spec(
        [0.0] * 6, 'double_array',
        'Payload inertia [kg m^2] ixx ixy ixz iyy iyz izz about its CoM, link axes.',
        constraints='6 finite numbers'),
    'initial_positions': Spec(
        None, 'double_array',
        'Joint positions at start [rad | m] in `joints` order. Unset: zeros.'),
    'gravity': Spec(
        [0.0, 0.0, -9.81], 'double_array',
        'Gravitational acceleration [m/s^2] in the URDF root frame.',
        constraints='3 finite numbers'),
    'report_file': Spec(
        '', 'string',
        'When set, a JSON file written at exit: the counts, the tracking error q_d - q per '
        'joint (RMS and max over the steps a trajectory spans) and its time series (every 10th '
        'step). Empty: none.'),
    'joint_limits': Spec(
        False, 'bool',
        "true: MuJoCo enforces the URDF's joint position limits (its constraint solver on); "
        'false: no limits and no constraint forces, so the dynamics are the rigid-body ones.'),
}
DEFAULTS: Dict[str, Any] = {name: spec.default for name, spec in PARAMETERS.items()}
RUNTIME: frozenset[str] = frozenset()
"""No parameter changes while the simulation runs: the robot is built once."""


@dataclass(frozen=True)
class SimSettings:
    """A validated parameter set of invdyn_sim."""

    robot_description: str
    joints: Tuple[str, ...]
    rate: float
    clock: str
    lock_step_timeout: float
    start_time: float
    duration: float
    publish_clock: bool
    controller: str
    kp: Tuple[float, ...]
    kd: Tuple[float, ...]
    trajectory_topic: str
    wait_for_trajectory: bool
    feedforward_topic: str
    command_topic: str
    model_parameters_file: str
    use_urdf_dynamics: bool
    payload: Optional[Tuple[str, float, Tuple[float, ...], Tuple[float, ...]]]
    initial_positions: Tuple[float, ...]
    gravity: Tuple[float, ...]
    joint_limits: bool
    report_file: str

    @property
    def dt(self) -> float:
        """Return the time step [s]."""
        return 1.0 / self.rate


def _finite(values: Any, name: str, count: Optional[int] = None,
            minimum: Optional[float] = None) -> Tuple[float, ...]:
    try:
        out = tuple(float(x) for x in (values or ()))
    except (TypeError, ValueError):
        raise SimulationError(f'{name} must be numbers') from None
    if count is not None and len(out) != count:
        raise SimulationError(f'{name} must have {count} values, got {len(out)}')
    if not all(math.isfinite(x) for x in out):
        raise SimulationError(f'{name} must be finite')
    if minimum is not None and any(x < minimum for x in out):
        raise SimulationError(f'{name} must be >= {minimum:g}')
    return out


def _choice(values: Mapping[str, Any], name: str) -> str:
    allowed = PARAMETERS[name].choices
    value = values[name]
    if value not in allowed:
        raise SimulationError(f'{name} must be {" or ".join(allowed)}, got {value!r}')
    return str(value)


def _topic(values: Mapping[str, Any], name: str) -> str:
    topic = str(values[name] or '')
    problem = topic_name_problem(topic) if topic else ''
    if problem:
        raise SimulationError(f'{name} {topic!r} is not a valid topic name: {problem}')
    return topic


def _range(values: Mapping[str, Any], name: str) -> float:
    low, high = PARAMETERS[name].fp_range or (-math.inf, math.inf)
    value = float(values[name])
    if not low <= value <= high:
        raise SimulationError(f'{name} must be within [{low:g}, {high:g}], got {value:g}')
    return value


def _gains(values: Mapping[str, Any], name: str) -> Tuple[float, ...]:
    gains = _finite(values[name], name, minimum=0.0)
    if not gains or any(g > MAX_GAIN for g in gains):
        raise SimulationError(f'{name} must be 1 or one value per joint, each <= {MAX_GAIN:g}')
    return gains


def validate(values: Mapping[str, Any]) -> SimSettings:
    """Check a full set of parameter values; raise SimulationError naming the one at fault."""
    merged = {**DEFAULTS, **{k: v for k, v in values.items() if v is not None}}
    joints = tuple(str(j) for j in (merged['joints'] or ()))
    if len(set(joints)) != len(joints) or any(not j for j in joints):
        raise SimulationError('joints must name each joint once, none empty')
    payload = None
    if merged['payload.link']:
        payload = (str(merged['payload.link']),
                   _finite([merged['payload.mass']], 'payload.mass', 1, 0.0)[0],
                   _finite(merged['payload.com'], 'payload.com', 3),
                   _finite(merged['payload.inertia'], 'payload.inertia', 6))
    return SimSettings(
        robot_description=str(merged['robot_description'] or ''), joints=joints,
        rate=_range(merged, 'rate'), clock=_choice(merged, 'clock'),
        lock_step_timeout=_range(merged, 'lock_step_timeout'),
        start_time=_range(merged, 'start_time'), duration=_range(merged, 'duration'),
        publish_clock=bool(merged['publish_clock']),
        controller=_choice(merged, 'controller'),
        kp=_gains(merged, 'pd.kp'), kd=_gains(merged, 'pd.kd'),
        trajectory_topic=_topic(merged, 'trajectory_topic'),
        wait_for_trajectory=bool(merged['wait_for_trajectory']),
        feedforward_topic=_topic(merged, 'feedforward_topic'),
        command_topic=_topic(merged, 'command_topic'),
        model_parameters_file=str(merged['model_parameters_file'] or ''),
        use_urdf_dynamics=bool(merged['use_urdf_dynamics']), payload=payload,
        initial_positions=_finite(merged['initial_positions'], 'initial_positions'),
        gravity=_finite(merged['gravity'], 'gravity', 3),
        joint_limits=bool(merged['joint_limits']),
        report_file=str(merged['report_file'] or ''))
