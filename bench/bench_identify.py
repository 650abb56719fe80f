# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_identify on real data (fit on one run, validate on another) and its speed.

1. KUKA LWR4+ (../shared/realdata/kuka_lwr4, FloBaRoID, LGPL-3.0; not in the package): fit on
   run1, validate on run2, with the URDF the data came with. Printed per joint: the validation
   RMS of measured − model after identification ÷ before (the URDF model), and their mean.
2. Speed: 20 s of a 7-DoF arm at 1 kHz (a synthetic bag made here: arm7 with changed inertials,
   friction, armature and 1 % noise), the whole identify() call (bag reading included), after
   one warm-up on a short bag (numba's on-disk cache loaded); best of two, wall and CPU time
   (all threads: on a machine shared with other work the wall time is the larger).
"""
import argparse
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test' / 'support'))   # the synthetic bags' generator

from ident_bags import make_identification_bag, true_robot  # noqa: E402, I100
from invdyn_ros.bag.identify.fit import (  # noqa: E402
    DEFAULT_TERMS, identify, IdentifyOptions,
)
from invdyn_ros.core.kernels import quiet_idle_threads  # noqa: E402
from realdata import realdata  # noqa: E402


def kuka(data: Path, terms, out: Path) -> None:
    """Fit on run1, validate on run2; print the per-joint ratios and the mean."""
    urdf = data / 'kuka_lwr4_centroepiaggio.urdf'
    start = time.perf_counter()
    result = identify(IdentifyOptions(bags=(str(data / 'run1'),), urdf=str(urdf),
                                      output=str(out), validate=(str(data / 'run2'),),
                                      identify=tuple(terms)))
    took = time.perf_counter() - start
    val = result.validation
    ratio = val.rms_after / val.rms_before
    print(f'KUKA LWR4+ run1 -> run2, --identify {",".join(terms)}: {result.fit.samples} fit / '
          f'{val.samples} validation samples, condition number {result.condition_number:.0f}, '
          f'{took:.2f} s')
    print(f'  {"joint":<12} {"before":>8} {"after":>8} {"after/before":>12}   '
          '(validation RMS, N m)')
    for j, name in enumerate(result.joint_names):
        print(f'  {name:<12} {val.rms_before[j]:8.4f} {val.rms_after[j]:8.4f} {ratio[j]:12.3f}')
    print(f'  {"mean":<12} {"":8} {"":8} {np.mean(ratio):12.3f}   (every joint: limit 1.0, goal '
          f'0.8; mean: limit 0.75, goal 0.6)')
    print(f'  worst joint {np.max(ratio):.3f}, mean {np.mean(ratio):.3f}')


def speed(tmp: Path, duration: float, rate: float, terms) -> None:
    """Time identify() on a synthetic 7-DoF bag of ``duration`` s at ``rate`` Hz."""
    xml = (ROOT / 'urdf' / 'arm7.urdf').read_text()
    robot = true_robot(xml, seed=3)
    make_identification_bag(tmp / 'warm', xml, robot, duration=2.0, rate=rate, seed=5)
    make_identification_bag(tmp / 'big', xml, robot, duration=duration, rate=rate, seed=0)
    urdf = str(ROOT / 'urdf' / 'arm7.urdf')

    def run(bag):
        return identify(IdentifyOptions(bags=(str(tmp / bag),), urdf=urdf,
                                        output=str(tmp / 'p.yaml'), identify=tuple(terms)))

    cold = time.perf_counter()
    run('warm')
    cold = time.perf_counter() - cold
    times, cpu = [], []
    for _ in range(2):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = run('big')
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    best = int(np.argmin(times))
    print(f'speed: identify {",".join(terms)} on {result.fit.samples} joint states ({duration:g} '
          f's at {rate:g} Hz, 7 joints, {result.parameters.robot}): {times[best]:.2f} s wall, '
          f'{cpu[best]:.2f} s CPU (limit 10 s, goal 3 s); a 2 s bag before it: {cold:.2f} s')


def main() -> None:
    """Run both parts and print their lines."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--kuka', type=Path, default=realdata('kuka_lwr4'),
                        help='directory with run1/, run2/ and the URDF')
    parser.add_argument('--identify', default=','.join(DEFAULT_TERMS))
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--rate', type=float, default=1000.0)
    opts = parser.parse_args()
    terms = opts.identify.split(',')
    with tempfile.TemporaryDirectory() as tmp:
        if opts.kuka is None:
            print('KUKA LWR4+: no ../shared/realdata/kuka_lwr4 here (give --kuka DIR); skipped')
        else:
            kuka(opts.kuka, terms, Path(tmp) / 'kuka.yaml')
        speed(Path(tmp), opts.duration, opts.rate, terms)


if __name__ == '__main__':
    quiet_idle_threads()   # as the executables do
    main()
