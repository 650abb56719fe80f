# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""rclpy Contexts for tests (a helper module; rclpy is imported only when one is made)."""
from typing import Any, Iterator


def fresh_context() -> Iterator[Any]:
    """Yield an initialised rclpy Context of its own (skip without rclpy); shut down after."""
    import pytest
    from optional import NO_RCLPY
    rclpy = pytest.importorskip('rclpy', reason=NO_RCLPY)
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
