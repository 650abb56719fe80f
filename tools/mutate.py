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

from mutations import apply, Mutation, MUTATIONS, ROOT

COPIED = ('invdyn_ros', 'test', 'tools', 'urdf', 'setup.cfg')
TEST_DIRS = ('test/core', 'test/description')
# The oracles (Pinocchio, closed forms, identities) run first, so that the test named as a
# mutation's killer is the strongest that sees it; the rest of TEST_DIRS follows.
ORACLES_FIRST = ('test/core/test_pinocchio.py', 'test/core/test_seed_examples.py',
                 'test/core/test_identities.py', 'test/description/test_mimic_trees.py',
                 'test/description/test_mimic_chains.py')
TIMEOUT = 900.0
"""Seconds one test run may take (a compile included) before the mutation counts as killed."""


class Outcome(NamedTuple):
    """What one mutation's test run gave: 'killed', 'survived' or 'error', and why."""

    status: str
    detail: str
    seconds: float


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
