# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""ament_pep257 over the package, as every ament_python package runs it."""
from pathlib import Path

from optional import NO_LINTER
import pytest

main = pytest.importorskip('ament_pep257.main', reason=NO_LINTER.format('ament_pep257')).main
ROOT = Path(__file__).resolve().parents[2]
PATHS = ['invdyn_ros', 'test', 'bench', 'launch', 'tools', 'setup.py']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    paths = [str(ROOT / p) for p in PATHS if (ROOT / p).exists()]
    rc = main(argv=paths)
    assert rc == 0, 'Found code style errors / warnings'
