# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The rclpy-free logic that invdyn_node and the bag tools share: settings, joint plans, inputs."""
