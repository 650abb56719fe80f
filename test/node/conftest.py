# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Every test here runs invdyn_node once per pass (executor kind, hot path).

The passes: each executor kind it has (events and single-threaded) with the compiled
joint-state path, and events with the Python hot path. A pass sets $INVDYN_EXECUTOR and
$INVDYN_HOT_PATH (read by in-process harnesses at node construction, inherited by node
processes); its id names it: ``events``, ``single_threaded``, ``events-python``. A test
that is about the compiled path itself asks for ``native_only``.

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


def _passes():
    """Return the (executor kind, hot path) of each pass."""
    if not HAVE_RCLPY:
        return [('none', 'none')]
    from invdyn_ros.node import executor as executors
    kinds = [k for k in executors.KINDS if k != 'events' or executors.events_available()]
    # The Python hot path on the executor invdyn_node prefers (the first one available).
    return [(k, 'native') for k in kinds] + [(kinds[0], 'python')]


def _pass_id(run) -> str:
    kind, hot = run
    return kind if hot == 'native' else f'{kind}-{hot}'


@pytest.fixture(scope='module', params=_passes(), ids=_pass_id)
def node_pass(request):
    """Yield (executor kind, hot path) of this pass: harnesses and node processes use both."""
    from invdyn_ros.live.settings import DEVELOPER_DEFAULTS
    import node_harness
    kind, hot = request.param
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(node_harness, 'EXECUTOR', kind)
        # The parameters' developer defaults: read at node construction, and inherited.
        patch.setenv(DEVELOPER_DEFAULTS['executor'], kind)
        patch.setenv(DEVELOPER_DEFAULTS['hot_path'], hot)
        yield request.param


@pytest.fixture(scope='module')
def executor_kind(node_pass):
    """Yield the executor kind of this pass."""
    yield node_pass[0]


@pytest.fixture(scope='module')
def hot_path(node_pass):
    """Yield the hot path this pass asks for ('native' or 'python')."""
    yield node_pass[1]


@pytest.fixture
def native_only(hot_path):
    """Skip a test about the compiled joint-state path on the Python pass."""
    if hot_path != 'native':
        pytest.skip(f'about the compiled joint-state path; this pass runs the {hot_path} one')


@pytest.fixture
def ros_context(executor_kind):
    """Yield an initialised rclpy Context of the test's own (one pass per executor kind)."""
    yield from fresh_context()


@pytest.fixture(scope='module')
def module_context(executor_kind):
    """Yield one rclpy Context shared by a module's harnesses (one pass per executor kind)."""
    yield from fresh_context()


# The arm most node tests talk to, and what its answers are checked against; a module that needs
# another one defines its own fixture of the same name.
@pytest.fixture(scope='module')
def arm(module_context):
    """Yield a harness around a node for arm7 with tip tool0 and the default timeouts."""
    from node_harness import ARM, Harness, overrides
    h = Harness(module_context, overrides(robot_description=ARM, tip_link='tool0'))
    yield h
    h.close()


@pytest.fixture(scope='module')
def held(module_context):
    """
    Yield a harness for arm7 (tip tool0) whose accelerations and wrench are held for a minute.

    With the default 0.1 s a loaded machine can let one expire between its acceptance and the
    state it is meant for: for tests about the torques of those inputs, not their timeouts.
    """
    from node_harness import ARM, Harness, overrides
    h = Harness(module_context, overrides(robot_description=ARM, tip_link='tool0',
                                          acceleration_timeout=60.0, wrench_timeout=60.0))
    yield h
    h.close()


@pytest.fixture(scope='module')
def model():
    """Return the core model of arm7 with tip tool0."""
    from invdyn_ros import RobotModel
    from node_harness import ARM
    return RobotModel.from_urdf_string(ARM, tip_link='tool0')


@pytest.fixture(scope='module')
def oracle(model):
    """Return Pinocchio for arm7 in the model's joint order."""
    from node_harness import ARM
    from pin_oracle import PinOracle
    return PinOracle(ARM, model.joint_names)
