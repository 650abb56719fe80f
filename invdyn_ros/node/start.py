# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The ``invdyn_node`` executable: start the URDF reader's child, then the node.

A cold start spends most of its time in two imports: rclpy with the compiled kernels in the
node, and the URDF reader in the builder's child (:mod:`invdyn_ros.live.builder`). Starting
the child here, before this process imports either, lets the two run side by side on a
machine's cores, so that the first torque comes sooner. The child is stopped as soon as the
first model turns out to be cached.
"""
from typing import List, Optional


def main(args: Optional[List[str]] = None) -> int:
    """Run invdyn_node (see :func:`invdyn_ros.node.managed.main`: either node class)."""
    from invdyn_ros.core.kernels import quiet_idle_threads
    quiet_idle_threads()
    from invdyn_ros.live import builder
    builder.start_spare()
    from invdyn_ros.node import lean
    lean.import_numba()   # before anything else imports it: see node/lean.py
    from invdyn_ros.node.managed import main as run_node
    return run_node(args)


if __name__ == '__main__':
    import sys
    sys.exit(main())
