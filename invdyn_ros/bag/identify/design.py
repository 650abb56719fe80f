# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The unknowns of invdyn_identify and how they enter the torque: τ = known + A(q, v, a) x.

* ``inertial``: per body, the 10 parameters π (:mod:`invdyn_ros.core.inertial_params`) of ONE
  link, in that link's own frame: the body's heaviest link (its joint's child link when none of
  its fixed children is heavier). The other links lumped into the body by fixed joints keep
  their URDF (or start-file) values, so the result is a plain ``links:`` entry of that link.
  Bodies without mass in the URDF are not identified.
* ``payload``: the 10 parameters of a load on ``tip_link``, in the tip_link frame, the arm kept.
* ``friction``: per joint Coulomb, viscous and offset for a fixed velocity_scale (chosen by the
  caller); ``armature``: per joint. Only joints the caller passes are fitted.

Whatever is not an unknown is in ``known``, at the start values: the URDF with the start file's
links, friction and armature (the model before identification).
"""
from __future__ import annotations

from typing import Dict, List, Optional, Sequence

from invdyn_ros.bag.identify.data import Samples
from invdyn_ros.bag.identify.urdf_info import link_inertials
from invdyn_ros.core import inertial_params as ip
from invdyn_ros.description.parameters import (
    Friction, JointParameters, LinkInertial, ModelParameters,
)
import numpy as np

FRICTION_TERMS = ('coulomb', 'viscous', 'offset')


class Design:
    """Unknowns, their names, priors and columns, for one model and start file."""

    def __init__(self, model, xml, start: Optional[ModelParameters], inertial: bool,
                 payload: bool, friction_joints: Sequence[int],
                 armature_joints: Sequence[int]) -> None:
        self.model = model
        self.start = start or ModelParameters(robot=model.robot_name)
        names = model.joint_names
        urdf = link_inertials(xml)
        nb = len(model.body_joints)
        self.link_pi: Dict[str, np.ndarray] = {}    # own frame, start file applied
        self.link_body: Dict[str, tuple] = {}
        self.prior_body = np.zeros((nb, 10))
        for link in model.link_names:
            body, T = model.link_frame(link)
            if link in self.start.links:
                li = self.start.links[link]
                pi = ip.from_inertial(li.mass, li.com, li.matrix())
            elif link in urdf:
                pi = ip.from_inertial(*urdf[link])
            else:
                pi = np.zeros(10)
            self.link_pi[link] = pi
            self.link_body[link] = (body, T)
            if body >= 0:
                self.prior_body[body] += ip.transform(T) @ pi
        self.labels: List[str] = []
        self.blocks: List[tuple] = []                # (body, link, X, idx)
        self.skipped: List[str] = []                 # bodies without mass
        if inertial:
            for body in range(nb):
                links = [k for k, (b, _) in self.link_body.items() if b == body]
                if not links or self.prior_body[body, 0] <= 0.0:
                    self.skipped.append(model.body_joints[body])
                    continue
                rep = max(links, key=lambda k: (self.link_pi[k][0],
                                                np.allclose(self.link_body[k][1], np.eye(4))))
                X = ip.transform(self.link_body[rep][1])
                self.blocks.append((body, rep, X, self._add([f'{rep}.{p}' for p in
                                                             ip.PARAM_NAMES])))
        self.payload = None
        if payload:
            tip = model.tip_link
            body, T = self.link_body[tip]
            self.payload = (body, ip.transform(T), self._add([f'payload.{p}'
                                                              for p in ip.PARAM_NAMES]))
        self.scales = np.array([self._joint(j).friction.velocity_scale
                                for j in range(len(names))])
        self.friction = {j: self._add([f'{names[j]}.{t}' for t in FRICTION_TERMS])
                         for j in friction_joints}
        self.armature = {j: self._add([f'{names[j]}.armature'])[0] for j in armature_joints}

    def _add(self, labels: Sequence[str]) -> np.ndarray:
        start = len(self.labels)
        self.labels.extend(labels)
        return np.arange(start, len(self.labels))

    def _joint(self, j: int) -> JointParameters:
        return self.start.joints.get(self.model.joint_names[j], JointParameters())

    @property
    def size(self) -> int:
        """Return the number of unknowns P."""
        return len(self.labels)

    # ------------------------------------------------------------------ priors
    def prior(self) -> np.ndarray:
        """Return the start values of the unknowns (P,): the model before identification."""
        x = np.zeros(self.size)
        for _, link, _, idx in self.blocks:
            x[idx] = self.link_pi[link]
        for j, idx in self.friction.items():
            f = self._joint(j).friction
            x[idx] = f.coulomb, f.viscous, f.offset
        for j, i in self.armature.items():
            x[i] = self._joint(j).armature
        return x

    def bounded(self) -> np.ndarray:
        """Return the unknowns that must be > 0: Coulomb, viscous and armature."""
        out = [i for idx in self.friction.values() for i in idx[:2]]
        return np.array(sorted(out + list(self.armature.values())), dtype=np.intp)

    # ------------------------------------------------------------------ torques
    def rows(self, s: Samples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return A (n, N, P) (joint-major), known (N, n) and the start model's torques (N, n).

        τ = known + Σ_p A[:, :, p]ᵀ x_p [N m | N]; "before" is the URDF with the start file, the
        model the identification starts from.
        """
        Y = self.model.regressor(s.q, s.v, s.a)
        before = Y @ self.prior_body.reshape(-1)
        known = before.copy()
        N, n = Y.shape[:2]
        A = np.zeros((n, N, self.size))
        for body, link, X, idx in self.blocks:
            Yb = Y[:, :, 10 * body:10 * body + 10]
            A[:, :, idx[0]:idx[-1] + 1] = np.moveaxis(Yb @ X, 1, 0)
            known -= Yb @ (X @ self.link_pi[link])
        if self.payload is not None:
            body, X, idx = self.payload
            A[:, :, idx[0]:idx[-1] + 1] = np.moveaxis(Y[:, :, 10 * body:10 * body + 10] @ X,
                                                      1, 0)
        for j in range(n):
            joint = self._joint(j)
            before[:, j] += joint.friction.torque(s.v[:, j]) + joint.armature * s.a[:, j]
            if j in self.friction:
                c, b, o = self.friction[j]
                A[j, :, c] = np.tanh(s.v[:, j] / self.scales[j])
                A[j, :, b] = s.v[:, j]
                A[j, :, o] = 1.0
            else:
                known[:, j] += joint.friction.torque(s.v[:, j])
            if j in self.armature:
                A[j, :, self.armature[j]] = s.a[:, j]
            else:
                known[:, j] += joint.armature * s.a[:, j]
        return A, known, before

    @staticmethod
    def predict(A: np.ndarray, known: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Return τ (N, n) = known + A x for rows A (n, N, P) of :meth:`rows`."""
        return known + (A @ x).T

    # ------------------------------------------------------------------ the result
    def parameters(self, x: np.ndarray, source: Optional[str] = None) -> ModelParameters:
        """Return the model-parameters file of the estimate x (start values where not fitted)."""
        names = self.model.joint_names
        joints = dict(self.start.joints)
        for j in sorted(set(self.friction) | set(self.armature)):
            old = self._joint(j)
            friction = old.friction
            if j in self.friction:
                c, v, o = (float(x[i]) for i in self.friction[j])
                friction = Friction(coulomb=max(c, 0.0), viscous=max(v, 0.0), offset=o,
                                    velocity_scale=float(self.scales[j]))
            armature = max(float(x[self.armature[j]]), 0.0) if j in self.armature \
                else old.armature
            joints[names[j]] = JointParameters(friction=friction, armature=armature)
        links = dict(self.start.links)
        for _, link, _, idx in self.blocks:
            links[link] = _link_inertial(x[idx])
        if self.payload is not None:
            tip = self.model.tip_link
            links[tip] = _link_inertial(self.link_pi[tip] + x[self.payload[2]])
        ordered = {name: joints[name] for name in names if name in joints}
        return ModelParameters(robot=self.model.robot_name, joints=ordered, links=links,
                               source=source)


def _link_inertial(pi: np.ndarray) -> LinkInertial:
    m, c, inertia = ip.to_inertial(pi)
    return LinkInertial(mass=m, com=(float(c[0]), float(c[1]), float(c[2])),
                        inertia=tuple(float(inertia[i, j]) for i, j in
                                      ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))))
