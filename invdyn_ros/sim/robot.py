# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A robot of a URDF simulated in MuJoCo, with the effort interface of a torque-controlled arm.

MuJoCo reads the URDF itself (its own parser, its own dynamics: an oracle independent of the
core): ``<visual>`` and ``<collision>`` are dropped (no meshes to find, no contacts) and a
``<mujoco><compiler .../></mujoco>`` element keeps every link a body (``fusestatic="false"``)
and the URDF inertials as written. The simulated robot may differ from the URDF as a real one
does, described as the node describes its own model:

- a model-parameters file (and, with ``use_urdf_dynamics``, the URDF's ``<dynamics>`` tags):
  link inertials replace the URDF's ``<inertial>`` before MuJoCo reads it; armature is
  MuJoCo's ``dof_armature``; viscous friction is MuJoCo's joint ``damping``; the Coulomb term
  ``coulomb·tanh(v / velocity_scale) + offset`` (MuJoCo's dry friction is a constraint, off
  here) is applied as a joint torque each step, evaluated at the step's velocity;
- a payload: a body of its own (mass [kg], CoM [m] and inertia [kg m²] about the CoM in the
  link frame) welded to a link.

Joint limits and contacts are off unless asked (``joint_limits``): MuJoCo's constraint solver
is then disabled, so forward and inverse dynamics are the rigid-body ones. Joint vectors are in
the order of ``joints`` (default: the URDF's movable joints as MuJoCo orders them); positions
[rad | m], velocities [rad/s | m/s], torques [N m | N]; the base is fixed at the URDF root.
"""
from __future__ import annotations

from typing import Any, List, Optional, Sequence, Tuple
from xml.etree import ElementTree

from invdyn_ros.description.parameters import ModelParameters
from invdyn_ros.description.xmlsafe import parse_xml
from invdyn_ros.errors import SimulationError
import numpy as np

Payload = Tuple[str, float, Sequence[float], Sequence[float]]
"""(link, mass [kg], com (3,) [m] in the link frame, inertia (6,) ixx ixy ixz iyy iyz izz)."""

_COMPILER = {'discardvisual': 'true', 'fusestatic': 'false', 'balanceinertia': 'false',
             'strippath': 'true', 'inertiafromgeom': 'false', 'autolimits': 'true'}


def _inertial_element(mass: float, com: Sequence[float],
                      inertia: Sequence[float]) -> ElementTree.Element:
    elem = ElementTree.Element('inertial')
    ElementTree.SubElement(elem, 'origin', xyz=' '.join(repr(float(c)) for c in com),
                           rpy='0 0 0')
    ElementTree.SubElement(elem, 'mass', value=repr(float(mass)))
    names = ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz')
    ElementTree.SubElement(elem, 'inertia', {k: repr(float(x)) for k, x in zip(names, inertia)})
    return elem


def mujoco_urdf(xml: str, params: Optional[ModelParameters] = None) -> str:
    """
    Return the URDF text MuJoCo is given: no geometry, no ``<dynamics>``, the compiler element.

    Link inertials of ``params`` replace the URDF's. Joint friction and armature are not in
    the text: :class:`SimRobot` sets them on the compiled model.
    """
    root = parse_xml(xml)
    for joint in root.iter('joint'):
        if joint.find('mimic') is not None:
            raise SimulationError(f"joint '{joint.get('name')}' has <mimic>: mimic joints are "
                                  'not simulated (they would need an equality constraint)')
    for parent in root.iter():
        for child in list(parent):
            if child.tag in ('visual', 'collision', 'dynamics', 'mujoco', 'transmission',
                             'gazebo'):
                parent.remove(child)
    links = {link.get('name'): link for link in root.iter('link')}
    for name, inertial in (params.links.items() if params is not None else ()):
        link = links.get(name)
        if link is None:
            raise SimulationError(f"{params.source}: link '{name}' is not in the URDF")
        for old in link.findall('inertial'):
            link.remove(old)
        link.append(_inertial_element(inertial.mass, inertial.com, inertial.inertia))
    ElementTree.SubElement(ElementTree.SubElement(root, 'mujoco'), 'compiler', _COMPILER)
    return ElementTree.tostring(root, encoding='unicode')


class SimRobot:
    """A MuJoCo model and data of one robot, stepped with joint torques in ``joints`` order."""

    def __init__(self, xml: str, *, dt: float = 0.001,
                 params: Optional[ModelParameters] = None,
                 payload: Optional[Payload] = None,
                 joints: Optional[Sequence[str]] = None,
                 gravity: Sequence[float] = (0.0, 0.0, -9.81),
                 joint_limits: bool = False) -> None:
        """Build the simulation; raise SimulationError naming the joint, link or file at fault."""
        import mujoco
        self._mj = mujoco
        text = mujoco_urdf(xml, params)
        try:
            spec = mujoco.MjSpec.from_string(text)
        except ValueError as err:   # MuJoCo's own compiler message names the element
            raise SimulationError(f'MuJoCo cannot load the URDF: {err}') from None
        if payload is not None:
            self._add_payload(spec, payload)
        try:
            model = spec.compile()
        except ValueError as err:
            raise SimulationError(f'MuJoCo cannot compile the URDF: {err}') from None
        model.opt.timestep = dt
        model.opt.gravity[:] = gravity
        if not joint_limits:
            model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self.model, self.data = model, mujoco.MjData(model)
        movable = [model.joint(i).name for i in range(model.njnt)
                   if int(model.jnt_type[i]) in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                                 int(mujoco.mjtJoint.mjJNT_SLIDE))]
        if len(movable) != model.nv or model.nq != model.nv:
            raise SimulationError('the URDF has a floating or ball joint: only revolute, '
                                  'continuous and prismatic joints are simulated')
        self.joint_names: Tuple[str, ...] = tuple(joints) if joints else tuple(movable)
        unknown = [j for j in self.joint_names if j not in movable]
        if unknown or len(set(self.joint_names)) != len(self.joint_names):
            raise SimulationError(f'joints: {unknown[0]!r} is not a movable URDF joint' if unknown
                                  else 'joints: a joint is named twice')
        if len(self.joint_names) != model.nv:
            missing = [j for j in movable if j not in self.joint_names]
            raise SimulationError(f'joints: {missing[0]!r} is missing (joints lists every '
                                  'movable joint of the simulated robot)')
        self._dof = np.array([model.jnt_dofadr[model.joint(j).id] for j in self.joint_names])
        self._qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in self.joint_names])
        self._coulomb = np.zeros(model.nv)
        self._offset = np.zeros(model.nv)
        self._scale = np.ones(model.nv)
        self._viscous = np.zeros(model.nv)
        self._kd = np.zeros(model.nv)
        self._apply_joint_terms(params)
        mujoco.mj_forward(model, self.data)

    @staticmethod
    def _add_payload(spec: Any, payload: Payload) -> None:
        link, mass, com, inertia = payload
        body = spec.body(link)
        if body is None:
            raise SimulationError(f"payload.link: '{link}' is not a link of the URDF")
        ixx, ixy, ixz, iyy, iyz, izz = (float(x) for x in inertia)
        load = body.add_body(name='payload', pos=[0.0, 0.0, 0.0])
        load.explicitinertial = True
        load.mass = float(mass)
        load.ipos = [float(c) for c in com]
        # MuJoCo's order: Ixx Iyy Izz Ixy Ixz Iyz.
        load.fullinertia = [ixx, iyy, izz, ixy, ixz, iyz]

    def _apply_joint_terms(self, params: Optional[ModelParameters]) -> None:
        if params is None:
            return
        for name, jp in params.joints.items():
            if name not in self.joint_names:
                raise SimulationError(f"{params.source}: joint '{name}' is not a movable joint "
                                      'of the simulated robot')
            k = self.joint_names.index(name)
            dof = int(self._dof[k])
            self.model.dof_armature[dof] = jp.armature
            self._viscous[k] = jp.friction.viscous
            self.model.dof_damping[dof] = jp.friction.viscous
            self._coulomb[k] = jp.friction.coulomb
            self._offset[k] = jp.friction.offset
            self._scale[k] = jp.friction.velocity_scale

    @property
    def nq(self) -> int:
        """Return the number of simulated joints."""
        return len(self.joint_names)

    @property
    def time(self) -> float:
        """Return the simulation time [s] since the start."""
        return float(self.data.time)

    def set_state(self, q: Sequence[float], v: Optional[Sequence[float]] = None) -> None:
        """Set joint positions (and velocities, default zero) in ``joints`` order."""
        self.data.qpos[self._qadr] = q
        self.data.qvel[self._dof] = np.zeros(self.nq) if v is None else v
        self._mj.mj_forward(self.model, self.data)

    def state(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return copies of (q, v) in ``joints`` order."""
        return self.data.qpos[self._qadr].copy(), self.data.qvel[self._dof].copy()

    def dry_friction(self, v: np.ndarray) -> np.ndarray:
        """Return the Coulomb and offset friction [N m | N] at ``v`` (``joints`` order)."""
        out: np.ndarray = self._coulomb * np.tanh(v / self._scale) + self._offset
        return out

    def set_velocity_gain(self, kd: np.ndarray) -> None:
        """Let each step also apply −kd·v [N m | N], integrated implicitly (see :meth:`step`)."""
        self._kd = np.array(kd, dtype=float)
        self.model.dof_damping[self._dof] = self._viscous + self._kd

    def step(self, tau: np.ndarray) -> np.ndarray:
        """
        Advance one time step with joint torques ``tau`` [N m | N] held over it.

        The velocity gain of :meth:`set_velocity_gain` acts as MuJoCo joint damping, which its
        Euler step integrates implicitly (on the velocity at the end of the step): a derivative
        gain is then stable at any rate, where an explicit one on a light wrist under a heavy
        elbow diverges. Return the torque applied over the step: ``tau`` − kd·v_k+1.
        Raise SimulationError when MuJoCo finds the state diverging (it would reset it).
        """
        t = self.time
        v = self.data.qvel[self._dof]
        applied = np.zeros(self.model.nv)
        applied[self._dof] = tau - self.dry_friction(v)
        self.data.qfrc_applied[:] = applied
        warnings = self.data.warning[int(self._mj.mjtWarning.mjWARN_BADQACC)]
        before = int(warnings.number)
        self._mj.mj_step(self.model, self.data)
        if int(warnings.number) != before:
            dof = int(warnings.lastinfo)
            name = self._joint_of_dof(dof)
            raise SimulationError(f'the simulation diverged at t = {t:.4f} s (joint '
                                  f"'{name}'): torques too large for the step, e.g. PD gains "
                                  'too high for the rate')
        applied: np.ndarray = tau - self._kd * self.data.qvel[self._dof]
        return applied

    def _joint_of_dof(self, dof: int) -> str:
        hits = [self.joint_names[k] for k in range(self.nq) if int(self._dof[k]) == dof]
        return hits[0] if hits else f'dof {dof}'

    def mass_matrix(self) -> np.ndarray:
        """Return MuJoCo's mass matrix (armature included) at the current state, ``joints``."""
        full = np.zeros((self.model.nv, self.model.nv))
        self._mj.mj_fullM(self.model, self.data, full)
        out: np.ndarray = full[np.ix_(self._dof, self._dof)].copy()
        return out

    def accelerations(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Return MuJoCo's forward dynamics a(q, v, τ) with every friction term, no step."""
        self.set_state(q, v)
        applied = np.zeros(self.model.nv)
        applied[self._dof] = tau - self.dry_friction(np.asarray(v))
        self.data.qfrc_applied[:] = applied
        self._mj.mj_forward(self.model, self.data)
        out: np.ndarray = self.data.qacc[self._dof].copy()
        return out

    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Return MuJoCo's inverse dynamics τ(q, v, a) (``mj_inverse``), every friction term in."""
        self.set_state(q, v)
        self.data.qacc[self._dof] = a
        self._mj.mj_inverse(self.model, self.data)
        out: np.ndarray = self.data.qfrc_inverse[self._dof] + self.dry_friction(np.asarray(v))
        return out


def joint_positions(names: Sequence[str], values: Optional[Sequence[float]]) -> List[float]:
    """Return initial positions for ``names``: ``values`` (one per joint) or zeros."""
    if not values:
        return [0.0] * len(names)
    if len(values) != len(names):
        raise SimulationError(f'initial_positions has {len(values)} values for {len(names)} '
                              'joints')
    return [float(x) for x in values]
