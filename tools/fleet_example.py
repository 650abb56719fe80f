# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
doc/fleet.md's example: ten nights of one arm's logs, one of them corrupt, checked at once.

Bags come from the fleet tests' generator (test/support/bagfactory.nightly_bag): the same 5 s
test motion of arm7 at 500 Hz each night, efforts from Pinocchio plus a viscous friction on
joint2 that grows by 0.5 N m s/rad a night and a Coulomb friction on joint4 that grows by 0.3 N m
a night. Writes out/fleet_example/logs/, prints the summary table and writes
doc/figures/fleet_trend.png with each bag's identified friction (--trend-identify). Usage:
`python -m tools.fleet_example`.
"""
from pathlib import Path
import shutil
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test' / 'support'))

from bagfactory import nightly_bag  # noqa: E402, I100
from invdyn_ros import RobotModel  # noqa: E402
from invdyn_ros.cli.check import main as check_main  # noqa: E402


def main() -> int:
    """Make the logs, run invdyn_check over them; return its exit status."""
    xml = (ROOT / 'urdf' / 'arm7.urdf').read_text()
    model = RobotModel.from_urdf_string(xml)
    logs = ROOT / 'out' / 'fleet_example' / 'logs'
    shutil.rmtree(logs, ignore_errors=True)
    for night in range(10):
        nightly_bag(logs / f'arm7_night{night:02d}', model, xml, night, seconds=5.0,
                    friction=0.5, coulomb=0.3)
    broken = logs / 'arm7_night10'
    shutil.copytree(logs / 'arm7_night09', broken)
    mcap = broken / 'arm7_night09.mcap'
    mcap.write_bytes(mcap.read_bytes()[:4000])  # cut short before the first joint state
    (ROOT / 'doc' / 'figures').mkdir(parents=True, exist_ok=True)
    return check_main([str(logs.relative_to(ROOT)), '--jobs', '2', '--trend',
                       str(Path('doc') / 'figures' / 'fleet_trend.png'), '--trend-identify'])


if __name__ == '__main__':
    sys.exit(main())
