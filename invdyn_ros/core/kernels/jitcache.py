# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Keep numba's on-disk cache of the kernels consistent across the kernel modules.

numba keys a cached kernel on its own source file's time stamp only, but the kernels in ``crba``
(and ``batch``) inline helpers and constants from ``dynamics``, ``momentum`` and ``wrench`` those
of ``coriolis`` (and ``joint_terms``): after an edit of dynamics.py alone they would load stale
machine code. A hash over all kernel sources, kept beside the cache, drops
every cached kernel of these modules when any of them changed. A read-only install cannot have
been edited in place, so there the check quietly does nothing.
"""
import hashlib
from pathlib import Path

KERNEL_MODULES = ('dynamics', 'crba', 'batch', 'joint_terms', 'coriolis', 'momentum',
                  'wrench')
STAMP_NAME = 'invdyn_kernels.sha256'


def invalidate_stale_cache(package_dir: Path) -> bool:
    """Delete cached kernels in ``package_dir/__pycache__`` if the sources changed; say if so."""
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        path = package_dir / f'{name}.py'
        if path.exists():
            digest.update(path.read_bytes())
    cache_dir = package_dir / '__pycache__'
    stamp = cache_dir / STAMP_NAME
    try:
        if stamp.read_text() == digest.hexdigest():
            return False
    except OSError:
        pass
    try:
        cache_dir.mkdir(exist_ok=True)
        for path in cache_dir.iterdir():
            if path.suffix in ('.nbi', '.nbc') and path.name.split('.')[0] in KERNEL_MODULES:
                path.unlink()
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return True
