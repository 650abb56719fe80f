# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
What invdyn_node's published torque sums: the ``feedforward_terms`` parameter (no rclpy).

τ = M(θ)θ̈_d + c(θ, θ̇) + g(θ) + J_tipᵀ F_tip + τ_f(θ̇_f), with armature·θ̈_d inside M θ̈_d, and
each term can be left out: ``inertial`` (M θ̈_d, armature included), ``coriolis`` (c),
``gravity`` (g), ``tip_wrench`` (J_tipᵀ F_tip) and ``friction`` (τ_f). Every mode is still one
RNEA call, on masked inputs: without ``inertial`` θ̈ = 0; without ``coriolis`` θ̇ = 0 (c is
the only term of the RNEA that depends on θ̇, so the inertial and gravity terms stay exact);
without ``tip_wrench`` no wrench; without ``gravity`` the RNEA of a twin of the model whose
gravity is zero, built once per configuration (:func:`prepare`). Friction is evaluated at the
given velocity ``v_friction`` (the desired one) or at the measured θ̇, whether ``coriolis`` is
on or not. With all five terms (the default) the call is the model's ``inverse_dynamics`` and
nothing else: a model without friction or armature pays nothing for this module.

Units: θ [rad | m], θ̇ [rad/s | m/s], θ̈ [rad/s² | m/s²], τ [N m | N], wrench (m [N m], f [N]).
"""
from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple, TYPE_CHECKING, Union

from invdyn_ros.errors import StateError
import numpy as np

if TYPE_CHECKING:  # the model (and numba with it) loads when a configuration is built
    from invdyn_ros.core.model import RobotModel

TERMS: Tuple[str, ...] = ('inertial', 'coriolis', 'gravity', 'tip_wrench', 'friction')
"""The names ``feedforward_terms`` may hold; the default is all of them."""
FRICTION_VELOCITIES = ('measured', 'desired')
"""The values of ``friction_velocity``."""
RNEA_VELOCITY, RNEA_ACCELERATION, RNEA_WRENCH = 1, 2, 4
"""Bits of :attr:`Terms.rnea_inputs`: the RNEA is given θ̇ (coriolis), θ̈_d (inertial), F_tip."""


def terms_problem(names: Any) -> str:
    """Return why ``names`` is not a valid ``feedforward_terms`` value, or ''."""
    if isinstance(names, str) or not isinstance(names, (list, tuple)):
        return f'must be a list of term names, got {names!r}'
    if not names:
        return f'must name at least one term of {", ".join(TERMS)}'
    unknown = [n for n in names if n not in TERMS]
    if unknown:
        return (f'unknown term {", ".join(repr(n) for n in unknown)} (known: '
                f'{", ".join(TERMS)})')
    dup = sorted({n for n in names if list(names).count(n) > 1})
    if dup:
        return f'{", ".join(dup)} listed more than once'
    return ''


def _has_friction(model: RobotModel) -> bool:
    params = model.parameters
    return params is not None and any(
        p.friction.coulomb or p.friction.viscous or p.friction.offset
        for p in params.joints.values())


def rigid_twin(model: RobotModel, gravity: Union[Sequence[float], np.ndarray]) -> RobotModel:
    """
    Return a model with ``model``'s bodies (payload included), tip and frames, and ``gravity``.

    It has no joint terms (friction, armature): its inverse_dynamics is the rigid-body RNEA.
    Built from the model's public arrays, so its torques are the model's bit for bit.
    """
    from invdyn_ros.core.model import RobotModel
    b = model.bodies
    return RobotModel(
        robot_name=model.robot_name, joint_names=model.joint_names, base_link=model.base_link,
        tip_link=model.tip_link, gravity=gravity, body_joints=model.body_joints,
        parent=b.parent, jtype=b.jtype, src=b.src, mul=b.mul, off=b.off, axis=b.axis,
        R_home=b.R_home, p_home=b.p_home, G=b.G,
        link_frames={name: model.link_frame(name) for name in model.link_names})


class Terms:
    """The terms of one configuration and what computing them needs, prepared at load."""

    def __init__(self, model: RobotModel, names: Sequence[str]) -> None:
        self.names = tuple(names)
        on = set(names)
        self.full = on == set(TERMS)
        """All five: τ is the model's inverse_dynamics."""
        self.inertial = 'inertial' in on
        self.coriolis = 'coriolis' in on
        self.tip_wrench = 'tip_wrench' in on
        self.model = model
        self.zeros = np.zeros(model.nq)
        friction = 'friction' in on and _has_friction(model)
        # The model itself adds armature·θ̈ and τ_f: usable when gravity is wanted and its
        # friction too (or it has none). Otherwise the rigid twin, and the joint terms by hand.
        self.twin: Optional[RobotModel] = None
        self.armature: Optional[np.ndarray] = None
        self.friction = False
        if 'gravity' not in on or ('friction' not in on and _has_friction(model)):
            gravity = model.gravity if 'gravity' in on else np.zeros(3)
            self.twin = rigid_twin(model, gravity)
            armature = model.armature
            if self.inertial and np.any(armature):
                self.armature = np.array(armature)
            self.friction = friction
        # The same sum as one RNEA and one joint-terms pass on prepared arrays, for compiled
        # callers (invdyn_node's native path): θ̇, θ̈ and the wrench masked as above, the RNEA
        # of the model or (without gravity) of its twin, then armature·θ̈ (θ̈ masked) and, when
        # friction is wanted, τ_f at the measured θ̇: ``kernel_arrays``, ``rnea_inputs``.
        jt = model.kernel_arrays()[2]
        if jt is not None and 'friction' not in on:
            from invdyn_ros.core.kernels.layout import COULOMB, OFFSET, VISCOUS
            jt = jt.copy()
            jt[:, [COULOMB, VISCOUS, OFFSET]] = 0.0
        rnea_model = model if 'gravity' in on else self.twin
        assert rnea_model is not None   # without gravity the twin is built above
        fb, ctx, _ = rnea_model.kernel_arrays()
        self.kernel_arrays: Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]] = (fb, ctx, jt)
        """(bodies, context, joint terms or None): ``RobotModel.kernel_arrays`` for these terms."""
        self.rnea_inputs = (RNEA_VELOCITY * self.coriolis + RNEA_ACCELERATION * self.inertial
                            + RNEA_WRENCH * self.tip_wrench)
        """Which of θ̇, θ̈_d and F_tip the RNEA is given (RNEA_* bits; zeros for the others)."""

    def torques(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, w: Optional[np.ndarray],
                v_friction: Optional[np.ndarray]) -> np.ndarray:
        """Return the selected terms' τ (a new array); raise what inverse_dynamics raises."""
        if self.full:
            return self.model.inverse_dynamics(q, v, a, w, v_friction)
        zeros = self.zeros
        if not self.coriolis and not np.isfinite(v).all():
            # Unused here, but the manual's contract (doc/node.md) holds for every mode: refused.
            raise StateError('v contains NaN or inf')
        v_rnea = v if self.coriolis else zeros
        a_rnea = a if self.inertial else zeros
        w_rnea = w if self.tip_wrench else None
        if self.twin is None:
            # Friction at v_friction, or at v (passed explicitly when the RNEA gets zeros).
            fv = v_friction if v_friction is not None or self.coriolis else v
            return self.model.inverse_dynamics(q, v_rnea, a_rnea, w_rnea, fv)
        tau = self.twin.inverse_dynamics(q, v_rnea, a_rnea, w_rnea)
        if self.armature is not None:
            tau += self.armature * a
        if self.friction:
            tau += self.model.friction_torques(v if v_friction is None else v_friction)
        return tau


def prepare(model: RobotModel, names: Sequence[str]) -> Terms:
    """Return the :class:`Terms` of ``model`` (payload and parameters applied) for ``names``."""
    return Terms(model, names)


def feedforward_torques(cfg: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                        w: Optional[np.ndarray],
                        v_friction: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return the published τ of configuration ``cfg`` (its ``terms``) at θ = q, θ̇ = v, θ̈_d = a.

    ``w`` is F_tip (m, f) in tip_link (None: no wrench); ``v_friction`` the velocity friction is
    evaluated at (None: ``v``, the measured one). Raise StateError for NaN/inf inputs and
    DynamicsError when the result overflows, as ``RobotModel.inverse_dynamics`` does.
    """
    terms: Terms = cfg.terms
    if terms.full:
        return terms.model.inverse_dynamics(q, v, a, w, v_friction)
    return terms.torques(q, v, a, w, v_friction)
