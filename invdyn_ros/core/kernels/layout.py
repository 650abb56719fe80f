# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The packed arrays the kernels read: each layout is one ordered table, every column derived from it.

A model reaches the kernels as two float64 arrays, so that a call from Python passes few
arguments:

* ``fb`` (nb, BODY.width): one row per body, the fields of :data:`BODY` side by side. Integer
  fields (parent, joint type, source joint) are stored as floats, so that one array carries
  the whole model; the last four fields are derived from the others when packing.
* ``ctx`` (CTX.width,): what one model's calls differ in: the base acceleration 𝒱̇₀ = (0, −g)
  and the tip frame (full dynamics, gravity only, velocity products only).

* ``jt`` (n, JOINT_TERMS.width): per actuated joint, armature and friction (models with model
  parameters only).

The batch kernel's scratch row (:data:`ROW`) and per-body constants (:data:`CONST`) are laid
out by tables here too.

A :class:`Layout` derives each field's first column and width from the table. numba reads
module-level ints as compile-time constants, so the module binds every first column to a
plain int below (``R0``, ``MUL``, ``CTX_TIP_BODY``, ...); the kernels use only those.
"""
from math import prod
from typing import Dict, Mapping, NamedTuple, Optional, Sequence, Tuple

from invdyn_ros.core.kernels.jit import FloatArray
import numpy as np
from numpy.typing import ArrayLike, NDArray


class Field(NamedTuple):
    """One field of a packed row: its name, the shape of one row's value and its meaning."""

    name: str
    shape: Tuple[int, ...]
    meaning: str
    integer: bool = False

    @property
    def width(self) -> int:
        """Return the number of columns the field takes."""
        return prod(self.shape)


class Layout:
    """An ordered table of fields packed side by side into the columns of a float64 array."""

    def __init__(self, fields: Sequence[Field]) -> None:
        self.fields = tuple(fields)
        self._start: Dict[str, int] = {}
        column = 0
        for f in self.fields:
            if f.name in self._start:
                raise ValueError(f'layout: field {f.name!r} appears twice')
            self._start[f.name] = column
            column += f.width
        self.width = column
        """Number of columns of a packed row."""
        self._by_name = {f.name: f for f in self.fields}

    def start(self, name: str) -> int:
        """Return the first column of field ``name``."""
        return self._start[name]

    def columns(self, name: str) -> slice:
        """Return the columns of field ``name`` as a slice."""
        start = self._start[name]
        return slice(start, start + self._by_name[name].width)

    def pack(self, values: Mapping[str, ArrayLike], rows: Optional[int] = None) -> FloatArray:
        """
        Return a packed array: (rows, width), or (width,) for ``rows`` None.

        ``values`` gives every field, each (rows,) + shape (or shape for rows None).
        """
        missing = [f.name for f in self.fields if f.name not in values]
        extra = sorted(set(values) - set(self._start))
        if missing or extra:
            raise ValueError(f'layout: missing fields {missing}, unknown fields {extra}')
        lead = () if rows is None else (rows,)
        out = np.zeros(lead + (self.width,))
        for f in self.fields:
            out[..., self.columns(f.name)] = np.asarray(values[f.name], dtype=float).reshape(
                lead + (f.width,))
        return out

    def unpack(self, packed: FloatArray) -> Dict[str, NDArray[np.generic]]:
        """Return every field of a packed array, (rows,) + shape each; integer fields as int."""
        packed = np.asarray(packed, dtype=float)
        if packed.shape[-1] != self.width:
            raise ValueError(f'layout: {packed.shape[-1]} columns, expected {self.width}')
        lead = packed.shape[:-1]
        out: Dict[str, NDArray[np.generic]] = {}
        for f in self.fields:
            value = packed[..., self.columns(f.name)].reshape(lead + f.shape)
            out[f.name] = value.astype(np.int64) if f.integer else value.copy()
        return out


REVOLUTE, PRISMATIC = 0, 1
"""Values of the ``jtype`` field."""

