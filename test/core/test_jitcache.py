# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Cached kernels are dropped when any kernel module changes, and kept otherwise."""
from pathlib import Path

from invdyn_ros.core.kernels.jitcache import invalidate_stale_cache, STAMP_NAME


def test_cache_dropped_only_when_sources_change(tmp_path: Path):
    (tmp_path / 'dynamics.py').write_text('A = 1\n')
    (tmp_path / 'crba.py').write_text('B = 2\n')
    cache = tmp_path / '__pycache__'
    cache.mkdir()
    kernel = cache / 'crba._crba_body-60.py311.nbc'
    index = cache / 'crba._crba_body-60.py311.nbi'
    other = cache / 'model.cpython-311.pyc'
    for path in (kernel, index, other):
        path.write_bytes(b'x')
    assert invalidate_stale_cache(tmp_path)          # first sight: no stamp yet
    assert not kernel.exists() and not index.exists() and other.exists()
    assert (cache / STAMP_NAME).exists()
    kernel.write_bytes(b'x')
    assert not invalidate_stale_cache(tmp_path)      # unchanged sources keep the cache
    assert kernel.exists()
    (tmp_path / 'dynamics.py').write_text('A = 3\n')  # an edit of the helpers' module alone
    assert invalidate_stale_cache(tmp_path)
    assert not kernel.exists() and other.exists()
