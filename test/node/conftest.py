# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Every test here runs invdyn_node: without rclpy each module is skipped, with the reason.

Not by a skip raised while this conftest loads: given as ``pytest test/node`` it loads before
collection starts, and pytest aborts there. Instead each test module is collected as one that
skips (reported per module), and nothing of ROS is imported.
"""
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
