# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The mutations of ``make mutate`` (tools/mutate.py): exact source edits that break the dynamics.

Each replaces text that must occur exactly once in one module under invdyn_ros/; the
mutation run applies them to a copy of the tree, and test/lint/test_mutations.py checks that
each still applies to the current sources.
"""
from pathlib import Path
from typing import NamedTuple, Optional, Tuple

ROOT = Path(__file__).resolve().parents[2]
"""The repository's root."""


class Mutation(NamedTuple):
    """A named source change: in ``path`` (under invdyn_ros/), each ``old`` becomes ``new``."""

    name: str
    path: str
    edits: Tuple[Tuple[str, str], ...]


def _one(name: str, path: str, old: str, new: str) -> Mutation:
    return Mutation(name, path, ((old, new),))


MUTATIONS = (
    # ---- core/kernels: the packed context (layout.py), the scalar RNEA and joint transforms
    # (dynamics.py, also CRBA's and FK's)
    _one('tip wrench force sign flipped', 'core/kernels/dynamics.py',
         'F[tip, 3 + c] += r0 * w[3] + r1 * w[4] + r2 * w[5]',
         'F[tip, 3 + c] -= r0 * w[3] + r1 * w[4] + r2 * w[5]'),
    _one('gravity sign flipped', 'core/kernels/layout.py',
         'dV0[3:] = -np.asarray(gravity, dtype=float)',
         'dV0[3:] = np.asarray(gravity, dtype=float)'),
    _one('Coriolis term v x a_w of the body acceleration dropped', 'core/kernels/dynamics.py',
         'Vd[k, 3] += (l1 * a2 - l2 * a1 + w1 * a5 - w2 * a4) * vk + a3 * ak',
         'Vd[k, 3] += (w1 * a5 - w2 * a4) * vk + a3 * ak'),
    _one('gyroscopic term w x I w of the body wrench dropped', 'core/kernels/dynamics.py',
         'F[k, 0] += w1 * P[2] - w2 * P[1] + l1 * P[5] - l2 * P[4]',
         'F[k, 0] += l1 * P[5] - l2 * P[4]'),
    _one('moment transfer p x f to the parent sign flipped', 'core/kernels/dynamics.py',
         'm0 = f0 - (p[k, 1] * f5 - p[k, 2] * f4)', 'm0 = f0 + (p[k, 1] * f5 - p[k, 2] * f4)'),
    _one('mimic multiplier left out of the torque projection', 'core/kernels/dynamics.py',
         'tau[int(fb[k, SRC])] += fb[k, MUL] * tk', 'tau[int(fb[k, SRC])] += tk'),
    _one('mimic offset left out of the joint angle', 'core/kernels/dynamics.py',
         'th = fb[k, MUL] * q[int(fb[k, SRC])] + fb[k, OFF]',
         'th = fb[k, MUL] * q[int(fb[k, SRC])]'),
    _one('revolute joints turn the other way', 'core/kernels/dynamics.py',
         's, c = np.sin(th), np.cos(th)', 's, c = -np.sin(th), np.cos(th)'),
    Mutation('prismatic joints slide the other way', 'core/kernels/dynamics.py', tuple(
        (f'p[k, {i}] = fb[k, P0{o}] - a{x} * th', f'p[k, {i}] = fb[k, P0{o}] + a{x} * th')
        for i, o, x in ((0, '', 'x'), (1, ' + 1', 'y'), (2, ' + 2', 'z')))),
    # ---- core/kernels/crba.py: mass matrix and forward dynamics
    _one('composite inertia cross term halved', 'core/kernels/crba.py',
         'val += 2.0 * ut + m * tt', 'val += ut + m * tt'),
    _one('Cholesky back substitution sign flipped', 'core/kernels/crba.py',
         's -= M[k, i] * x[k]', 's += M[k, i] * x[k]'),
    # ---- core/kernels/batch.py: the blocked SIMD RNEA (batches of BATCH_KERNEL_MIN or more)
    _one('batch: tip moment transfer sign flipped', 'core/kernels/batch.py',
         'm0 = w0 - (t1 * w5 - t2 * w4)', 'm0 = w0 + (t1 * w5 - t2 * w4)'),
    _one('batch: Coriolis term of the body acceleration dropped', 'core/kernels/batch.py',
         '+ (l1 * A2 - l2 * A1 + w1 * A5 - w2 * A4) * vk + A3 * ak)', '+ A3 * ak)'),
    # ---- core/kernels/joint_terms.py: armature and friction (models with model parameters)
    _one('armature left out of the torque (one state)', 'core/kernels/joint_terms.py',
         'tau[j] += jt[j, ARMATURE] * a[j] + _friction(jt, j, vf[j])',
         'tau[j] += _friction(jt, j, vf[j])'),
    _one('Coulomb friction sign flipped', 'core/kernels/joint_terms.py',
         'tau_f: float = (jt[j, COULOMB] * np.tanh(',
         'tau_f: float = (-jt[j, COULOMB] * np.tanh('),
    # ---- core/model.py
    _one('armature left out of the mass matrix', 'core/model.py',
         'M[..., idx, idx] += self._jt[:, ARMATURE]',
         'M[..., idx, idx] += 0.0 * self._jt[:, ARMATURE]'),
    _one('payload inertia not moved into the tip body frame', 'core/model.py',
         'G[self._tip_body] += transform_spatial_inertia(G_tip, self._T_tip_body)',
         'G[self._tip_body] += G_tip'),
    _one('wrench_to_tip (one state) moment transfer sign flipped', 'core/kernels/dynamics.py',
         'm0 = w[0] - (p1 * f2 - p2 * f1)', 'm0 = w[0] + (p1 * f2 - p2 * f1)'),
    # ---- description/urdf.py
    _one('mimic chain offset not scaled by the outer multiplier', 'description/urdf.py',
         'm, o = m * joint.mimic.multiplier, o + m * joint.mimic.offset',
         'm, o = m * joint.mimic.multiplier, o + joint.mimic.offset'),
    _one('mimic chain multipliers not multiplied', 'description/urdf.py',
         'm, o = m * joint.mimic.multiplier, o + m * joint.mimic.offset',
         'm, o = joint.mimic.multiplier, o + m * joint.mimic.offset'),
    _one('inertial rotation applied transposed', 'description/urdf.py',
         'rotated_inertia(inertia, T[:3, :3].T)', 'rotated_inertia(inertia, T[:3, :3])'),
    _one('joint axis not normalised', 'description/urdf.py',
         "'axis': axis / np.linalg.norm(axis)", "'axis': axis"),
)


def apply(mutation: Mutation, tree: Path) -> Optional[str]:
    """Apply ``mutation`` to the copy ``tree``; return None, or why it does not apply."""
    path = tree / 'invdyn_ros' / mutation.path
    text = path.read_text(encoding='utf-8')
    for old, new in mutation.edits:
        count = text.count(old)
        if count != 1:
            return f'{mutation.path}: found {count} times (not once): {old!r}'
        text = text.replace(old, new)
    path.write_text(text, encoding='utf-8')
    return None
