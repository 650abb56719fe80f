# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_sim in real time at 1 kHz against the same loop in lock step (the anchor).

The bundled 7-DoF arm follows one trajectory (q0 + A(1 − cos 2πft)/2 per joint, 0.5 Hz, the
duration given) with PD + full feed-forward from invdyn_node, both as the console scripts over
loopback DDS. Printed: the share of steps whose own answer (the feed-forward stamped with
that state) arrived within the period, those that used an older answer (late) or none
(missed), the loop's own overruns, and the RMS tracking error, beside lock-step's, whose every
step waits for its answer; the ratio of the two errors is what real time costs in tracking.
"""
import argparse
import os
from pathlib import Path
import sys
import tempfile

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from invdyn_ros.sim import loop  # noqa: E402

JOINTS = [f'joint{k}' for k in range(1, 8)]
Q0 = [0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.5]
AMPLITUDE = [0.6, 0.4, 0.5, 0.5, 0.8, 0.6, 1.0]


def main() -> int:
    """Run both clocks on one trajectory; print one line each and their ratio."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--duration', type=float, default=10.0, help='trajectory length [s]')
    p.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 63)))
    args = p.parse_args()
    urdf = (ROOT / 'urdf' / 'arm7.urdf').read_text(encoding='utf-8')
    traj = loop.smooth_trajectory(JOINTS, Q0, AMPLITUDE, 0.5, args.duration)
    results = {}
    with tempfile.TemporaryDirectory(prefix='bench_sim_') as tmp:
        for clock in ('lock_step', 'real_time'):
            trial = loop.Trial(clock, 'full', sim={'clock': clock})
            results[clock] = loop.run_trial(trial, urdf, traj, Path(tmp), args.domain_id)
    for clock, rep in results.items():
        c, o = rep['counts'], loop.overall(rep)
        steps = max(c['steps'], 1)
        print(f'bench_sim {clock:9}: 1000 Hz, {c["steps"]} steps: own answer in time '
              f'{100 * c["in_time"] / steps:.2f} %, late {100 * c["late"] / steps:.2f} %, missed '
              f'{100 * c["missed"] / steps:.2f} %, overruns {c["overruns"]}; RMS tracking error '
              f'{o["rms"] * 1e3:.4f} mrad (worst joint {o["worst_rms"] * 1e3:.4f}, max '
              f'{o["max"] * 1e3:.4f})')
        d = rep['answer_delay_us']
        print(f'bench_sim {clock:9}: answer delay (state published -> answer in the sim) p50 '
              f'{d["p50"]:.0f} us, p99 {d["p99"]:.0f} us, p99.9 {d["p99.9"]:.0f} us, max '
              f'{d["max"]:.0f} us')
    ratio = loop.overall(results['real_time'])['rms'] / loop.overall(results['lock_step'])['rms']
    print(f'bench_sim real_time / lock_step RMS tracking error: {ratio:.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
