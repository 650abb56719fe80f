# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Test harness for invdyn_node (a helper module: pytest does not collect it).

:class:`Harness` runs an InverseDynamicsNode in-process on its own rclpy Context (spun in a
thread by the executor :data:`EXECUTOR` names, as invdyn_node would) next to a peer node that
talks to it over real DDS: it publishes joint states, desired accelerations, wrenches and robot
descriptions, collects the answers by header stamp and sets parameters through the node's
parameter services. test/node/conftest.py runs every node test once per executor kind.
"""
import itertools
import os
import threading
import time
from typing import Dict, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from invdyn_ros.node import executor as executors
from invdyn_ros.node.node import InverseDynamicsNode
import numpy as np
from pin_oracle import urdf_text
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

TIMEOUT = 5.0
"""Seconds to wait for anything that should happen (discovery, an answer)."""
BUILD_TIMEOUT = 30.0
"""Seconds to wait for what needs a model build: the URDF is parsed in a child process, at a
lower priority once the node runs, which a busy machine can slow down to several seconds."""

ARM = urdf_text('arm7')
"""The bundled 7-DoF arm's URDF, which most node tests run."""
NAMES = [f'joint{i}' for i in range(1, 8)]
"""Its joints, in model order."""
Q = [0.1, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7]
"""A pose of it [rad]."""

EXECUTOR: Optional[str] = None
"""The executor kind harnesses spin their node with (None: what invdyn_node would choose)."""

Stamp = Tuple[int, int]
_harnesses = itertools.count()


def unique_namespace() -> str:
    """Return a namespace no other harness of any test run on this machine uses."""
    return f'/harness{os.getpid()}_{next(_harnesses)}'


def overrides(**values) -> List[Parameter]:
    """Return parameter overrides; ``payload_mass`` style keys stand for ``payload.mass``."""
    return [Parameter(k.replace('payload_', 'payload.'), value=v) for k, v in values.items()]


def trajectory(names: Sequence[str], acc: Sequence[float]) -> JointTrajectory:
    """Return a JointTrajectory whose first point carries accelerations ``acc`` for ``names``."""
    return JointTrajectory(joint_names=list(names), points=[
        JointTrajectoryPoint(accelerations=[float(x) for x in acc])])


def wrench_msg(w: Sequence[float], frame: str = '') -> WrenchStamped:
    """Return a WrenchStamped for the wrench w = (m, f) in ``frame``."""
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = map(float, w[:3])
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = map(float, w[3:])
    return msg


