# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The offline tools' optional dependencies, imported when a feature needs one.

The node needs none of them (package.xml lists what it runs on); ``pip install
invdyn_ros[tools]`` installs them all: matplotlib (``--plot``, ``--trend``), scipy
(invdyn_excite's optimiser) and tqdm (a progress bar on a terminal).
"""
from __future__ import annotations

import importlib
from types import ModuleType
from typing import Optional

from invdyn_ros.errors import BagError

EXTRA = 'invdyn_ros[tools]'


def load(name: str, feature: str) -> ModuleType:
    """Return module ``name``; BagError naming ``feature`` and the extra when it is missing."""
    try:
        return importlib.import_module(name)
    except ImportError:
        top = name.split('.')[0]
        raise BagError(f'{feature} needs {top}, which is not installed (pip install {top}, or '
                       f'pip install {EXTRA} for every tool)') from None


def maybe(name: str) -> Optional[ModuleType]:
    """Return module ``name``, or None when it is not installed (a nicety, not a feature)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


__all__ = ['EXTRA', 'load', 'maybe']
