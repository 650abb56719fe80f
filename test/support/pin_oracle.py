# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Pinocchio as a test oracle for invdyn_ros (a helper module: pytest does not collect it).

Pinocchio (``pin`` 4.x) is built from the same URDF text with ``mimic=False``, so every mimic
joint is an independent joint there. States are mapped BY JOINT NAME through a matrix P
(nv_pin x n): v_pin = P v, a_pin = P a, q_pin = P q + offset (mimic offsets), and the reduced
answers are tau = P^T tau_pin, M = P^T M_pin P. Continuous joints have nq = 2 (cos, sin) in
Pinocchio. Units are SI; twists/wrenches here are ordered (angular, linear) like invdyn_ros, and
converted to Pinocchio's (linear, angular) objects at this boundary only.
"""
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin

URDF_DIR = Path(__file__).resolve().parents[2] / 'urdf'
BUNDLED = tuple(sorted(p.stem for p in URDF_DIR.glob('*.urdf')))


def urdf_text(name: str) -> str:
    """Return the text of the bundled URDF ``urdf/<name>.urdf``."""
    return (URDF_DIR / f'{name}.urdf').read_text()


def mimic_table(xml: str) -> Dict[str, Tuple[str, float, float]]:
    """Map each mimic joint to (followed joint, multiplier, offset), chains resolved."""
    root = ElementTree.fromstring(xml)
    direct = {}
    for joint in root.iter('joint'):
        mimic = joint.find('mimic')
        if mimic is not None:
            direct[joint.get('name')] = (mimic.get('joint'),
                                         float(mimic.get('multiplier', '1')),
                                         float(mimic.get('offset', '0')))
    table = {}
    for name, (src, mul, off) in direct.items():
        while src in direct:  # q = mul (mul2 q_src2 + off2) + off
            src2, mul2, off2 = direct[src]
            src, mul, off = src2, mul * mul2, mul * off2 + off
        table[name] = (src, mul, off)
    return table


def joint_types(xml: str) -> Dict[str, str]:
    """Map each joint name of the URDF to its type attribute."""
    return {j.get('name'): j.get('type') for j in ElementTree.fromstring(xml).iter('joint')}


def joint_limits(xml: str) -> Dict[str, Tuple[float, float]]:
    """Map revolute/prismatic joints to their (lower, upper) limits [rad | m]."""
    limits = {}
    for joint in ElementTree.fromstring(xml).iter('joint'):
        lim = joint.find('limit')
        if joint.get('type') in ('revolute', 'prismatic') and lim is not None:
            limits[joint.get('name')] = (float(lim.get('lower', '0')),
                                         float(lim.get('upper', '0')))
    return limits


def is_tree(xml: str) -> bool:
    """Return True when some link has more than one child joint (a branching robot)."""
    parents = [j.find('parent').get('link') for j in ElementTree.fromstring(xml).iter('joint')]
    return len(parents) != len(set(parents))


def subtree_urdf(xml: str, base_link: str) -> str:
    """Return URDF text with only ``base_link`` and the links below it (it becomes the root)."""
    root = ElementTree.fromstring(xml)
    joints = list(root.iter('joint'))
    keep = {base_link}
    grew = True
    while grew:
        grew = False
        for joint in joints:
            child = joint.find('child').get('link')
            if joint.find('parent').get('link') in keep and child not in keep:
                keep.add(child)
                grew = True
    for element in list(root):
        if element.tag == 'link' and element.get('name') not in keep:
            root.remove(element)
        elif element.tag == 'joint' and element.find('parent').get('link') not in keep:
            root.remove(element)
    return ElementTree.tostring(root, encoding='unicode')


def rel_err(ours, ref) -> float:
    """Return |ours - ref| / max(1, |ref|) (Frobenius norms), the tests' error measure."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, f'shape {ours.shape} != reference {ref.shape}'
    return float(np.linalg.norm(ours - ref) / max(1.0, np.linalg.norm(ref)))


def assert_close(ours, ref, tol: float = 1e-9, what: str = '', batch: bool = False) -> None:
    """Assert rel_err <= tol; with ``batch`` each sample (leading axis) is checked on its own."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, f'{what}: shape {ours.shape} != reference {ref.shape}'
    pairs = list(zip(ours, ref)) if batch else [(ours, ref)]
    errs = [rel_err(o, r) for o, r in pairs]
    k = int(np.argmax(errs))
    assert errs[k] <= tol, (f'{what}: relative error {errs[k]:.3e} > {tol:g} (sample {k})'
                            f'\nours {pairs[k][0]}\nref  {pairs[k][1]}')


def random_states(rng: np.random.Generator, xml: str, joint_names: Sequence[str],
                  size: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw (q, v, a): q uniform within the URDF limits (continuous: +-2 pi), v, a normal."""
    limits = joint_limits(xml)
    lo = np.array([limits.get(j, (-2 * np.pi, 2 * np.pi))[0] for j in joint_names])
    hi = np.array([limits.get(j, (-2 * np.pi, 2 * np.pi))[1] for j in joint_names])
    shape = (len(joint_names),) if size is None else (size, len(joint_names))
    q = lo + (hi - lo) * rng.random(shape)
    return q, rng.normal(0.0, 1.5, shape), rng.normal(0.0, 3.0, shape)


