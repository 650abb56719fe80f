# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Real bags made for tests (a helper module: pytest does not collect it).

Trajectories are analytic sums of sines, so positions, velocities and accelerations are exact;
bags are written with rosbags' own writers: rosbag2 MCAP or sqlite3, and ROS 1.
"""
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import get_typestore, Stores

URDF_DIR = Path(__file__).resolve().parents[2] / 'urdf'


@dataclass
class Trajectory:
    """Sampled analytic joint motion: t (N,) [s], q, v, a (N, n)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def excitation(n: int, duration: float = 2.0, rate: float = 500.0, seed: int = 0,
               jitter: float = 0.0, amplitude: float = 0.4,
               times: Optional[np.ndarray] = None) -> Trajectory:
    """
    Two sines per joint; `jitter` is the spread of the stamps (fraction of the period).

    `times` [s]: sample the motion of `seed` at these instead.
    """
    rng = np.random.default_rng(seed)
    count = int(round(duration * rate))
    dt = 1.0 / rate
    t = np.arange(count) * dt + jitter * dt * (rng.random(count) - 0.5)
    t[0] = 0.0
    if times is not None:
        t = np.asarray(times, dtype=float)
    amp = amplitude * (0.5 + rng.random((2, n)))
    w = 2 * np.pi * np.array([[0.4], [1.1]]) * (0.8 + 0.4 * rng.random((2, n)))
    ph = 2 * np.pi * rng.random((2, n))
    arg = t[:, None, None] * w + ph
    q = (amp * np.sin(arg)).sum(axis=1)
    v = (amp * w * np.cos(arg)).sum(axis=1)
    a = (-amp * w ** 2 * np.sin(arg)).sum(axis=1)
    return Trajectory(t, q, v, a)


def wrenches(count: int, seed: int = 1) -> np.ndarray:
    """Draw a smoothly changing tip wrench (m, f) [N m, N] for each of `count` samples."""
    s = np.linspace(0.0, 1.0, count)[:, None]
    rng = np.random.default_rng(seed)
    return (rng.normal(0.0, 1.0, 6) * np.array([0.5] * 3 + [5.0] * 3)) * np.sin(
        2 * np.pi * (s + rng.random(6)))


