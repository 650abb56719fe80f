# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Developer tools beside the package: the demo, the bag makers, the Pinocchio oracle."""
