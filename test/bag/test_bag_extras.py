# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The tools' optional dependencies: present ones load, a missing one is named with its extra."""
from invdyn_ros.bag import extras
from invdyn_ros.errors import BagError
import pytest


def test_a_present_extra_loads():
    assert extras.load('json', '--plot').dumps([1]) == '[1]'
    assert extras.maybe('json') is not None


def test_a_missing_extra_is_named_with_the_feature_and_the_pip_extra():
    with pytest.raises(BagError) as err:
        extras.load('invdyn_no_such_module.sub', '--plot')
    text = str(err.value)
    assert text.startswith('--plot needs invdyn_no_such_module, which is not installed')
    assert 'invdyn_ros[tools]' in text
    assert extras.maybe('invdyn_no_such_module') is None
