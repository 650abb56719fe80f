# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiler of the kernels: numba's ``njit`` and ``prange``, or stand-ins without numba.

Without numba (not installed) ``njit`` returns each function unchanged and ``prange`` is
``range``, so the same kernel source runs in the interpreter; with ``NUMBA_DISABLE_JIT=1``
numba does the same itself. ``njit`` is typed to keep a kernel's signature, so that the type
checker sees the annotated Python function a kernel is compiled from (numba has no stubs).
"""
from typing import Any, Callable, cast, Iterable, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = ['FloatArray', 'HAVE_NUMBA', 'JIT', 'njit', 'prange']

FloatArray = NDArray[np.float64]
"""Every array a kernel reads or writes: float64, C-contiguous (joint indices included)."""

_Function = TypeVar('_Function', bound=Callable[..., Any])

try:
    import numba as _numba
except ImportError:  # pragma: no cover - exercised by the no-compiler tests in a subprocess
    _numba = None
HAVE_NUMBA = _numba is not None
JIT = HAVE_NUMBA and not _numba.config.DISABLE_JIT
prange: Callable[[int], Iterable[int]] = range if _numba is None else _numba.prange


def _unchanged(func: _Function) -> _Function:
    """Return ``func`` itself: the interpreter runs the kernel's source."""
    return func


def njit(**options: Any) -> Callable[[_Function], _Function]:
    """Return numba's decorator for these options, or without numba one that changes nothing."""
    if _numba is None:
        return _unchanged
    return cast(Callable[[_Function], _Function], _numba.njit(**options))
