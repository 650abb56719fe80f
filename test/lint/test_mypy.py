# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""mypy --strict over core, description, live and errors, as make lint runs it."""
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]
PATHS = ['invdyn_ros/core', 'invdyn_ros/description', 'invdyn_ros/live', 'invdyn_ros/errors.py']


@pytest.mark.linter
@pytest.mark.mypy
def test_mypy_strict():
    pytest.importorskip('mypy', reason='mypy is not installed (it is in requirements-dev.txt)')
    # Its own process, from the repository root: setup.cfg's [mypy] sections configure it.
    run = subprocess.run([sys.executable, '-m', 'mypy', '--strict', *PATHS], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f'mypy --strict found errors:\n{run.stdout}{run.stderr}'
