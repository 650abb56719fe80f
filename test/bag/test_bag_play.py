# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_play into invdyn_record over real DDS (loopback): what goes in comes out."""
import json
import signal
import struct
import subprocess
import sys
import threading
import time

from bagfactory import excitation, make_bag, URDF_DIR, wrenches
from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio.bags import BagReader, ros2_typestore
from invdyn_ros.cli.check import main as check_main
from invdyn_ros.live.procs import finish, ros_env
from optional import NO_RCLPY
import pytest

# invdyn_play and invdyn_record are rclpy processes.
pytest.importorskip('rclpy', reason=NO_RCLPY)
ARM = (URDF_DIR / 'arm7.urdf').read_text()
TOPICS = ['/joint_states', '/desired_accelerations', '/tip_wrench', '/robot_description']


@pytest.fixture(scope='module')
def arm_bags(tmp_path_factory):
    """Return the same 1.5 s arm excitation as MCAP, sqlite3 and ROS 1 bags."""
    tmp = tmp_path_factory.mktemp('play')
    model = RobotModel.from_urdf_string(ARM, tip_link='tool0')
    traj = excitation(7, duration=1.5, rate=500.0, jitter=0.2, amplitude=0.3)
    w = wrenches(len(traj.t))
    return {storage: make_bag(tmp / (f'arm_{storage}' + ('.bag' if storage == 'ros1' else '')),
                              model, traj, xml=ARM, storage=storage, wrench=w,
                              wrench_frame='tool0')
            for storage in ('mcap', 'sqlite3', 'ros1')}


def tool(name: str, *args, **kwargs) -> subprocess.Popen:
    """Start `python -m invdyn_ros.cli.<name> args` on the test's DDS domain."""
    return subprocess.Popen([sys.executable, '-m', f'invdyn_ros.cli.{name}', *map(str, args)],
                            env=ros_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kwargs)


def play_into_recorder(bag, out, play_args=(), topics=TOPICS, idle=2.0):
    """Record `topics` while invdyn_play plays `bag`; return the two (rc, out, err)."""
    recorder = tool('record', '-o', out, *topics, '--idle-timeout', idle, '--duration', 60)
    player = tool('play', bag, '--wait-for-subscribers', 20, *play_args)
    played = finish(player)
    recorded = finish(recorder)
    return played, recorded


def payloads(bag) -> dict:
    """
    Return {topic: [ROS 2 CDR bytes in order]} of a bag, re-serialised by rosbags.

    Serialisers differ only in trailing padding, so messages are compared after one
    decode/encode round with the same serialiser.
    """
    store = ros2_typestore()
    with BagReader(bag) as reader:
        out = {}
        for topic, _, raw in reader.messages():
            msgtype = reader.topics[topic].msgtype
            msg = store.deserialize_cdr(reader.cdr(raw, topic), msgtype)
            out.setdefault(topic, []).append(bytes(store.serialize_cdr(msg, msgtype)))
        return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3', 'ros1'])