class Harness:
    """An InverseDynamicsNode under test and a peer node wired to all its topics."""

    def __init__(self, context, node_overrides: List[Parameter],
                 command_topic: Optional[str] = None, namespace: Optional[str] = None,
                 node_class=InverseDynamicsNode) -> None:
        self.context = context
        # A namespace of its own: harnesses (of any run on the domain) never hear each other.
        self.namespace = namespace or unique_namespace()
        self.node = node_class(context=context, parameter_overrides=node_overrides,
                               namespace=self.namespace)
        self.peer = rclpy.create_node('invdyn_test_peer', context=context,
                                      namespace=self.namespace)
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_js = self.peer.create_publisher(JointState, 'joint_states', qos)
        self.pub_acc = self.peer.create_publisher(JointTrajectory, 'desired_accelerations', qos)
        self.pub_wrench = self.peer.create_publisher(WrenchStamped, 'tip_wrench', qos)
        self.pub_desc = self.peer.create_publisher(String, 'robot_description', latched)
        self.cond = threading.Condition()
        self.answers: Dict[Stamp, JointState] = {}
        self.commands: List[np.ndarray] = []
        self.diagnostics: List[DiagnosticArray] = []
        self.peer.create_subscription(JointState, 'feedforward_torques', self._on_answer, qos)
        self.peer.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        if command_topic:
            self.peer.create_subscription(Float64MultiArray, command_topic, self._on_cmd, qos)
        self.params = AsyncParameterClient(self.peer, 'inverse_dynamics')
        self._stamp = 1000
        self.node_exec = executors.make(self.node, EXECUTOR, context=context)
        self.peer_exec = SingleThreadedExecutor(context=context)
        self.peer_exec.add_node(self.peer)
        self._threads = [threading.Thread(target=ex.spin, daemon=True)
                         for ex in (self.node_exec, self.peer_exec)]
        for t in self._threads:
            t.start()
        try:
            if node_class is not InverseDynamicsNode:
                return  # a managed node: its test drives it to where it subscribes
            self.wait(lambda: all(p.get_subscription_count() > 0
                                  for p in (self.pub_js, self.pub_acc, self.pub_wrench)),
                      'the node subscribing to its inputs')
            self.wait(lambda: self.node._pub.get_subscription_count() > 0,
                      'the peer subscribing to feedforward_torques')
        except BaseException:
            self.close()  # no node or spinning thread may outlive a failed set-up
            raise

    def close(self) -> None:
        """Stop both executors and destroy both nodes."""
        self.node_exec.shutdown()
        self.peer_exec.shutdown()
        for t in self._threads:
            t.join(timeout=TIMEOUT)
        self.node.destroy_node()
        self.peer.destroy_node()

    # ------------------------------------------------------------------ receiving
    def _on_answer(self, msg: JointState) -> None:
        with self.cond:
            self.answers[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = msg
            self.cond.notify_all()

    def _on_cmd(self, msg: Float64MultiArray) -> None:
        with self.cond:
            self.commands.append(np.array(msg.data))
            self.cond.notify_all()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self.cond:
            self.diagnostics.append(msg)
            self.cond.notify_all()

    def wait(self, predicate, what: str, timeout: float = TIMEOUT) -> None:
        """Wait until ``predicate()`` holds; fail naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while not predicate():
                left = deadline - time.monotonic()
                assert left > 0, f'timed out waiting for {what}'
                self.cond.wait(min(left, 0.02))

    # ------------------------------------------------------------------ sending
    def next_stamp(self) -> Stamp:
        """Return a stamp no earlier message used."""
        self._stamp += 1
        return self._stamp, 0

    def send_state(self, names: Sequence[str], q: Sequence[float],
                   v: Sequence[float] = ()) -> Stamp:
        """Publish a JointState and return its stamp."""
        stamp = self.next_stamp()
        msg = JointState(name=list(names), position=[float(x) for x in q],
                         velocity=[float(x) for x in v])
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
        self.pub_js.publish(msg)
        return stamp

    def torques(self, names: Sequence[str], q: Sequence[float],
                v: Sequence[float] = ()) -> np.ndarray:
        """Publish a JointState and return the effort of the answer carrying its stamp."""
        stamp = self.send_state(names, q, v)
        self.wait(lambda: stamp in self.answers, f'the answer to stamp {stamp}')
        return np.array(self.answers[stamp].effort)

    def refused(self, publish, key: str, names: Sequence[str], q: Sequence[float]) -> None:
        """
        Check that ``publish()`` is refused and counted under ``key``, the node staying alive.

        ``publish`` returns the stamp of a JointState it sent, or None; a good state follows
        and is answered, and (topics being ordered) no answer carries the bad stamp.
        """
        before = self.node.activity.rejected.get(key, 0)
        bad = publish()
        self.wait(lambda: self.node.activity.rejected.get(key, 0) > before,
                  f'a refusal counted as {key}')
        good = self.send_state(names, q)
        self.wait(lambda: good in self.answers, 'the answer to the good state after a bad one')
        assert bad is None or bad not in self.answers, f'{key}: the bad input was answered'

    def set_params(self, **values) -> List:
        """Set parameters through the node's parameter service; return the results."""
        assert self.params.wait_for_services(timeout_sec=TIMEOUT), 'no parameter services'
        future = self.params.set_parameters(overrides(**values))
        self.wait(future.done, 'the set_parameters answer', BUILD_TIMEOUT)
        return list(future.result().results)

    def publish_description(self, xml: str) -> None:
        """Publish a robot description on the latched topic."""
        self.pub_desc.publish(String(data=xml))
