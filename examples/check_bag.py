# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The offline check from Python: a bundled bag's reference torques against the model.

Equivalent to ``invdyn_check bags/arm7_excitation --reference-topic /reference_torques``.
Run: ``python examples/check_bag.py``.
"""
from pathlib import Path

from invdyn_ros.bag.check import check, CheckOptions
import numpy as np

BAG = Path(__file__).resolve().parents[1] / 'bags' / 'arm7_excitation'


def main() -> None:
    """Print the per-joint RMS difference [N m] between the bag's torques and the model's."""
    result = check(CheckOptions(bag=str(BAG), reference_topic='/reference_torques'))
    s = result.summary
    rms = np.sqrt(s.sq_err / max(s.count, 1))
    print(f'{s.count} joint states, model from {result.robot!r}')
    for name, value in zip(result.joint_names, rms):
        print(f'{name:10} RMS {value:.3g} N m')
    assert np.all(rms < 1e-6), rms


if __name__ == '__main__':
    main()
