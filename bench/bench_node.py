# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Benchmark invdyn_node against an rclpy echo node: JointState in, torques out.

Both run as their own processes, side by side, each in a namespace of its own. The echo
(SingleThreadedExecutor, message objects in and out) republishes each state without computing:
the anchor of every ratio; a raw echo (EventsExecutor, bytes in and out) is printed beside as
the floor of the node's own path through rclpy + DDS. This process publishes arm7 joint
states (pre-serialised bytes, only the stamp patched) and receives the answers as bytes on an
EventsExecutor, so that it takes little of the two cores itself. Printed, from one run:

1. 1 kHz in alternating turns (slow phases of the machine hit both): latency p50/p99 from
   publish to receipt (the answer carries the input's stamp), and CPU per joint state, each
   process's utime + stime over its own turns divided by the states it answered; a second
   invdyn_node on the Python hot path (INVDYN_HOT_PATH=python) takes turns too, for its CPU;
   then the node's CPU per state with a 101-point trajectory (feedforward_state measured and
   desired), with a tip wrench in link5's frame (against one in tip_link) and with
   feedforward_terms [gravity, coriolis], each in turns with the plain one-point, all-terms
   path;
2. 2 kHz into the node alone, twice: the share of states answered;
3. a reload loop: 1 kHz into the node while robot_description is set again and again through
   the parameter service (each set is answered once its model is built); the latency of states
   sent while a set is pending and of the others;
4. a real 1 kHz bag replayed at 1x by invdyn_play (default options) into a second invdyn_node
   while invdyn_record records its answers (replay_bag.py says which bag);
5. process start to first torque, with an empty model cache (the URDF parsed in the builder's
   child) and again with the cache the first start filled; each process's resident memory;
6. the momentum observer: 1 kHz of states with effort in alternating turns into the node and
   into two with observer.enabled and a collision threshold, one whose external_torques and
   external_wrench this process subscribes, one without subscribers (collision detection
   only): CPU per joint state, on vs off, and the ratios.

Speed is not a test: nothing is asserted. Run it in a network namespace of its own.

    python bench/bench_node.py [--turns 8] [--turn-seconds 1] [--no-replay]
"""
import argparse
import os
from pathlib import Path
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Callable, Dict, List, Optional

from geometry_msgs.msg import WrenchStamped
from invdyn_ros.bag.bagio import joint_state_cdr
from invdyn_ros.live.terms import TERMS as ALL_TERMS
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
import yaml

ROOT = Path(__file__).resolve().parents[1]
ARM = (ROOT / 'urdf' / 'arm7.urdf').read_text()


def heavier(k: int) -> str:
    """Return arm7 with a hand heavier by k grams: a URDF no cache has seen, parsed anew."""
    return ARM.replace('<mass value="0.73"/>', f'<mass value="{0.73 + 0.001 * k:.3f}"/>')


NAMES = [f'joint{i}' for i in range(1, 8)]
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
ANSWER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
"""This process's own subscriptions to the answers: deep, so that a pause of the measuring side
is never counted as a state the node dropped."""
CLK_TCK = os.sysconf('SC_CLK_TCK')


def echo_main(namespace: str) -> None:
    """Run the echo node: republish each joint state as the answer, computing nothing."""
    rclpy.init()
    node = rclpy.create_node('echo', namespace=namespace)
    pub = node.create_publisher(JointState, 'feedforward_torques', QOS)

    def echo(msg: JointState) -> None:
        out = JointState(name=msg.name, effort=msg.position)
        out.header.stamp = msg.header.stamp
        pub.publish(out)
    node.create_subscription(JointState, 'joint_states', echo, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def raw_echo_main(namespace: str) -> None:
    """
    Run the floor: republish each joint state's bytes as the answer (raw in, bytes out).

    An EventsExecutor driven as invdyn_node drives its own: this is what rclpy + DDS cost per
    message on the node's path, with nothing decoded, computed or encoded.
    """
    from rclpy.task import Future
    rclpy.init()
    node = rclpy.create_node('raw_echo', namespace=namespace)
    pub = node.create_publisher(JointState, 'feedforward_torques', QOS)
    node.create_subscription(JointState, 'joint_states', pub.publish, QOS, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    never = Future()
    try:
        while rclpy.ok():
            executor.spin_until_future_complete(never, timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def cpu_seconds(pid: int) -> float:
    """Return utime + stime [s] of process ``pid`` (all its threads)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def memory_mb(pid: int) -> str:
    """Return 'VmRSS (peak VmHWM)' of process ``pid`` in MB."""
    status = dict(line.split(':', 1) for line in Path(f'/proc/{pid}/status').read_text()
                  .splitlines() if ':' in line)
    rss, hwm = (int(status[k].split()[0]) / 1024 for k in ('VmRSS', 'VmHWM'))
    return f'{rss:.0f} (peak {hwm:.0f})'


