# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Every mutation of ``make mutate`` (test/support/mutations.py) still applies to the current sources.

A source edit that moves the text a mutation replaces would make it silently test nothing;
this fails instead, naming the mutation. The mutated module must still compile, so that a kill
is a test noticing wrong numbers, not an import failing.
"""
from pathlib import Path
import shutil

from mutations import apply, MUTATIONS, ROOT
import pytest


def test_mutations_are_distinct_and_cover_the_layers():
    assert len({m.name for m in MUTATIONS}) == len(MUTATIONS)
    assert len({m.edits for m in MUTATIONS}) == len(MUTATIONS)
    paths = {m.path for m in MUTATIONS}
    assert {'core/kernels/dynamics.py', 'core/kernels/batch.py', 'core/kernels/crba.py',
            'core/kernels/joint_terms.py', 'core/model.py', 'description/urdf.py'} <= paths


@pytest.mark.parametrize('mutation', MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_mutation_applies(tmp_path: Path, mutation):
    src = ROOT / 'invdyn_ros' / mutation.path
    copy = tmp_path / 'invdyn_ros' / mutation.path
    copy.parent.mkdir(parents=True)
    shutil.copy2(src, copy)
    assert apply(mutation, tmp_path) is None
    mutated = copy.read_text(encoding='utf-8')
    assert mutated != src.read_text(encoding='utf-8')
    compile(mutated, str(copy), 'exec')