def test_play_all_formats_byte_exact(tmp_path, capsys, arm_bags, storage):
    """Every message arrives once and unchanged (ROS 1 converted to CDR); latching is kept."""
    rec = tmp_path / 'rec'
    (prc, _, perr), (rrc, _, rerr) = play_into_recorder(arm_bags[storage], rec)
    assert prc == 0, perr
    assert rrc == 0, rerr
    assert 'done:' in perr
    sent, got = payloads(arm_bags[storage]), payloads(rec)
    assert set(got) == set(TOPICS)
    for topic in TOPICS:
        assert got[topic] == sent[topic], f'{topic}: {len(got[topic])} of {len(sent[topic])}'
    with BagReader(rec) as reader:
        assert reader.topics['/robot_description'].latched
        assert not reader.topics['/joint_states'].latched
    assert check_main([str(rec), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['samples'] == len(sent['/joint_states'])
    assert max(report['max_abs_error']) < 1e-9


def test_topics_offset_rate_and_reliability(tmp_path, arm_bags):
    """--topics, --start-offset (latched description still sent), --rate, best effort QoS."""
    bag = arm_bags['mcap']
    rec = tmp_path / 'rec'
    (prc, _, perr), (rrc, _, rerr) = play_into_recorder(
        bag, rec, ['--topics', '/joint_states', '/robot_description', '--start-offset', 1.0,
                   '--rate', 2.0, '--qos-reliability', 'best_effort'],
        topics=['/joint_states', '/robot_description', '/tip_wrench'])
    assert prc == 0, perr
    assert rrc == 0, rerr
    sent, got = payloads(bag), payloads(rec)
    assert '/tip_wrench' not in got
    assert got['/robot_description'] == sent['/robot_description']
    with BagReader(bag) as reader:
        start = reader.start_ns + 10 ** 9
        skipped = sum(1 for _, s, _ in reader.messages(['/joint_states']) if s < start)
    expected = payloads(bag)['/joint_states'][skipped:]
    # Best effort over loopback loses nothing in practice, but it is allowed to.
    assert 0.9 * len(expected) <= len(got['/joint_states']) <= len(expected)
    assert set(got['/joint_states']) <= set(expected)


def test_loop_until_signal(tmp_path, arm_bags):
    """--loop replays until SIGINT, then exits 0."""
    rec = tmp_path / 'rec'
    recorder = tool('record', '-o', rec, '/joint_states', '--duration', 60, '--idle-timeout', 2)
    player = tool('play', arm_bags['mcap'], '--loop', '--topics', '/joint_states', '--rate', 3,
                  '--wait-for-subscribers', 20)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(player.stderr), daemon=True)
    reader.start()
    # The signal goes once three passes are done: sent during a slow start-up it would come
    # before the player's handler (and a shell's background job inherits SIGINT ignored).
    deadline = time.monotonic() + 60.0
    while sum('done:' in line for line in lines) < 3 and time.monotonic() < deadline:
        assert player.poll() is None, ''.join(lines)
        time.sleep(0.1)
    player.send_signal(signal.SIGINT)
    try:
        prc = player.wait(60.0)
    except subprocess.TimeoutExpired:
        player.kill()
        raise AssertionError('invdyn_play --loop did not stop on SIGINT:\n' + ''.join(lines))
    reader.join(10.0)
    perr = ''.join(lines)
    rrc, _, rerr = finish(recorder)
    assert prc == 0, perr
    assert rrc == 0, rerr
    once = len(payloads(arm_bags['mcap'])['/joint_states'])
    assert len(payloads(rec)['/joint_states']) > 2 * once
    assert 'stopped:' in perr


class Listener:
    """An in-process node subscribed to the bag's topics, counting what arrives on each."""

    def __init__(self, context) -> None:
        from geometry_msgs.msg import WrenchStamped
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from trajectory_msgs.msg import JointTrajectory
        import rclpy
        self.node = rclpy.create_node('invdyn_play_listener', context=context)
        self.heard = dict.fromkeys(TOPICS, 0)
        types = {'/joint_states': JointState, '/desired_accelerations': JointTrajectory,
                 '/tip_wrench': WrenchStamped, '/robot_description': String}
        for topic, kind in types.items():
            self.node.create_subscription(kind, topic, lambda _msg, t=topic: self._hear(t), 10)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _hear(self, topic: str) -> None:
        self.heard[topic] += 1

    def close(self) -> None:
        """Stop spinning and destroy the node."""
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        self.node.destroy_node()


def test_bad_bags_exit_2(tmp_path, arm_bags, ros_context):
    """
    A missing bag or topic: exit 2 naming it, without hanging, and nothing is published.

    The player is told to wait for subscribers, so had it published anything the listener
    (subscribed before it starts) would have heard it.
    """
    listener = Listener(ros_context)
    try:
        rc, _, err = finish(tool('play', tmp_path / 'missing', '--wait-for-subscribers', 20))
        assert rc == 2 and 'missing' in err
        rc, _, err = finish(tool('play', arm_bags['mcap'], '--topics', '/joint_states',
                                 '/robot_description', '/nope', '--wait-for-subscribers', 20))
        assert rc == 2 and '/nope' in err and '/joint_states' in err
        time.sleep(0.5)  # not a timing assertion: a late message would have arrived by now
        assert listener.heard == dict.fromkeys(TOPICS, 0), listener.heard
    finally:
        listener.close()


def _count_into_running_subscriber(ros_context, bag, play_args=()) -> tuple:
    """
    Play ``bag``'s /joint_states into a subscriber that runs before the player starts.

    Return (stamps sent, stamps received, the player's stderr). The subscriber keeps 10,000
    messages, so that only discovery can lose one.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    probe = rclpy.create_node('play_probe', context=ros_context)
    got, lock = set(), threading.Lock()

    def on_state(raw: bytes) -> None:
        with lock:
            got.add(struct.unpack_from('<iI', raw, 4))
    probe.create_subscription(JointState, '/joint_states', on_state, QoSProfile(
        depth=10000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        rc, _, err = finish(tool('play', bag, '--topics', '/joint_states', *play_args))
        assert rc == 0, err
        with BagReader(bag) as reader:
            sent = {struct.unpack_from('<iI', reader.cdr(raw, t), 4)
                    for t, _, raw in reader.messages(['/joint_states'])}
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            with lock:
                if sent <= got:
                    break
            time.sleep(0.05)
        with lock:
            return sent, set(got), err
    finally:
        executor.shutdown()
        spinner.join(timeout=5.0)
        probe.destroy_node()


def test_default_options_lose_nothing_to_discovery(ros_context, arm_bags):
    """With its default options the player waits until the running subscriber is matched."""
    sent, got, err = _count_into_running_subscriber(ros_context, arm_bags['mcap'])
    assert 'waiting up to 5 s' in err and 'subscribers matched after' in err, err
    assert got == sent, f'{len(sent - got)} of {len(sent)} lost'


def test_no_wait_for_subscribers_plays_at_once(ros_context, arm_bags):
    """--wait-for-subscribers 0 keeps its meaning: no wait (and no promise about discovery)."""
    _sent, _got, err = _count_into_running_subscriber(ros_context, arm_bags['mcap'],
                                                      ['--wait-for-subscribers', 0])
    assert 'waiting' not in err and 'done:' in err, err


def test_min_subscribers_waits_for_that_many(ros_context, arm_bags):
    """--min-subscribers TOPIC=N: one running subscriber of two asked for is not enough."""
    sent, got, err = _count_into_running_subscriber(
        ros_context, arm_bags['mcap'],
        ['--wait-for-subscribers', 8, '--min-subscribers', '/joint_states=2'])
    assert 'not all matched after 8 s: /joint_states (1 of 2); playing anyway' in err, err
    assert got == sent, f'{len(sent - got)} of {len(sent)} lost'
    sent, got, err = _count_into_running_subscriber(
        ros_context, arm_bags['mcap'], ['--min-subscribers', '/joint_states=1'])
    assert 'subscribers matched after' in err and got == sent, err


def test_min_subscribers_refuses_what_it_cannot_mean(arm_bags):
    """A count below 1 or a topic not played: exit 2 naming it."""
    rc, _, err = finish(tool('play', arm_bags['mcap'], '--min-subscribers', '/joint_states=0'))
    assert rc == 2 and "'/joint_states=0'" in err, err
    rc, _, err = finish(tool('play', arm_bags['mcap'], '--topics', '/joint_states',
                             '--min-subscribers', '/tip_wrench=1'))
    assert rc == 2 and '/tip_wrench not played' in err, err
