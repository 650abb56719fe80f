# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node on a hostile graph: another participant attacks every input while a robot streams.

The node runs as its own process (the console script), following the robot_description topic, on
which the robot participant publishes arm7; it then streams good joint states at 1 kHz. An attacker
participant, at the same time: publishes garbage on every input topic (random bytes, NaN states,
ragged arrays, wrenches in unknown frames, accelerations for no joint), publishes another robot's
description and a broken one on robot_description, and sets parameters back to back —
model_parameters_file to /dev/zero, a FIFO, a 100 MB file, a file of /etc/shadow's shape, /proc and
links to them, robot_description to a robot with other joints, the read-only effort_limits and
description_updates. Every attack must be refused, nothing quoted, no bad state answered, the model
unchanged; the good states ≥ 99.9 % answered (98 % on the Python fallback path), the node's RSS
within 10 MB, exit 0 on SIGINT. The figures are printed (pytest -s).
"""
import os
import struct
import threading
import time

from geometry_msgs.msg import WrenchStamped
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import joint_state_cdr
from node_harness import ARM, NAMES, Q
import numpy as np
from pin_oracle import urdf_text
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from test_node_hostile_files import hostile_files, rss_kb, SECRET
from test_node_process import params_file, Peer, start, stop
from trajectory_msgs.msg import JointTrajectory

RATE = 1000.0
SECONDS = 8.0
GARBAGE_PERIOD = 0.01
"""Seconds between the attacker's rounds of eight bad messages (up to 800 a second)."""
BAD_SEC = 900_000
"""Header seconds of every bad joint state: no answer may carry them."""


