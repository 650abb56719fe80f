# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim: a MuJoCo robot on the ROS graph with the effort interface of a ros2_control robot.

Each step k (time t_k = start_time + k / rate on the simulation clock, the stamp of every
message about it): the node publishes ``joint_states`` (position, velocity, and as effort the
torque applied over the step that led to this state), then applies over [t_k, t_k+1)

    τ_k = command + feed-forward_k + PD(q_d(t_k) − q_k, v_d(t_k) − v_k)   (PD with controller pd)

where *command* is the latest Float64MultiArray on ``command_topic`` (held, as a
JointGroupEffortController holds it) and *feed-forward_k* the effort of the
``feedforward_topic`` message whose stamp is t_k (invdyn_node's answer to state k).

- ``clock: lock_step``: step k waits for that answer (with no ``feedforward_topic``: for a
  command received after state k), at most ``lock_step_timeout``; a step without it is counted
  missed. The run is then the same on any machine, only slower than real time.
- ``clock: real_time``: steps are paced by the wall clock. Step k takes what arrived within its
  period: its own answer (counted in time), else the latest older one (counted late), else
  none (counted missed). Overruns of the loop itself are counted and skipped, not caught up.

In either clock the first state is held (published again every FIRST_REPEAT s) until it is
answered, as a simulator stays paused until its controllers are up.

The counts are logged every 5 s and at exit; ``/clock`` carries the simulation time when
``publish_clock`` is set. The simulated robot (:class:`invdyn_ros.sim.robot.SimRobot`) is
built once, at start, from the parameters; malformed inputs are refused, counted and logged at
most once a second, naming the field and never quoting the message.
"""
from __future__ import annotations

from array import array
import json
import math
import sys
import threading
import time
from typing import Callable, Dict, List, Optional

from builtin_interfaces.msg import Time
from invdyn_ros.description.parameters import from_urdf, ModelParameters
from invdyn_ros.errors import InvdynError, SimulationError
from invdyn_ros.live import cdr
from invdyn_ros.live.trajectory import NS
from invdyn_ros.node import executor as executors
from invdyn_ros.node import params
from invdyn_ros.sim.control import (
    gains_problem, pd_held_torque, per_joint, percentiles, Tracker, TrackingError)
from invdyn_ros.sim.inputs import FeedforwardReader, joint_vector, trajectory_fields
from invdyn_ros.sim.robot import joint_positions, SimRobot
from invdyn_ros.sim.settings import PARAMETERS, RUNTIME, SimSettings, validate
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory

NODE_NAME = 'invdyn_sim'
STREAM_DEPTH = 100
ANSWERS_KEPT = 64
"""Feed-forward answers kept by stamp: more than a real-time step can be behind."""
FIRST_REPEAT = 0.2
"""lock_step: seconds between two publishes of the first state while it waits for its answer."""
SPIN_TIMEOUT = 0.5
"""Seconds one spin call runs at most: how soon the main thread sees the end of a run."""
SWITCH_INTERVAL = 0.0005
"""Seconds a thread may hold the GIL before another is let in."""
MAX_DELAYS = 1_000_000
"""Answer delays kept for the report (8 MB at most: about 17 minutes at 1 kHz)."""
REPORT_PERIOD = 5.0
"""Seconds between two logged count lines."""
COUNTS = ('steps', 'in_time', 'late', 'missed', 'overruns', 'refused_commands',
          'refused_feedforward', 'refused_trajectories')


def _stamp(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


class SimNode(Node):
    """The ``invdyn_sim`` node: builds the robot, then steps it on a thread of its own."""

    def __init__(self, **kwargs) -> None:
        """Declare and check the parameters; raise SimulationError naming the one at fault."""
        super().__init__(NODE_NAME, **kwargs)
        params.declare(self, PARAMETERS, RUNTIME)
        self.settings: SimSettings = validate(params.read(self, PARAMETERS))
        self.counts: Dict[str, int] = dict.fromkeys(COUNTS, 0)
        self.done = threading.Event()
        self.failed = ''
        """Why the stepping thread stopped early ('' while it runs or after a full run)."""
        self.on_done: Optional[Callable[[bool], None]] = None
        """Called (from the stepping thread) once the run is over."""
        self.robot: Optional[SimRobot] = None
        self._cond = threading.Condition()
        self._answers: Dict[int, np.ndarray] = {}
        self._latest: Optional[np.ndarray] = None
        self._command: Optional[np.ndarray] = None
        self._commands_seen = 0
        self._trajectory: Optional[JointTrajectory] = None
        self._last_refusal = 0.0
        self._sent: Dict[int, int] = {}
        """Publish time (monotonic [ns]) of the latest states, by stamp."""
        self._delays = array('q')
        """Each answer's delay from its state's publish to its arrival here [ns]."""
        self._ff_reader: Optional[FeedforwardReader] = None
        self._thread: Optional[threading.Thread] = None
        self._awaited = ('feedforward' if self.settings.feedforward_topic else
                         'command' if self.settings.command_topic else None)
        """What answers a state: the stamped feed-forward, else a new command (else nothing)."""
        stream = QoSProfile(depth=STREAM_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._state_pub = self.create_publisher(JointState, 'joint_states', stream)
        self._clock_pub = (self.create_publisher(Clock, '/clock', 10)
                           if self.settings.publish_clock else None)
        s = self.settings
        if s.feedforward_topic:
            self.create_subscription(JointState, s.feedforward_topic, self._on_feedforward,
                                     stream, raw=True)
        if s.command_topic:
            self.create_subscription(Float64MultiArray, s.command_topic, self._on_command,
                                     stream)
        if s.controller == 'pd':
            self.create_subscription(JointTrajectory, s.trajectory_topic, self._on_trajectory,
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        if s.robot_description:
            self._start(s.robot_description)
        else:
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._description_sub = self.create_subscription(
                String, 'robot_description', self._on_description, latched)
            self.get_logger().info('waiting for robot_description')

    # ------------------------------------------------------------------ set-up
    def _true_parameters(self, xml: str) -> Optional[ModelParameters]:
        s = self.settings
        found = from_urdf(xml) if s.use_urdf_dynamics else None
        if s.model_parameters_file:
            given = ModelParameters.from_yaml(s.model_parameters_file)
            found = given if found is None else found.merged(given)
        return found

    def _start(self, xml: str) -> None:
        s = self.settings
        robot = SimRobot(xml, dt=s.dt, params=self._true_parameters(xml), payload=s.payload,
                         joints=s.joints or None, gravity=s.gravity,
                         joint_limits=s.joint_limits)
        n = robot.nq
        self._kp = per_joint(s.kp, n, 'pd.kp')
        self._kd = per_joint(s.kd, n, 'pd.kd')
        q0 = np.array(joint_positions(robot.joint_names, s.initial_positions))
        robot.set_state(q0)
        if s.controller == 'pd':
            problem = gains_problem(self._kp, robot.mass_matrix(), s.dt, robot.joint_names)
            if problem:
                raise SimulationError(problem)
            robot.set_velocity_gain(self._kd)
        self.tracker = Tracker(robot.joint_names, q0)
        self._state_msg = cdr.StateTemplate(robot.joint_names)
        self._ff_reader = FeedforwardReader(robot.joint_names)
        self.tracking = TrackingError(n)
        self.robot = robot
        self._start_ns = int(round(s.start_time * NS)) if s.start_time else time.time_ns()
        self.get_logger().info(
            f'simulating {n} joints at {s.rate:g} Hz ({s.clock}, controller {s.controller})')
        self._thread = threading.Thread(target=self._run, name='invdyn_sim-step', daemon=True)
        self._thread.start()

    def _on_description(self, msg: String) -> None:
        if self.robot is not None or self._thread is not None:
            return
        try:
            self._start(msg.data)
        except InvdynError as err:
            self.get_logger().error(f'robot_description refused: {err}')

    # ------------------------------------------------------------------ inputs
    def _refuse(self, what: str, why: str) -> None:
        self.counts[what] += 1
        now = time.monotonic()
        if now - self._last_refusal >= 1.0:
            self._last_refusal = now
            self.get_logger().warning(f'{what.replace("_", " ")}: {why} '
                                      f'({self.counts[what]} so far)')

    def _vector(self, values, what: str) -> Optional[np.ndarray]:
        robot = self.robot
        if robot is None:
            return None
        vec = joint_vector(values, robot.nq)
        if isinstance(vec, str):
            self._refuse(what, vec)
            return None
        return vec

    def _on_feedforward(self, buf: bytes) -> None:
        """
        Take invdyn_node's answer as CDR bytes: a known layout costs a few byte compares.

        (One argument: rclpy 7.1.6's EventsExecutor fails on a raw subscription whose callback
        also takes the message info, so the round trip is not split into its parts here.)
        """
        reader = self._ff_reader
        if reader is None:
            return
        got = reader.read(buf)
        if isinstance(got, str):
            self._refuse('refused_feedforward', got)
            return
        stamp, effort = got
        sent = self._sent.get(stamp)
        if sent is not None and len(self._delays) < MAX_DELAYS:
            self._delays.append(time.monotonic_ns() - sent)
        with self._cond:
            self._answers[stamp] = effort
            self._latest = effort
            while len(self._answers) > ANSWERS_KEPT:
                self._answers.pop(next(iter(self._answers)))
            self._cond.notify_all()

    def _on_command(self, msg: Float64MultiArray) -> None:
        command = self._vector(msg.data, 'refused_commands')
        if command is None:
            return
        with self._cond:
            self._command = command
            self._commands_seen += 1
            self._cond.notify_all()

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        with self._cond:
            self._trajectory = msg   # applied by the stepping thread, at a step boundary
            self._cond.notify_all()

    def _take_trajectory(self, now_ns: int) -> None:
        with self._cond:
            msg, self._trajectory = self._trajectory, None
        if msg is None:
            return
        got = trajectory_fields(msg)
        why = got if isinstance(got, str) else self.tracker.accept(
            got.stamp_ns, got.names, got.times, got.positions, got.velocities,
            got.accelerations, now_ns=now_ns)
        if why is not None:
            self._refuse('refused_trajectories', why)

    # ------------------------------------------------------------------ stepping
    def _publish(self, stamp_ns: int, q: np.ndarray, v: np.ndarray, effort: np.ndarray) -> None:
        out = self._state_msg
        out.position[:], out.velocity[:], out.effort[:] = q, v, effort
        self._sent[stamp_ns] = time.monotonic_ns()
        if len(self._sent) > ANSWERS_KEPT:
            self._sent.pop(next(iter(self._sent)))
        self._state_pub.publish(out.message(stamp_ns))
        # The state first: its answer's round trip starts here; /clock consumers only need
        # the time before the next state.
        if self._clock_pub is not None:
            self._clock_pub.publish(Clock(clock=_stamp(stamp_ns)))

    def _answered(self, stamp: int, commands_before: int) -> bool:
        """Whether the lock-step answer to state ``stamp`` is in (call with _cond held)."""
        if self._awaited == 'feedforward':
            return stamp in self._answers
        return self._awaited != 'command' or self._commands_seen > commands_before

    def _wait_lock_step(self, stamp: int, commands_before: int) -> Optional[np.ndarray]:
        with self._cond:
            ok = self._cond.wait_for(
                lambda: self._answered(stamp, commands_before) or self.done.is_set(),
                self.settings.lock_step_timeout)
            answer = self._answers.pop(stamp, None)
        if self._awaited is not None:
            self.counts['in_time' if ok and not self.done.is_set() else 'missed'] += 1
        return answer

    def _hold_first(self, stamp: int, commands_before: int, q: np.ndarray, v: np.ndarray,
                    applied: np.ndarray) -> None:
        """
        Hold the first state, published again every FIRST_REPEAT s, until the run may start.

        That is once it is answered (the answering node may still be discovering the graph or
        building its model: the loop starts when it is ready, not with a run of missed steps
        or a falling arm) and, with wait_for_trajectory, once a trajectory is accepted.
        """
        def ready() -> bool:
            return ((self._awaited is None or self._answered(stamp, commands_before))
                    and (not self.settings.wait_for_trajectory
                         or self._trajectory is not None))

        while not self.done.is_set() and rclpy.ok(context=self.context):
            with self._cond:
                if self._cond.wait_for(ready, FIRST_REPEAT):
                    break
            self._publish(stamp, q, v, applied)
        self._take_trajectory(stamp)

    def _take_real_time(self, stamp: int, commands_before: int) -> Optional[np.ndarray]:
        with self._cond:
            answered = self._answered(stamp, commands_before)
            answer = self._answers.pop(stamp, None)
            latest = self._latest if self._awaited == 'feedforward' else self._command
        if self._awaited is not None:
            self.counts['in_time' if answered else 'late' if latest is not None
                        else 'missed'] += 1
        return answer if answered else (latest if self._awaited == 'feedforward' else None)

    def _torque(self, q: np.ndarray, q_d: np.ndarray, v_d: np.ndarray,
                feedforward: Optional[np.ndarray]) -> np.ndarray:
        """Return the torque held over the step; the robot adds the PD's −kd·v."""
        with self._cond:
            command = self._command
        tau = np.zeros(len(q)) if command is None else command.copy()
        if feedforward is not None:
            tau += feedforward
        if self.settings.controller == 'pd':
            tau += pd_held_torque(self._kp, self._kd, q_d, v_d, q)
        return tau

    def _run(self) -> None:
        try:
            self._loop()
        except SimulationError as err:
            self.failed = str(err)
            self.get_logger().error(f'simulation stopped: {err}')
        except Exception as err:  # noqa: B902 - a dying step thread must say why, then stop
            self.failed = f'{type(err).__name__}: {err}'
            self.get_logger().error(f'simulation stopped: {self.failed}')
        finally:
            self.done.set()
            if self.on_done is not None:
                self.on_done(True)

    def _loop(self) -> None:
        robot, s = self.robot, self.settings
        assert robot is not None
        period_ns = int(round(s.dt * NS))
        steps = math.inf if not s.duration else int(round(s.duration * s.rate))
        applied = np.zeros(robot.nq)
        next_report = time.monotonic() + REPORT_PERIOD
        deadline = time.monotonic_ns()
        k = 0
        while k <= steps and not self.done.is_set() and rclpy.ok(context=self.context):
            stamp = self._start_ns + k * period_ns
            q, v = robot.state()
            self._take_trajectory(stamp)
            with self._cond:
                commands_before = self._commands_seen
            self._publish(stamp, q, v, applied)
            if k == 0 and (self._awaited is not None or s.wait_for_trajectory):
                self._hold_first(stamp, commands_before, q, v, applied)
                deadline = time.monotonic_ns()   # the clock starts once the run may
            # Bookkeeping while the answer is on its way: the publish above comes first.
            q_d, v_d = self.tracker.desired(stamp)
            if self.tracker.active(stamp):
                self.tracking.add(stamp, q_d - q)
            if time.monotonic() >= next_report:
                next_report += REPORT_PERIOD
                self.get_logger().info(self.summary())
            if s.clock == 'lock_step':
                feedforward = self._wait_lock_step(stamp, commands_before)
            else:
                deadline += period_ns
                pause = deadline - time.monotonic_ns()
                if pause > 0:
                    time.sleep(pause / NS)
                elif -pause > period_ns:
                    self.counts['overruns'] += 1
                    deadline = time.monotonic_ns()
                feedforward = self._take_real_time(stamp, commands_before)
            applied = robot.step(self._torque(q, q_d, v_d, feedforward))
            self.counts['steps'] += 1
            k += 1
        self.get_logger().info(f'done: {self.summary()}')
        if s.report_file:
            self.write_report(s.report_file)

    def report(self) -> dict:
        """Return the counts and the tracking error (see the report_file parameter)."""
        t = self.tracking
        q, v = self.robot.state() if self.robot is not None else (np.zeros(0), np.zeros(0))
        return {'joints': list(self.tracker.joints), 'counts': dict(self.counts),
                'final': {'time': self.robot.time if self.robot is not None else 0.0,
                          'positions': q.tolist(), 'velocities': v.tolist()},
                'answer_delay_us': percentiles(self._delays),
                'tracking': {'steps': t.count, 'rms': t.rms().tolist(),
                             'max': t.peak.tolist(), 'series': t.series}}

    def write_report(self, path: str) -> None:
        """Write :meth:`report` as JSON to ``path``."""
        with open(path, 'w', encoding='utf-8') as out:
            json.dump(self.report(), out)

    def summary(self) -> str:
        """Return the counts as one line, e.g. ``steps 5000, in_time 5000, ...``."""
        return ', '.join(f'{k} {v}' for k, v in self.counts.items())

    def stop(self) -> None:
        """Stop the stepping thread and wait for it."""
        self.done.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=5.0)


