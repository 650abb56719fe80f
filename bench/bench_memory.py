# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Measure invdyn_node's resident memory and what it is made of; time start to first torque.

The node (console script, bundled arm7, tip_link tool0) is started as a subprocess, fed arm7
joint states at 100 Hz until it answers (start to first torque, timed from Popen), then for
``--settle`` more seconds. Then, from ``/proc/PID/smaps`` (``Rss`` of each mapping):

- the total (VmRSS and VmHWM, the peak) and the split into anonymous memory (the Python heap,
  numpy arrays, LLVM's compiled code and numba's state: everything not backed by a file) and
  file-backed pages (shared libraries' code and data, mostly shared with other processes);
- the file-backed RSS grouped by library package (numba/llvmlite, numpy, rclpy + ROS, Python,
  ...), largest first.

The node is started ``--runs`` times with ``INVDYN_LEAN=0`` (node/lean.py's savings off: the
anchor) and as many times by default, alternating (the first of each with an empty model cache
of the run's own, the others finding the model cached); each figure is printed per run. Speed and
memory are not tests: nothing is asserted. Run it in a network namespace of its own.

    python bench/bench_memory.py [--runs 3] [--settle 3] [--top 12]
"""
import argparse
from collections import defaultdict
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import threading
import time
from typing import Dict, List, Tuple

ROOT = Path(__file__).resolve().parents[1]
NAMES = [f'joint{i}' for i in range(1, 8)]
_GROUPS = (('numba', 'numba/llvmlite'), ('llvmlite', 'numba/llvmlite'),
           ('numpy', 'numpy'), ('scipy', 'scipy'), ('/opt/ros', 'ROS (rcl, rmw, DDS, msgs)'),
           ('rclpy', 'ROS (rcl, rmw, DDS, msgs)'), ('libpython', 'Python'),
           ('lib-dynload', 'Python'), ('/usr/bin/python', 'Python'), ('.venv/bin', 'Python'),
           ('/usr/lib/x86_64-linux-gnu', 'system libraries'), ('/lib/x86_64-linux-gnu',
                                                               'system libraries'))


def smaps(pid: int) -> List[Tuple[str, int]]:
    """Return (mapped path or '[anon]', Rss kB) per mapping of process ``pid``."""
    out, name = [], '[anon]'
    head = re.compile(r'^[0-9a-f]+-[0-9a-f]+ ')
    for line in Path(f'/proc/{pid}/smaps').read_text().splitlines():
        if head.match(line):
            parts = line.split(maxsplit=5)
            name = parts[5] if len(parts) == 6 else '[anon]'
        elif line.startswith('Rss:'):
            out.append((name, int(line.split()[1])))
    return out


def group(path: str) -> str:
    """Return the package a mapped file belongs to (anonymous mappings: 'anonymous')."""
    if not path.startswith('/'):
        return 'anonymous' if path in ('[anon]', '[heap]') or path.startswith('[anon') \
            else path
    for needle, label in _GROUPS:
        if needle in path:
            return label
    return 'other files'


def status(pid: int) -> Dict[str, int]:
    """Return VmRSS, VmHWM, RssAnon, RssFile [kB] of process ``pid``."""
    out = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key = line.split(':', 1)[0]
        if key in ('VmRSS', 'VmHWM', 'RssAnon', 'RssFile', 'RssShmem'):
            out[key] = int(line.split()[1])
    return out


def run_once(params: Path, settle: float, env: Dict[str, str]) -> dict:
    """Start one node, feed it until it answers, settle, and read its memory."""
    from invdyn_ros.bag.bagio import joint_state_cdr
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    ns = f'/mem{os.getpid()}_{time.monotonic_ns() % 100000}'
    node = rclpy.create_node('bench_memory')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, f'{ns}/joint_states', qos)
    answered = threading.Event()
    count = [0]

    def on_answer(raw: bytes) -> None:
        count[0] += 1
        answered.set()
    node.create_subscription(JointState, f'{ns}/feedforward_torques', on_answer, qos, raw=True)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.02)
    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    msg = joint_state_cdr(0, NAMES, position=[0.1] * 7, velocity=[0.2] * 7)
    exe = Path(sys.executable).parent / 'invdyn_node'
    log = tempfile.TemporaryFile()
    t0 = time.perf_counter()
    proc = subprocess.Popen([str(exe), '--ros-args', '-r', f'__ns:={ns}', '--params-file',
                             str(params)], stdout=subprocess.DEVNULL, stderr=log, env=env)
    try:
        while not answered.wait(0.01):
            if proc.poll() is not None or time.perf_counter() - t0 > 60:
                log.seek(0)
                raise SystemExit(f'invdyn_node did not answer: {log.read().decode()}')
            pub.publish(msg)
        first = time.perf_counter() - t0
        end = time.perf_counter() + settle
        while time.perf_counter() < end:
            pub.publish(msg)
            time.sleep(0.01)
        maps = smaps(proc.pid)
        st = status(proc.pid)
    finally:
        proc.terminate()
        proc.wait(timeout=15)
        stop.set()
        spinner.join()
        node.destroy_node()
    groups: Dict[str, int] = defaultdict(int)
    for path, rss in maps:
        groups[group(path)] += rss
    files: Dict[str, int] = defaultdict(int)
    for path, rss in maps:
        if path.startswith('/'):
            files[path] += rss
    return {'first': first, 'status': st, 'groups': dict(groups), 'files': dict(files),
            'answered': count[0]}


def main() -> int:
    """Parse arguments, run the node ``--runs`` times, print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--settle', type=float, default=3.0)
    ap.add_argument('--top', type=int, default=12, help='largest mapped files printed')
    args = ap.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', '62')
    # Built before any node starts (once after an install): a node that finds it unbuilt runs
    # the Python path while a child builds it (invdyn_ros/node/native_build.py).
    subprocess.run([sys.executable, '-m', 'invdyn_ros.node.native_build'], check=True)
    import rclpy
    import yaml
    rclpy.init()
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        params.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': {
            'robot_description': (ROOT / 'urdf' / 'arm7.urdf').read_text(),
            'tip_link': 'tool0'}}}))
        results = [[], []]
        for _ in range(args.runs):   # alternating: a slow phase of the machine hits both
            for side, lean in enumerate(('0', '')):   # INVDYN_LEAN=0 (lean.py off), default
                env = dict(os.environ, INVDYN_LEAN=lean,
                           INVDYN_MODEL_CACHE=str(Path(tmp) / f'models{lean}'))
                results[side].append(run_once(params, args.settle, env))
    rclpy.try_shutdown()
    print(f'bench_memory: invdyn_node, arm7, {args.runs} runs each (the first with an empty '
          f'model cache), {args.settle:g} s of 100 Hz joint states after the first torque')
    for label, runs in (('INVDYN_LEAN=0', results[0]), ('default', results[1])):
        _print(label, runs, args)
    rss = [sum(r['status']['VmRSS'] for r in runs) / len(runs) / 1024 for runs in results]
    first = [sorted(r['first'] for r in runs)[len(runs) // 2] for runs in results]
    print(f'{"resident memory [MB]":28s}{rss[1]:10.1f} default / {rss[0]:.1f} INVDYN_LEAN=0 '
          f'= {rss[1] / rss[0]:.2f}   aim 200 MB')
    print(f'{"start to first torque [s]":28s}{first[1]:10.2f} default / {first[0]:.2f} '
          f'INVDYN_LEAN=0 = {first[1] / first[0]:.2f}   (medians)')
    return 0


def _print(title: str, results: List[dict], args: argparse.Namespace) -> None:
    mb = 1024.0
    print(f'{title:28s}' + ''.join(f'{"run " + str(k):>10s}' for k in range(1, args.runs + 1)))
    print(f'{"start to first torque [s]":28s}' + ''.join(f'{r["first"]:10.2f}'
                                                         for r in results))
    for key, label in (('VmRSS', 'resident memory [MB]'), ('VmHWM', '  peak [MB]'),
                       ('RssAnon', '  anonymous [MB]'), ('RssFile', '  file-backed [MB]')):
        print(f'{label:28s}' + ''.join(f'{r["status"].get(key, 0) / mb:10.1f}'
                                       for r in results))
    last = results[-1]
    print('last run, Rss by mapping group [MB]:')
    for name, kb in sorted(last['groups'].items(), key=lambda x: -x[1]):
        if kb >= 100:
            print(f'  {name:40s}{kb / mb:8.1f}')
    print(f'last run, the {args.top} largest mapped files [MB]:')
    for path, kb in sorted(last['files'].items(), key=lambda x: -x[1])[:args.top]:
        print(f'  {kb / mb:6.1f}  {path}')


if __name__ == '__main__':
    sys.exit(main())
