# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Node tests run once per executor kind invdyn_node has: events and the single-threaded one."""
from contexts import fresh_context
from invdyn_ros.node import executor as executors
import node_harness
import pytest

KINDS = [k for k in executors.KINDS if k != 'events' or executors.events_available()]


@pytest.fixture(scope='module', params=KINDS)
def executor_kind(request):
    """Yield the executor kind of this pass: harnesses and node processes spin with it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(node_harness, 'EXECUTOR', request.param)
        patch.setenv(executors.ENV, request.param)  # inherited by the console script
        yield request.param


@pytest.fixture
def ros_context(executor_kind):
    """Yield an initialised rclpy Context of the test's own (one pass per executor kind)."""
    yield from fresh_context()


@pytest.fixture(scope='module')
def module_context(executor_kind):
    """Yield one rclpy Context shared by a module's harnesses (one pass per executor kind)."""
    yield from fresh_context()
