# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiler of the kernels: numba's ``njit`` and ``prange``, or stand-ins without numba.

Without numba (not installed) ``njit`` returns each function unchanged and ``prange`` is
``range``, so the same kernel source runs in the interpreter; with ``NUMBA_DISABLE_JIT=1``
numba does the same itself. ``njit`` is typed to keep a kernel's signature, so that the type
checker sees the annotated Python function a kernel is compiled from (numba has no stubs).
"""
from typing import Any, Callable, cast, Optional, TypeVar

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
"""Every array a kernel reads or writes: float64, C-contiguous (joint indices included)."""

_Function = TypeVar('_Function', bound=Callable[..., Any])
_numba_njit: Optional[Callable[..., Any]]

try:
    from numba import config as _numba_config, njit as _numba_njit, prange
    HAVE_NUMBA = True
    JIT = not _numba_config.DISABLE_JIT
except ImportError:  # pragma: no cover - exercised by the no-compiler tests in a subprocess
    HAVE_NUMBA = False
    JIT = False
    _numba_njit = None
    prange = range


def _unchanged(func: _Function) -> _Function:
    """Return ``func`` itself: the interpreter runs the kernel's source."""
    return func


def njit(**options: Any) -> Callable[[_Function], _Function]:
    """Return numba's decorator for these options, or without numba one that changes nothing."""
    if _numba_njit is None:
        return _unchanged
    return cast(Callable[[_Function], _Function], _numba_njit(**options))
