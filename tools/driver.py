# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The rclpy driver of tools/make_bags.py: publishes the inputs of invdyn_node and the reference.

Each sample goes out as: tip wrench (when it changed) and desired accelerations right after the
previous joint state, then, a period later, the joint state and the reference torques; all four
carry the same header stamp, so that a subscriber holding the latest wrench and acceleration
(invdyn_node) uses the ones meant for that state.
"""
import time
from typing import Callable, Optional, Sequence

from invdyn_ros.bag.bagio import joint_state_cdr, joint_trajectory_cdr
import numpy as np
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from geometry_msgs.msg import WrenchStamped  # noqa: I100
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

WRENCH_PERIOD = 5
"""Joint states per tip wrench message (100 Hz at 500 Hz)."""


class Driver:
    """A context manager owning an rclpy context and the publishers."""

    def __init__(self, domain_id: int, xml: str, joint_names: Sequence[str],
                 with_wrench: bool = True) -> None:
        """Create the node on `domain_id` and publish the robot description (latched)."""
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('invdyn_bag_driver', context=self.context)
        self.names = list(joint_names)
        reliable = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_desc = self.node.create_publisher(String, '/robot_description', latched)
        self.pub_js = self.node.create_publisher(JointState, '/joint_states', reliable)
        self.pub_acc = self.node.create_publisher(JointTrajectory, '/desired_accelerations',
                                                  reliable)
        self.pub_wrench = (self.node.create_publisher(WrenchStamped, '/tip_wrench', reliable)
                           if with_wrench else None)
        self.pub_ref = self.node.create_publisher(JointState, '/reference_torques', reliable)
        self.pub_desc.publish(String(data=xml))
        self.answers = 0
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def __enter__(self) -> 'Driver':
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Let the last messages be acknowledged, then shut the context down."""
        for pub in (self.pub_js, self.pub_acc, self.pub_wrench, self.pub_ref):
            if pub is not None:
                pub.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def _publish_state(self, stamp: int, q, v, a) -> None:
        self.pub_acc.publish(joint_trajectory_cdr(stamp, self.names, a))
        self.pub_js.publish(joint_state_cdr(stamp, self.names, q, v))

    def warm_up(self, excitation: Callable, timeout: float) -> None:
        """Hold the start state at 50 Hz until invdyn_node answers (its model is built)."""
        def count(_msg) -> None:
            self.answers += 1
        sub = self.node.create_subscription(JointState, '/feedforward_torques', count, 50)
        q, v, a = excitation(0.0)
        deadline = time.monotonic() + timeout
        while self.answers < 5:
            if time.monotonic() > deadline:
                raise RuntimeError(f'invdyn_node did not answer within {timeout:g} s')
            self._publish_state(time.time_ns(), q, v, a)
            self.executor.spin_once(timeout_sec=0.02)
        self.node.destroy_subscription(sub)

    def wait_for_recorder(self, timeout: float) -> None:
        """Wait until a recorder subscribes to every topic (the node to its inputs too)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if (self.pub_js.get_subscription_count() >= 2
                    and self.pub_ref.get_subscription_count() >= 1
                    and self.node.count_subscribers('/feedforward_torques') >= 1
                    and self.pub_desc.get_subscription_count() >= 2):
                time.sleep(0.5)
                return
            time.sleep(0.05)
        raise RuntimeError('invdyn_record did not subscribe in time')

    def stream(self, excitation: Callable, rate: float, duration: float, reference,
               wrench: Optional[Callable], wrench_frame: str = '', seed: int = 0) -> int:
        """
        Publish the excitation at `rate` [Hz] for `duration` [s]; return the states sent.

        Sample k has the stamp t0 + k/rate + jitter (uniform, +-15 % of the period: a sensor's
        uneven time stamps), and the motion is evaluated at that stamp. invdyn_node holds the
        latest acceleration and wrench it received, so those of sample k go out right after the
        joint state of sample k - 1, a whole period before their own. `wrench`(t) gives the tip
        wrench (m, f) in `wrench_frame`, sent with every WRENCH_PERIOD-th sample and held in
        between (by the node as by the reference).
        """
        period = 1.0 / rate
        count = int(duration * rate)
        jitter = 0.3 * period * (np.random.default_rng(seed).random(count) - 0.5)
        stamp0 = time.time_ns() + 50_000_000
        start_wall = time.monotonic() + 0.05
        held = None

        def prepare(k: int):
            nonlocal held
            t = k * period + jitter[k]
            stamp = stamp0 + int(round(t * 1e9))
            q, v, a = excitation(t)
            if wrench is not None and k % WRENCH_PERIOD == 0:
                held = wrench(t)
                self.pub_wrench.publish(_wrench_msg(stamp, held, wrench_frame))
            self.pub_acc.publish(joint_trajectory_cdr(stamp, self.names, a))
            return t, stamp, q, v, reference(q, v, a, held)

        sample = prepare(0)
        for k in range(count):
            t, stamp, q, v, tau = sample
            self._sleep_until(start_wall + t)
            self.pub_js.publish(joint_state_cdr(stamp, self.names, q, v))
            self.pub_ref.publish(joint_state_cdr(stamp, self.names, q, v, tau))
            if k + 1 < count:
                sample = prepare(k + 1)
        return count

    @staticmethod
    def _sleep_until(wall: float) -> None:
        delay = wall - time.monotonic()
        if delay > 0:
            time.sleep(delay)


def _wrench_msg(stamp: int, w: np.ndarray, frame: str) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    msg.header.frame_id = frame
    (msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z,
     msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z) = (float(x) for x in w)
    return msg
