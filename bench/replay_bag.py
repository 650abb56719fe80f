# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
bench_node's replay: a real robot's joint states as a 1 kHz bag, played into invdyn_node.

The KUKA LWR4+ recordings in ../shared/realdata/kuka_lwr4 beside the clone (development data,
never copied into the package) are sampled at about 200 Hz; :func:`resample` interpolates
position, velocity and measured effort linearly onto a 1 kHz grid of header stamps and writes
them to a temporary MCAP bag with one topic, /joint_states. Without that data the bundled arm7
excitation bag (500 Hz) is resampled the same way.
"""
from pathlib import Path
import signal
import struct
import subprocess
import sys
import time
from typing import List, Tuple

from invdyn_ros.bag.bagio import BagReader, BagWriter
from invdyn_ros.bag.bagio.msgs import JOINT_STATE, joint_state_cdr
import numpy as np
from realdata import realdata, ROOT
import yaml


def console(name: str) -> List[str]:
    """Return the command of this venv's console script ``name``."""
    return [str(Path(sys.executable).parent / name)]


def source() -> Tuple[Path, str, str]:
    """Return (bag, URDF text, description) of the joint states to replay."""
    kuka = realdata('kuka_lwr4')
    if kuka is not None and (kuka / 'run1').is_dir():
        return (kuka / 'run1', (kuka / 'kuka_lwr4_centroepiaggio.urdf').read_text(),
                'KUKA LWR4+ run1 (real, ~200 Hz)')
    return (ROOT / 'bags' / 'arm7_excitation', (ROOT / 'urdf' / 'arm7.urdf').read_text(),
            'bundled arm7_excitation (simulated, 500 Hz)')


def resample(bag: Path, out: Path, rate: float = 1000.0) -> Tuple[int, float, int]:
    """Write ``bag``'s /joint_states at ``rate`` [Hz] to ``out``; return (states, s, source n)."""
    with BagReader(bag) as reader:
        msgs = [reader.deserialize(raw, '/joint_states')
                for _, _, raw in reader.messages(['/joint_states'])]
    names = list(msgs[0].name)
    t = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs])
    fields = {f: np.array([getattr(m, f) for m in msgs], dtype=float)
              for f in ('position', 'velocity', 'effort')}
    grid = np.arange(t[0], t[-1], int(round(1e9 / rate)), dtype=np.int64)
    values = {f: np.column_stack([np.interp(grid, t, x[:, j]) for j in range(x.shape[1])])
              for f, x in fields.items() if x.ndim == 2 and x.shape[1] == len(names)}
    with BagWriter(out) as writer:
        writer.add_topic('/joint_states', JOINT_STATE)
        for k, stamp in enumerate(grid):
            writer.write('/joint_states', int(stamp), joint_state_cdr(
                int(stamp), names, **{f: v[k] for f, v in values.items()}))
    return len(grid), (grid[-1] - grid[0]) * 1e-9, len(msgs)


def _wait(what: str, predicate, proc, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit(f'bench replay: no {what}')
        time.sleep(0.05)


def replay(driver, tmp: Path, tag: str) -> dict:
    """
    Replay the 1 kHz bag at 1x into a fresh invdyn_node; return what was sent and answered.

    invdyn_play plays with its default options, invdyn_record records the node's answers.
    ``driver`` is an rclpy node of the bench (for graph queries only).
    """
    bag, urdf, what = source()
    played = tmp / 'replay_1khz'
    count, seconds, source_count = resample(bag, played)
    params = tmp / 'replay.yaml'
    params.write_text(yaml.safe_dump({'/**/inverse_dynamics': {'ros__parameters': {
        'robot_description': urdf}}}))
    ns = f'/{tag}_replay'
    answers_topic = f'{ns}/feedforward_torques'
    node = subprocess.Popen(console('invdyn_node') + [
        '--ros-args', '-r', f'__ns:={ns}', '-r', 'joint_states:=/joint_states',
        '--params-file', str(params)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    recorder = player = None
    try:
        _wait('replay node', lambda: driver.count_subscribers('/joint_states') > 0
              and driver.count_publishers(answers_topic) > 0, node)
        recorded = tmp / 'replay_answers'
        recorder = subprocess.Popen(console('invdyn_record') + [
            '-o', str(recorded), answers_topic, '--idle-timeout', '3', '--duration',
            str(seconds + 90)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _wait('recorder', lambda: driver.count_subscribers(answers_topic) > 0, recorder)
        player = subprocess.run(console('invdyn_play') + [str(played)], capture_output=True,
                                text=True, timeout=seconds + 120)
        recorder.wait(timeout=120)
    finally:
        for proc in (recorder, node):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=20)
    with BagReader(played) as reader:
        sent = {struct.unpack_from('<iI', reader.cdr(raw, t), 4)
                for t, _, raw in reader.messages(['/joint_states'])}
    with BagReader(recorded) as reader:
        got = {struct.unpack_from('<iI', reader.cdr(raw, t), 4)
               for t, _, raw in reader.messages([answers_topic])}
    waited = [line for line in player.stderr.splitlines() if 'matched' in line]
    return {'what': what, 'source_count': source_count, 'count': count, 'seconds': seconds,
            'sent': len(sent), 'answered': len(sent & got), 'player': waited}