def _executor():
    """
    Return rclpy's EventsExecutor where it has one, else a SingleThreadedExecutor.

    The EventsExecutor costs about a third of the CPU per message. It is driven as invdyn_node
    drives it, by spin_until_future_complete with a timeout: its spin() busy-loops in rclpy
    7.1.6.
    """
    if not executors.events_available():
        return SingleThreadedExecutor()
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def main(args: Optional[List[str]] = None) -> int:
    """Run invdyn_sim until ``duration`` is simulated or SIGINT; 1 if it cannot start."""
    rclpy.init(args=args)
    # The stepping thread and the executor share the GIL: hand it over within half a period
    # (Python's default is 5 ms, five steps at 1 kHz).
    sys.setswitchinterval(SWITCH_INTERVAL)
    node = None
    rc = 0
    try:
        try:
            node = SimNode()
        except (InvdynError, OSError) as err:
            print(f'invdyn_sim: {err}', file=sys.stderr)
            return 1
        executor = _executor()
        executor.add_node(node)
        done = Future()
        # Wakes the spin below when the run is over (set once, from either thread).
        node.on_done = lambda result: None if done.done() else done.set_result(result)
        if node.done.is_set():
            node.on_done(True)
        while rclpy.ok() and not done.done():
            executor.spin_until_future_complete(done, timeout_sec=SPIN_TIMEOUT)
        rc = 1 if node.failed else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.stop()
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())


__all__ = ['main', 'SimNode', 'SimulationError']