class Target:
    """One node under measurement: its process, the driver's publisher and the timings."""

    def __init__(self, label: str, driver, namespace: str, cmd: List[str],
                 env: Optional[Dict[str, str]] = None) -> None:
        self.label, self.namespace = label, namespace
        self.pub = driver.create_publisher(JointState, f'{namespace}/joint_states', QOS)
        self.sent: Dict[int, int] = {}
        self.answers: Dict[int, float] = {}
        self.first_answer = threading.Event()
        self.lock = threading.Lock()
        driver.create_subscription(JointState, f'{namespace}/feedforward_torques',
                                   self._on_answer, ANSWER_QOS, raw=True)
        self.t_start = time.perf_counter()
        # A file, not a pipe: nobody reads a pipe while the target runs.
        self.log = tempfile.TemporaryFile(mode='w+')
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=self.log, text=True,
                                     env=None if env is None else {**os.environ, **env})
        self.t_first: Optional[float] = None

    def _on_answer(self, raw: bytes) -> None:
        t = time.perf_counter_ns()
        sec, nsec = struct.unpack_from('<iI', raw, 4)
        stamp = sec * 1_000_000_000 + nsec
        with self.lock:
            sent = self.sent.get(stamp)
            if sent is not None:
                self.answers[stamp] = (t - sent) / 1e3
        if self.t_first is None:
            self.t_first = time.perf_counter() - self.t_start
            self.first_answer.set()

    def publish(self, template: bytearray, measured: bool) -> int:
        """Publish ``template`` with a fresh stamp [ns] (returned); time it if ``measured``."""
        stamp = time.time_ns()
        struct.pack_into('<iI', template, 4, *divmod(stamp, 1_000_000_000))
        if measured:
            with self.lock:
                self.sent[stamp] = time.perf_counter_ns()
        self.pub.publish(bytes(template))
        return stamp

    def take(self) -> Dict[int, float]:
        """Return {stamp: latency [us]} of the answered measured states, and start over."""
        with self.lock:
            answers, self.answers = self.answers, {}
            self.sent = {}
        return answers

    def stop(self) -> None:
        """Stop the process with SIGINT (the node's clean shutdown)."""
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=15.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()

    def stderr(self) -> str:
        """Return what the process wrote to stderr so far."""
        self.log.flush()
        self.log.seek(0)
        return self.log.read()


def states(n: int, effort: bool = False) -> List[bytearray]:
    """Return ``n`` arm7 states 1 ms apart as CDR bytes: positions [rad], velocities [rad/s]."""
    base = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
    out = []
    for t in np.arange(n) * 1e-3:
        q = base + 0.3 * np.sin(np.pi * t + np.arange(7))
        v = 0.3 * np.pi * np.cos(np.pi * t + np.arange(7))
        tau = np.linspace(-5.0, 5.0, 7) if effort else ()   # a measured torque [N m]
        out.append(bytearray(joint_state_cdr(0, NAMES, position=q, velocity=v, effort=tau)))
    return out


def wait_first_answer(target: Target, msgs: List[bytearray], timeout: float) -> None:
    """Publish states at 100 Hz until the target answers (its start-up time is timed)."""
    deadline = time.monotonic() + timeout
    k = 0
    while not target.first_answer.wait(0.01):
        if time.monotonic() > deadline or target.proc.poll() is not None:
            raise SystemExit(f'{target.label} did not answer: {target.stderr()}')
        target.publish(msgs[k % len(msgs)], measured=False)
        k += 1


