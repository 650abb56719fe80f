# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Every test here runs invdyn_node, once per executor kind it has (events and single-threaded).

Without rclpy each module is skipped, with the reason. Not by a skip raised while this conftest
loads: given as ``pytest test/node`` it loads before collection starts, and pytest aborts there.
Instead each test module is collected as one that skips (reported per module), and nothing of
ROS is imported.
"""
from contexts import fresh_context
from optional import NO_RCLPY
import pytest

try:
    import rclpy  # noqa: F401 - only whether it imports
    HAVE_RCLPY = True
except ImportError:
    HAVE_RCLPY = False


class _SkippedModule(pytest.Module):
    """A test module that is skipped instead of imported."""

    def _getobj(self):
        pytest.skip(NO_RCLPY, allow_module_level=True)


def pytest_pycollect_makemodule(module_path, parent):
    """Collect each test module of this directory as skipped when rclpy is missing."""
    if HAVE_RCLPY:
        return None
    return _SkippedModule.from_parent(parent, path=module_path)


def _kinds():
    if not HAVE_RCLPY:
        return ['none']
    from invdyn_ros.node import executor as executors
    return [k for k in executors.KINDS if k != 'events' or executors.events_available()]


@pytest.fixture(scope='module', params=_kinds())
def executor_kind(request):
    """Yield the executor kind of this pass: harnesses and node processes spin with it."""
    from invdyn_ros.node import executor as executors
    import node_harness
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
