# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""ament_flake8 over the package, as every ament_python package runs it."""
from pathlib import Path

from optional import NO_LINTER
import pytest

main_with_errors = pytest.importorskip(
    'ament_flake8.main', reason=NO_LINTER.format('ament_flake8')).main_with_errors
ROOT = Path(__file__).resolve().parents[2]
PATHS = ['invdyn_ros', 'test', 'bench', 'launch', 'tools', 'setup.py']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    paths = [str(ROOT / p) for p in PATHS if (ROOT / p).exists()]
    rc, errors = main_with_errors(argv=paths)
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
