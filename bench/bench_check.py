# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Time invdyn_check against plainly reading and deserialising the same bag.

The bag (made in a temporary directory) holds 20 s of a 7-DoF arm at 1 kHz: joint states with
effort, desired accelerations, tip wrenches, reference torques and the robot description. Both
sides run in this process after one warm-up each (file cache and numba's on-disk cache filled),
best of three; a second pair of lines times fresh interpreters, imports included.
"""
import argparse
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test' / 'support')]

from bagfactory import excitation, make_bag, wrenches  # noqa: E402, I100
from invdyn_ros import RobotModel  # noqa: E402
from invdyn_ros.bag.check.checker import check  # noqa: E402
from invdyn_ros.cli.check import build_parser, options  # noqa: E402
from invdyn_ros.core.kernels import quiet_idle_threads  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.typesys import get_typestore, Stores  # noqa: E402

STARTUP = ('import numpy as np\nfrom invdyn_ros import RobotModel\nimport invdyn_ros.bag.check\n'
           'from pathlib import Path\n'
           'm = RobotModel.from_urdf_file(Path("urdf/arm7.urdf"), tip_link="tool0")\n'
           'm.inverse_dynamics(np.zeros((2, 7)), np.zeros((2, 7)), np.zeros((2, 7)), '
           'np.zeros((2, 6)))\n')
BASELINE = (
    'import sys\nfrom pathlib import Path\nfrom rosbags.highlevel import AnyReader\n'
    'with AnyReader([Path(sys.argv[1])]) as r:\n'
    '    for c, t, raw in r.messages():\n'
    '        r.deserialize(raw, c.msgtype)\n')


def read_and_deserialise(path: Path) -> int:
    """Read every message of the bag and deserialise it; return the count."""
    count = 0
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            count += 1
    return count


def best_of(fn, repeat: int = 3) -> float:
    """Return the fastest of `repeat` runs of fn() [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    """Build the bag, time both sides, print the lines and the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=20.0, help='bag length [s]')
    parser.add_argument('--rate', type=float, default=1000.0, help='joint state rate [Hz]')
    opts = parser.parse_args()
    xml = (ROOT / 'urdf' / 'arm7.urdf').read_text()
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    traj = excitation(7, duration=opts.duration, rate=opts.rate, jitter=0.2, amplitude=0.3)
    with tempfile.TemporaryDirectory() as tmp:
        path = make_bag(Path(tmp) / 'bench', model, traj, xml=xml,
                        wrench=wrenches(len(traj.t)), wrench_frame='tool0',
                        reference_topic='/reference_torques')
        count = read_and_deserialise(path)
        runs = {
            'check (accel topic)': options(build_parser().parse_args([str(path)])),
            'check (estimated accel)': options(build_parser().parse_args(
                [str(path), '--accel-source', 'estimate'])),
            'check (--reference-topic)': options(build_parser().parse_args(
                [str(path), '--reference-topic', '/reference_torques'])),
        }
        for args in runs.values():
            check(args)
        base = best_of(lambda: read_and_deserialise(path))
        size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
        print(f'bench_check: {len(traj.t)} joint states, {count} messages, {size:.1f} MB MCAP '
              f'({opts.duration:g} s at {opts.rate:g} Hz, arm7)')
        print(f'  read + deserialise all messages: {base * 1e3:8.1f} ms')
        for name, args in runs.items():
            took = best_of(lambda: check(args))
            print(f'  {name + ":":32s} {took * 1e3:8.1f} ms   ratio {took / base:.2f} '
                  f'(limit 1.50)')
        cold_base = _cold([sys.executable, '-c', BASELINE, str(path)])
        cold_check = _cold([sys.executable, '-m', 'invdyn_ros.cli.check', str(path), '--json'])
        startup = _cold([sys.executable, '-c', STARTUP]) - _cold([sys.executable, '-c',
                                                                  'import rosbags.highlevel'])
        print(f'  fresh interpreter, read + deserialise: {cold_base * 1e3:8.1f} ms')
        print(f'  fresh interpreter, invdyn_check --json: {cold_check * 1e3:7.1f} ms   ratio '
              f'{cold_check / cold_base:.2f}, of which {startup * 1e3:.0f} ms start-up '
              f'(importing invdyn_ros: numba, yourdfpy -> trimesh, scipy; loading the kernels)')
        assert np.isfinite(base)


def _cold(cmd) -> float:
    """Return the best of three wall times [s] of a subprocess."""
    def run():
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
    return best_of(run)


if __name__ == '__main__':
    quiet_idle_threads()   # as the executables do
    main()