def drive(target: Target, msgs: List[bytearray], seconds: float, rate: float,
          measured: bool = True, on_send=None) -> int:
    """Publish at ``rate`` Hz for ``seconds`` to ``target`` on an absolute schedule."""
    period, n = 1.0 / rate, int(round(seconds * rate))
    t0 = time.perf_counter()
    for k in range(n):
        delay = t0 + k * period - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        stamp = target.publish(msgs[k % len(msgs)], measured)
        if on_send is not None:
            on_send(stamp)
    return n


def machine_busy(window: float = 0.5) -> float:
    """Return the share of all CPUs busy over the next ``window`` seconds (from /proc/stat)."""
    def sample():
        ticks = [int(x) for x in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:]]
        return sum(ticks), ticks[3] + ticks[4]   # idle + iowait
    total0, idle0 = sample()
    time.sleep(window)
    total1, idle1 = sample()
    return 1.0 - (idle1 - idle0) / max(1, total1 - total0)


def wait_quiet(timeout: float = 15.0, busy: float = 0.25) -> None:
    """
    Wait (up to ``timeout`` [s]) until the machine is mostly idle.

    A node just started still trims its pages and starts its spare builder child: a second
    node started meanwhile would be timed against that work, not its own start.
    """
    deadline = time.monotonic() + timeout
    while machine_busy() > busy and time.monotonic() < deadline:
        pass


def settle() -> None:
    """Let the last answers of a phase arrive."""
    time.sleep(0.3)


def turns(targets: List[Target], msgs, args) -> dict:
    """1 kHz in alternating turns; return {label: (latencies [us], answered, sent, CPU [s])}."""
    found = {t.label: [[], 0, 0.0] for t in targets}
    for target in targets:  # warm every path before measuring
        drive(target, msgs, 0.5, args.rate, measured=False)
    settle()
    for _ in range(args.turns):
        for target in targets:
            cpu = cpu_seconds(target.proc.pid)
            sent = drive(target, msgs, args.turn_seconds, args.rate)
            settle()
            found[target.label][2] += cpu_seconds(target.proc.pid) - cpu
            found[target.label][0] += list(target.take().values())
            found[target.label][1] += sent
    return {k: (np.array(v[0]), len(v[0]), v[1], v[2]) for k, v in found.items()}


def parameter_setter(driver, ours: Target, msgs, args) -> Callable[[str, Any], None]:
    """Return set(name, value): a parameter of the node set, then its first states driven."""
    client = AsyncParameterClient(driver, f'{ours.namespace}/inverse_dynamics')
    client.wait_for_services(timeout_sec=10.0)

    def set_parameter(name: str, value: Any) -> None:
        future = client.set_parameters([Parameter(name, value=value)])
        deadline = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not (future.done() and future.result().results[0].successful):
            raise SystemExit(f'{name} {value} not set')
        drive(ours, msgs, 0.1, args.rate, measured=False)   # the first states of a model
    return set_parameter


def trajectory_turns(driver, ours: Target, msgs, args) -> Dict[str, float]:
    """
    1 kHz into the node holding a 101-point quintic trajectory (sampled per state).

    In turns: the trajectory with feedforward_state measured, then desired, then a one-point
    message (held, then stale: today's path); return {'trajectory' | 'desired' | 'one-point':
    CPU per answered joint state [us]}. feedforward_state is measured at the end.
    """
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    pub = driver.create_publisher(JointTrajectory, f'{ours.namespace}/desired_accelerations',
                                  QOS)
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    traj = JointTrajectory(joint_names=list(NAMES))
    traj.header.stamp.sec, traj.header.stamp.nanosec = divmod(time.time_ns(), 1_000_000_000)
    for k in range(101):  # 2 s apart: the whole run falls inside the trajectory
        t = 2.0 * k + np.arange(7)
        traj.points.append(JointTrajectoryPoint(
            positions=(0.3 * np.sin(t)).tolist(), velocities=(0.3 * np.cos(t)).tolist(),
            accelerations=(-0.3 * np.sin(t)).tolist(), time_from_start=Duration(sec=2 * k)))
    one = JointTrajectory(joint_names=list(NAMES),
                          points=[JointTrajectoryPoint(accelerations=[0.5] * 7)])
    set_parameter = parameter_setter(driver, ours, msgs, args)

    def held(state: str, msg) -> Callable[[], None]:
        def set_up() -> None:
            set_parameter('feedforward_state', state)
            pub.publish(msg)
        return set_up
    # Last the one-point message: the phases after this one run without inputs.
    return cpu_turns(ours, msgs, args, [('trajectory', held('measured', traj)),
                                        ('desired', held('desired', traj)),
                                        ('one-point', held('measured', one))])


