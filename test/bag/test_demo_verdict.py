# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""A live replay passes only when every state is answered, none wrong, few enough mispaired."""
from invdyn_ros.bag.check import Verdict
import numpy as np


def verdict(answered=5000, mispaired=0, wrong=0) -> Verdict:
    """Return a verdict over 5000 states with those counts."""
    return Verdict(answered=answered, states=5000, right=answered - mispaired - wrong,
                   mispaired=np.arange(mispaired), wrong=np.arange(wrong), worst_wrong=1.0,
                   right_stamps=np.zeros(0, np.int64))


def test_a_replay_passes_only_when_full_and_exact():
    assert verdict().failures() == [] and verdict(mispaired=5).failures(0.001) == []
    assert verdict(answered=4999).failures() == ['1 joint states unanswered']
    assert verdict(mispaired=6).failures(0.001) == ['6 mispaired, more than 0.1% of 5000']
    assert verdict(mispaired=1).failures() == ['1 mispaired, more than 0.0% of 5000']
    assert verdict(wrong=1).failures(0.001) == ['1 answered wrong']
    assert len(verdict(answered=4000, mispaired=10, wrong=2).failures()) == 3
