# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Bags for identification tests and the benchmark, from a robot whose true parameters are known.

The "true" robot is the URDF with its links' inertials changed (mass, CoM and inertia scaled or
shifted, each still physically consistent), plus friction τ_f = c tanh(v/s) + b v + o and
armature; its torque is RobotModel.inverse_dynamics of the changed URDF (not the regressor
under test) plus those terms, plus Gaussian effort noise. Motion: a random rest-to-rest Fourier
series per joint (invdyn_excite's), scaled into the URDF limits; q, v exact, written as
sensor_msgs/JointState with the measured torque in effort.
"""
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence
import xml.etree.ElementTree as ElementTree

from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import BagWriter, msgs
from invdyn_ros.bag.identify import joint_limits
from invdyn_ros.bag.identify.excitation import fourier
import numpy as np

T0 = 1_700_000_000 * 10 ** 9


@dataclass
class TrueRobot:
    """The robot behind the bags: URDF text and per-joint friction and armature (model order)."""

    xml: str
    coulomb: np.ndarray
    viscous: np.ndarray
    offset: np.ndarray
    velocity_scale: np.ndarray
    armature: np.ndarray
    changed_links: Dict[str, tuple] = field(default_factory=dict)

    def torque(self, model: RobotModel, q, v, a) -> np.ndarray:
        """Return the noise-free joint torques (N, n) of this robot."""
        return (model.inverse_dynamics(q, v, a)
                + self.coulomb * np.tanh(v / self.velocity_scale) + self.viscous * v
                + self.offset + self.armature * a)


def perturbed_urdf(xml: str, rng: np.random.Generator, mass: float = 0.15, com: float = 0.01,
                   inertia: float = 0.3, links: Optional[Sequence[str]] = None):
    """
    Return (URDF text, {link: (mass factor, com shift, inertia factor)}) with changed inertials.

    Each chosen link (default: every link with an inertial) gets its mass × (1 ± ``mass``), CoM
    shifted by up to ``com`` m per axis and inertia × (1 + U(0, ``inertia``)): still a rigid body.
    """
    root = ElementTree.fromstring(xml)
    changed = {}
    for link in root.iter('link'):
        inertial = link.find('inertial')
        if inertial is None or (links is not None and link.get('name') not in links):
            continue
        fm = 1.0 + mass * rng.uniform(-1.0, 1.0)
        shift = com * rng.uniform(-1.0, 1.0, 3)
        fi = 1.0 + inertia * rng.uniform(0.0, 1.0)
        m = inertial.find('mass')
        m.set('value', repr(float(m.get('value')) * fm))
        origin = inertial.find('origin')
        if origin is None:
            origin = ElementTree.SubElement(inertial, 'origin')
        xyz = np.array([float(x) for x in (origin.get('xyz') or '0 0 0').split()]) + shift
        origin.set('xyz', ' '.join(repr(float(x)) for x in xyz))
        el = inertial.find('inertia')
        for key in ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz'):
            el.set(key, repr(float(el.get(key)) * fm * fi))
        changed[link.get('name')] = (fm, shift, fi)
    return ElementTree.tostring(root, encoding='unicode'), changed


def true_robot(xml: str, seed: int = 0, friction: bool = True, armature: bool = True,
               **perturb) -> TrueRobot:
    """Return a robot with changed inertials and random friction (and armature) per joint."""
    rng = np.random.default_rng(seed)
    true_xml, changed = perturbed_urdf(xml, rng, **perturb)
    n = RobotModel.from_urdf_string(xml).nq
    on = 1.0 if friction else 0.0
    return TrueRobot(true_xml, on * rng.uniform(0.3, 2.0, n), on * rng.uniform(0.1, 1.0, n),
                     on * rng.uniform(-0.3, 0.3, n), np.full(n, 0.02),
                     (1.0 if armature else 0.0) * rng.uniform(0.05, 0.4, n), changed)


def random_motion(model: RobotModel, xml: str, duration: float, rate: float, seed: int = 0,
                  period: float = 10.0, harmonics: int = 5, use: float = 0.7,
                  still: Sequence[str] = ()):
    """
    Return t (N,), q, v, a (N, n): a random Fourier series, rest to rest, within the limits.

    The motion is scaled so that the largest excursion uses ``use`` of every joint's position
    range and velocity limit; joints in ``still`` stay at the centre of their range.
    """
    rng = np.random.default_rng(seed)
    n, L = model.nq, harmonics
    limits = joint_limits(xml, model.joint_names)
    centre = 0.5 * (limits.lower + limits.upper)
    z = np.concatenate([centre, rng.normal(0.0, 1.0, 2 * n * (L - 1))])
    t = np.arange(int(round(duration * rate))) / rate
    traj = fourier(z, n, L, period)
    q, v, _ = traj.sample(t)
    pos = np.max(np.abs(q - centre), axis=0) / (0.5 * (limits.upper - limits.lower))
    vel = np.max(np.abs(v), axis=0) / limits.velocity
    scale = use / np.maximum(pos, vel)
    for name in still:
        scale[model.joint_names.index(name)] = 0.0
    traj.a *= scale[:, None]
    traj.b *= scale[:, None]
    q, v, a = traj.sample(t)
    return t, q, v, a


def write_joint_states(path, names: Sequence[str], t, q, v, effort) -> None:
    """Write /joint_states (position, velocity, effort) at times t [s] to an MCAP bag."""
    with BagWriter(path, overwrite=True) as writer:
        writer.add_topic('/joint_states', msgs.JOINT_STATE)
        for k in range(len(t)):
            stamp = T0 + int(round(t[k] * 1e9))
            writer.write('/joint_states', stamp + 100_000, msgs.joint_state_cdr(
                stamp, names, position=q[k], velocity=v[k], effort=effort[k]))


def make_identification_bag(path, xml: str, robot: TrueRobot, duration: float = 20.0,
                            rate: float = 500.0, seed: int = 0, noise: float = 0.01,
                            still: Sequence[str] = (), use: float = 0.7,
                            effort_delay: float = 0.0) -> np.ndarray:
    """
    Write a bag of ``robot`` moving; return the effort noise σ per joint [N m | N].

    The noise is Gaussian with σ_j = ``noise`` × RMS of joint j's true torque. The effort
    stamped t is the torque at t − ``effort_delay`` [s] (a drive's lag).
    """
    model = RobotModel.from_urdf_string(xml)
    true_model = RobotModel.from_urdf_string(robot.xml)
    t, q, v, a = random_motion(model, xml, duration, rate, seed, still=still, use=use)
    tau = robot.torque(true_model, q, v, a)
    if effort_delay:
        tau = np.column_stack([np.interp(t - effort_delay, t, tau[:, j])
                               for j in range(tau.shape[1])])
    sigma = noise * np.sqrt(np.mean(tau ** 2, axis=0))
    rng = np.random.default_rng(seed + 1000)
    write_joint_states(path, model.joint_names, t, q, v, tau + sigma * rng.normal(size=tau.shape))
    return sigma