def cpu_turns(ours: Target, msgs, args, phases) -> Dict[str, float]:
    """
    1 kHz into the node in turns, each after its phase's set-up: ``phases`` [(label, set_up)].

    Return {label: CPU per answered joint state [us]}.
    """
    found = {label: [0, 0.0] for label, _ in phases}
    for _ in range(args.turns):
        for label, set_up in phases:
            set_up()
            settle()
            cpu = cpu_seconds(ours.proc.pid)
            drive(ours, msgs, args.turn_seconds, args.rate)
            settle()
            found[label][1] += cpu_seconds(ours.proc.pid) - cpu
            found[label][0] += len(ours.take())
    return {k: cpu / max(n, 1) * 1e6 for k, (n, cpu) in found.items()}


def terms_turns(driver, ours: Target, msgs, args) -> Dict[str, float]:
    """
    1 kHz into the node with feedforward_terms [gravity, coriolis], in turns with all terms.

    Return {'subset' | 'all': CPU per answered joint state [us]}; all terms are set at the end.
    """
    set_parameter = parameter_setter(driver, ours, msgs, args)
    return cpu_turns(ours, msgs, args, [
        ('subset', lambda: set_parameter('feedforward_terms', ['gravity', 'coriolis'])),
        ('all', lambda: set_parameter('feedforward_terms', list(ALL_TERMS)))])


def wrench_turns(driver, ours: Target, msgs, args) -> Dict[str, float]:
    """
    1 kHz into the node holding a tip wrench in link5's frame, in turns with one in tip_link.

    The wrench in another link's frame is re-expressed at each state's θ. Return {'link5' |
    'tip_link': CPU per answered joint state [us]}; wrench_timeout is 10 s meanwhile, its
    default (0.1 s) after, when the last wrench is long stale.
    """
    from geometry_msgs.msg import WrenchStamped
    pub = driver.create_publisher(WrenchStamped, f'{ours.namespace}/tip_wrench', QOS)
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    set_parameter = parameter_setter(driver, ours, msgs, args)
    set_parameter('wrench_timeout', 10.0)

    def held(frame: str) -> Callable[[], None]:
        def set_up() -> None:
            msg = WrenchStamped()
            msg.header.frame_id = frame
            msg.wrench.force.x, msg.wrench.force.z, msg.wrench.torque.y = 5.0, -3.0, 0.4
            pub.publish(msg)
        return set_up
    found = cpu_turns(ours, msgs, args, [('link5', held('link5')), ('tip_link', held(''))])
    set_parameter('wrench_timeout', 0.1)
    return found


def reload_loop(driver, ours: Target, msgs, seconds: float) -> tuple:
    """
    Drive 1 kHz into the node while robot_description is set over and over.

    Each set is a URDF the node has not seen, so that every set runs a build in the child.
    Return (reloads [(seconds, successful, answered)], latencies [us] of states sent while
    a set was pending, of the others, states sent in each group).
    """
    client = AsyncParameterClient(driver, f'{ours.namespace}/inverse_dynamics')
    client.wait_for_services(timeout_sec=10.0)
    reloads, stop, pending = [], threading.Event(), threading.Event()
    during: Dict[int, bool] = {}

    def loop() -> None:
        k = 0
        while not stop.is_set():
            start = time.perf_counter()
            pending.set()
            future = client.set_parameters([Parameter('robot_description',
                                                      value=heavier(k + 1))])
            while not future.done() and not stop.is_set():
                time.sleep(0.001)
            pending.clear()
            reloads.append((time.perf_counter() - start, future.done()
                            and future.result().results[0].successful, future.done()))
            k += 1
            stop.wait(0.3)
    thread = threading.Thread(target=loop)
    thread.start()
    drive(ours, msgs, seconds, 1000.0,
          on_send=lambda stamp: during.__setitem__(stamp, pending.is_set()))
    stop.set()
    thread.join()
    settle()
    answers = ours.take()
    inside = np.array([answers[s] for s, p in during.items() if p and s in answers])
    outside = np.array([answers[s] for s, p in during.items() if not p and s in answers])
    sent_in = sum(during.values())
    return reloads, inside, outside, sent_in, len(during) - sent_in


