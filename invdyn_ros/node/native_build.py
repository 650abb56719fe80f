# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Whether the compiled joint-state callback is built, and building it without holding a start.

numba compiles :mod:`invdyn_ros.node.native_kernel` when it is imported and caches the machine
code; with the cache filled the import takes a fraction of a second, without it about 30 s on
2 cores (the callback and every kernel it compiles in). A node must not wait that long for its
first torque after an install, so (``INVDYN_NATIVE_BUILD=background``, the default) a node that
finds no built callback answers on the Python hot path and starts one child process, at nice
+10, that builds it; when it is built the running node switches over
(:class:`invdyn_ros.node.native_path.AwaitingBuild`, :func:`wait_until_built`).
``INVDYN_NATIVE_BUILD=wait`` builds in the node's own process instead (the first torque waits).

"Built" is a marker this module writes beside numba's cache once the import has succeeded in
some process. Its content is a digest of what the machine code depends on: the callback's and
the core kernels' sources (and the callback file's time stamp, which numba's own index keys on),
numba's and Python's versions. Where the cache directory is not writable the marker cannot be
kept either, and the build always happens in the process (numba then caches elsewhere itself).
"""
from __future__ import annotations

import fcntl
import hashlib
import os
from pathlib import Path
import subprocess
import sys
import threading
from types import ModuleType
from typing import List, Optional

from invdyn_ros.node.rcl_ffi import Unavailable

ENV = 'INVDYN_NATIVE_BUILD'
KINDS = ('background', 'wait')
KERNEL = Path(__file__).resolve().parent / 'native_kernel.py'
ATTEMPTS = 3
"""Builds a waiting node starts (another process's failed build is retried) before it gives up."""
POLL = 0.5
"""Seconds between two looks at the build by a waiting node (it also looks for a stop)."""


class NotBuilt(Unavailable):
    """The callback is not built yet; ``child`` is the process building it."""

    def __init__(self, message: str, child: subprocess.Popen) -> None:
        super().__init__(message)
        self.child = child


def choose() -> str:
    """Return the build mode asked by $INVDYN_NATIVE_BUILD (default background); ValueError."""
    kind = os.environ.get(ENV, '') or 'background'
    if kind not in KINDS:
        raise ValueError(f'{ENV}={kind!r}: expected {" or ".join(KINDS)}')
    return kind


def _cache_dir() -> Path:
    """Return where numba caches the callback: $NUMBA_CACHE_DIR, else the module's __pycache__."""
    custom = os.environ.get('NUMBA_CACHE_DIR')
    return Path(custom) if custom else KERNEL.parent / '__pycache__'


def marker() -> Path:
    """Return the marker file of the built callback (one per source location of it)."""
    where = hashlib.sha256(str(KERNEL).encode()).hexdigest()[:12]
    return _cache_dir() / f'native_kernel.{where}.built'


def digest() -> str:
    """Return the digest the marker must hold for the cache to match these sources."""
    import numba
    from invdyn_ros.core.kernels.jitcache import KERNELS_DIR
    h = hashlib.sha256(f'{numba.__version__}\0{sys.version}\0'.encode())
    stat = KERNEL.stat()
    h.update(f'{stat.st_mtime_ns}\0{stat.st_size}\0'.encode())
    for path in [KERNEL, *sorted(KERNELS_DIR.glob('*.py'))]:
        h.update(path.name.encode() + b'\0' + path.read_bytes())
    return h.hexdigest()


def built() -> Optional[bool]:
    """Return True if the marker matches, False if not, None where it cannot be kept."""
    path = marker()
    try:
        if path.read_text() == digest():
            return True
    except OSError:
        pass
    directory = path.parent
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return False if os.access(directory, os.W_OK) else None


def mark_built() -> None:
    """Write the marker (after the callback was imported in this process); quiet if it cannot."""
    path = marker()
    try:
        tmp = path.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(digest())
        os.replace(tmp, path)
    except OSError:
        pass


def import_kernel() -> ModuleType:
    """Import the compiled callback (compiling it if its cache is cold), its cache checked."""
    from invdyn_ros.core.kernels import jit, jitcache
    if not jit.JIT:
        raise Unavailable('numba is missing or disabled (NUMBA_DISABLE_JIT)')
    jitcache.invalidate_stale_cache(KERNEL.parent, modules=(KERNEL.stem,),
                                    depends=sorted(jitcache.KERNELS_DIR.glob('*.py')))
    from invdyn_ros.node import native_kernel
    mark_built()
    return native_kernel


def kernel(mode: str) -> ModuleType:
    """
    Return the compiled callback's module for a node starting in build ``mode``.

    Unavailable (the node runs the Python path, saying why) if numba cannot run it; NotBuilt in
    ``background`` mode while it is not built yet: then the child that builds it is started.
    """
    from invdyn_ros.core.kernels import jit
    if not jit.JIT:
        raise Unavailable('numba is missing or disabled (NUMBA_DISABLE_JIT)')
    if mode == 'background' and built() is False:
        raise NotBuilt('the compiled callback is not built yet; a child process at nice +10 '
                       'builds it now (once after an install or an upgrade, about 30 s on 2 '
                       'cores) and the node switches to it then; '
                       f'{ENV}=wait builds it at start instead', start_background_build())
    return import_kernel()


def wait_until_built(child: subprocess.Popen, stop: threading.Event) -> Optional[str]:
    """
    Wait for the callback to be built (``child`` building it); None then, else why not.

    A child that leaves at once found another process building (the lock): then this waits
    for that one's lock and, if it failed, starts a build again, ATTEMPTS builds in all. Returns
    'stopped' as soon as ``stop`` is set.
    """
    for attempt in range(ATTEMPTS):
        if attempt:
            child = start_background_build()
        while child.poll() is None:
            if stop.wait(POLL):
                return 'stopped'
        if built():
            return None
        if child.returncode != 0:
            return f'the build failed (exit {child.returncode})'
        with open(marker().with_suffix('.lock'), 'w') as lock:   # the other builder's
            while True:
                try:
                    fcntl.flock(lock, fcntl.LOCK_SH | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if stop.wait(POLL):
                        return 'stopped'
        if built():
            return None
    return f'{ATTEMPTS} builds ended without it'


def warm_up_kernels() -> None:
    """Compile (or load from numba's cache) every core kernel, for one state and for batches."""
    from invdyn_ros.live import feedforward
    feedforward.warm_up_model().warm_up()


def start_background_build() -> subprocess.Popen:
    """Start the child that builds the callback (it returns at once if another one is at it)."""
    return subprocess.Popen(
        [sys.executable, '-m', 'invdyn_ros.node.native_build', '--background'],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True, close_fds=True)


def main(argv: Optional[List[str]] = None) -> int:
    """
    Build every kernel and the callback under a lock: ``python -m invdyn_ros.node.native_build``.

    ``make venv`` runs it, and so should an install (colcon, a container image) before the first
    node starts. The node's child (``--background``) runs at nice +10 and leaves at once if
    another process holds the lock; by hand (or from the benchmarks) it waits for that one and
    returns when the callback is built. Exit 0, or 1 (said on stderr) where it cannot be built.
    """
    args = sys.argv[1:] if argv is None else argv
    background = '--background' in args
    if background:
        os.nice(10)
    try:
        built()   # makes the cache directory
        with open(marker().with_suffix('.lock'), 'w') as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | (fcntl.LOCK_NB if background else 0))
            except BlockingIOError:
                return 0   # another process is building it
            warm_up_kernels()
            if not built():
                import_kernel()
    except (OSError, Unavailable) as err:
        print(f'native_build: the compiled callback cannot be built: {err}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
