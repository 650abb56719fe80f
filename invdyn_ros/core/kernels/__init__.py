# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled kernels: RNEA and forward kinematics (``dynamics``), CRBA (``crba``), SIMD batches.

The batch kernels run on numba's OpenMP threads; OpenMP's default of spinning idle threads
stalls each call by tens of ms when the cores are shared with other processes (a ROS graph
always is). The default is set here, before numba starts its threading layer; a value the user
set wins.
"""
import os

os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')
