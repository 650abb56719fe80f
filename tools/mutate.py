# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
`make mutate`: break the dynamics on purpose, one term at a time, and check the tests notice.

Each mutation replaces exact source text (every piece must occur exactly once) in one module of
a temporary copy of the tree: a flipped sign, a dropped term, a mimic offset resolved wrong.
The fast tests (``test/core`` and ``test/description``, ``pytest -x``) then run in that copy;
a mutation they fail on is killed, one they pass is a survivor, i.e. a missing test. The
working tree is never written: Ctrl-C at any point leaves it as it was, and the copies go.

The copies keep the tree's numba cache (file times preserved), so a mutation outside the
kernels loads the compiled kernels; one inside them recompiles (about a minute). Usage::

    python -m tools.mutate            # all; exit 0 only if every mutation is killed
    python -m tools.mutate -k mimic   # those whose name contains 'mimic'
    python -m tools.mutate --check    # only check that every mutation still applies
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time
from typing import List, NamedTuple, Optional, Sequence, Tuple

ROOT = Path(__file__).resolve().parents[1]
COPIED = ('invdyn_ros', 'test', 'tools', 'urdf', 'setup.cfg')
TEST_DIRS = ('test/core', 'test/description')
# The oracles (Pinocchio, closed forms, identities) run first, so that the test named as a
# mutation's killer is the strongest that sees it; the rest of TEST_DIRS follows.
ORACLES_FIRST = ('test/core/test_pinocchio.py', 'test/core/test_seed_examples.py',
                 'test/core/test_identities.py', 'test/description/test_mimic_trees.py',
                 'test/description/test_mimic_chains.py')
TIMEOUT = 900.0
"""Seconds one test run may take (a compile included) before the mutation counts as killed."""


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
    _one('wrench_to_tip (one state) moment transfer sign flipped', 'core/model.py',
         'moment = m - np.array([', 'moment = m + np.array(['),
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


class Outcome(NamedTuple):
    """What one mutation's test run gave: 'killed', 'survived' or 'error', and why."""

    status: str
    detail: str
    seconds: float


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


def _env(tree: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE='1')
    # The in-tree cache (each copy's own __pycache__) is the one the copies carry over.
    env.pop('NUMBA_CACHE_DIR', None)
    return env


