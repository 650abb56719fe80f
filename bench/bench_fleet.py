# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_check at fleet scale: wall time for many bags, and peak memory against bag length.

Bags (made in a temporary directory, deleted after): a 7-DoF arm at 1 kHz, joint states with
effort and the robot description (accelerations estimated from the velocities), as in the
issue's measurement. Wall time: 8 bags of 60 s checked by fresh `invdyn_check DIR --json`
processes with --jobs 1, --jobs 2, and --ray on a local Ray cluster of 2 workers (loopback
only, in a network namespace of its own; the cluster's start is not counted). Peak RSS: one
`invdyn_check BAG --json` process per bag of 60, 240 and 960 s (and 3600 s with --hour), beside
the floor: a process that imports the same and computes one sample. And the 960 s bag unsplit
on --jobs 1 against --range-seconds 240 (4 time-range tasks) on --jobs 2.
"""
import argparse
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test' / 'support')]

from bagfactory import BagMaker, excitation, fast_joint_state_bag  # noqa: E402, I100
from invdyn_ros import RobotModel  # noqa: E402
from invdyn_ros.core.kernels import quiet_idle_threads  # noqa: E402
import ray_local  # noqa: E402

# The peak is VmHWM (this process image's high-water mark). getrusage's ru_maxrss would count
# the forked copy of the parent before exec, i.e. the bench's own size.
PEAK = ('import sys\nprint([ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")][0]'
        ', file=sys.stderr)\n')
RSS = ('import sys\nfrom invdyn_ros.cli.check import main\nrc = main(sys.argv[1:])\n' + PEAK
       + 'sys.exit(rc)\n')
FLOOR = ('import sys\nfrom pathlib import Path\nimport numpy as np\n'
         'import invdyn_ros.bag.check, invdyn_ros.bag.fleet\n'
         'from invdyn_ros import RobotModel\n'
         'm = RobotModel.from_urdf_string(Path(sys.argv[1]).read_text())\n'
         'm.inverse_dynamics(np.zeros((2, 7)), np.zeros((2, 7)), np.zeros((2, 7)))\n' + PEAK)
CHECK = [sys.executable, '-m', 'invdyn_ros.cli.check']


def make(path: Path, model, xml: str, seconds: float, day: int = 0) -> Path:
    """Write a bag of `seconds` at 1 kHz starting `day` days after T0."""
    traj = excitation(7, duration=seconds, rate=1000.0, jitter=0.2, amplitude=0.3, seed=day)
    return fast_joint_state_bag(path, model, traj, xml=xml,
                                start_ns=BagMaker.T0 + day * 86400 * 10 ** 9)


def peak_mb(cmd) -> tuple[float, float]:
    """Run a Python snippet command; return (its peak RSS [MB], wall time [s])."""
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    took = time.perf_counter() - start
    line = [ln for ln in done.stderr.splitlines() if ln.startswith('VmHWM')]
    if not line:
        raise SystemExit(f'bench_fleet: {cmd} failed: {done.stderr[-2000:]}')
    return int(line[-1].split()[1]) / 1024, took


def wall(cmd) -> float:
    """Return the wall time [s] of a command that must print a JSON list of checked bags."""
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    took = time.perf_counter() - start
    items = json.loads(done.stdout)
    if done.returncode or any(i['error'] for i in items):
        raise SystemExit(f'bench_fleet: {cmd} failed: {done.stderr[-2000:]}')
    return took


def main() -> None:
    """Make the bags, time and measure, print the lines."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--bags', type=int, default=8, help='bags for the wall times')
    parser.add_argument('--hour', action='store_true', help='also a 3600 s bag for the RSS')
    opts = parser.parse_args()
    xml_path = ROOT / 'urdf' / 'arm7.urdf'
    xml = xml_path.read_text()
    model = RobotModel.from_urdf_string(xml)
    with tempfile.TemporaryDirectory(prefix='bench_fleet') as tmp:
        fleet = Path(tmp) / 'fleet'
        for day in range(opts.bags):
            make(fleet / f'night{day}', model, xml, 60.0, day)
        samples = opts.bags * 60_000
        print(f'bench_fleet: {opts.bags} bags of 60 s (7-DoF, 1 kHz, {samples} joint states), '
              f'fresh invdyn_check processes, accelerations estimated; {os.cpu_count()} CPUs, '
              f'load average {os.getloadavg()[0]:.1f} before')
        base = wall(CHECK + [str(fleet), '--json', '--jobs', '1'])
        print(f'  --jobs 1:             {base:7.2f} s  {base / samples * 1e6:6.1f} us/sample')
        two = wall(CHECK + [str(fleet), '--json', '--jobs', '2'])
        print(f'  --jobs 2:             {two:7.2f} s  {two / samples * 1e6:6.1f} us/sample   '
              f'ratio to --jobs 1: {two / base:.2f}')
        done = ray_local.run(2, CHECK + [str(fleet), '--json', '--ray', '{address}'])
        took = [ln for ln in done.stderr.splitlines() if ln.startswith('ray_local:')]
        if done.returncode or not took:
            print(f'  --ray (2 workers):    failed: {done.stderr[-1500:]}')
        else:
            ray_s = float(took[-1].split()[-2])
            print(f'  --ray (2 workers):    {ray_s:7.2f} s  {ray_s / samples * 1e6:6.1f} '
                  f'us/sample   ratio to --jobs 1: {ray_s / base:.2f}  (local cluster on '
                  f'127.0.0.1{"" if ray_local.loopback_only() else ", own netns"}; its start '
                  'not counted)')
        shutil.rmtree(fleet)
        floor, _ = peak_mb([sys.executable, '-c', FLOOR, str(xml_path)])
        print(f'  peak RSS, one bag per process (floor: imports + one sample = {floor:.0f} MB)')
        for seconds in (60, 240, 960) + ((3600,) if opts.hour else ()):
            bag = make(Path(tmp) / f'long{seconds}', model, xml, float(seconds))
            size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
            mb, took = peak_mb([sys.executable, '-c', RSS, str(bag), '--json'])
            print(f'    {seconds:5d} s bag ({size:6.0f} MB MCAP): {mb:6.0f} MB peak RSS, '
                  f'{mb - floor:5.0f} MB above the floor, {took:6.1f} s')
            if seconds == 960:  # the same bag as 4 time-range tasks on 2 processes
                folder = Path(tmp) / 'split'
                folder.mkdir()
                bag.rename(folder / bag.name)
                whole = wall(CHECK + [str(folder), '--json', '--jobs', '1'])
                split = wall(CHECK + [str(folder), '--json', '--jobs', '2',
                                      '--range-seconds', '240'])
                print(f'      the 960 s bag, --jobs 1: {whole:6.1f} s; --jobs 2 --range-seconds '
                      f'240 (4 tasks): {split:6.1f} s, ratio {split / whole:.2f}')
                bag = folder
            shutil.rmtree(bag)


if __name__ == '__main__':
    quiet_idle_threads()   # as the executables do
    main()
