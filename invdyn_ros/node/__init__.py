# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""invdyn_node (rclpy): parameter descriptors, the node, its executor and its diagnostics."""
