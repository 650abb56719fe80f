# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
How a kernel says that it failed: one exception class per failure, raised by the compiled code.

``RobotModel`` catches :class:`KernelError` and maps each class, in one place (its ``_fail``),
to the package's :class:`~invdyn_ros.errors.StateError` or
:class:`~invdyn_ros.errors.DynamicsError` with the culprit named; nothing compares messages.
The classes also derive from the builtin a caller of the bare kernels would expect (ValueError
for bad input, ArithmeticError for a result without an answer). numba raises module-level
exception classes cheaply and keeps them across its disk cache.
"""


class KernelError(Exception):
    """Base of the kernels' failures."""


class NonFiniteInput(KernelError, ValueError):
    """A q, v, a, τ or tip wrench value that a kernel reads is NaN or inf."""


class NonFiniteResult(KernelError, ArithmeticError):
    """Finite inputs, but the result overflowed to inf or NaN."""


class NotPositiveDefinite(KernelError, ArithmeticError):
    """The mass matrix is not positive definite: forward dynamics has no unique answer."""


class BadShape(KernelError, ValueError):
    """Arrays whose shapes do not fit together (the batch kernel checks; the others trust)."""


# What one block of the batch kernel answers (threads return codes; the caller raises).
BLOCK_DONE, BLOCK_BAD_INPUT, BLOCK_BAD_RESULT = 0, 1, 2
