# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Every test here runs invdyn_node, so without rclpy the directory is skipped, with a reason."""
from optional import NO_RCLPY
import pytest

# At import of this conftest: the skip then covers the whole directory, before any test module
# fails to import rclpy at collection.
pytest.importorskip('rclpy', reason=NO_RCLPY)
