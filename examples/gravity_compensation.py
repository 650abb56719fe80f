# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Gravity compensation and the mass matrix of the bundled 7-DoF arm, checked by an identity.

g(q) holds the arm still; τ(q, 0, a) − g(q) = M(q) a for any a (no velocity, no Coriolis).
Run: ``python examples/gravity_compensation.py``.
"""
from pathlib import Path

from invdyn_ros import RobotModel
import numpy as np

URDF = Path(__file__).resolve().parents[1] / 'urdf' / 'arm7.urdf'


def main() -> None:
    """Print g(q) at a pose, and check M(q) against two inverse-dynamics calls."""
    model = RobotModel.from_urdf_file(URDF, tip_link='tool0')
    q = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.5])
    g = model.gravity_torques(q)
    print('joints:', ', '.join(model.joint_names))
    print('g(q) [N m]:', np.array2string(g, precision=3))
    a = np.linspace(-1.0, 1.0, model.nq)
    tau = model.inverse_dynamics(q, np.zeros(model.nq), a)
    M = model.mass_matrix(q)
    assert np.allclose(tau - g, M @ a, atol=1e-10)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    print('tau(q, 0, a) - g(q) = M(q) a: holds; M symmetric positive definite')


if __name__ == '__main__':
    main()
