# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The exceptions and warnings of invdyn_ros: one family each, every message names the culprit."""


class InvdynError(Exception):
    """Base of every error raised on purpose by invdyn_ros."""


class URDFError(InvdynError, ValueError):
    """A robot description that cannot be modelled; the message names the link or joint."""


class InertiaError(InvdynError, ValueError):
    """Mass or inertia values that no rigid body can have."""


class StateError(InvdynError, ValueError):
    """A joint state, acceleration or wrench array of the wrong shape or with NaN/inf."""


class DynamicsError(InvdynError, ArithmeticError):
    """A computation that has no answer, e.g. a singular mass matrix in forward dynamics."""


class BagError(InvdynError):
    """A bag that is missing, corrupt, truncated or lacks what was asked of it."""


class ParametersError(InvdynError, ValueError):
    """A model-parameters file (or value) that cannot be applied; names file, item and field."""


class SettingsError(InvdynError, ValueError):
    """A node parameter's value that cannot be taken; ``parameter`` names it."""

    def __init__(self, parameter: str, message: str) -> None:
        """Refuse ``parameter`` for ``message`` (which says what was expected)."""
        super().__init__(message)
        self.parameter = parameter


class SimulationError(InvdynError, ValueError):
    """A simulated robot that cannot be built or driven; names the joint, link or parameter."""


class InvdynWarning(UserWarning):
    """Base of every warning issued by invdyn_ros (filter them with this category)."""


class URDFWarning(InvdynWarning):
    """A robot description that loads, but only after something in it was ignored or fixed."""
