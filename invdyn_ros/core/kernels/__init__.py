# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The compiled kernels: RNEA and forward kinematics (``dynamics``), CRBA (``crba``), SIMD batches.

The batch kernels run on numba's OpenMP threads; OpenMP's default of spinning idle threads
stalls each call by tens of ms when the cores are shared with other processes (a ROS graph
always is). :func:`quiet_idle_threads` asks for passive waiting. The executables call it first
thing; importing the library changes nothing in its process's environment, so a program that
runs batches on shared cores calls it (or sets ``OMP_WAIT_POLICY``) before its first batch.
"""
import os


def quiet_idle_threads() -> None:
    """
    Set ``OMP_WAIT_POLICY=PASSIVE`` unless it is set: idle OpenMP threads sleep, not spin.

    It takes effect if called before numba starts its threading layer (the first parallel
    kernel call of the process, and in child processes started after it).
    """
    os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')
