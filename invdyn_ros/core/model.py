# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
RobotModel: an immutable multibody model built once, with the dynamics as methods.

Units are SI throughout: q [rad | m], v [rad/s | m/s], a [rad/s² | m/s²], τ [N m | N]. The
dynamics methods take one state ``(n,)`` or a batch ``(N, n)`` (a batch is one compiled call).
"""
import copy
import os
import threading
from typing import (
    Any, Dict, List, Mapping, NamedTuple, NoReturn, Optional, Protocol, Sequence, Tuple, Union,
)

from invdyn_ros.core.inertia import (
    check_inertia, compound, rotated_inertia, spatial_inertia_at, transform_spatial_inertia,
)
from invdyn_ros.core.kernels import batch as batch_kernels
from invdyn_ros.core.kernels import crba
from invdyn_ros.core.kernels import dynamics as dyn
from invdyn_ros.core.kernels import joint_terms
from invdyn_ros.core.kernels import regressor as reg
from invdyn_ros.core.kernels import sampling
from invdyn_ros.core.kernels.jitcache import ensure_fresh_cache
from invdyn_ros.core.kernels.layout import ARMATURE, INV_SCALE, N_TERMS, pack_bodies, pack_context
from invdyn_ros.core.kernels.status import (
    KernelError, NonFiniteInput, NonFiniteResult, NotPositiveDefinite,
)
from invdyn_ros.core.spatial import inv_T
from invdyn_ros.core.velocity import VelocityTerms
from invdyn_ros.errors import DynamicsError, InertiaError, ParametersError, StateError
import numpy as np
from numpy.typing import ArrayLike

_IDENTITY4 = np.eye(4)
_F64 = np.dtype(np.float64)
_ND = np.ndarray
# numba's fallback 'workqueue' threading layer aborts the process when two threads launch
# parallel kernels at once; the batch kernels run one at a time (they use every core anyway).
_BATCH_LOCK = threading.Lock()
# Below this many states the per-sample kernel is faster than the blocked SIMD one (fixed costs).
BATCH_KERNEL_MIN = 64


class BodyArrays(NamedTuple):
    """
    A model's per-body arrays, body k in topological order (parent index < k, −1 = base).

    ``R_home``/``p_home`` give M_{k,parent} = T_{k,parent}(θ_k = 0); ``axis`` is the unit axis in
    the body frame; ``jtype`` 0 = revolute, 1 = prismatic; θ_k = mul_k q[src_k] + off_k; ``G`` is
    𝒢_k about the body frame origin; ``T_tip_body`` is M_{tip,tip_body} (identity without a tip).
    """

    parent: np.ndarray
    jtype: np.ndarray
    src: np.ndarray
    mul: np.ndarray
    off: np.ndarray
    axis: np.ndarray
    R_home: np.ndarray
    p_home: np.ndarray
    G: np.ndarray
    tip_body: int
    T_tip_body: np.ndarray


Part = Tuple[float, np.ndarray, np.ndarray]
"""(mass [kg], com (3,) [m], I_com (3, 3) [kg m²]) of a rigid part in a body's frame."""


class Parameters(Protocol):
    """What :meth:`RobotModel.with_parameters` reads (``invdyn_ros.ModelParameters``)."""

    @property
    def robot(self) -> str:
        """Return the robot name the parameters are for."""

    @property
    def joints(self) -> Mapping[str, Any]:
        """Return each named joint's armature and friction."""

    @property
    def links(self) -> Mapping[str, Any]:
        """Return each named link's inertial."""

    @property
    def source(self) -> Optional[str]:
        """Return the file the parameters came from, or None."""


def _frozen(x: ArrayLike) -> np.ndarray:
    x = np.array(x)
    x.setflags(write=False)
    return x


def _as_real(x: ArrayLike, name: str) -> np.ndarray:
    """
    Return x as a C-contiguous, writeable float64 array, or raise StateError naming it.

    Text, ragged lists and complex numbers are refused. Read-only or strided arrays are copied:
    numba would compile a kernel specialisation for each such flavour (np.require is slower).
    """
    try:
        arr = np.asarray(x)
        if arr.dtype is not _F64:
            if arr.dtype.kind not in 'biuf':
                raise TypeError(f'dtype {arr.dtype}')
            arr = arr.astype(np.float64)
    except (TypeError, ValueError) as err:
        raise StateError(f'{name} must be an array of real numbers ({err})') from None
    flags = arr.flags
    return arr if flags.c_contiguous and flags.writeable else np.array(arr)


