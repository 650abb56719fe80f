# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The manual's worked example: the joint torque that pushes a one-link arm's tip on a wall.

The link is 0.5 m long and turns about z; at θ = 0 the tip is at (0.5, 0, 0). Pushing 10 N along
the tip's +y is the wrench F_tip = (m, f) = (0, 0, 0, 0, 10, 0) in the tip frame, so
τ = J_bᵀ F_tip = 0.5 m · 10 N = 5 N m. Run: ``python examples/tip_wrench.py``.
"""
from invdyn_ros import RobotModel
import numpy as np

URDF = '''<robot name="one">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.25 0 0"/><mass value="1.0"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.0208" iyz="0" izz="0.0208"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="0.5 0 0"/></joint>
</robot>'''


def main() -> None:
    """Print τ for the wall push, and the same wrench given in the base frame."""
    model = RobotModel.from_urdf_string(URDF, tip_link='tip', gravity=(0, 0, -9.81))
    wrench = [0, 0, 0, 0, 10.0, 0]
    tau = model.inverse_dynamics([0.0], [0.0], [0.0], tip_wrench=wrench)
    print(f'tau = {tau} N m (expected [5.])')
    assert np.allclose(tau, [5.0], rtol=1e-12)
    # At θ = 0 the base and tip axes agree: only the moment arm moves the wrench.
    at_tip = model.wrench_to_tip([0.0], wrench, 'base')
    print(f'the same push given in the base frame, at the tip: {at_tip}')


if __name__ == '__main__':
    main()
