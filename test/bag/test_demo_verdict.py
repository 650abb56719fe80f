# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""`make demo` fails when its live judge finds a state unanswered, wrong, or too many mispaired."""
from invdyn_ros.bag.explain import Verdict
import numpy as np
from tools.demo import _passed


def verdict(answered=5000, mispaired=0, wrong=0) -> Verdict:
    """Return a verdict over 5000 states with those counts."""
    return Verdict(answered=answered, states=5000, right=answered - mispaired - wrong,
                   mispaired=np.arange(mispaired), wrong=np.arange(wrong), worst_wrong=1.0,
                   right_stamps=np.zeros(0, np.int64))


def test_the_demo_passes_only_a_full_exact_replay(capsys):
    assert _passed(verdict()) and _passed(verdict(mispaired=5))
    assert capsys.readouterr().out == ''
    assert not _passed(verdict(answered=4999))
    assert '1 joint states unanswered' in capsys.readouterr().out
    assert not _passed(verdict(mispaired=6))
    assert '6 mispaired, more than 0.1% of 5000' in capsys.readouterr().out
    assert not _passed(verdict(wrong=1))
    assert '1 answered wrong' in capsys.readouterr().out
