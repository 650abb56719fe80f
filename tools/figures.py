# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The manual's figures, made again from data the repository makes itself: ``make figures``.

- ``doc/figures/check.png``: invdyn_check on the bundled ``bags/arm7_excitation`` (the model's
  torques against the bag's Pinocchio reference);
- ``doc/figures/fleet_trend.png``: ten nights of one arm's logs, checked as a fleet with the
  friction identified per bag (``tools/fleet_example.py``);
- ``doc/figures/identification.png``: invdyn_identify on a 20 s bag of arm7 with known friction,
  armature and inertial errors (test/support/ident_bags.py), validated on another run;
- ``doc/figures/sim_tracking.png`` with ``--sim``: ``make sim``'s tracking errors (3 minutes).

Usage: ``python -m tools.figures [--sim]`` from the repository root.
"""
import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / 'doc' / 'figures'
sys.path.insert(0, str(ROOT / 'test' / 'support'))

from ident_bags import make_identification_bag, true_robot  # noqa: E402, I100
from invdyn_ros.cli.check import main as check_main  # noqa: E402
from invdyn_ros.cli.identify import main as identify_main  # noqa: E402


def main() -> int:
    """Write every figure; return 0, or the first failing step's exit status."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--sim', action='store_true', help="also run make sim's loop for its plot")
    args = p.parse_args()
    FIGURES.mkdir(parents=True, exist_ok=True)
    os.chdir(ROOT)
    rc = check_main(['bags/arm7_excitation', '--reference-topic', '/reference_torques',
                     '--plot', str(FIGURES / 'check.png')])
    if rc:
        return rc
    # The fleet holds one corrupt bag on purpose: its check reports it and exits non-zero.
    trend = FIGURES / 'fleet_trend.png'
    before = trend.stat().st_mtime_ns if trend.exists() else 0
    subprocess.run([sys.executable, '-m', 'tools.fleet_example'], cwd=ROOT)
    if not trend.exists() or trend.stat().st_mtime_ns == before:
        print('figures: tools.fleet_example wrote no trend plot', file=sys.stderr)
        return 1
    urdf = ROOT / 'urdf' / 'arm7.urdf'
    robot = true_robot(urdf.read_text(encoding='utf-8'), seed=3)
    with tempfile.TemporaryDirectory(prefix='invdyn_figures_') as tmp:
        fit, val = Path(tmp) / 'fit', Path(tmp) / 'val'
        make_identification_bag(fit, urdf.read_text(encoding='utf-8'), robot, duration=20.0,
                                seed=0)
        make_identification_bag(val, urdf.read_text(encoding='utf-8'), robot, duration=8.0,
                                seed=1)
        rc = identify_main([str(fit), '--urdf', str(urdf), '--identify',
                            'friction,armature,inertial', '--validate', str(val), '-o',
                            str(Path(tmp) / 'params.yaml'), '--plot',
                            str(FIGURES / 'identification.png')])
    if rc:
        return rc
    if args.sim:
        rc = subprocess.run([sys.executable, '-m', 'invdyn_ros.sim.loop', '--plot',
                             str(FIGURES / 'sim_tracking.png')], cwd=ROOT).returncode
    return rc


if __name__ == '__main__':
    sys.exit(main())