def run_tests(tree: Path) -> Tuple[int, str]:
    """Run the fast tests in ``tree``; return (pytest's exit status, its output)."""
    files = [f for f in ORACLES_FIRST if (tree / f).is_file()]
    files += sorted(str(p.relative_to(tree)) for d in TEST_DIRS
                    for p in (tree / d).glob('test_*.py') if str(p.relative_to(tree)) not in files)
    cmd = [sys.executable, '-m', 'pytest', '-x', '-q', '-p', 'no:cacheprovider', *files]
    try:
        done = subprocess.run(cmd, cwd=tree, env=_env(tree), capture_output=True, text=True,
                              timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return -1, f'timed out after {TIMEOUT:g} s'
    return done.returncode, done.stdout + done.stderr


def _first_failure(output: str) -> str:
    for line in output.splitlines():
        if line.startswith(('FAILED ', 'ERROR ')):
            return line.split(' - ')[0]
    lines = [ln for ln in output.splitlines() if ln.strip()]
    return lines[-1] if lines else 'no output'


def judge(mutation: Mutation, pristine: Path, work: Path) -> Outcome:
    """Copy ``pristine`` to ``work``, apply the mutation, run the tests, remove the copy."""
    start = time.monotonic()
    shutil.copytree(pristine, work, symlinks=True)
    try:
        problem = apply(mutation, work)
        if problem:
            return Outcome('error', problem, 0.0)
        rc, output = run_tests(work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    seconds = time.monotonic() - start
    if rc == 0:
        return Outcome('survived', 'every test passed', seconds)
    if rc in (1, 2, -1):  # failed, failed to collect (e.g. an import broke), hung
        return Outcome('killed', _first_failure(output), seconds)
    return Outcome('error', f'pytest exit status {rc}: {_first_failure(output)}', seconds)


def _copy_tree(dst: Path) -> None:
    dst.mkdir()
    ignore = shutil.ignore_patterns('.pytest_cache', 'out')
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, symlinks=True, ignore=ignore)
        else:
            shutil.copy2(src, dst / name)


def _baseline(pristine: Path) -> Optional[str]:
    """Check the copy is what Python imports and that its tests pass; None or the problem."""
    probe = subprocess.run([sys.executable, '-c', 'import invdyn_ros; print(invdyn_ros.__file__)'],
                           cwd=pristine, env=_env(pristine), capture_output=True, text=True)
    where = probe.stdout.strip()
    if probe.returncode != 0 or not where.startswith(str(pristine)):
        return f'the copy is not what Python imports (invdyn_ros from {where!r}): {probe.stderr}'
    rc, output = run_tests(pristine)  # also fills the copy's kernel cache once
    if rc != 0:
        return 'the unmutated tests fail, so no mutation can be judged:\n' + output[-3000:]
    return None


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the mutations; return 0 if all were killed, 1 if any survived, 2 on errors."""
    p = argparse.ArgumentParser(prog='python -m tools.mutate', description=__doc__.split(
        '\n\n')[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('-k', metavar='TEXT', help='only mutations whose name contains TEXT')
    p.add_argument('--check', action='store_true',
                   help='only check that every mutation applies to the current sources')
    p.add_argument('--list', action='store_true', help='list the mutations and exit')
    args = p.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.k or args.k.lower() in m.name.lower()]
    if args.list:
        for m in chosen:
            print(f'{m.path:28} {m.name}')
        return 0
    if not chosen:
        print(f'no mutation matches {args.k!r}', file=sys.stderr)
        return 2
    tmp = Path(tempfile.mkdtemp(prefix='invdyn_mutate_'))
    try:
        pristine = tmp / 'pristine'
        _copy_tree(pristine)
        if args.check:
            return _check(chosen, pristine, tmp)
        problem = _baseline(pristine)
        if problem:
            print(f'mutate: {problem}', file=sys.stderr)
            return 2
        results: List[Tuple[Mutation, Outcome]] = []
        for i, m in enumerate(chosen, 1):
            outcome = judge(m, pristine, tmp / 'mutant')
            results.append((m, outcome))
            print(f'[{i:2}/{len(chosen)}] {outcome.status:8} {m.path:26} {m.name}  '
                  f'({outcome.detail}; {outcome.seconds:.0f} s)', flush=True)
        return _summary(results)
    except KeyboardInterrupt:
        print('\nmutate: interrupted; the working tree was never modified', file=sys.stderr)
        return 130
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _check(chosen: Sequence[Mutation], pristine: Path, tmp: Path) -> int:
    bad = 0
    for m in chosen:
        work = tmp / 'mutant'
        shutil.copytree(pristine, work, symlinks=True)
        try:
            problem = apply(m, work)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        if problem:
            bad += 1
            print(f'does not apply: {m.name}: {problem}')
    print(f'{len(chosen) - bad} of {len(chosen)} mutations apply')
    return 2 if bad else 0


def _summary(results: Sequence[Tuple[Mutation, Outcome]]) -> int:
    killed = [m for m, o in results if o.status == 'killed']
    survivors = [(m, o) for m, o in results if o.status == 'survived']
    errors = [(m, o) for m, o in results if o.status == 'error']
    print(f'killed {len(killed)} of {len(results)}')
    for m, _ in survivors:
        print(f'  survived: {m.path}: {m.name}')
    for m, o in errors:
        print(f'  error:    {m.path}: {m.name}: {o.detail}')
    if errors:
        return 2
    return 1 if survivors else 0


if __name__ == '__main__':
    sys.exit(main())
