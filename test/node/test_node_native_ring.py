# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled joint-state path's ring, lifecycle and cross-topic order (node/native_*.py).

A full ring: once Python falls behind by ``native_path.RING`` taken messages, the compiled
callback leaves the next ones in rcl's queue (``R_BLOCKED``). When Python has caught up, nothing
takes them until another joint state arrives: after a burst, the last states of it wait for the
next one, however long that is (1024 of 1044 handled, the other 20 only once a 1045th
state came). Every joint state must be answered: the hot thread re-runs the callback when it
frees a slot of a full ring.

Arrival order across topics: a joint state is answered on the DDS thread as it arrives, while a
desired acceleration (or tip wrench, gravity, trajectory) that arrived before it waited for the
executor, where the Python path on the EventsExecutor applies them in arrival order (the bag
replays, test/bag/test_bundled_bags.py and test_trajectory_bag.py, were mispaired). The other
inputs now go through the same ring as the joint states.
"""
import time

from node_harness import ARM, BUILD_TIMEOUT, Harness, NAMES, overrides, Q, TIMEOUT, trajectory
import numpy as np
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


def _handled(h: Harness) -> int:
    """Return the joint states the node handled: by the Python path and answered natively."""
    native = h.node.native
    return h.node.activity.counts['joint_states'] + (native.counts()[0] if native else 0)


def test_states_left_in_rcl_when_the_ring_was_full_are_answered(ros_context, native_only):
    """A burst longer than the ring, Python held back meanwhile: every state is handled."""
    from invdyn_ros.node import native_path
    h = Harness(ros_context, overrides(robot_description=ARM, tip_link='tool0'))
    try:
        native = h.node.native
        h.torques(NAMES, Q)                       # the Python path answers, the context is on
        extra = 20                                # fewer than rcl's queue (STREAM_DEPTH) keeps
        # A writer that keeps the whole burst: a shallow one drops unacknowledged samples when
        # the burst outruns delivery, and the ring would never fill.
        deep = h.peer.create_publisher(JointState, 'joint_states', QoSProfile(
            depth=2 * native_path.RING, reliability=ReliabilityPolicy.RELIABLE))
        h.wait(lambda: deep.get_subscription_count() > 0, 'the deep writer matched')
        before = _handled(h)
        k = native._k
        taken = int(native._table[k.C_TAKEN])
        with h.node.hot_lock:                     # Python busy: what it must answer waits
            for i in range(native_path.RING + extra):
                # With velocities: another layout, so each goes to the ring, in order.
                msg = JointState(name=NAMES, position=Q, velocity=[0.1] * len(NAMES))
                msg.header.stamp.sec, msg.header.stamp.nanosec = h.next_stamp()
                deep.publish(msg)
                if i % 50 == 49:
                    # In step with the callback: one starved by the other threads for longer
                    # than rcl's queue lasts (STREAM_DEPTH messages) would see the oldest
                    # dropped by DDS (KEEP_LAST), and the ring would never fill.
                    sent = min(i + 1, native_path.RING)
                    h.wait(lambda: int(native._table[k.C_TAKEN]) - taken >= sent,
                           'the callback to take the states sent', timeout=BUILD_TIMEOUT)
            # A loaded machine delivers the burst slowly (seen: over 5 s in a CI run).
            h.wait(lambda: int(native._table[k.R_BLOCKED]) == 1, 'the ring to fill',
                   timeout=BUILD_TIMEOUT)
        h.wait(lambda: _handled(h) - before >= native_path.RING, 'the ring drained',
               timeout=30.0)
        # No further joint state: the ones left in rcl's queue must still be taken.
        h.wait(lambda: _handled(h) - before == native_path.RING + extra,
               f'the {extra} states left in rcl while the ring was full to be handled '
               f'(handled {_handled(h) - before} of {native_path.RING + extra})',
               timeout=TIMEOUT)
    finally:
        h.close()


def test_deactivating_a_managed_node_keeps_its_joint_state_count(ros_context, native_only):
    """The joint_states count a diagnostics status reports never goes down at deactivate."""
    from lifecycle_msgs.msg import Transition
    from test_node_lifecycle import start
    h = start(ros_context, robot_description=ARM, tip_link='tool0')
    try:
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        for _ in range(20):                        # the first by Python, the rest natively
            h.torques(NAMES, Q)
        h.wait(lambda: h.node.native.counts()[1] > 0, 'a state answered natively')
        name = h.node.get_fully_qualified_name()
        activity = h.node.activity
        activity.status(name, h.node.config, time.monotonic())
        handled = activity._prev[1]['joint_states']
        assert handled >= 20
        assert h.transition(Transition.TRANSITION_DEACTIVATE)
        activity.status(name, h.node.config, time.monotonic())
        assert activity._prev[1]['joint_states'] >= handled, 'the rate since went negative'
    finally:
        h.close()


def test_an_acceleration_sent_before_a_state_is_applied_to_it(ros_context, model, native_only):
    """Inputs are applied in arrival order across topics (as the EventsExecutor runs them)."""
    h = Harness(ros_context, overrides(robot_description=ARM, tip_link='tool0'))
    try:
        h.torques(NAMES, Q)                               # the context is on
        wrong = []
        for k in range(20):
            acc = [0.5 + 0.1 * k] * len(NAMES)
            h.pub_acc.publish(trajectory(NAMES, acc))    # first the acceleration ...
            stamp = h.send_state(NAMES, Q)               # ... then the state it is for
            h.wait(lambda: stamp in h.answers, f'the answer to {stamp}')
            tau = np.array(h.answers[stamp].effort)
            if not np.allclose(tau, model.inverse_dynamics(Q, [0.0] * 7, acc), atol=1e-9):
                wrong.append(k)
        assert wrong == [], f'answered without the acceleration sent before: {wrong}'
    finally:
        h.close()
