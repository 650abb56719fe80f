# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Shared test set-up: rclpy processes stay on loopback, on the test run's own DDS domain.

Where rclpy is not importable (a venv without ROS, such as ``make test-numpy1``'s), every test
that needs it is skipped with a reason (test/support/optional.py): test/node/ as a whole (its
own conftest), and elsewhere each test that asks for an rclpy context or calls pytest.importorskip.
A missing rclpy never makes collection fail.
"""
import os

from optional import NO_RCLPY
import pytest

os.environ.setdefault('ROS_DOMAIN_ID', '61')
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def _context():
    # Imported here: tests that must run without rclpy (bag checks) share this conftest.
    rclpy = pytest.importorskip('rclpy', reason=NO_RCLPY)
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_context():
    """Yield an initialised rclpy Context of the test's own; it is shut down afterwards."""
    yield from _context()


@pytest.fixture(scope='module')
def module_context():
    """Yield one initialised rclpy Context shared by a test module's node harnesses."""
    yield from _context()
