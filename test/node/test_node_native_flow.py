# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's compiled joint-state path over real DDS: order, reloads, diagnostics, lifecycle.

Answers are kept by the harness in arrival order (a dict by stamp), and stamps grow with each
state sent: arrival order is stamp order exactly when the keys come sorted. Which path answered
is read from ``node.native.counts()`` (test/support/native_support.py).
"""
import threading
import time

from invdyn_ros import RobotModel
from invdyn_ros.node import native_path
from lifecycle_msgs.msg import Transition
from native_support import compiled, first_then_compiled, settle
from node_harness import ARM, Harness, NAMES, overrides, Q, trajectory
import numpy as np
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from test_node_lifecycle import Managed
from test_node_reload import HEAVY_HAND
from test_node_torques import _statuses

V = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6]
NAN_Q = Q[:3] + [float('nan')] + Q[4:]


def core(xml: str) -> np.ndarray:
    """Return the core's τ for ``xml`` at (Q, V), no accelerations or wrench."""
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    return model.inverse_dynamics(np.array(Q), np.array(V), np.zeros(7))


def paced(h: Harness, names, period: float = 0.001):
    """Send the state (Q, V) of ``names`` after ``period`` seconds; return its stamp."""
    time.sleep(period)
    return h.send_state(names, Q, V)


def test_answers_in_stamp_order_across_the_paths(arm, native_only):
    """
    Refused and odd states between compiled ones, and a layout new to the node, in order.

    While the test holds the hot lock (Python busy), the compiled path answers states of its
    layout until a NaN one and one of another layout go to Python's ring; every state after
    those must queue behind them, not overtake. Then states of a new layout at 1 kHz: Python
    answers the first while the next ones arrive, the compiled path the later ones.
    """
    arm.torques(NAMES, Q, V)
    settle(arm)
    before, start = compiled(arm), len(arm.answers)
    with arm.node.hot_lock:
        good = [arm.send_state(NAMES, Q, V) for _ in range(3)]
        arm.wait(lambda: compiled(arm) == before + 3, 'compiled answers while Python is busy')
        bad = arm.send_state(NAMES, NAN_Q, V)
        good += [arm.send_state(NAMES, Q, V) for _ in range(3)]
        good.append(arm.send_state(NAMES[::-1], Q[::-1], V[::-1]))   # odd: another layout
        good += [arm.send_state(NAMES, Q, V) for _ in range(3)]
        time.sleep(0.1)
    new = NAMES[1:] + NAMES[:1]
    good += [paced(arm, new) for _ in range(12)]
    arm.wait(lambda: all(s in arm.answers for s in good), 'every good state answered')
    settle(arm)
    assert list(arm.answers)[start:] == good, 'answers out of stamp order'
    assert bad not in arm.answers
    assert compiled(arm) > before + 3, 'the compiled path answered none of the new layout'


def state(stamp, q) -> JointState:
    """Return the JointState (NAMES, q, V) with ``stamp``."""
    msg = JointState(name=NAMES, position=[float(x) for x in q], velocity=V)
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    return msg


def test_a_full_ring_leaves_nothing_behind(arm, native_only):
    """
    More states than the ring holds wait while Python is held up; all are answered after.

    The test holds the hot lock (as a slow Python callback would): a NaN state goes to the ring
    first, so every state after it queues behind it until the ring is full and the rest stay
    in rcl's queue (STREAM_DEPTH of them kept). Once Python catches up they must be taken,
    without waiting for another message to arrive, and answered by the callback: Python has
    only the NaN state to handle, not the answerable ones queued behind it.
    """
    arm.torques(NAMES, Q, V)
    settle(arm)
    extra = 20
    counts = arm.node.activity.counts

    def answered():
        return counts['feedforward_torques'] + compiled(arm)
    before, before_python = answered(), counts['feedforward_torques']
    # A writer that keeps what it sent until the node has it (the harness's keeps 50).
    pub = arm.peer.create_publisher(JointState, 'joint_states', QoSProfile(
        depth=2 * native_path.RING, reliability=ReliabilityPolicy.RELIABLE))
    arm.wait(lambda: pub.get_subscription_count() > 0, 'the node hearing the new writer')
    good = []
    with arm.node.hot_lock:
        pub.publish(state(arm.next_stamp(), NAN_Q))
        for i in range(native_path.RING + extra):
            good.append(arm.next_stamp())
            pub.publish(state(good[-1], Q))
            if i % 50 == 0:
                time.sleep(0.002)
        time.sleep(0.5)   # delivered meanwhile, into the ring and then rcl's queue
    # Python's answers leave in a burst that the peer's history (50) cannot all keep: the
    # node's own count says what it published, the last answer that nothing stayed behind.
    arm.wait(lambda: answered() >= before + len(good), 'every state answered', 20.0)
    assert answered() == before + len(good)
    assert counts['feedforward_torques'] == before_python, 'answerable states left to Python'
    arm.peer.destroy_publisher(pub)
    arm.wait(lambda: good[-1] in arm.answers, 'the answer to the last state')


