# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Keep numba's on-disk cache of the kernels consistent across the kernel modules.

numba keys a cached kernel on its own source file's time stamp only, but the kernels in ``crba``
and ``batch`` inline helpers from ``dynamics``, and all of them compile the column constants of
``layout`` in: after an edit of one module alone the others would load stale machine code. A
hash over every module of the kernels' package, kept beside the cache, drops every cached
kernel of the package when any of them changed. A read-only install cannot have been edited in
place, so there the check quietly does nothing.

Importing touches no file: the check runs once per process, the first time a model is built
(:func:`ensure_fresh_cache`, called by ``RobotModel``), before any kernel is loaded. numba's
decorators only probe at import that ``__pycache__`` is writable (an unnamed temporary file);
each kernel's cache is read on its first call.
"""
import hashlib
from pathlib import Path
import threading
from typing import Optional, Sequence

STAMP_NAME = 'invdyn_kernels.sha256'
KERNELS_DIR = Path(__file__).resolve().parent
"""The kernels' package directory, whose ``__pycache__`` numba caches the kernels in."""

_lock = threading.Lock()
_checked = False


def invalidate_stale_cache(package_dir: Path, modules: Optional[Sequence[str]] = None,
                           depends: Sequence[Path] = ()) -> bool:
    """
    Delete cached kernels in ``package_dir/__pycache__`` if the sources changed; say if so.

    ``modules`` (default: every module of ``package_dir``) are the kernel modules whose cache is
    dropped; the hash covers them and the files in ``depends`` (kernels they compile in).
    """
    sources = sorted(package_dir.glob('*.py'))
    if modules is not None:
        sources = [path for path in sources if path.stem in modules]
    digest = hashlib.sha256()
    for path in [*sources, *sorted(depends)]:
        digest.update(path.name.encode() + b'\0' + path.read_bytes())
    names = {path.stem for path in sources}
    cache_dir = package_dir / '__pycache__'
    stamp = cache_dir / (STAMP_NAME if modules is None else f'{"+".join(sorted(names))}.sha256')
    try:
        if stamp.read_text() == digest.hexdigest():
            return False
    except OSError:
        pass
    try:
        cache_dir.mkdir(exist_ok=True)
        for path in cache_dir.iterdir():
            if path.suffix in ('.nbi', '.nbc') and path.name.split('.')[0] in names:
                path.unlink()
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return True


def ensure_fresh_cache() -> None:
    """Run :func:`invalidate_stale_cache` on the kernels once per process (thread-safe)."""
    global _checked
    if _checked:
        return
    with _lock:
        if not _checked:
            invalidate_stale_cache(KERNELS_DIR)
            _checked = True