def _pct(part: int, whole: int) -> str:
    return f'{100.0 * part / max(whole, 1):.2f} %'


def _stats(lat: np.ndarray) -> str:
    if not lat.size:
        return 'none answered'
    return (f'p50 {np.percentile(lat, 50):7.1f}  p99 {np.percentile(lat, 99):7.1f}  max '
            f'{lat.max():7.1f} us; over 2 ms: {int((lat > 2000).sum())}')


def report(f: dict) -> None:
    """Print every figure, ours beside the echo's where there is one, and the ratios."""
    args = f['args']
    load = ' '.join(f'{x:.2f}' for x in f['load_before'])
    print(f'bench_node: arm7 (7 joints), {os.cpu_count()} CPUs, invdyn_node executor '
          f'{f["executor"]}, hot path {f["hot_path"]}; load average at start {load}')
    print(f'{args.rate:g} Hz, {args.turns} alternating turns x {args.turn_seconds:g} s '
          f'per node:')
    print(f'{"":28s}{"invdyn_node":>12s}{"echo":>12s}{"ratio":>8s}   must / goal'
          f'{"raw echo":>12s}')
    labels = ('invdyn_node', 'echo', 'raw echo', 'python path')
    ours, echo, floor, python = (f['turns'][k] for k in labels)
    cpu = [t[3] / max(t[1], 1) * 1e6 for t in (ours, echo, floor, python)]
    print(f'{"CPU per joint state [us]":28s}{cpu[0]:12.1f}{cpu[1]:12.1f}'
          f'{cpu[0] / cpu[1]:8.2f}   0.4 / 0.25 {cpu[2]:12.1f}')
    print(f'{"  python hot path [us]":28s}{cpu[3]:12.1f}{cpu[1]:12.1f}{cpu[3] / cpu[1]:8.2f}   '
          '(INVDYN_HOT_PATH=python: the rclpy subscription and TorquePath per state)')
    for name, p, limit in (('latency p50 [us]', 50, '1.0 / 0.8 '),
                           ('latency p99 [us]', 99, '1.5 / 1.0 '),
                           ('latency p99.9 [us]', 99.9, ' ' * 10),
                           ('latency max [us]', 100, ' ' * 10)):
        x, y, z = (np.percentile(t[0], p) for t in (ours, echo, floor))
        print(f'{name:28s}{x:12.1f}{y:12.1f}{x / y:8.2f}   {limit} {z:12.1f}')
    one = f['trajectory']['one-point']
    for label, key in (('  101-point trajectory [us]', 'trajectory'),
                       ('  feedforward_state desired', 'desired')):
        traj = f['trajectory'][key]
        print(f'{label:28s}{traj:12.1f}{one:12.1f}{traj / one:8.2f}   '
              '(CPU per joint state: sampled / one-point path, alternating turns)')
    link, tip = f['wrench']['link5'], f['wrench']['tip_link']
    print(f'{"  wrench in link5 [us]":28s}{link:12.1f}{tip:12.1f}{link / tip:8.2f}   '
          '(CPU per joint state: re-expressed at each state / in tip_link, alternating turns)')
    subset, every = f['terms']['subset'], f['terms']['all']
    print(f'{"  [gravity, coriolis] [us]":28s}{subset:12.1f}{every:12.1f}{subset / every:8.2f}   '
          '(CPU per joint state: feedforward_terms subset / all terms, alternating turns)')
    print(f'{"answered":28s}{_pct(ours[1], ours[2]):>12s}{_pct(echo[1], echo[2]):>12s}'
          f'{"":8s}   {"":10s} {_pct(floor[1], floor[2]):>12s}   (of {ours[2]} sent each)')
    print(f'{"over 2 ms":28s}' + ''.join(f'{int((t[0] > 2000).sum()):12d}'
                                         for t in (ours, echo)) + f'{"":22s}'
          f'{int((floor[0] > 2000).sum()):12d}')
    first = f['first']
    print(f'{"start to first torque [s]":28s}{first[0]:12.2f}{first[2]:12.2f}{"":8s}'
          '   2 / 1 (invdyn_node, URDF parsed)')
    print(f'{"  with the model cached [s]":28s}{first[1]:12.2f}')
    print(f'{"resident memory [MB]":28s}{f["memory"]["invdyn_node"]:>22s} / echo '
          f'{f["memory"]["echo"]}   aim 200')
    for k, (answered, sent) in enumerate(f['fast'], 1):
        print(f'{args.fast_rate:g} Hz for {args.fast_seconds:g} s, invdyn_node alone, run {k}: '
              f'answered {answered} of {sent} ({_pct(answered, sent)})   must 99.9 %')
    reloads, inside, outside, sent_in, sent_out = f['reload']
    took = [t for t, _, done in reloads if done]
    print(f'reload loop, 1 kHz for {args.reload_seconds:g} s: {len(took)} robot_description '
          f'sets answered ({sum(ok for _, ok, _ in reloads)} successful) after '
          f'{min(took, default=0):.2f}-{max(took, default=0):.2f} s each, '
          f'{len(reloads) - len(took)} still building at the end')
    print(f'  states sent during a set: {inside.size} of {sent_in} answered, {_stats(inside)}')
    print(f'  (the 1 kHz turns above, no reload: {_stats(ours[0])})')
    print(f'  states sent between sets: {outside.size} of {sent_out} answered, '
          f'{_stats(outside)}')
    r = f.get('replay')
    if r:
        print(f'replay: {r["what"]}, {r["source_count"]} states resampled to 1 kHz: '
              f'{r["count"]} states over {r["seconds"]:.1f} s, played at 1x by invdyn_play '
              f'(default options) into invdyn_node, invdyn_record recording the answers')
        print(f'  answered {r["answered"]} of {r["sent"]} ({_pct(r["answered"], r["sent"])})'
              f'   must 99.9 %; player: {" / ".join(x.strip() for x in r["player"])}')
    o = f.get('observer')
    if o:
        off = o['invdyn_node'][3] / max(o['invdyn_node'][1], 1) * 1e6
        print(f'observer, 1 kHz of states with effort, {args.turns} alternating turns x '
              f'{args.turn_seconds:g} s; CPU per joint state [us], observer off: {off:.1f}')
        for label, what in (('observer', 'external_torques + external_wrench subscribed'),
                            ('observer, unsubscribed', 'no subscriber (collisions only)')):
            on = o[label][3] / max(o[label][1], 1) * 1e6
            print(f'  observer on, {what:46s}{on:8.1f}   ratio {on / off:.2f}   must 1.3 / '
                  f'goal 1.1; answered {_pct(o[label][1], o[label][2])}')
    load = ' '.join(f'{x:.2f}' for x in f['load_after'])
    print(f'load average at the end {load}')


