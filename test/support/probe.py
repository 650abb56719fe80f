# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""An rclpy probe of its own context that watches the graph and pokes invdyn_node."""
from pathlib import Path
import time

from invdyn_ros.bag.bagio import BagReader


class Probe:
    """An rclpy node of its own context that watches the graph and pokes invdyn_node."""

    def __init__(self) -> None:
        """Start the probe node (on the environment's domain)."""
        import rclpy
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('invdyn_probe', context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def __enter__(self) -> 'Probe':
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Shut the probe down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)

    def wait_for_answer(self, joint_state: bytes, timeout: float) -> bool:
        """Send `joint_state` (CDR) until /feedforward_torques answers; True if it did."""
        from sensor_msgs.msg import JointState
        answers = []
        sub = self.node.create_subscription(JointState, '/feedforward_torques', answers.append,
                                            10)
        pub = self.node.create_publisher(JointState, '/joint_states', 10)
        deadline = time.monotonic() + timeout
        try:
            while not answers and time.monotonic() < deadline:
                pub.publish(joint_state)
                self.executor.spin_once(timeout_sec=0.1)
            return bool(answers)
        finally:
            self.node.destroy_subscription(sub)
            self.node.destroy_publisher(pub)

    def wait_for_subscribers(self, counts: dict, timeout: float) -> bool:
        """Wait until each topic has at least counts[topic] subscribers; True if so."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(self.node.count_subscribers(t) >= n for t, n in counts.items()):
                return True
            time.sleep(0.05)
        return False


def first_joint_state(bag: Path) -> bytes:
    """Return the first /joint_states message of `bag` as CDR bytes."""
    with BagReader(bag) as reader:
        raw = next(raw for _, _, raw in reader.messages(['/joint_states']))
        return reader.cdr(raw, '/joint_states')
