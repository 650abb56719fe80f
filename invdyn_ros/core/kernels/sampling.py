# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The desired state of a trajectory at one stamp, compiled: one function for every caller.

invdyn_node's Python torque path and its compiled joint-state callback both call
:func:`sample_trajectory` per joint state (``invdyn_ros.live.inputs.sample_into``); the bag
tools sample whole arrays of stamps with ``invdyn_ros.live.trajectory.Trajectory.sample``,
which a test holds equal to this to 1e-12. The arrays are those of
``invdyn_ros.live.inputs.TrajectoryInput``, for m trajectory joints:

- ``t`` (K,): each point's time from the start [s], strictly increasing;
- ``qva`` (K-1, 6, 3 m): per segment, the coefficients of dt⁰..dt⁵ of [q | v | a], dt [s]
  the time since the segment's first point;
- ``ends`` (2, 3, m): (q, v, a) held before the first point and after the last (zeros where
  the trajectory gives none);
- ``dst`` (m,) int64: the model joint of each trajectory joint.

Stamps are int64 nanoseconds of the joint states' clock; q [rad | m], v [rad/s | m/s],
a [rad/s² | m/s²].
"""
from invdyn_ros.core.kernels.jit import FloatArray, njit
import numpy as np
from numpy.typing import NDArray


@njit(cache=True)
def sample_trajectory(t: FloatArray, qva: FloatArray, ends: FloatArray, start_ns: int,
                      stale_ns: int, stamp: int, dst: NDArray[np.int64], state: bool,
                      a: FloatArray, q: FloatArray, v: FloatArray) -> bool:
    """
    Write the trajectory's θ̈_d at ``stamp`` into ``a`` (n,); False, untouched, once stale.

    ``a`` is zero at the model joints the trajectory does not name. With ``state`` its q_d and
    v_d overwrite ``q`` and ``v`` (n,) at the joints it names; the others keep theirs. Stale:
    ``stamp`` after ``stale_ns`` (the last point plus acceleration_timeout).
    """
    if stamp > stale_ns:
        return False
    m = dst.shape[0]
    k = t.shape[0]
    tau = (stamp - start_ns) / 1e9
    a[:] = 0.0
    if tau < t[0] or k < 2 or tau >= t[k - 1]:
        end = ends[0] if (tau < t[0] or k < 2) else ends[1]
        for j in range(m):
            a[dst[j]] = end[2, j]
            if state:
                q[dst[j]] = end[0, j]
                v[dst[j]] = end[1, j]
        return True
    seg = np.searchsorted(t, tau, side='right') - 1
    dt = tau - t[seg]
    d2 = dt * dt
    d3 = d2 * dt
    powers = (1.0, dt, d2, d3, d3 * dt, d3 * d2)
    c = qva[seg]
    for j in range(m):
        qj = vj = aj = 0.0
        for i in range(6):
            qj += powers[i] * c[i, j]
            vj += powers[i] * c[i, m + j]
            aj += powers[i] * c[i, 2 * m + j]
        a[dst[j]] = aj
        if state:
            q[dst[j]] = qj
            v[dst[j]] = vj
    return True