def test_reload_under_1khz_traffic(module_context, hot_path):
    """Every state answered by the old model or the new one, exactly; then compiled again."""
    h = Harness(module_context, overrides(robot_description=ARM, tip_link='tool0'))
    old, new = core(ARM), core(HEAVY_HAND)
    assert not np.allclose(old, new)
    stamps, stop = [], threading.Event()
    # The peer's Python thread pauses (GIL, a reload's install) longer than the harness's
    # history of 50 answers lasts at 1 kHz: this reader keeps them all.
    got = {}

    def on_answer(msg: JointState) -> None:
        with h.cond:
            got[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = np.array(msg.effort)

    def stream():
        period, t = 0.001, time.monotonic()
        while not stop.is_set():
            stamps.append(h.send_state(NAMES, Q, V))
            t += period
            time.sleep(max(0.0, t - time.monotonic()))
    try:
        deep = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        h.peer.create_subscription(JointState, 'feedforward_torques', on_answer, deep)
        h.wait(lambda: h.node._pub.get_subscription_count() > 1, 'the deep reader matched')
        h.torques(NAMES, Q, V)
        before = compiled(h) if hot_path == 'native' else 0
        sender = threading.Thread(target=stream)
        sender.start()
        try:
            for xml in (HEAVY_HAND, ARM, HEAVY_HAND):
                (result,) = h.set_params(robot_description=xml)
                assert result.successful, result.reason
                time.sleep(0.2)   # traffic on each model
        finally:
            stop.set()
            sender.join()
        h.wait(lambda: all(s in got for s in stamps), 'answers to every state', 20.0)
        kinds = []
        for s in stamps:
            tau = got[s]
            is_old, is_new = np.array_equal(tau, old), np.array_equal(tau, new)
            assert is_old or is_new, f'{s}: neither model: {tau - old}, {tau - new}'
            kinds.append('old' if is_old else 'new')
        # (old first unless the model cache had the new one before the first state went out)
        assert 'old' in kinds and kinds[-1] == 'new', 'not each model answered'
        if hot_path == 'native':
            assert compiled(h) > before, 'no compiled answer under the traffic'
            first_then_compiled(h, lambda: np.testing.assert_array_equal(
                h.torques(NAMES, Q, V), new), 5, first=False)
    finally:
        h.close()


def _rate_sums(statuses, topics):
    """Return Σ rate·Δt per topic over consecutive statuses (the messages between them)."""
    sums = dict.fromkeys(topics, 0.0)
    for (t0, *_), (t1, _, _, vals) in zip(statuses, statuses[1:]):
        for topic in topics:
            sums[topic] += float(vals[f'{topic} rate [Hz]']) * (t1 - t0)
    return sums


TOPICS = ('joint_states', 'feedforward_torques')


def test_diagnostics_count_compiled_answers(module_context, native_only):
    h = Harness(module_context, overrides(robot_description=ARM, tip_link='tool0'))
    name = f'{h.namespace}/inverse_dynamics: feed-forward torques'
    n = 40
    try:
        h.wait(lambda: _statuses(h, name), 'a first status', timeout=4.0)
        first = len(_statuses(h, name))
        for _ in range(n):
            h.torques(NAMES, Q, V)
        sent = time.monotonic()
        assert compiled(h) >= n - 3, 'the compiled path answered too few to test'
        h.wait(lambda: len(_statuses(h, name)) >= first + 2, 'two more statuses', 4.0)
        seen = time.monotonic()
    finally:
        h.close()
    statuses = _statuses(h, name)[first - 1:]
    sums = _rate_sums(statuses, TOPICS)
    tol = 0.1 * len(statuses) + 0.5
    assert abs(sums['joint_states'] - n) <= tol, sums
    assert abs(sums['feedforward_torques'] - n) <= tol, sums
    ages = [float(st[3]['joint_states age [s]']) for st in statuses[1:]]
    assert 0.0 <= ages[-1] <= seen - sent + 1e-3, ages


def test_managed_deactivate_silences_the_compiled_path(ros_context, native_only):
    h = Managed(ros_context, overrides(robot_description=ARM, tip_link='tool0'))
    name = f'{h.namespace}/inverse_dynamics: feed-forward torques'
    try:
        assert h.transition(Transition.TRANSITION_CONFIGURE)
        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        first_then_compiled(h, lambda: h.torques(NAMES, Q, V), 30)
        shown = len(_statuses(h, name))
        h.wait(lambda: len(_statuses(h, name)) >= shown + 2, 'statuses counting them', 4.0)
        old = h.node.native
        counted = old.counts()

        assert h.transition(Transition.TRANSITION_DEACTIVATE)
        assert h.node.native is None
        h.nothing_answered()
        assert old.counts() == counted, 'the closed compiled path took a state'

        assert h.transition(Transition.TRANSITION_ACTIVATE)
        h.wait_active_io()
        assert h.node.native is not None and h.node.native is not old
        shown = len(_statuses(h, name))
        first_then_compiled(h, lambda: h.torques(NAMES, Q, V), 3)
        h.wait(lambda: len(_statuses(h, name)) >= shown + 2, 'statuses after activation', 4.0)
    finally:
        h.close()
    after = _statuses(h, name)[shown - 1:]
    rates = [float(st[3][f'{t} rate [Hz]']) for st in after for t in TOPICS]
    assert min(rates) >= 0.0, rates
    sums = _rate_sums(after, TOPICS)
    # The four sent after the activation (the one sent while inactive had no reader).
    assert abs(sums['joint_states'] - 4) <= 0.1 * len(after) + 0.5, sums


def test_waiting_messages_are_applied_in_arrival_order(ros_context, model, native_only):
    """
    A state and the next state's acceleration, both waiting in rcl, in the order they came.

    The callback takes the other inputs before the joint states; while the test holds its
    mutex (as the hot thread does while it changes the fast context) a state arrives, then an
    acceleration meant for a later state. Both are taken once the mutex is free, acceleration
    first: the state must still be answered with the acceleration it came after.
    """
    h = Harness(ros_context, overrides(robot_description=ARM, tip_link='tool0',
                                       acceleration_timeout=60.0))
    try:
        before, after = [0.5] * len(NAMES), [-1.5] * len(NAMES)
        h.pub_acc.publish(trajectory(NAMES, before))
        expected = model.inverse_dynamics(Q, [0.0] * 7, before)
        assert any(np.allclose(h.torques(NAMES, Q), expected, atol=1e-9) for _ in range(50)), \
            'the first acceleration was never applied'
        native = h.node.native
        with native._locked():
            stamp = h.send_state(NAMES, Q)   # received first: its callback finds the mutex
            h.wait(lambda: int(native._table[native._k.R_PENDING]) == 1, 'a callback waiting')
            h.pub_acc.publish(trajectory(NAMES, after))
            time.sleep(0.2)                  # ... then the acceleration
        h.wait(lambda: stamp in h.answers, f'the answer to {stamp}')
        np.testing.assert_allclose(h.answers[stamp].effort, expected, atol=1e-9)
        np.testing.assert_allclose(h.torques(NAMES, Q),
                                   model.inverse_dynamics(Q, [0.0] * 7, after), atol=1e-9)
    finally:
        h.close()