BODY = Layout((
    Field('R_home', (3, 3), 'rotation of M_{k,parent} = T_{k,parent}(θ_k = 0), row-major'),
    Field('p_home', (3,), 'translation of M_{k,parent} [m]'),
    Field('axis', (3,), 'unit joint axis a_k in {k}'),
    Field('G', (6, 6), 'spatial inertia 𝒢_k about the origin of {k}, row-major'),
    Field('mul', (), 'θ_k = mul q[src] + off: multiplier (1 for an actuated joint)'),
    Field('off', (), 'θ_k = mul q[src] + off: offset [rad | m]'),
    Field('parent', (), 'index of the parent body, −1 for the base', integer=True),
    Field('jtype', (), 'REVOLUTE or PRISMATIC', integer=True),
    Field('src', (), 'index into q of the actuated joint driving the body', integer=True),
    Field('screw', (6,), 'derived: 𝒜_k = (a_k, 0) revolute or (0, a_k) prismatic'),
    Field('mass', (), 'derived from 𝒢_k: m [kg]'),
    Field('h', (3,), 'derived from 𝒢_k: first moment h = m c about the origin of {k} [kg m]'),
    Field('I', (3, 3), 'derived from 𝒢_k: rotational inertia about the origin of {k} [kg m²]'),
))
"""A row of ``fb``: body k in its link frame {k}."""
INPUT_FIELDS = ('parent', 'jtype', 'src', 'mul', 'off', 'axis', 'R_home', 'p_home', 'G')
"""The fields given to :func:`pack_bodies`; the others are derived from them."""

CTX = Layout((
    Field('dV0', (6,), 'base acceleration 𝒱̇₀ = (0, −g) in {0} [m/s²]: gravity as an '
                       'upward acceleration of the base'),
    Field('R_tip', (3, 3), 'rotation of T_tip_body (tip link frame in its body), row-major'),
    Field('p_tip', (3,), 'translation of T_tip_body [m]'),
    Field('tip_body', (), 'body the tip link is fixed to; −1: no tip wrench', integer=True),
))
"""The context vector ``ctx``."""

JOINT_TERMS = Layout((
    Field('armature', (), 'reflected rotor inertia [kg m² | kg], added to M and as armature·a'),
    Field('coulomb', (), 'Coulomb friction [N m | N]: coulomb·tanh(v / velocity_scale)'),
    Field('viscous', (), 'viscous friction [N m s/rad | N s/m]: viscous·v'),
    Field('offset', (), 'constant friction offset [N m | N]'),
    Field('inv_scale', (), '1 / velocity_scale [s/rad | s/m] of the Coulomb term'),
))
"""A row of ``jt`` (kernels ``joint_terms``): one actuated joint's armature and friction."""

# First columns as plain ints, the kernels' compile-time constants.
R0, P0, AX0, G0 = (BODY.start(n) for n in ('R_home', 'p_home', 'axis', 'G'))
MUL, OFF, PARENT, JTYPE, SRC = (BODY.start(n) for n in ('mul', 'off', 'parent', 'jtype', 'src'))
S0, MASS, H0, I0 = (BODY.start(n) for n in ('screw', 'mass', 'h', 'I'))
N_FLOAT = BODY.width
CTX_DV0, CTX_RT0, CTX_PT0, CTX_TIP_BODY = (CTX.start(n) for n in ('dV0', 'R_tip', 'p_tip',
                                                                  'tip_body'))
N_CTX = CTX.width
ARMATURE, COULOMB, VISCOUS, OFFSET, INV_SCALE = (JOINT_TERMS.start(n) for n in (
    'armature', 'coulomb', 'viscous', 'offset', 'inv_scale'))
N_TERMS = JOINT_TERMS.width