def main(argv=None) -> int:
    """Run the nodes, drive them, print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--turns', type=int, default=8)
    parser.add_argument('--turn-seconds', type=float, default=1.0)
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--fast-rate', type=float, default=2000.0)
    parser.add_argument('--fast-seconds', type=float, default=8.0)
    parser.add_argument('--reload-seconds', type=float, default=8.0)
    parser.add_argument('--no-replay', action='store_true')
    parser.add_argument('--echo', metavar='NAMESPACE', help=argparse.SUPPRESS)
    parser.add_argument('--raw-echo', metavar='NAMESPACE', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.echo:
        echo_main(args.echo)
        return 0
    if args.raw_echo:
        raw_echo_main(args.raw_echo)
        return 0
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    # Never the user's domain 0 when run by hand (make bench sets its own); children inherit it.
    os.environ.setdefault('ROS_DOMAIN_ID', '62')
    # Built before any node starts (once after an install): a node that finds it unbuilt runs
    # the Python path while a child builds it (invdyn_ros/node/native_build.py).
    subprocess.run([sys.executable, '-m', 'invdyn_ros.node.native_build'], check=True)
    from replay_bag import replay
    tag = f'bench{os.getpid()}'
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        params.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': {
            'robot_description': ARM, 'tip_link': 'tool0'}}}))
        observed = Path(tmp) / 'observer.yaml'
        observed.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': {
            'observer.enabled': True, 'observer.gain': [50.0],
            'observer.collision_threshold': [1000.0]}}}))
        rclpy.init()
        driver = rclpy.create_node('bench_driver')
        executor = EventsExecutor()
        executor.add_node(driver)
        running = threading.Event()

        def spin() -> None:
            while not running.is_set():
                executor.spin_once(timeout_sec=0.05)
        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()
        exe = Path(sys.executable).parent / 'invdyn_node'
        msgs = states(1000)
        load_before = os.getloadavg()
        # A model cache of the run's own: the first start parses, the second finds the model.
        os.environ['INVDYN_MODEL_CACHE'] = str(Path(tmp) / 'models')

        def node_cmd(ns: str) -> List[str]:
            return [str(exe), '--ros-args', '-r', f'__ns:={ns}', '--params-file', str(params)]
        ours = Target('invdyn_node', driver, f'/{tag}_node', node_cmd(f'/{tag}_node'))
        echo = floor = obs = quiet = python = None
        figures = {'load_before': load_before, 'args': args}
        try:
            wait_first_answer(ours, msgs, 60.0)
            wait_quiet()
            warm = Target('warm', driver, f'/{tag}_warm', node_cmd(f'/{tag}_warm'))
            wait_first_answer(warm, msgs, 60.0)
            warm.stop()
            echo = Target('echo', driver, f'/{tag}_echo',
                          [sys.executable, __file__, '--echo', f'/{tag}_echo'])
            wait_first_answer(echo, msgs, 60.0)
            floor = Target('raw echo', driver, f'/{tag}_raw',
                           [sys.executable, __file__, '--raw-echo', f'/{tag}_raw'])
            wait_first_answer(floor, msgs, 60.0)
            python = Target('python path', driver, f'/{tag}_py', node_cmd(f'/{tag}_py'),
                            env={'INVDYN_HOT_PATH': 'python'})
            wait_first_answer(python, msgs, 60.0)
            figures['turns'] = turns([echo, floor, ours, python], msgs, args)
            python.stop()
            figures['trajectory'] = trajectory_turns(driver, ours, msgs, args)
            figures['terms'] = terms_turns(driver, ours, msgs, args)
            figures['wrench'] = wrench_turns(driver, ours, msgs, args)
            figures['fast'] = []
            for _ in range(2):
                sent = drive(ours, msgs, args.fast_seconds, args.fast_rate)
                settle()
                figures['fast'].append((len(ours.take()), sent))
            figures['reload'] = reload_loop(driver, ours, msgs, args.reload_seconds)
            figures['memory'] = {t.label: memory_mb(t.proc.pid) for t in (ours, echo)}
            figures['first'] = (ours.t_first, warm.t_first, echo.t_first)
            obs = Target('observer', driver, f'/{tag}_obs',
                         node_cmd(f'/{tag}_obs') + ['--params-file', str(observed)])
            for topic in ('external_torques', 'external_wrench'):   # published to someone
                driver.create_subscription(JointState if topic[-1] == 's' else WrenchStamped,
                                           f'/{tag}_obs/{topic}', lambda raw: None, QOS,
                                           raw=True)
            wait_first_answer(obs, msgs, 60.0)
            quiet = Target('observer, unsubscribed', driver, f'/{tag}_quiet',
                           node_cmd(f'/{tag}_quiet') + ['--params-file', str(observed)])
            wait_first_answer(quiet, msgs, 60.0)
            figures['observer'] = turns([ours, obs, quiet], states(1000, effort=True), args)
            log = ours.stderr().splitlines()
            figures['executor'], figures['hot_path'] = (
                next((line.split(key)[1] for line in log if key in line), '?')
                for key in ('executor: ', 'hot path: '))
        finally:
            for target in (ours, echo, floor, obs, quiet, python):
                if target is not None and target.proc.poll() is None:
                    target.stop()
        if not args.no_replay:
            figures['replay'] = replay(driver, Path(tmp), tag)
        figures['load_after'] = os.getloadavg()
        running.set()
        spinner.join(timeout=2.0)
        executor.shutdown()
        driver.destroy_node()
        rclpy.try_shutdown()
    report(figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