def _parent_joint(frame) -> int:
    """Return a frame's joint index (Pinocchio 3+: parentJoint; 2.x, for numpy 1.26: parent)."""
    return frame.parentJoint if hasattr(frame, 'parentJoint') else frame.parent


class PinOracle:
    """Pinocchio answers for a RobotModel, in the model's joint order (by name)."""

    def __init__(self, xml: str, joint_names: Sequence[str],
                 gravity: Sequence[float] = (0.0, 0.0, -9.81),
                 base_link: Optional[str] = None) -> None:
        if base_link is not None:
            xml = subtree_urdf(xml, base_link)
        self.model = pin.buildModelFromXML(xml)  # mimic joints as free joints (the default)
        self.model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        self.data = self.model.createData()
        self.joint_names = tuple(joint_names)
        n = len(self.joint_names)
        mimics = mimic_table(xml)
        col = {name: i for i, name in enumerate(self.joint_names)}
        self.P = np.zeros((self.model.nv, n))
        self.offset = np.zeros(self.model.nv)
        self.mimic_joints: List[str] = []
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            iv = self.model.idx_vs[jid]
            assert self.model.nvs[jid] == 1, f'{name}: unexpected nv {self.model.nvs[jid]}'
            if name in col:
                self.P[iv, col[name]] = 1.0
            elif name in mimics:
                src, mul, off = mimics[name]
                self.P[iv, col[src]] = mul
                self.offset[iv] = off
                self.mimic_joints.append(name)
            else:
                raise AssertionError(f'pinocchio joint {name} is not in the model')
        missing = set(self.joint_names) - set(self.model.names)
        assert not missing, f'joints {missing} are not in the pinocchio model'

    @property
    def has_mimic(self) -> bool:
        """Whether any joint of the oracle's model is a mimic joint."""
        return bool(self.mimic_joints)

    # ------------------------------------------------------------------ state mapping
    def q_pin(self, q: np.ndarray) -> np.ndarray:
        """Map reduced joint positions q (n,) to a Pinocchio configuration (nq,)."""
        angles = self.P @ np.asarray(q, dtype=float) + self.offset
        out = np.zeros(self.model.nq)
        for jid in range(1, self.model.njoints):
            iq, iv = self.model.idx_qs[jid], self.model.idx_vs[jid]
            if self.model.nqs[jid] == 2:
                out[iq:iq + 2] = np.cos(angles[iv]), np.sin(angles[iv])
            else:
                out[iq] = angles[iv]
        return out

    def fext(self, tip_link: Optional[str], tip_wrench) -> Optional[list]:
        """
        Return Pinocchio external forces for a tip wrench F_tip = (m, f), or None.

        F_tip is what the tip EXERTS on the environment (tip frame, at its origin); the force
        applied ON the body is -F_tip, re-expressed in the parent joint frame.
        """
        if tip_wrench is None:
            return None
        w = np.asarray(tip_wrench, dtype=float)
        frame = self.model.frames[self.model.getFrameId(tip_link)]
        forces = [pin.Force.Zero() for _ in range(self.model.njoints)]
        on_body = pin.Force(-w[3:], -w[:3])
        forces[_parent_joint(frame)] = frame.placement.act(on_body)
        return forces

    def _rnea(self, q, v_pin, a_pin, fext) -> np.ndarray:
        qp = self.q_pin(q)
        if fext is None:
            return pin.rnea(self.model, self.data, qp, v_pin, a_pin)
        return pin.rnea(self.model, self.data, qp, v_pin, a_pin, fext)

    # ------------------------------------------------------------------ one state
    def _id1(self, q, v, a, tip_link, w) -> np.ndarray:
        return self.P.T @ self._rnea(q, self.P @ v, self.P @ a, self.fext(tip_link, w))

    def _m1(self, q) -> np.ndarray:
        M = pin.crba(self.model, self.data, self.q_pin(q))
        M = np.triu(M) + np.triu(M, 1).T
        return self.P.T @ M @ self.P

    def _fd1(self, q, v, tau, tip_link, w) -> np.ndarray:
        fext = self.fext(tip_link, w)
        if not self.has_mimic:
            # P is a permutation: Pinocchio's ABA is an independent algorithm to compare with.
            qp, vp, tp = self.q_pin(q), self.P @ v, self.P @ tau
            if fext is None:
                a = pin.aba(self.model, self.data, qp, vp, tp)
            else:
                a = pin.aba(self.model, self.data, qp, vp, tp, fext)
            return self.P.T @ a
        h = self.P.T @ self._rnea(q, self.P @ v, np.zeros(self.model.nv), fext)
        return np.linalg.solve(self._m1(q), tau - h)

    # ------------------------------------------------------------------ public, batched
    @staticmethod
    def _each(fn, *arrays, wrench=None):
        first = np.asarray(arrays[0], dtype=float)
        if first.ndim == 1:
            return fn(*arrays, wrench)
        if wrench is None or np.ndim(wrench) == 1:
            wrenches = [wrench] * len(first)
        else:
            wrenches = list(wrench)
        return np.stack([fn(*xs, w) for *xs, w in zip(*arrays, wrenches)])

    def inverse_dynamics(self, q, v, a, tip_link=None, tip_wrench=None) -> np.ndarray:
        """Return tau for one state (n,) or a batch (N, n); wrench (6,) or (N, 6)."""
        return self._each(lambda q1, v1, a1, w: self._id1(q1, v1, a1, tip_link, w),
                          q, v, a, wrench=tip_wrench)

    def gravity_torques(self, q) -> np.ndarray:
        """Return g(q) [N m | N]."""
        return self._each(lambda q1, w: self._id1(q1, 0 * q1, 0 * q1, None, None), q)

    def coriolis_torques(self, q, v) -> np.ndarray:
        """Return c(q, v) = tau(q, v, 0) - g(q)."""
        return self._each(lambda q1, v1, w: self._id1(q1, v1, 0 * q1, None, None)
                          - self._id1(q1, 0 * q1, 0 * q1, None, None), q, v)

    def mass_matrix(self, q) -> np.ndarray:
        """Return M(q) (n, n) or (N, n, n) in the reduced (mimic-free) coordinates."""
        return self._each(lambda q1, w: self._m1(q1), q)

    def forward_dynamics(self, q, v, tau, tip_link=None, tip_wrench=None) -> np.ndarray:
        """Return a = M^-1 (tau - h - J^T F_tip)."""
        return self._each(lambda q1, v1, t1, w: self._fd1(q1, v1, t1, tip_link, w),
                          q, v, tau, wrench=tip_wrench)

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """
        Return C (n, n) or (N, n, n) = P^T C_pin(P v) P from pin.computeCoriolisMatrix.

        Pinocchio's C is the Christoffel one; with q_pin = P q + offset the reduced Christoffel
        symbols are those of P^T M_pin P, so the projection holds for mimic joints too.
        """
        return self._each(lambda q1, v1, w: self.P.T @ pin.computeCoriolisMatrix(
            self.model, self.data, self.q_pin(q1), self.P @ v1) @ self.P, q, v)

    def tip_jacobian(self, q, link: str) -> np.ndarray:
        """Return the body Jacobian (6, n) of a link frame, rows (omega, v) in its own axes."""
        def one(q1, w):
            fid = self.model.getFrameId(link, pin.BODY)
            J = pin.computeFrameJacobian(self.model, self.data, self.q_pin(q1), fid, pin.LOCAL)
            return np.vstack((J[3:], J[:3])) @ self.P
        return self._each(one, q)

    def frame_transform(self, q, link: str) -> np.ndarray:
        """Return T_base_link (4x4) of a link (a Pinocchio BODY frame) at q (n,)."""
        pin.framesForwardKinematics(self.model, self.data, self.q_pin(q))
        return self.data.oMf[self.model.getFrameId(link, pin.BODY)].homogeneous.copy()

    def set_armature(self, armature) -> None:
        """Set model.armature from (n,) values [kg m² | kg] in the oracle's joint order."""
        arm = np.zeros(self.model.nv)
        for j, name in enumerate(self.joint_names):
            arm[self.model.idx_vs[self.model.getJointId(name)]] = armature[j]
        self.model.armature = arm
        self.data = self.model.createData()

    def wrench_at(self, q, wrench, frame: str, link: str) -> np.ndarray:
        """
        Re-express wrenches (m, f) given in ``frame`` (at its origin) in ``link`` at its origin.

        Pinocchio's own kinematics and force action: ℱ_link = (oMf_frame⁻¹ oMf_link)⁻¹ · ℱ_frame.
        q (n,) with wrench (6,), or q (N, n) with wrench (N, 6).
        """
        q, w = np.asarray(q, dtype=float), np.asarray(wrench, dtype=float)
        if q.ndim == 2:
            return np.stack([self.wrench_at(qk, wk, frame, link) for qk, wk in zip(q, w)])
        pin.framesForwardKinematics(self.model, self.data, self.q_pin(q))
        pose = self.data.oMf[self.model.getFrameId(frame, pin.BODY)]
        target = self.data.oMf[self.model.getFrameId(link, pin.BODY)]
        moved = (pose.inverse() * target).actInv(pin.Force(w[3:], w[:3]))
        return np.concatenate([moved.angular, moved.linear])

    def add_payload(self, link: str, mass: float, com, inertia6) -> None:
        """Add a rigid load: mass [kg], com [m] in the link frame, inertia6 about the CoM."""
        ixx, ixy, ixz, iyy, iyz, izz = inertia6
        I_com = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        frame = self.model.frames[self.model.getFrameId(link, pin.BODY)]
        load = frame.placement.act(pin.Inertia(mass, np.asarray(com, dtype=float), I_com))
        joint = _parent_joint(frame)
        self.model.inertias[joint] = self.model.inertias[joint] + load
        self.data = self.model.createData()