# The batch kernel's (``batch``) own tables. Its scratch holds, per body, ROW's quantities, each
# a run of samples; its per-body constants are a CONST row, built from ``fb`` by the kernel.
ROW = Layout((
    Field('R', (9,), 'R_{k,p}(θ), row-major'),
    Field('p', (3,), 'p_{k,p}(θ) [m]'),
    Field('F', (6,), 'ℱ_k'),
    Field('PV', (6,), "the parent's 𝒱 (input); PD must follow it"),
    Field('PD', (6,), "the parent's 𝒱̇ (input)"),
    Field('SV', (6,), '𝒱_k kept for later, non-adjacent children; SD must follow it'),
    Field('SD', (6,), '𝒱̇_k kept likewise'),
    Field('Y', (6,), '[Ad_T]ᵀ ℱ_k for a non-adjacent parent'),
    Field('sin', (), 'sin θ_k'), Field('cos', (), 'cos θ_k'), Field('th', (), 'θ_k'),
    Field('vj', (), 'θ̇_k'), Field('aj', (), 'θ̈_k'), Field('tk', (), 'mul_k τ_k'),
))
"""A body's row of the batch kernel's scratch (one quantity per column)."""
CONST = Layout((
    Field('A0', (3, 3), 'R(θ) = A0 + cosθ A1 + sinθ A2, row-major; A1, A2 must follow'),
    Field('A1', (3, 3), 'cosθ coefficient of R(θ)'),
    Field('A2', (3, 3), 'sinθ coefficient of R(θ)'),
    Field('b0', (3,), 'p(θ) = b0 + cosθ b1 + sinθ b2 + θ b3 [m]; b1, b2 must follow'),
    Field('b1', (3,), 'cosθ coefficient of p(θ) [m]'),
    Field('b2', (3,), 'sinθ coefficient of p(θ) [m]'),
    Field('b3', (3,), 'θ coefficient of p(θ): −a for a prismatic joint'),
    Field('screw', (6,), '𝒜_k'),
    Field('I', (3, 3), 'rotational inertia about the origin of {k} [kg m²]'),
    Field('h', (3,), 'first moment h = m c [kg m]'),
    Field('mass', (), 'm [kg]'),
    Field('mul', (), 'θ_k = mul q[src] + off: multiplier'),
    Field('off', (), 'θ_k = mul q[src] + off: offset [rad | m]'),
    Field('parent', (), 'parent body, −1 for the base', integer=True),
    Field('src', (), 'index into q of the joint driving the body', integer=True),
    Field('keep', (), '1 if a later child, not body k + 1, needs 𝒱_k, 𝒱̇_k'),
    Field('first', (), '1 if no later body adds to τ[src_k]'),
))
"""A row of the batch kernel's per-body constants."""


def inertial_parameters(G: ArrayLike) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """
    Return m (nb,), h (nb, 3) and I (nb, 3, 3) read back from spatial inertias 𝒢 (nb, 6, 6).

    𝒢 = [[I, [h]], [[h]ᵀ, m 1]] about a body origin (inertia.spatial_inertia_at): h = m c is
    the vee of the skew block [h] = 𝒢[:3, 3:], whose entries (2, 1), (0, 2), (1, 0) are
    h_x, h_y, h_z.
    """
    G = np.asarray(G, dtype=float)
    skew_h = G[:, :3, 3:]
    h = np.stack([skew_h[:, 2, 1], skew_h[:, 0, 2], skew_h[:, 1, 0]], axis=1)
    return G[:, 3, 3].copy(), h, G[:, :3, :3].copy()


def pack_bodies(parent: ArrayLike, jtype: ArrayLike, src: ArrayLike, mul: ArrayLike,
                off: ArrayLike, axis: ArrayLike, R_home: ArrayLike, p_home: ArrayLike,
                G: ArrayLike) -> FloatArray:
    """Pack a model's per-body arrays (see ``model.BodyArrays``) into ``fb`` (nb, N_FLOAT)."""
    jt = np.asarray(jtype, dtype=np.int64).reshape(-1)
    nb = len(jt)
    ax = np.asarray(axis, dtype=float).reshape(nb, 3)
    G = np.asarray(G, dtype=float).reshape(nb, 6, 6)
    screw = np.zeros((nb, 6))
    for k in range(nb):
        screw[k, 3 * jt[k]:3 * jt[k] + 3] = ax[k]
    mass, h, inertia = inertial_parameters(G)
    return BODY.pack({'parent': parent, 'jtype': jt, 'src': src, 'mul': mul, 'off': off,
                      'axis': ax, 'R_home': R_home, 'p_home': p_home, 'G': G, 'screw': screw,
                      'mass': mass, 'h': h, 'I': inertia}, nb)


def unpack_bodies(fb: FloatArray) -> Dict[str, NDArray[np.generic]]:
    """Return the per-body arrays that :func:`pack_bodies` was given (INPUT_FIELDS)."""
    fields = BODY.unpack(fb)
    return {name: fields[name] for name in INPUT_FIELDS}


def pack_context(gravity: ArrayLike, tip_body: int, T_tip_body: ArrayLike) -> FloatArray:
    """Return ``ctx`` for gravity (3,) [m/s²] and the tip frame T_tip_body (tip_body −1: none)."""
    T = np.asarray(T_tip_body, dtype=float)
    dV0 = np.zeros(6)
    dV0[3:] = -np.asarray(gravity, dtype=float)
    return CTX.pack({'dV0': dV0, 'R_tip': T[:3, :3], 'p_tip': T[:3, 3], 'tip_body': tip_body})
