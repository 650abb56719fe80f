# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Shared test set-up: rclpy processes stay on loopback, on the test run's own DDS domain.

Where rclpy is not importable (a venv without ROS, such as ``make test-numpy1``'s), every test
that needs it is skipped with a reason (test/support/optional.py): test/node/ as a whole (its
own conftest), and elsewhere each test that asks for an rclpy context or calls pytest.importorskip.
A missing rclpy never makes collection fail.
"""
import os
import shutil
import tempfile

from contexts import fresh_context
import pytest

os.environ.setdefault('ROS_DOMAIN_ID', '61')
# Idle OpenMP threads sleep, as in the executables: the suite shares two cores with its nodes.
os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# The node's model cache of the run's own (inherited by node processes): never the user's.
_MODEL_CACHE = tempfile.mkdtemp(prefix='invdyn_test_models_')
os.environ['INVDYN_MODEL_CACHE'] = _MODEL_CACHE


def pytest_sessionfinish(session, exitstatus):
    """Remove the run's model cache."""
    shutil.rmtree(_MODEL_CACHE, ignore_errors=True)


@pytest.fixture
def ros_context():
    """Yield an initialised rclpy Context of the test's own; it is shut down afterwards."""
    yield from fresh_context()


@pytest.fixture(scope='module')
def module_context():
    """Yield one initialised rclpy Context shared by a test module's node harnesses."""
    yield from fresh_context()
