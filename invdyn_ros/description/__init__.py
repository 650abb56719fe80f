# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Untrusted text into a core model: safe XML, URDF loading (the model-parameters file later)."""