class RobotModel(VelocityTerms):
    """
    Rigid-body model of a fixed-base kinematic tree, with RNEA-based dynamics.

    Build it with :meth:`from_urdf_string` or :meth:`from_urdf_file`. The model is immutable:
    :meth:`with_payload` answers a new model. Conventions (the lecture notes'): twists (ω, v) and
    wrenches (m, f) put the angular part first; ``gravity`` [m/s²] is expressed in the
    ``base_link`` frame; a tip wrench is the wrench the ``tip_link`` exerts on the environment,
    expressed in the ``tip_link`` frame and acting at its origin, and adds J_b(q)ᵀ F_tip to τ.
    """

    _batch_lock = _BATCH_LOCK

    def __init__(self, *, robot_name: str, joint_names: Sequence[str], base_link: str,
                 tip_link: Optional[str], gravity: ArrayLike,
                 body_joints: Sequence[str], parent: ArrayLike, jtype: ArrayLike,
                 src: ArrayLike, mul: ArrayLike, off: ArrayLike, axis: ArrayLike,
                 R_home: ArrayLike, p_home: ArrayLike, G: ArrayLike,
                 link_frames: Dict[str, Tuple[int, np.ndarray]],
                 payload: Optional[Tuple[float, np.ndarray, np.ndarray]] = None,
                 G_unloaded: Optional[ArrayLike] = None, parameters: Optional[Parameters] = None,
                 joint_terms_: Optional[np.ndarray] = None,
                 link_inertials: Optional[Mapping[str, Optional[Part]]] = None,
                 warnings: Sequence[str] = (),
                 effort_limits: Optional[ArrayLike] = None) -> None:
        self._robot_name = str(robot_name)
        self._joint_names = tuple(joint_names)
        self._base_link = base_link
        self._tip_link = tip_link
        self._gravity = _frozen(np.asarray(gravity, dtype=float).reshape(3))
        self._body_joints = tuple(body_joints)
        self._link_frames = {name: (int(b), _frozen(T)) for name, (b, T) in link_frames.items()}
        self._parts: Dict[str, Any] = {
            'parent': parent, 'jtype': jtype, 'src': src, 'mul': mul, 'off': off, 'axis': axis,
            'R_home': R_home, 'p_home': p_home}
        self._G = _frozen(G)
        self._G_unloaded = self._G if G_unloaded is None else _frozen(G_unloaded)
        self._payload = payload
        self._parameters = parameters
        # Each modelled link's (mass, com, I_com) in its body's frame as the URDF gives it (None:
        # massless), so that a parameters file can replace one and the body be lumped again.
        self._link_inertials = dict(link_inertials or {})
        # (n, 5) per-joint armature and friction (joint_terms), or None: a model without them
        # never calls those kernels.
        self._jt = joint_terms_
        self._warnings = tuple(str(w) for w in warnings)
        n = len(self._joint_names)
        limits = np.full(n, np.inf) if effort_limits is None else np.array(
            effort_limits, dtype=float).reshape(n)
        self._effort_limits = _frozen(np.where(limits > 0.0, limits, np.inf))
        # Before the first kernel loads: drop cached kernels compiled from older sources.
        ensure_fresh_cache()
        # Kernel arguments stay writeable (they are private and never written): numba compiles a
        # separate specialisation for read-only arrays, and the callers' arrays are writeable.
        self._fb = pack_bodies(G=self._G, **self._parts)
        self._shape = (n,)
        self._zeros = np.zeros(n)
        self._no_wrench = np.zeros(6)
        self._no_wrench2 = np.zeros((1, 6))
        if tip_link is None:
            self._tip_body, self._T_tip_body = -1, _frozen(_IDENTITY4)
        else:
            body, T_body_tip = self._link_frames[tip_link]
            self._tip_body, self._T_tip_body = body, _frozen(inv_T(T_body_tip))
        # Kernel contexts: full dynamics, gravity only (no tip), velocity products only.
        self._ctx = pack_context(self._gravity, self._tip_body, self._T_tip_body)
        self._ctx_gravity = pack_context(self._gravity, -1, _IDENTITY4)
        self._ctx_inertial = pack_context(np.zeros(3), -1, _IDENTITY4)
        # Packed on the first regressor() call: (per-body array, base acceleration).
        self._regressor_pack: Optional[Tuple[np.ndarray, np.ndarray]] = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf_string(cls, xml: Union[str, bytes], base_link: Optional[str] = None,
                         tip_link: Optional[str] = None,
                         gravity: Sequence[float] = (0.0, 0.0, -9.81),
                         urdf_dynamics: bool = False,
                         strict_inertia: bool = True) -> 'RobotModel':
        """
        Build a model from URDF text; raise URDFError naming the culprit on bad input.

        ``bytes`` are decoded as their XML declaration says; a ``str`` is taken as already decoded.
        ``urdf_dynamics``: take joint friction from ``<dynamics damping friction>`` and armature
        from Drake's rotor tags (off by default: many URDFs carry simulation values there).
        An inertia that is not positive semi-definite beyond rounding is a URDFError, or with
        ``strict_inertia=False`` replaced by the nearest valid one. What was ignored or replaced
        is issued as a URDFWarning and kept in :attr:`warnings`.
        """
        return cls._from_urdf(xml, base_link, tip_link, gravity, urdf_dynamics, strict_inertia)

    @classmethod
    def from_urdf_file(cls, path: Union[str, 'os.PathLike[str]'], base_link: Optional[str] = None,
                       tip_link: Optional[str] = None,
                       gravity: Sequence[float] = (0.0, 0.0, -9.81),
                       urdf_dynamics: bool = False,
                       strict_inertia: bool = True) -> 'RobotModel':
        """Build a model from a URDF file; see :meth:`from_urdf_string`."""
        from invdyn_ros.description.urdf import read_urdf_file
        return cls._from_urdf(read_urdf_file(path), base_link, tip_link, gravity, urdf_dynamics,
                              strict_inertia)

    @classmethod
    def _from_urdf(cls, xml: Union[str, bytes], base_link: Optional[str],
                   tip_link: Optional[str], gravity: Sequence[float], urdf_dynamics: bool,
                   strict_inertia: bool) -> 'RobotModel':
        from invdyn_ros.description.urdf import model_from_urdf_string
        # stacklevel 4: a URDFWarning points at the caller of from_urdf_string/from_urdf_file.
        model = model_from_urdf_string(cls, xml, base_link=base_link, tip_link=tip_link,
                                       gravity=gravity, strict_inertia=strict_inertia,
                                       stacklevel=4)
        if urdf_dynamics:
            from invdyn_ros.description.parameters import from_urdf
            model = model.with_parameters(from_urdf(xml))
        return model

    def with_payload(self, mass: float, com: ArrayLike, inertia: ArrayLike) -> 'RobotModel':
        """
        Return a copy with a rigid load on ``tip_link``; this model is unchanged.

        ``mass`` [kg]; ``com`` (3,) [m] in the tip_link frame; ``inertia`` (6,) = ixx ixy ixz iyy
        iyz izz [kg m²] about the load's CoM, tip_link axes. A payload replaces any earlier one.
        """
        if self._tip_link is None:
            raise StateError('a payload needs a tip_link, and this model has none')
        try:
            mass = float(mass)
            c = np.asarray(com, dtype=float).reshape(-1)
            values = np.asarray(inertia, dtype=float).reshape(-1)
        except (TypeError, ValueError) as err:
            raise InertiaError(f'payload: mass, com and inertia must be numbers ({err})') from None
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InertiaError(f'payload: com must be 3 finite numbers [m], got {c.tolist()}')
        if values.shape != (6,):
            raise InertiaError('payload: inertia must be 6 numbers (ixx ixy ixz iyy iyz izz), '
                               f'got {values.size}')
        ixx, ixy, ixz, iyy, iyz, izz = values
        I_com = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        check_inertia(mass, I_com, 'payload: ')
        G = np.array(self._G_unloaded)
        if self._tip_body >= 0:
            G_tip = spatial_inertia_at(mass, c, I_com)
            G[self._tip_body] += transform_spatial_inertia(G_tip, self._T_tip_body)
        return RobotModel(
            robot_name=self._robot_name, joint_names=self._joint_names,
            base_link=self._base_link, tip_link=self._tip_link, gravity=self._gravity,
            body_joints=self._body_joints, link_frames=self._link_frames, G=G,
            G_unloaded=self._G_unloaded, payload=(mass, _frozen(c), _frozen(I_com)),
            parameters=self._parameters, joint_terms_=self._jt,
            link_inertials=self._link_inertials, warnings=self._warnings,
            effort_limits=self._effort_limits, **self._parts)

    def with_parameters(self, params: Parameters) -> 'RobotModel':
        """
        Return a copy with the joint friction, armature and link inertials of ``params``.

        ``params`` (ModelParameters) replaces whatever parameters this model has: joints it does
        not name get no friction or armature, links it does not name keep the URDF's
        ``<inertial>``; this model is unchanged. Raise ParametersError, naming the source, for
        another robot, a joint the model does not actuate or a link it does not model.
        """
        where = params.source or 'model parameters'
        if params.robot != self._robot_name:
            raise ParametersError(f"{where}: robot '{params.robot}' is not this model's robot "
                                  f"'{self._robot_name}'")
        index = {name: j for j, name in enumerate(self._joint_names)}
        jt = np.zeros((len(index), N_TERMS))
        jt[:, INV_SCALE] = 1.0
        for name, joint in params.joints.items():
            if name not in index:
                what = ('a mimic joint (give its terms to the joint it follows)'
                        if name in self._body_joints else 'not an actuated joint of the model')
                raise ParametersError(f'{where}: joints.{name}: {what}')
            f = joint.friction
            jt[index[name]] = (joint.armature, f.coulomb, f.viscous, f.offset,
                               1.0 / f.velocity_scale)
        unused = not np.any(jt[:, :INV_SCALE])
        G = self._lumped(params.links, where)
        model = RobotModel(
            robot_name=self._robot_name, joint_names=self._joint_names,
            base_link=self._base_link, tip_link=self._tip_link, gravity=self._gravity,
            body_joints=self._body_joints, link_frames=self._link_frames, G=G,
            parameters=params, joint_terms_=None if unused else _frozen(jt),
            link_inertials=self._link_inertials, warnings=self._warnings,
            effort_limits=self._effort_limits, **self._parts)
        if self._payload is None:
            return model
        mass, com, I_com = self._payload
        return model.with_payload(mass, com, I_com[np.triu_indices(3)])

    def with_gravity(self, gravity: ArrayLike) -> 'RobotModel':
        """
        Return a copy with ``gravity`` (3,) [m/s²] in the base_link frame; this one is unchanged.

        Only the kernels' gravity contexts are repacked (microseconds, no URDF or body work), so
        a live gravity vector can follow a tilting base (invdyn_node's gravity_topic).
        """
        g = np.asarray(gravity, dtype=float).reshape(3)
        if not np.all(np.isfinite(g)):
            raise StateError(f'gravity must be 3 finite numbers [m/s²], got {g.tolist()}')
        model = copy.copy(self)
        model._gravity = _frozen(g)
        model._ctx = pack_context(model._gravity, self._tip_body, self._T_tip_body)
        model._ctx_gravity = pack_context(model._gravity, -1, _IDENTITY4)
        model._regressor_pack = None
        model._velocity_pack = None
        return model

    def _lumped(self, links: Mapping[str, Any], where: str) -> np.ndarray:
        """Return the bodies' payload-free 𝒢 with the inertials of ``links`` for the URDF's."""
        parts: Dict[int, List[Part]] = {}
        for name, part in self._link_inertials.items():
            body, T_body_link = self._link_frames[name]
            if name in links:
                li = links[name]
                R, p = T_body_link[:3, :3], T_body_link[:3, 3]
                part = (float(li.mass), R @ np.asarray(li.com) + p,
                        rotated_inertia(li.matrix(), R.T))
            if part is not None and body >= 0:
                parts.setdefault(body, []).append(part)
        unknown = sorted(set(links) - set(self._link_inertials))
        if unknown:
            raise ParametersError(f'{where}: links.{unknown[0]}: not a modelled link of robot '
                                  f"'{self._robot_name}'")
        if not links and not (self._parameters is not None and self._parameters.links):
            return self._G_unloaded  # this model's bodies are the URDF's already
        return np.array([spatial_inertia_at(*compound(parts[k])) if k in parts
                         else np.zeros((6, 6)) for k in range(len(self._body_joints))])

    # ------------------------------------------------------------------ description
    @property
    def joint_names(self) -> Tuple[str, ...]:
        """Return the actuated joints in model (depth-first) order: the order of q, v, a, τ."""
        return self._joint_names

    @property
    def nq(self) -> int:
        """Return the number n of actuated joints."""
        return len(self._joint_names)

    @property
    def robot_name(self) -> str:
        """Return the URDF's robot name."""
        return self._robot_name

    @property
    def base_link(self) -> str:
        """Return the link whose frame is the fixed base {0}."""
        return self._base_link

    @property
    def tip_link(self) -> Optional[str]:
        """Return the link a tip wrench acts on and a payload is fixed to, or None."""
        return self._tip_link

    @property
    def gravity(self) -> np.ndarray:
        """Return gravity [m/s²] in the base_link frame (read-only)."""
        return self._gravity

    @property
    def link_names(self) -> Tuple[str, ...]:
        """Return every modelled link, base-fixed ones included."""
        return tuple(self._link_frames)

    @property
    def bodies(self) -> BodyArrays:
        """Return the per-body arrays (read-only), for references such as closed_form."""
        parts = {k: _frozen(v) for k, v in self._parts.items()}
        return BodyArrays(G=self._G, tip_body=self._tip_body, T_tip_body=self._T_tip_body,
                          **parts)

    @property
    def body_joints(self) -> Tuple[str, ...]:
        """Return the joint of each body (mimic joints included), in body order."""
        return self._body_joints

    @property
    def payload(self) -> Optional[Tuple[float, np.ndarray, np.ndarray]]:
        """Return (mass, com, I_com) of the payload on tip_link, or None."""
        return self._payload

    @property
    def parameters(self) -> Optional[Parameters]:
        """Return the model parameters applied by :meth:`with_parameters`, or None."""
        return self._parameters

    @property
    def armature(self) -> np.ndarray:
        """Return each joint's reflected rotor inertia [kg m² | kg] (zeros without any)."""
        if self._jt is None:
            return _frozen(self._zeros)
        return _frozen(self._jt[:, ARMATURE])

    @property
    def effort_limits(self) -> np.ndarray:
        """Return each joint's URDF ``<limit effort>`` [N m | N] (n,), inf where none (or 0)."""
        return self._effort_limits

    @property
    def warnings(self) -> Tuple[str, ...]:
        """Return what the loader ignored or replaced in the description (URDFWarning texts)."""
        return self._warnings

    @property
    def total_mass(self) -> float:
        """Return the mass [kg] of all that moves (a payload on a moving tip included)."""
        return float(self._G[:, 3, 3].sum()) if len(self._G) else 0.0

    def summary(self) -> str:
        """Return one line describing the model, for logs and diagnostics."""
        mimics = len(self._body_joints) - self.nq
        return (f"robot '{self._robot_name}': {self.nq} joints"
                + (f' (+{mimics} mimic)' if mimics else '')
                + f", base '{self._base_link}', tip '{self._tip_link or '-'}', "
                f'moving mass {self.total_mass:.3f} kg, gravity {self._gravity.tolist()} m/s²'
                + (f', payload {self._payload[0]:.3f} kg' if self._payload else '')
                + (f', parameters {self._parameters.source}' if self._parameters else ''))

    def __repr__(self) -> str:
        """Return the summary line."""
        return f'<RobotModel {self.summary()}>'

    # ------------------------------------------------------------------ argument checks
    def _state(self, x: ArrayLike, name: str, batch: Optional[int] = None) -> np.ndarray:
        """
        Return x as a C-contiguous writeable float64 state (see _as_real), checking its shape.

        ``batch`` None: one state (n,) or a batch (N, n); 0: one state only; N: a batch of N.
        """
        arr = _as_real(x, name)
        n = len(self._joint_names)
        if arr.shape == (n,) and not batch:
            return arr
        if arr.ndim == 2 and arr.shape[1] == n and batch != 0 and batch in (None, arr.shape[0]):
            return arr
        want = {None: f'({n},) or (N, {n})', 0: f'({n},)'}.get(batch, f'({batch}, {n})')
        raise StateError(f'{name} has shape {arr.shape}, expected {want}')

    def _wrench(self, tip_wrench: Optional[ArrayLike], batch: int) -> np.ndarray:
        if tip_wrench is None:
            return self._no_wrench if batch == 0 else self._no_wrench2
        if self._tip_link is None:
            raise StateError('tip_wrench given, but the model has no tip_link')
        w = _as_real(tip_wrench, 'tip_wrench')
        if w.shape == (6,):
            return w if batch == 0 else w.reshape(1, 6)
        if batch and w.shape == (batch, 6):
            return w
        raise StateError(f'tip_wrench has shape {w.shape}, expected (6,)'
                         + (f' or ({batch}, 6)' if batch else ''))

    @staticmethod
    def _fail(err: KernelError, what: str, **inputs: np.ndarray) -> NoReturn:
        """
        Raise for a kernel's failure the package's exception, naming the argument (and row).

        The one place where kernel failures (``kernels.status``) become StateError or
        DynamicsError; any other KernelError (a kernel bug) is raised as it is.
        """
        if isinstance(err, NonFiniteInput):
            bad = []
            for key, x in inputs.items():
                finite = np.isfinite(x)
                if not finite.all():
                    where = ''
                    if x.ndim == 2:
                        where = f' (first at row {np.flatnonzero(~finite.all(axis=-1))[0]})'
                    bad.append(key + where)
            raise StateError(f'{what}: {", ".join(bad)} contains NaN or inf') from None
        if isinstance(err, NotPositiveDefinite):
            raise DynamicsError(f'{what}: the mass matrix is not positive definite (a joint '
                                'moves no mass); forward dynamics has no unique answer') from None
        if isinstance(err, NonFiniteResult):
            raise DynamicsError(f'{what}: the result overflowed to inf/NaN; inputs are too '
                                'large') from None
        raise err

    # ------------------------------------------------------------------ dynamics
    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike,
                         tip_wrench: Optional[ArrayLike] = None,
                         friction_velocity: Optional[ArrayLike] = None) -> np.ndarray:
        """
        Return τ = M(q)a + c(q, v) + g(q) + J_b(q)ᵀ F_tip (+ joint terms) by Newton–Euler.

        ``tip_wrench`` is F_tip = (m [N m], f [N]): exerted by tip_link on the environment, in
        tip_link coordinates, acting at the tip_link origin; (6,) or (N, 6). With model
        parameters, τ also holds armature·a and the friction τ_f evaluated at
        ``friction_velocity`` (shaped like v), or at ``v`` when it is None.
        """
        # The per-message path (one float64 state): no conversion, one compiled call.
        if (q.__class__ is _ND and v.__class__ is _ND and a.__class__ is _ND
                and q.dtype is _F64 and v.dtype is _F64 and a.dtype is _F64
                and q.shape == v.shape == a.shape == self._shape):
            w = self._no_wrench if tip_wrench is None else self._wrench(tip_wrench, 0)
            tau = np.empty(self._shape)
            try:
                dyn.rnea_one(self._fb, self._ctx, q, v, a, w, tau)
            except KernelError as err:
                self._fail(err, 'inverse_dynamics', q=q, v=v, a=a, tip_wrench=w)
            if self._jt is not None:
                if friction_velocity is None:  # v was checked by the kernel
                    if not joint_terms.add_one(self._jt, a, v, tau):
                        self._overflow('inverse_dynamics')
                else:
                    self._add_joint_terms(tau, a, friction_velocity)
            return tau
        q = self._state(q, 'q')
        batch = 0 if q.ndim == 1 else q.shape[0]
        v, a = self._state(v, 'v', batch), self._state(a, 'a', batch)
        tau = self._rnea('inverse_dynamics', self._ctx, q, v, a, self._wrench(tip_wrench, batch))
        if self._jt is not None:
            if friction_velocity is None:  # v was checked by the kernel
                add = joint_terms.add_one if batch == 0 else joint_terms.add_many
                if not add(self._jt, a, v, tau):
                    self._overflow('inverse_dynamics')
            else:
                self._add_joint_terms(tau, a, friction_velocity)
        return tau

    def _add_joint_terms(self, tau: np.ndarray, a: np.ndarray, vf: ArrayLike) -> None:
        """Add armature·a + τ_f(vf) to τ (one state or a batch) in place."""
        assert self._jt is not None  # called for models with joint terms only
        vf = self._state(vf, 'friction_velocity', 0 if tau.ndim == 1 else tau.shape[0])
        if not np.all(np.isfinite(vf)):
            raise StateError('inverse_dynamics: friction_velocity contains NaN or inf')
        add = joint_terms.add_one if tau.ndim == 1 else joint_terms.add_many
        if not add(self._jt, a, vf, tau):
            self._overflow('inverse_dynamics')

    @classmethod
    def _overflow(cls, what: str) -> NoReturn:
        """Raise for a kernel that answered a non-finite result (the joint-terms kernels)."""
        cls._fail(NonFiniteResult(), what)

    def kernel_arrays(self) -> Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]:
        """
        Return the packed arrays ``inverse_dynamics`` hands its compiled kernels (read only).

        (bodies, context, joint terms or None), for compiled callers that run the same kernels
        (invdyn_node's native path): ``kernels.dynamics._rnea_body(bodies, context, ...)`` then
        ``kernels.joint_terms.add_one(joint_terms, ...)`` is this model's τ for one state.
        """
        return self._fb, self._ctx, self._jt

    def friction_torques(self, v: ArrayLike) -> np.ndarray:
        """Return τ_f(v) = coulomb·tanh(v/velocity_scale) + viscous·v + offset, (n,) or (N, n)."""
        v = self._state(v, 'v')
        if not np.all(np.isfinite(v)):
            raise StateError('friction_torques: v contains NaN or inf')
        if self._jt is None:
            return np.zeros(v.shape)
        out = joint_terms.friction(self._jt, v.reshape(-1, self.nq))
        return out.reshape(v.shape)

    def _rnea(self, what: str, ctx: np.ndarray, q: np.ndarray, v: Optional[np.ndarray] = None,
              a: Optional[np.ndarray] = None, w: Optional[np.ndarray] = None) -> np.ndarray:
        """Run the single or batch RNEA kernel on checked arrays; None means zeros."""
        batch = q.ndim == 2
        zeros = np.zeros(q.shape) if batch else self._zeros
        v = zeros if v is None else v
        a = zeros if a is None else a
        if w is None:
            w = self._no_wrench2 if batch else self._no_wrench
        try:
            if batch:
                many = batch_kernels.rnea_batch if len(q) >= BATCH_KERNEL_MIN else dyn.rnea_many
                with _BATCH_LOCK:
                    return many(self._fb, ctx, q, v, a, w)
            tau = np.empty(self._shape)
            dyn.rnea_one(self._fb, ctx, q, v, a, w, tau)
            return tau
        except KernelError as err:
            self._fail(err, what, q=q, v=v, a=a, tip_wrench=w)

    def gravity_torques(self, q: ArrayLike) -> np.ndarray:
        """Return g(q) [N m | N], the torques that hold the robot still against gravity."""
        if not (q.__class__ is _ND and q.dtype is _F64 and q.shape == self._shape):
            q = self._state(q, 'q')
        return self._rnea('gravity_torques', self._ctx_gravity, q)

    def coriolis_torques(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Return c(q, v) = τ(q, v, 0) − g(q), the velocity-product (Coriolis) terms."""
        q = self._state(q, 'q')
        v = self._state(v, 'v', 0 if q.ndim == 1 else q.shape[0])
        return self._rnea('coriolis_torques', self._ctx_inertial, q, v)

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """Return the joint-space mass matrix M(q) (+ diag(armature)), (n, n) or (N, n, n)."""
        if not (q.__class__ is _ND and q.dtype is _F64 and q.shape == self._shape):
            q = self._state(q, 'q')
        try:
            if q.ndim == 2:
                with _BATCH_LOCK:
                    M = crba.crba_many(self._fb, q)
            else:
                M = crba.crba_one(self._fb, q)
        except KernelError as err:
            self._fail(err, 'mass_matrix', q=q)
        if self._jt is not None:
            idx = np.arange(self.nq)
            M[..., idx, idx] += self._jt[:, ARMATURE]
        return M

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                         tip_wrench: Optional[ArrayLike] = None) -> np.ndarray:
        """
        Return a = M(q)⁻¹(τ − h(q, v) − J_bᵀ F_tip), solved by Cholesky factorisation.

        With model parameters M holds the armature and h the friction τ_f(v).
        """
        q = self._state(q, 'q')
        batch = 0 if q.ndim == 1 else q.shape[0]
        v = self._state(v, 'v', batch)
        tau = self._state(tau, 'tau', batch)
        w = self._wrench(tip_wrench, batch)
        if self._jt is not None:
            return self._forward_with_joint_terms(q, v, tau, w)
        try:
            if batch:
                with _BATCH_LOCK:
                    return crba.fd_many(self._fb, self._ctx, q, v, tau, w)
            return crba.fd_one(self._fb, self._ctx, q, v, tau, w)
        except KernelError as err:
            self._fail(err, 'forward_dynamics', q=q, v=v, tau=tau, tip_wrench=w)

    def _forward_with_joint_terms(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                                  w: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(tau)):
            raise StateError('forward_dynamics: tau contains NaN or inf')
        h = self._rnea('forward_dynamics', self._ctx, q, v, None, w)
        rhs = tau - h - self.friction_torques(v)
        M = self.mass_matrix(q)
        try:
            L = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            self._fail(NotPositiveDefinite(), 'forward_dynamics')
        y = np.linalg.solve(L, rhs[..., None])
        a: np.ndarray = np.linalg.solve(np.swapaxes(L, -1, -2), y)[..., 0]
        if not np.all(np.isfinite(a)):
            self._overflow('forward_dynamics')
        return a

    def regressor(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> np.ndarray:
        """
        Return the joint-torque regressor Y(q, v, a): τ = Y π, (n, 10 nb) or (N, n, 10 nb).

        π = :meth:`inertial_parameters` stacks per body (``body_joints`` order) (m [kg],
        m c [kg m] (3), I_xx I_xy I_yy I_xz I_yz I_zz [kg m²]) with c the CoM and I the rotational
        inertia about the body frame's origin (the body joint's child link frame), I = I_com +
        m [c]ᵀ[c] (Pinocchio's order). Gravity is included; tip wrench, friction, armature not.
        """
        Q = self._state(q, 'q')
        batch = 0 if Q.ndim == 1 else Q.shape[0]
        V, A = self._state(v, 'v', batch), self._state(a, 'a', batch)
        pack = self._regressor_pack
        if pack is None:
            pack = self._regressor_pack = (reg.pack(self.bodies),
                                           reg.base_acceleration(self._gravity))
        rb, acc0 = pack
        try:
            if batch:
                with _BATCH_LOCK:
                    return reg.regressor_many(rb, acc0, Q, V, A)
            return reg.regressor_one(rb, acc0, Q, V, A, len(self._joint_names))
        except KernelError as err:
            self._fail(err, 'regressor', q=Q, v=V, a=A)

    def inertial_parameters(self) -> np.ndarray:
        """Return π (10 nb,): each body's (m, m c, I about its origin), as :meth:`regressor`."""
        G = self._G
        return np.column_stack([G[:, 3, 3], G[:, 2, 4], G[:, 0, 5], G[:, 1, 3], G[:, 0, 0],
                                G[:, 0, 1], G[:, 1, 1], G[:, 0, 2], G[:, 1, 2],
                                G[:, 2, 2]]).reshape(-1)

    def link_frame(self, link: str) -> Tuple[int, np.ndarray]:
        """Return (body index, T_body_link (4x4)) of a link: −1 for links fixed to the base."""
        body, T = self._frame(link)
        return body, np.array(T)

    def warm_up(self) -> None:
        """Compile (or load from the disk cache) every kernel now rather than on first use."""
        q = np.zeros(self._shape)
        Q = np.zeros((2,) + self._shape)
        self.inverse_dynamics(q, q, q)
        self.inverse_dynamics(Q, Q, Q)
        big = np.zeros((BATCH_KERNEL_MIN,) + self._shape)
        self.inverse_dynamics(big, big, big)
        if self._tip_link is not None:
            self.wrench_to_tip(q, np.zeros(6), self._tip_link)
        # Not a model's call, but the node's per-state trajectory sample (live.inputs), with
        # the argument types it is called with there.
        one = np.zeros(1)
        sampling.sample_trajectory(np.zeros(2), np.zeros((1, 6, 3)), np.zeros((2, 3, 1)), 0, 0,
                                   0, np.zeros(1, np.int64), True, one, one.copy(), one.copy())
        self.mass_matrix(q)
        self.mass_matrix(Q)
        self.regressor(q, q, q)
        self.regressor(Q, Q, Q)
        jt = np.zeros((self.nq, N_TERMS))
        joint_terms.add_one(jt, q, q, np.zeros(self._shape))
        joint_terms.add_many(jt, Q, Q, np.zeros(Q.shape))
        joint_terms.friction(jt, Q)
        for args in ((q, q, q), (Q, Q, Q)):
            try:
                self.forward_dynamics(*args)
            except DynamicsError:
                pass  # a robot with a massless joint has no forward dynamics; still compiled
        moving = next(name for name, (body, _) in self._link_frames.items() if body >= 0)
        self.frame_transform(q, moving)
        self._poses(Q, moving)
        self._warm_up_velocity()

    # ------------------------------------------------------------------ kinematics
    def _frame(self, link: str) -> Tuple[int, np.ndarray]:
        try:
            return self._link_frames[link]
        except KeyError:
            raise StateError(f"unknown link '{link}': not a link of the model") from None

    def _poses(self, q: np.ndarray, link: str) -> np.ndarray:
        """Return T_base_link (N, 4, 4) for checked states q (N, n)."""
        body, T_body_link = self._frame(link)
        if body < 0:
            return np.broadcast_to(T_body_link, (q.shape[0], 4, 4))
        if q.shape[0] == 1:  # the node's per-message case: no thread pool
            pose: np.ndarray = (dyn.fk_one(self._fb, q[0], body) @ T_body_link)[None]
            return pose
        with _BATCH_LOCK:
            poses: np.ndarray = dyn.fk_many(self._fb, q, body) @ T_body_link
            return poses

    def frame_transform(self, q: ArrayLike, link: str) -> np.ndarray:
        """Return T_base_link (4x4) at the joint positions q (n,): link pose in the base frame."""
        self._frame(link)
        q = self._state(q, 'q', 0)
        if not np.all(np.isfinite(q)):
            raise StateError('frame_transform: q contains NaN or inf')
        return np.array(self._poses(q[None, :], link)[0])

    def wrench_to_tip(self, q: ArrayLike, wrench: ArrayLike, frame: str) -> np.ndarray:
        """
        Re-express a wrench (m, f) given in link ``frame`` (at its origin) in the tip frame.

        Uses ℱ_tip = [Ad_T_frame_tip]ᵀ ℱ_frame = (Rᵀ(m − p × f), Rᵀf) with (R, p) = T_frame_tip
        at joint positions q; q (n,) or (N, n) with wrench (6,) or (N, 6).
        """
        if self._tip_link is None:
            raise StateError('wrench_to_tip: the model has no tip_link')
        self._frame(frame)
        q = self._state(q, 'q')
        if not np.all(np.isfinite(q)):
            raise StateError('wrench_to_tip: q contains NaN or inf')
        single = q.ndim == 1
        Q = q[None, :] if single else q
        w = _as_real(wrench, 'wrench')
        if w.shape != (6,) and (single or w.shape != (Q.shape[0], 6)):
            raise StateError(f'wrench has shape {w.shape}, expected (6,)'
                             + ('' if single else f' or ({Q.shape[0]}, 6)'))
        if not np.all(np.isfinite(w)):
            raise StateError('wrench_to_tip: wrench contains NaN or inf')
        if single:  # the compiled kernel invdyn_node's joint-state callback calls too
            nb = self._fb.shape[0]
            out = np.empty(6)
            dyn.wrench_to_tip_one(self._fb, Q[0], *self._frame(frame), *self._frame(
                self._tip_link), np.ascontiguousarray(w), np.empty((nb, 3, 3)),
                np.empty((nb, 3)), np.empty((nb, 4, 4)), np.empty((2, 4, 4)), out)
            return out
        T_base_frame, T_base_tip = self._poses(Q, frame), self._poses(Q, self._tip_link)
        W = np.broadcast_to(w, (Q.shape[0], 6))
        T = np.linalg.inv(T_base_frame) @ T_base_tip
        R, p = T[:, :3, :3], T[:, :3, 3]
        m, f = W[:, :3], W[:, 3:]
        return np.concatenate([np.einsum('nji,nj->ni', R, m - np.cross(p, f)),
                               np.einsum('nji,nj->ni', R, f)], axis=1)