class Robot:
    """
    Stream good joint states at RATE (stamps from 1000 s on) from a thread; record the answers.

    The answers are taken raw into a deep queue and only their stamps kept, so that a busy
    test process loses none of them: what is measured is the node.
    """

    def __init__(self, peer: Peer) -> None:
        self.peer, self.sent, self.stop = peer, [], threading.Event()
        self.answered: set = set()
        # A writer that keeps a second of states: after a stall of this busy test process the
        # schedule catches up in a burst, and a shallow writer would drop what the node has not
        # acknowledged yet (the probe's loss, not the node's).
        self.pub = peer.node.create_publisher(JointState, 'joint_states', QoSProfile(
            depth=int(RATE), reliability=ReliabilityPolicy.RELIABLE))
        peer.node.create_subscription(
            JointState, 'feedforward_torques', self._on_answer,
            QoSProfile(depth=100_000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
        deadline = time.monotonic() + 20.0
        while self.pub.get_subscription_count() == 0 or len(
                peer.node.get_publishers_info_by_topic(
                    f'{peer.node.get_namespace()}/feedforward_torques')) == 0:
            assert time.monotonic() < deadline, 'the node and the robot did not match'
            time.sleep(0.05)
        time.sleep(1.0)   # the deep reader matched the node's publisher too
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_answer(self, raw: bytes) -> None:
        self.answered.add(struct.unpack_from('<iI', raw, 4))

    def _run(self) -> None:
        period, k, start = 1.0 / RATE, 0, time.monotonic()
        while not self.stop.is_set():
            k += 1
            stamp = 1000 * 1_000_000_000 + k * 1_000_000
            self.sent.append(divmod(stamp, 1_000_000_000))
            self.pub.publish(joint_state_cdr(stamp, NAMES, Q))
            self.stop.wait(max(0.0, start + k * period - time.monotonic()))


class Attacker:
    """A participant of its own that publishes garbage and sets parameters back to back."""

    def __init__(self, namespace: str, files: dict) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('attacker', context=self.context, namespace=namespace)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pubs = {'js': self.node.create_publisher(JointState, 'joint_states', qos),
                     'acc': self.node.create_publisher(JointTrajectory, 'desired_accelerations',
                                                       qos),
                     'wrench': self.node.create_publisher(WrenchStamped, 'tip_wrench', qos),
                     'desc': self.node.create_publisher(String, 'robot_description', latched)}
        self.client = self.node.create_client(SetParameters,
                                              f'{namespace}/inverse_dynamics/set_parameters')
        self.files, self.stop = files, threading.Event()
        self.published, self.sets = 0, []
        self.rng = np.random.default_rng(7)
        self.threads = [threading.Thread(target=self._garbage, daemon=True),
                        threading.Thread(target=self._parameters, daemon=True)]
        for t in self.threads:
            t.start()

    def _bad_states(self, k: int) -> list:
        stamp = BAD_SEC * 1_000_000_000 + k
        nan = list(Q)
        nan[3] = float('nan')
        ragged = JointState(name=NAMES, position=Q[:4])
        ragged.header.stamp.sec, ragged.header.stamp.nanosec = BAD_SEC, k
        twice = JointState(name=NAMES[:6] + NAMES[:1], position=Q)
        twice.header.stamp.sec, twice.header.stamp.nanosec = BAD_SEC, k
        noise = bytes(self.rng.integers(0, 256, int(self.rng.integers(0, 400)), np.uint8))
        return [joint_state_cdr(stamp, NAMES, nan), ragged, twice,
                b'\x00\x01\x00\x00' + noise]

    def _garbage(self) -> None:
        k = 0
        while not self.stop.is_set():
            k += 1
            for msg in self._bad_states(k):
                self.pubs['js'].publish(msg)
            acc = JointTrajectory(joint_names=['no_such_joint'])
            self.pubs['acc'].publish(acc)
            self.pubs['acc'].publish(bytes(self.rng.integers(0, 256, 64, np.uint8)))
            wrench = WrenchStamped()
            wrench.header.frame_id = 'no_such_link'
            wrench.wrench.force.x = float('nan')
            self.pubs['wrench'].publish(wrench)
            if k % 50 == 0:
                self.pubs['desc'].publish(String(data=urdf_text('ur6')))
                self.pubs['desc'].publish(String(data='<robot name="x"><link name="a">'))
            self.published += 8
            self.stop.wait(GARBAGE_PERIOD)

    def _set(self, name: str, kind: int, value) -> SetParameters.Response:
        field = {ParameterType.PARAMETER_STRING: 'string_value'}[kind]
        request = SetParameters.Request(parameters=[ParameterMsg(
            name=name, value=ParameterValue(type=kind, **{field: value}))])
        future = self.client.call_async(request)
        # Right after discovery a reply can go nowhere (the server's reply writer had not
        # matched this client yet): such a call is given up and the next one made.
        deadline = time.monotonic() + 2.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.001)
        return future.result() if future.done() else None

    def _parameters(self) -> None:
        if not self.client.wait_for_service(timeout_sec=20.0):
            return
        ur = urdf_text('ur6')
        attempts = [('model_parameters_file', str(p)) for p in self.files.values()] + [
            ('robot_description', ur), ('effort_limits', 'off'),
            ('description_updates', 'any')]
        while not self.stop.is_set():
            for name, value in attempts:
                started = time.monotonic()
                response = self._set(name, ParameterType.PARAMETER_STRING, value)
                self.sets.append((name, value, response, time.monotonic() - started))

    def spin_and_close(self) -> None:
        """Stop the attacks and destroy the participant."""
        self.stop.set()
        for t in self.threads:
            t.join(timeout=25.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def spin(node, stop: threading.Event) -> None:
    """Serve the attacker's client futures (an executor of its own)."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()


def test_a_hostile_participant_changes_nothing(ros_context, hot_path, tmp_path):
    ns = f'/hostile_graph{os.getpid()}'
    proc = start(ns, params_file(tmp_path / 'p.yaml', tip_link='tool0'))
    peer = Peer(ros_context, ns)
    attacker = None
    try:
        peer.describe(proc, ARM)   # the node follows the topic: the attacker's reach it too
        peer.first_answer(proc)
        time.sleep(2.0)   # start-up over: the memory baseline is the running node's
        before = rss_kb(proc.pid)
        attacker = Attacker(ns, hostile_files(tmp_path))
        spinning = threading.Event()
        spinner = threading.Thread(target=spin, args=(attacker.node, spinning), daemon=True)
        spinner.start()
        deadline = time.monotonic() + 30.0   # the attack is on once its sets reach the node
        while not any(r is not None for _, _, r, _ in list(attacker.sets)):
            assert time.monotonic() < deadline, 'the attacker never reached the node'
            time.sleep(0.05)
        robot = Robot(peer)
        time.sleep(SECONDS)
        robot.stop.set()
        robot.thread.join(timeout=5.0)
        attacker.stop.set()
        time.sleep(1.5)   # the last answers arrive
        peak = rss_kb(proc.pid)
        spinning.set()
        spinner.join(timeout=5.0)
        got = set(robot.answered)
        answered = len(got & set(robot.sent)) / max(1, len(robot.sent))
        bad_answered = sum(1 for sec, _ in got if sec == BAD_SEC)
        refused = [s for s in attacker.sets if s[2] is not None]
        accepted = [f'{n}={v[:40]!r}' for n, v, r, _ in refused if r.results[0].successful]
        quoted = [r.results[0].reason for _, _, r, _ in refused
                  if any(x in r.results[0].reason for x in ('s3cr3t', 'backup:', '20228'))]
        slowest = max((t for *_, t in refused), default=0.0)
        print(f'hostile graph: {answered:.3%} of {len(robot.sent)} good joint states answered '
              f'at {RATE:g} Hz; {bad_answered} of {attacker.published} bad messages answered; '
              f'{len(refused)} parameter sets, {len(accepted)} accepted, slowest '
              f'{slowest * 1e3:.0f} ms; RSS {before / 1024:.1f} -> {peak / 1024:.1f} MB')
        crashed = [r.results[0].reason for _, _, r, _ in refused
                   if 'while checking the parameters' in r.results[0].reason]
        assert not accepted, f'accepted: {accepted}'
        assert not crashed, f'a set failed on an exception: {crashed[:1]}'
        assert not quoted, f'a refusal quotes a file: {quoted[:1]}'
        assert len(refused) >= 3 * len(attacker.files), 'too few parameter sets got an answer'
        assert bad_answered == 0
        # The Python hot path (INVDYN_HOT_PATH=python, the fallback) spends ~0.4 ms of CPU per
        # state and refuses the garbage on the same thread: its bar is lower.
        floor = 0.999 if hot_path == 'native' else 0.98
        assert answered >= floor, f'only {answered:.3%} of the good states answered'
        assert peak - before <= 10 * 1024, f'RSS grew {(peak - before) / 1024:.1f} MB'
        # The model is arm7's still (tip tool0, no file): the answer to Q is its gravity.
        peer.answers.clear()
        peer.got.clear()
        answer = peer.first_answer(proc)
        model = RobotModel.from_urdf_string(ARM, tip_link='tool0')
        np.testing.assert_allclose(answer.effort, model.gravity_torques(Q), atol=1e-9)
    finally:
        if attacker is not None:
            attacker.spin_and_close()
        peer.close()
        rc, _, err = stop(proc, 2)
    assert rc == 0, err
    assert SECRET.split(':')[1] not in err and 'backup:' not in err, 'the log quotes a file'