class BagMaker:
    """Write joint states (+ accelerations, wrenches, reference torques) into one bag."""

    T0 = 1_700_000_000 * 10 ** 9

    def __init__(self, path: Path, storage: str = 'mcap') -> None:
        self.path = Path(path)
        self.ros1 = storage == 'ros1'
        self.store = get_typestore(Stores.ROS1_NOETIC if self.ros1 else Stores.ROS2_JAZZY)
        if self.ros1:
            self.writer = Writer1(self.path)
        else:
            plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
            self.writer = Writer2(self.path, version=9, storage_plugin=plugin)
        self.writer.open()
        self.conns = {}

    def _conn(self, topic: str, msgtype: str):
        if topic not in self.conns:
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.store)
        return self.conns[topic]

    def _header(self, ns: int, frame: str = ''):
        types = self.store.types
        stamp = types['builtin_interfaces/msg/Time'](sec=ns // 10 ** 9, nanosec=ns % 10 ** 9)
        if self.ros1:
            return types['std_msgs/msg/Header'](seq=0, stamp=stamp, frame_id=frame)
        return types['std_msgs/msg/Header'](stamp=stamp, frame_id=frame)

    def write(self, topic: str, msgtype: str, log_ns: int, msg) -> None:
        """Serialise `msg` and write it at log time `log_ns`."""
        data = (self.store.serialize_ros1(msg, msgtype) if self.ros1
                else self.store.serialize_cdr(msg, msgtype))
        self.writer.write(self._conn(topic, msgtype), log_ns, data)

    def joint_state(self, topic: str, log_ns: int, stamp: int, names: Sequence[str],
                    position=(), velocity=(), effort=()) -> None:
        """Write a sensor_msgs/JointState."""
        cls = self.store.types['sensor_msgs/msg/JointState']
        msg = cls(header=self._header(stamp), name=list(names),
                  position=np.asarray(position, float), velocity=np.asarray(velocity, float),
                  effort=np.asarray(effort, float))
        self.write(topic, 'sensor_msgs/msg/JointState', log_ns, msg)

    def wrench(self, topic: str, log_ns: int, stamp: int, frame: str, w) -> None:
        """Write a geometry_msgs/WrenchStamped from (m, f)."""
        types = self.store.types
        vec = types['geometry_msgs/msg/Vector3']
        msg = types['geometry_msgs/msg/WrenchStamped'](
            header=self._header(stamp, frame),
            wrench=types['geometry_msgs/msg/Wrench'](force=vec(*w[3:]), torque=vec(*w[:3])))
        self.write(topic, 'geometry_msgs/msg/WrenchStamped', log_ns, msg)

    def trajectory(self, topic: str, log_ns: int, stamp: int, names: Sequence[str],
                   accelerations) -> None:
        """Write a one-point trajectory_msgs/JointTrajectory carrying accelerations."""
        types = self.store.types
        duration = types['builtin_interfaces/msg/Duration'](sec=0, nanosec=0)
        point = types['trajectory_msgs/msg/JointTrajectoryPoint'](
            positions=np.zeros(0), velocities=np.zeros(0),
            accelerations=np.asarray(accelerations, float), effort=np.zeros(0),
            time_from_start=duration)
        msg = types['trajectory_msgs/msg/JointTrajectory'](
            header=self._header(stamp), joint_names=list(names), points=[point])
        self.write(topic, 'trajectory_msgs/msg/JointTrajectory', log_ns, msg)

    def string(self, topic: str, log_ns: int, text: str) -> None:
        """Write a std_msgs/String."""
        self.write(topic, 'std_msgs/msg/String', log_ns,
                   self.store.types['std_msgs/msg/String'](data=text))

    def close(self) -> Path:
        """Finish the bag."""
        self.writer.close()
        return self.path


def oracle_torques(urdf: str, model, traj: Trajectory, wrench: Optional[np.ndarray] = None,
                   wrench_frame: str = '') -> np.ndarray:
    """
    Return Pinocchio's torques (N, n) for `traj`, in `model`'s joint order (by name).

    `wrench` (N, 6) = (m, f) is exerted by the model's tip link; given in `wrench_frame` (any
    link; '' = the tip link) it is re-expressed at the tip with Pinocchio's kinematics, not ours.
    """
    from pin_oracle import PinOracle
    oracle = PinOracle(urdf, model.joint_names, base_link=model.base_link)
    tip = model.tip_link
    if wrench is not None and wrench_frame not in ('', tip):
        wrench = oracle.wrench_at(traj.q, wrench, wrench_frame, tip)
    return oracle.inverse_dynamics(traj.q, traj.v, traj.a, tip, wrench)


def make_bag(path: Path, model, traj: Trajectory, *, xml: Optional[str] = None,
             urdf: Optional[str] = None, storage: str = 'mcap', effort: bool = True,
             accel: bool = True, wrench: Optional[np.ndarray] = None, wrench_frame: str = '',
             reference_topic: Optional[str] = None, names: Optional[Sequence[str]] = None,
             noise: float = 0.0, accel_type: str = 'trajectory',
             tau: Optional[np.ndarray] = None) -> Path:
    """
    Write a bag of `traj` for `model`: effort/reference = Pinocchio's torques for them.

    The torques come from `urdf` (default `xml`, the text put on /robot_description) through
    test/support/pin_oracle.py, independent of the RobotModel under test. Accelerations go out as
    invdyn_node takes them (`accel_type` 'trajectory': a one-point JointTrajectory) or as a
    JointState with the accelerations in `position` ('joint_state'). `tau` (N, n) replaces the
    torques (an oracle with more terms than Pinocchio's rigid body, e.g. friction).
    """
    maker = BagMaker(path, storage)
    names = list(names or model.joint_names)
    if (urdf or xml) is None:
        raise ValueError('make_bag needs the URDF text (xml or urdf) for the reference torques')
    if tau is None:
        tau = oracle_torques(urdf or xml, model, traj, wrench, wrench_frame)
    rng = np.random.default_rng(5)
    stamps = BagMaker.T0 + np.round(traj.t * 1e9).astype(np.int64)
    if xml is not None:
        maker.string('/robot_description', int(stamps[0]) - 1000, xml)
    for k, stamp in enumerate(stamps):
        log = int(stamp) + 200_000
        if wrench is not None:
            maker.wrench('/tip_wrench', log - 2, int(stamp), wrench_frame, wrench[k])
        if accel and accel_type == 'trajectory':
            maker.trajectory('/desired_accelerations', log - 1, int(stamp), names, traj.a[k])
        elif accel:
            maker.joint_state('/desired_accelerations', log - 1, int(stamp), names,
                              position=traj.a[k])
        maker.joint_state('/joint_states', log, int(stamp), names, traj.q[k],
                          traj.v[k] + noise * rng.normal(size=len(names)),
                          tau[k] if effort else ())
        if reference_topic:
            maker.joint_state(reference_topic, log + 1, int(stamp), names, effort=tau[k])
    return maker.close()


def fast_joint_state_bag(path: Path, model, traj: Trajectory, *, xml: str,
                         start_ns: int = BagMaker.T0, tau: Optional[np.ndarray] = None) -> Path:
    """
    Write /robot_description and /joint_states (with effort) quickly: for long bench bags.

    One JointState is serialised by rosbags as a template; the others are that template with
    their stamp and numbers patched in with numpy (the layout of a fixed-name message does not
    change), so an hour at 1 kHz takes seconds instead of minutes. Efforts are the model's
    torques unless `tau` is given.
    """
    from invdyn_ros.bag.bagio import fastcdr
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    names = list(model.joint_names)
    n = len(names)
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='')
    template = bytes(store.serialize_cdr(types['sensor_msgs/msg/JointState'](
        header=header, name=names, position=np.zeros(n), velocity=np.zeros(n),
        effort=np.zeros(n)), 'sensor_msgs/msg/JointState'))
    arrays = fastcdr.joint_state_layout(template).arrays
    tau = model.inverse_dynamics(traj.q, traj.v, traj.a) if tau is None else tau
    stamps = start_ns + np.round(traj.t * 1e9).astype(np.int64)
    writer = Writer2(Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    desc = writer.add_connection('/robot_description', 'std_msgs/msg/String', typestore=store)
    joints = writer.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=store)
    writer.write(desc, int(stamps[0]) - 1000, bytes(store.serialize_cdr(
        types['std_msgs/msg/String'](data=xml), 'std_msgs/msg/String')))
    block = 50_000  # rows patched at a time, so memory stays small for any length
    for start in range(0, len(stamps), block):
        rows = slice(start, start + block)
        st = stamps[rows]
        buf = np.tile(np.frombuffer(template, dtype=np.uint8), (len(st), 1))
        buf[:, 4:8] = (st // 10 ** 9).astype('<i4').view(np.uint8).reshape(-1, 4)
        buf[:, 8:12] = (st % 10 ** 9).astype('<u4').view(np.uint8).reshape(-1, 4)
        for field, values in zip(('position', 'velocity', 'effort'), (traj.q, traj.v, tau)):
            data = arrays[field].offset
            buf[:, data:data + 8 * n] = np.ascontiguousarray(
                values[rows], dtype='<f8').view(np.uint8).reshape(len(st), 8 * n)
        for k in range(len(st)):
            writer.write(joints, int(st[k]) + 200_000, buf[k].tobytes())
    writer.close()
    return Path(path)


def nightly_bag(path: Path, model, xml: str, night: int, *, seconds: float = 2.0,
                rate: float = 500.0, friction: float = 0.0, coulomb: float = 0.0) -> Path:
    """
    Write one night of a robot's log: `seconds` of joint states with effort at `rate` [Hz].

    It starts `night` days after BagMaker.T0 and runs the same test motion every night (only the
    stamps' jitter differs). The efforts are Pinocchio's torques plus a viscous friction on the
    second joint that grows by `friction` [N m s/rad] a night: what a model-health check over a
    fleet's logs should see drift. `coulomb` [N m]: a Coulomb friction on the fourth joint,
    coulomb · night · tanh(v / 0.02), drifting too.
    """
    count = int(round(seconds * rate))
    times = (np.arange(count) + 0.2 * (np.random.default_rng(night).random(count) - 0.5)) / rate
    times[0] = 0.0
    traj = excitation(len(model.joint_names), duration=seconds, rate=rate, amplitude=0.3,
                      times=times)
    tau = oracle_torques(xml, model, traj)
    tau[:, 1] += friction * night * traj.v[:, 1]
    tau[:, 3] += coulomb * night * np.tanh(traj.v[:, 3] / 0.02)
    return fast_joint_state_bag(path, model, traj, xml=xml, tau=tau,
                                start_ns=BagMaker.T0 + night * 86400 * 10 ** 9)
