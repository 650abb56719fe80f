# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node's resident memory: what numba would load that the node never uses, and LLVM's code.

Measured with ``bench/bench_memory.py`` (arm7, the model loaded, the node answering), the node
sits at about 200 MB, nearly all of it imports and the compiler, not the node's own data:

- numba, loading a kernel even from its cache, imports ``scipy.linalg`` (with ``numpy.testing``
  and ``numpy.f2py`` through scipy's array-API layer: ~16 MB) only to probe for a BLAS, and
  ``coverage`` (~9 MB) where it is installed, to report compiled lines to a coverage run;
- ``libllvmlite.so``, the compiler, is ~70 MB of mapped code pages, touched once while numba
  starts and loads the cached kernels and never again while the node only runs them (the
  compiled kernels live in memory of their own).

:func:`import_numba` (the console script calls it before anything imports numba) imports numba
with those two imports refused, so numba records that neither is there: the kernels use no BLAS
call (numba would import scipy for one when it compiles it, not at start) and no coverage run
measures the node (under ``COVERAGE_PROCESS_START`` coverage is imported first and kept).
:func:`trim_compiler` (at the end of start-up, and of each activation of the managed node, once
the compiled joint-state callback is loaded; ~10 ms, mostly the kernel writing smaps, GIL
released; a model reload compiles nothing, so it does not trim again) tells the kernel
that the process no longer needs libllvmlite's *clean, read-only* file pages
(``madvise(MADV_DONTNEED)``): they leave the process's resident set, stay in the page cache,
and a later compile (a new kernel signature) faults them back in like any first use; a mapping
with a page of its own (relocated data, ``Anonymous`` > 0 in smaps) is never touched.
``INVDYN_LEAN=0`` turns both off (the bench prints both sides).
"""
from __future__ import annotations

import ctypes
import os
import re
import sys
from typing import List, Tuple

ENV = 'INVDYN_LEAN'
_MADV_DONTNEED = 4
_LIBRARY = 'libllvmlite'
_HEAD = re.compile(r'^([0-9a-f]+)-([0-9a-f]+) (\S+) \S+ \S+ \S+\s*(.*)$', re.MULTILINE)
_NEXT_HEAD = re.compile(r'^[0-9a-f]+-[0-9a-f]+ ', re.MULTILINE)
_ANONYMOUS = re.compile(r'^Anonymous:\s+(\d+) kB', re.MULTILINE)
_REFUSED = ('scipy.linalg', 'coverage')


def enabled() -> bool:
    """Return whether $INVDYN_LEAN leaves the memory savings on (anything but '0')."""
    return os.environ.get(ENV, '') != '0'


def import_numba() -> None:
    """Import numba and its CPU target's registries without scipy.linalg and coverage."""
    if not enabled():
        return
    refused = [name for name in _REFUSED if name not in sys.modules]
    for name in refused:
        sys.modules[name] = None  # type: ignore[assignment] - import raises ImportError
    try:
        import numba  # noqa: F401
        # The BLAS probe runs when this module is first imported (numba.np.arraymath
        # _check_blas); numba imports it anyway when it loads the first kernel.
        import numba.np.arraymath  # noqa: F401
    except ImportError:
        pass   # no numba: the kernels run in the interpreter (core/kernels/jit.py)
    finally:
        for name in refused:
            if sys.modules.get(name, 0) is None:
                del sys.modules[name]


def _clean_mappings(smaps: str) -> List[Tuple[int, int]]:
    """Return (start, end) of libllvmlite's read-only mappings without private pages."""
    found: List[Tuple[int, int]] = []
    at = smaps.find(_LIBRARY)
    while at >= 0:   # only the library's blocks are parsed: smaps has ~25 lines per mapping
        line_start = smaps.rfind('\n', 0, at) + 1
        head = _HEAD.match(smaps, line_start, smaps.find('\n', at) % (len(smaps) + 1))
        at = smaps.find(_LIBRARY, at + len(_LIBRARY))
        if head is None or 'w' in head.group(3) or _LIBRARY not in head.group(4):
            continue
        following = smaps.find('\n', line_start)
        end_block = _NEXT_HEAD.search(smaps, following + 1) if following >= 0 else None
        block = smaps[following + 1:end_block.start() if end_block else len(smaps)]
        anonymous = _ANONYMOUS.search(block)
        if anonymous is not None and int(anonymous.group(1)) == 0:
            found.append((int(head.group(1), 16), int(head.group(2), 16)))
    return found


def trim_compiler() -> int:
    """Drop libllvmlite's clean code pages from the resident set; return the bytes advised."""
    if not enabled() or 'llvmlite.binding' not in sys.modules:
        return 0
    try:
        with open('/proc/self/smaps') as f:
            mappings = _clean_mappings(f.read())
    except OSError:
        return 0
    libc = ctypes.CDLL(None, use_errno=True)
    madvise = libc.madvise
    madvise.argtypes, madvise.restype = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int], \
        ctypes.c_int
    advised = 0
    for start, end in mappings:
        if madvise(start, end - start, _MADV_DONTNEED) == 0:
            advised += end - start
    return advised


__all__ = ['ENV', 'enabled', 'import_numba', 'trim_compiler']
