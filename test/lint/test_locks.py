# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The lock files pin every requirement of their ranges, within those ranges (`make lock`).

A requirement added to a requirements*.txt without `make lock` would be missing from the venvs
that CI and `make venv` build; a range narrowed without it would leave a pin outside it.
"""
from pathlib import Path
import re
from typing import Dict, List

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
import pytest

ROOT = Path(__file__).resolve().parents[2]
LOCKS = {'requirements-dev.txt': 'requirements-dev.lock',
         'requirements-numpy1.txt': 'requirements-numpy1.lock'}


def ranges(path: Path) -> List[Requirement]:
    """Return the requirements of ``path`` and of the files it includes with ``-r``."""
    found: List[Requirement] = []
    for line in path.read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if line.startswith('-r '):
            found += ranges(path.parent / line[3:].strip())
        elif line:
            found.append(Requirement(line))
    return found


def pins(path: Path) -> Dict[str, str]:
    """Return {canonical name: version} of a lock file."""
    return {canonicalize_name(m[1]): m[2]
            for m in re.finditer(r'^([A-Za-z0-9_.\-]+)==(\S+)', path.read_text(), re.M)}


@pytest.mark.parametrize('source', sorted(LOCKS))
def test_lock_pins_every_requirement_within_its_range(source):
    lock = ROOT / LOCKS[source]
    pinned = pins(lock)
    assert '--hash=sha256:' in lock.read_text() and 'make lock' in lock.read_text()
    for req in ranges(ROOT / source):
        name = canonicalize_name(req.name)
        assert name in pinned, f'{lock.name}: {req.name} is not pinned: run make lock'
        assert req.specifier.contains(pinned[name], prereleases=True), (
            f'{lock.name}: {req.name}=={pinned[name]} is outside {req}: run make lock')
