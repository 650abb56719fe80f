# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Why a test is skipped when an optional dependency is missing (pytest does not collect this).

rclpy and the ament linters come from ROS 2, which a plain pip venv (``make test-numpy1``'s)
does not have. A test module (or test) that needs one calls ``pytest.importorskip(name,
reason=...)`` with a reason from here, in its own file so that the skip report names it;
collection never fails on the import. CI installs both, so CI runs every test.
"""

NO_RCLPY = 'rclpy is not importable (no ROS 2 in this environment); CI installs it'
NO_LINTER = ('{} is not importable (an ament linter, from ROS 2 or the ros-jazzy-* wheels); '
             'CI installs it')
