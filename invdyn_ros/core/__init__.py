# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The dynamics core: spatial algebra, inertia tools, the frozen model, its kernels (numba)."""
