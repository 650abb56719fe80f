# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Where the benchmarks find the real-robot development data: ``../shared/realdata`` beside the clone.

The data (the KUKA LWR4+ recordings, from FloBaRoID, LGPL-3.0) is never copied into the package;
a clone without it runs each benchmark on the bundled bags instead and says so.
"""
from pathlib import Path
from typing import Optional

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root (this file is bench/realdata.py)."""


def realdata(name: str) -> Optional[Path]:
    """Return ``../shared/realdata/<name>`` beside the repository if it is there, else None."""
    path = ROOT.parent / 'shared' / 'realdata' / name
    return path if path.is_dir() else None
