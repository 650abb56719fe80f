# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Developer tools beside the package: the demo, the bag makers, the mutation run.

The bag makers compute reference torques with the tests' Pinocchio oracle
(test/support/pin_oracle.py), so test/support is put on the path of a ``python -m tools.*``.
"""
from pathlib import Path
import sys

_SUPPORT = str(Path(__file__).resolve().parents[1] / 'test' / 'support')
if _SUPPORT not in sys.path:
    sys.path.append(_SUPPORT)
