# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The lecture notes' worked examples (Ch2, Lynch & Park notation) as analytic oracles.

Every expected value below is a closed form derived by hand (or copied from the notes), never an
output of invdyn_ros. Units SI: lengths [m], masses [kg], angles [rad], torques [N m], forces
[N]. Twists and wrenches are (angular, linear). The tip wrench is the wrench the tip EXERTS on
the environment, in the tip frame (team contract).
"""
from invdyn_ros import RobotModel
from invdyn_ros.core.inertia import (
    box_inertia, compound, cylinder_inertia, principal_axes, spatial_inertia,
    spatial_inertia_at, steiner,
)
from invdyn_ros.core.spatial import ad
import numpy as np
import pytest

G0 = 9.81
ZERO_INERTIA = '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
# Float64 dynamics against float64 closed forms: only round-off separates them.
RTOL, ATOL = 1e-10, 1e-10


def _f(x: float) -> str:
    """Format a number for a URDF attribute without losing precision."""
    return f'{float(x):.17g}'


def _point_mass(m: float, x: float) -> str:
    """Return an <inertial> for a point mass m [kg] at (x, 0, 0) [m] of its link frame."""
    return (f'<inertial><origin xyz="{_f(x)} 0 0"/><mass value="{_f(m)}"/>{ZERO_INERTIA}'
            '</inertial>')


def _states(seed: int, n: int, count: int = 8):
    """Return seeded (q, v, a) rows, each (count, n), plus the all-zero state first."""
    rng = np.random.default_rng(seed)
    q = np.vstack([np.zeros(n), rng.uniform(-np.pi, np.pi, (count - 1, n))])
    v = np.vstack([np.zeros(n), rng.normal(0.0, 2.0, (count - 1, n))])
    a = np.vstack([np.zeros(n), rng.normal(0.0, 3.0, (count - 1, n))])
    return q, v, a


# ---------------------------------------------------------------- Example 1: the bent link
# Geometry (chosen; the notes' figure is not available). The joint axis z0 is HORIZONTAL: the
# base frame has z0 along the joint axis and gravity along -y0, g = (0, -g0, 0), so gravity acts
# in the plane of rotation. Part 1 leaves the axis perpendicular to it, along x1 (x1 = x0 rotated
# by θ about z0): m1 at p1 = l1 (cos θ, sin θ, 0). Part 2 starts at the end of part 1 and is
# bent by the constant angle φ, either
#   'out':  towards +z0 (bend about y1):  p2 = (l1 + l2 cos φ)(cos θ, sin θ, 0) + (0, 0, l2 sin φ)
#   'in':   inside the plane (about z1):  p2 = l1 (cos θ, sin θ, 0) + l2 (cos(θ+φ), sin(θ+φ), 0)
# Lagrangian: K = ½ Σ mᵢ |ṗᵢ|² = ½ M θ̇² with M constant, P = -Σ mᵢ g·pᵢ = g0 Σ mᵢ yᵢ:
#   'out':  M = m1 l1² + m2 (l1 + l2 cos φ)²,  g(θ) = g0 (m1 l1 + m2 (l1 + l2 cos φ)) cos θ
#   'in':   M = m1 l1² + m2 (l1² + l2² + 2 l1 l2 cos φ),
#           g(θ) = g0 (m1 l1 cos θ + m2 (l1 cos θ + l2 cos(θ + φ)))
# τ = M θ̈ + g(θ); c = 0 because M does not depend on θ. For any gravity vector (gx, gy, gz) and
# 'out': g(θ) = (m1 l1 + m2 (l1 + l2 cos φ)) (gx sin θ − gy cos θ); gz does nothing.
BENT = [  # (m1, m2, l1, l2, φ)
    (1.0, 1.0, 1.0, 1.0, np.pi / 3),
    (2.0, 0.5, 0.4, 0.9, 2.3),
    (0.3, 4.0, 0.25, 0.6, -0.8),
]


def _bent_link_urdf(m1, m2, l1, l2, phi, bend):
    rpy = f'0 {_f(-phi)} 0' if bend == 'out' else f'0 0 {_f(phi)}'  # Ry(-φ) tilts x1 to +z0
    return f"""<robot name="bent_link">
  <link name="base"/>
  <joint name="theta" type="continuous">
    <parent link="base"/><child link="part1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
  </joint>
  <link name="part1">{_point_mass(m1, l1)}</link>
  <joint name="bend" type="fixed">
    <parent link="part1"/><child link="part2"/><origin xyz="{_f(l1)} 0 0" rpy="{rpy}"/>
  </joint>
  <link name="part2">{_point_mass(m2, l2)}</link>
</robot>"""


def _bent_link_closed_form(m1, m2, l1, l2, phi, bend, theta):
    if bend == 'out':
        M = m1 * l1**2 + m2 * (l1 + l2 * np.cos(phi)) ** 2
        g = G0 * (m1 * l1 + m2 * (l1 + l2 * np.cos(phi))) * np.cos(theta)
    else:
        M = m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * np.cos(phi))
        g = G0 * (m1 * l1 * np.cos(theta) + m2 * (l1 * np.cos(theta) + l2 * np.cos(theta + phi)))
    return M, g


@pytest.mark.parametrize('bend', ['out', 'in'])
@pytest.mark.parametrize('params', BENT)
def test_example1_bent_link(params, bend):
    model = RobotModel.from_urdf_string(_bent_link_urdf(*params, bend), gravity=(0, -G0, 0))
    assert model.joint_names == ('theta',)
    assert model.total_mass == pytest.approx(params[0] + params[1], rel=1e-15)
    q, v, a = _states(11, 1)
    for qk, vk, ak in zip(q, v, a):
        M, g = _bent_link_closed_form(*params, bend, qk[0])
        np.testing.assert_allclose(model.mass_matrix(qk), [[M]], rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.gravity_torques(qk), [g], rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.coriolis_torques(qk, vk), [0.0], atol=ATOL)
        np.testing.assert_allclose(model.inverse_dynamics(qk, vk, ak), [M * ak[0] + g],
                                   rtol=RTOL, atol=ATOL)
        tau = np.array([1.7 - qk[0]])
        np.testing.assert_allclose(model.forward_dynamics(qk, vk, tau), (tau - g) / M,
                                   rtol=RTOL, atol=ATOL)
    # A batch answers the same as the closed form row by row.
    M, g = _bent_link_closed_form(*params, bend, q[:, 0])
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a)[:, 0], M * a[:, 0] + g,
                               rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize('gravity', [(G0, 0.0, 0.0), (0.0, 0.0, -G0), (1.2, -3.4, 5.6)])
def test_example1_any_gravity_direction(gravity):
    m1, m2, l1, l2, phi = BENT[1]
    model = RobotModel.from_urdf_string(_bent_link_urdf(m1, m2, l1, l2, phi, 'out'),
                                        gravity=gravity)
    gx, gy, _ = gravity
    for theta in np.linspace(-3.0, 3.0, 7):
        lever = m1 * l1 + m2 * (l1 + l2 * np.cos(phi))
        expect = lever * (gx * np.sin(theta) - gy * np.cos(theta))
        np.testing.assert_allclose(model.gravity_torques([theta]), [expect], rtol=RTOL,
                                   atol=ATOL)


# ---------------------------------------------------------------- Example 2: planar 2R
# Both joints about z, links along x of their frames, point masses at the link ends, gravity
# along -y of the plane: M, c, g exactly as printed in the notes.
TWO_R = [(1.0, 1.0, 1.0, 1.0), (2.0, 0.5, 0.7, 0.4), (0.3, 3.0, 0.25, 1.1)]  # m1, m2, L1, L2


def _two_r_urdf(m1, m2, L1, L2):
    return f"""<robot name="planar_2r">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="100" velocity="10"/>
  </joint>
  <link name="link1">{_point_mass(m1, L1)}</link>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="{_f(L1)} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="100" velocity="10"/>
  </joint>
  <link name="link2">{_point_mass(m2, L2)}</link>
  <joint name="ee_joint" type="fixed">
    <parent link="link2"/><child link="ee"/><origin xyz="{_f(L2)} 0 0"/>
  </joint>
  <link name="ee"/>
</robot>"""


def _two_r_closed_form(m1, m2, L1, L2, q, v):
    """Return (M, c, g) of the notes' Example 2 at one state."""
    t1, t2 = q
    d1, d2 = v
    c2, s2 = np.cos(t2), np.sin(t2)
    M = np.array([
        [m1 * L1**2 + m2 * (L1**2 + 2 * L1 * L2 * c2 + L2**2), m2 * (L1 * L2 * c2 + L2**2)],
        [m2 * (L1 * L2 * c2 + L2**2), m2 * L2**2],
    ])
    c = np.array([-m2 * L1 * L2 * s2 * (2 * d1 * d2 + d2**2), m2 * L1 * L2 * d1**2 * s2])
    g12 = m2 * G0 * L2 * np.cos(t1 + t2)
    g = np.array([(m1 + m2) * L1 * G0 * np.cos(t1) + g12, g12])
    return M, c, g


@pytest.mark.parametrize('params', TWO_R)
def test_example2_planar_2r(params):
    model = RobotModel.from_urdf_string(_two_r_urdf(*params), gravity=(0, -G0, 0))
    assert model.joint_names == ('j1', 'j2')
    q, v, a = _states(21, 2, 12)
    q[1] = (0.0, np.pi / 2)  # the notes' cos θ2 / sin θ2 terms at their extremes
    q[2] = (np.pi / 2, np.pi)
    for qk, vk, ak in zip(q, v, a):
        M, c, g = _two_r_closed_form(*params, qk, vk)
        np.testing.assert_allclose(model.mass_matrix(qk), M, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.coriolis_torques(qk, vk), c, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.gravity_torques(qk), g, rtol=RTOL, atol=ATOL)
        tau = M @ ak + c + g
        np.testing.assert_allclose(model.inverse_dynamics(qk, vk, ak), tau, rtol=RTOL,
                                   atol=ATOL)
        np.testing.assert_allclose(model.forward_dynamics(qk, vk, tau), ak, rtol=1e-9,
                                   atol=1e-9)
        other = np.array([3.0, -1.0])
        np.testing.assert_allclose(model.forward_dynamics(qk, vk, other),
                                   np.linalg.solve(M, other - c - g), rtol=1e-9, atol=1e-9)
    expect = np.array([_two_r_closed_form(*params, qk, vk)[0] @ ak
                       + sum(_two_r_closed_form(*params, qk, vk)[1:])
                       for qk, vk, ak in zip(q, v, a)])
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a), expect, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize('params', TWO_R)
def test_example2_tip_wrench_is_jacobian_transpose(params):
    """
    τ gains Jᵀ f + m_z (1, 1) for the wrench (m, f) that the end point exerts.

    The end point is p = (L1 c1 + L2 c12, L1 s1 + L2 s12); the ee frame is rotated by θ1 + θ2
    about z, so f in the base frame is Rz(θ1 + θ2) f_ee. Out-of-plane parts (f_z, m_x, m_y) do no
    work along z-axis joints and add nothing.
    """
    m1, m2, L1, L2 = params
    model = RobotModel.from_urdf_string(_two_r_urdf(*params), tip_link='ee',
                                        gravity=(0, -G0, 0))
    rng = np.random.default_rng(22)
    q, v, a = _states(23, 2)
    for qk, vk, ak in zip(q, v, a):
        wrench = rng.normal(0.0, 10.0, 6)
        t1, t12 = qk[0], qk[0] + qk[1]
        J = np.array([[-L1 * np.sin(t1) - L2 * np.sin(t12), -L2 * np.sin(t12)],
                      [L1 * np.cos(t1) + L2 * np.cos(t12), L2 * np.cos(t12)]])
        R = np.array([[np.cos(t12), -np.sin(t12)], [np.sin(t12), np.cos(t12)]])
        extra = J.T @ (R @ wrench[3:5]) + wrench[2]
        M, c, g = _two_r_closed_form(*params, qk, vk)
        np.testing.assert_allclose(model.inverse_dynamics(qk, vk, ak, tip_wrench=wrench),
                                   M @ ak + c + g + extra, rtol=RTOL, atol=1e-9)
        np.testing.assert_allclose(
            model.forward_dynamics(qk, vk, M @ ak + c + g + extra, tip_wrench=wrench), ak,
            rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------- Example 3: Cartesian PPP
# Joint 1 slides along z0 (vertical, gravity -z0) and carries links 1, 2, 3; joint 2 slides
# along x0 carrying links 2, 3; joint 3 along y0 carrying link 3. No link rotates, so rotational
# inertias and CoM offsets do not matter: K = ½ (m1+m2+m3) ḋ1² + ½ (m2+m3) ḋ2² + ½ m3 ḋ3²,
# P = (m1+m2+m3) g0 d1 (+ const): M = diag(m1+m2+m3, m2+m3, m3), c = 0,
# g = ((m1+m2+m3) g0, 0, 0). For any gravity vector gv: gᵢ = -(Σ_{k≥i} m_k) gv·aᵢ.
def _ppp_urdf(m1, m2, m3):
    def link(name, m, com, diag):
        return (f'<link name="{name}"><inertial><origin xyz="{com}" rpy="0.3 -0.2 0.5"/>'
                f'<mass value="{_f(m)}"/><inertia ixx="{diag[0]}" ixy="0.001" ixz="0" '
                f'iyy="{diag[1]}" iyz="-0.002" izz="{diag[2]}"/></inertial></link>')

    def joint(name, parent, child, xyz, axis):
        return (f'<joint name="{name}" type="prismatic"><parent link="{parent}"/>'
                f'<child link="{child}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/>'
                '<limit lower="-1" upper="1" effort="100" velocity="1"/></joint>')

    return ('<robot name="cartesian_ppp"><link name="base"/>'
            + joint('d1', 'base', 'link1', '0.1 0.2 0.3', '0 0 1')
            + link('link1', m1, '0.05 0 0.1', (0.02, 0.03, 0.04))
            + joint('d2', 'link1', 'link2', '0 0.1 0.4', '1 0 0')
            + link('link2', m2, '0.2 0.01 0', (0.01, 0.05, 0.05))
            + joint('d3', 'link2', 'link3', '0.3 0 -0.1', '0 1 0')
            + link('link3', m3, '0 0.1 -0.05', (0.004, 0.003, 0.005))
            + '</robot>')


PPP_AXES = np.eye(3)[[2, 0, 1]]  # joint axes in the base frame: z0, x0, y0


@pytest.mark.parametrize('masses', [(5.0, 3.0, 1.0), (0.7, 2.2, 4.1)])
def test_example3_cartesian_ppp(masses):
    m1, m2, m3 = masses
    carried = np.array([m1 + m2 + m3, m2 + m3, m3])
    model = RobotModel.from_urdf_string(_ppp_urdf(*masses))
    q, v, a = _states(31, 3)
    q *= 0.3  # [m] within the limits
    for qk, vk, ak in zip(q, v, a):
        np.testing.assert_allclose(model.mass_matrix(qk), np.diag(carried), rtol=RTOL,
                                   atol=ATOL)
        np.testing.assert_allclose(model.coriolis_torques(qk, vk), 0.0, atol=ATOL)
        g = np.array([carried[0] * G0, 0.0, 0.0])
        np.testing.assert_allclose(model.gravity_torques(qk), g, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.inverse_dynamics(qk, vk, ak), carried * ak + g,
                                   rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(model.forward_dynamics(qk, vk, g), 0.0, atol=ATOL)
    gv = np.array([1.5, -2.5, -9.0])
    tilted = RobotModel.from_urdf_string(_ppp_urdf(*masses), gravity=gv)
    np.testing.assert_allclose(tilted.gravity_torques(q), np.tile(-carried * (PPP_AXES @ gv),
                                                                  (len(q), 1)),
                               rtol=RTOL, atol=ATOL)


# ---------------------------------------------------------------- the compound body example
# Chosen dimensions (the notes' figure is not available): a solid cylinder of 2 kg, radius
# r = 0.1 m, height h = 0.2 m, axis along z_a, centred at the origin of {a}; a solid prism of
# 1 kg, 0.3 x 0.05 x 0.05 m (length along x_a), centred on the x_a axis and touching the
# cylinder's side: its centre is at (r + 0.15, 0, 0) = (0.25, 0, 0) in {a}.
# (I)  com = (2 (0, 0, 0) + 1 (0.25, 0, 0)) / 3 = (1/12, 0, 0) m.
# (II) about the com, axes of {a} (Steiner with d_cyl = 1/12, d_prism = 0.25 - 1/12 = 1/6):
#   Ixx = 2 (3r² + h²)/12 + 1 (0.05² + 0.05²)/12                      = 0.0120833 kg m²
#   Iyy = 2 (3r² + h²)/12 + 2 (1/12)² + 1 (0.3² + 0.05²)/12 + 1 (1/6)²  = 0.0610417 kg m²
#   Izz = 2 r²/2          + 2 (1/12)² + 1 (0.3² + 0.05²)/12 + 1 (1/6)²  = 0.0593750 kg m²
#   and the products of inertia vanish (both solids are symmetric about the x_a axis).
CYL_M, CYL_R, CYL_H = 2.0, 0.1, 0.2
BOX_M, BOX_L, BOX_W, BOX_T = 1.0, 0.3, 0.05, 0.05
BOX_X = CYL_R + BOX_L / 2


def _compound_by_hand():
    com = np.array([BOX_M * BOX_X / (CYL_M + BOX_M), 0.0, 0.0])
    d_cyl, d_box = com[0], BOX_X - com[0]
    cyl_side = CYL_M * (3 * CYL_R**2 + CYL_H**2) / 12
    box_long = BOX_M * (BOX_L**2 + BOX_W**2) / 12
    inertia = np.diag([cyl_side + BOX_M * (BOX_W**2 + BOX_T**2) / 12,
                       cyl_side + CYL_M * d_cyl**2 + box_long + BOX_M * d_box**2,
                       CYL_M * CYL_R**2 / 2 + CYL_M * d_cyl**2 + box_long + BOX_M * d_box**2])
    return com, inertia


def _midpoints(lo: float, hi: float, n: int) -> np.ndarray:
    edges = np.linspace(lo, hi, n + 1)
    return 0.5 * (edges[1:] + edges[:-1])


def _compound_by_integration():
    """
    Integrate the two solids as mass elements (midpoint rule) and sum over both.

    Cylinder in cylindrical coordinates (dm ∝ ρ dρ dα dz), prism on a Cartesian grid. Mass and
    CoM (degree ≤ 1) are exact. For second moments the midpoint rule on n cells of a centred
    interval errs by exactly −1/n² relative (∫ρ³dρ on [0, R]: ≈ −1/(2n²)); α is exact for cos²,
    sin². With the cells below each diagonal moment is within ~2e-4 of its value.
    """
    rho, alpha, z = np.meshgrid(_midpoints(0, CYL_R, 100), _midpoints(0, 2 * np.pi, 64),
                                _midpoints(-CYL_H / 2, CYL_H / 2, 100), indexing='ij')
    w_cyl = rho.ravel()
    pts_cyl = np.stack([(rho * np.cos(alpha)).ravel(), (rho * np.sin(alpha)).ravel(),
                        z.ravel()], axis=1)
    box = np.meshgrid(_midpoints(CYL_R, CYL_R + BOX_L, 100), _midpoints(-BOX_W / 2, BOX_W / 2, 20),
                      _midpoints(-BOX_T / 2, BOX_T / 2, 20), indexing='ij')
    pts_box = np.stack([b.ravel() for b in box], axis=1)
    pts = np.vstack([pts_cyl, pts_box])
    dm = np.concatenate([CYL_M * w_cyl / w_cyl.sum(),
                         np.full(len(pts_box), BOX_M / len(pts_box))])
    com = dm @ pts / dm.sum()
    r = pts - com
    inertia = np.eye(3) * (dm @ np.sum(r * r, axis=1)) - (r * dm[:, None]).T @ r
    return dm.sum(), com, inertia


def test_compound_cylinder_and_prism():
    com_hand, I_hand = _compound_by_hand()
    np.testing.assert_allclose(com_hand, [1 / 12, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(np.diag(I_hand), [0.0120833, 0.0610417, 0.0593750], rtol=1e-5)
    parts = [(CYL_M, np.zeros(3), cylinder_inertia(CYL_M, CYL_R, CYL_H)),
             (BOX_M, np.array([BOX_X, 0.0, 0.0]), box_inertia(BOX_M, BOX_L, BOX_W, BOX_T))]
    mass, com, I_b = compound(parts)
    assert mass == pytest.approx(3.0, rel=1e-15)
    np.testing.assert_allclose(com, com_hand, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(I_b, I_hand, rtol=1e-12, atol=1e-15)
    # Steiner back to {a}: the compound's inertia about the cylinder centre is the plain sum of
    # the parts' inertias about that point (notes: inertias add in a common frame).
    about_a = sum(steiner(I, m, c) for m, c, I in parts)
    np.testing.assert_allclose(steiner(I_b, mass, com), about_a, rtol=1e-12, atol=1e-15)
    G_sum = sum(spatial_inertia_at(m, c, I) for m, c, I in parts)
    np.testing.assert_allclose(spatial_inertia_at(mass, com, I_b), G_sum, rtol=1e-12,
                               atol=1e-14)
    mass_num, com_num, I_num = _compound_by_integration()
    assert mass_num == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(com, com_num, rtol=1e-9, atol=1e-12)  # linear: exact
    # Tolerance: 5x the midpoint-rule bias above; products of inertia vanish by symmetry.
    np.testing.assert_allclose(np.diag(I_b), np.diag(I_num), rtol=1e-3)
    np.testing.assert_allclose(I_b - np.diag(np.diag(I_b)), I_num - np.diag(np.diag(I_num)),
                               rtol=0, atol=1e-12)


# ---------------------------------------------------------------- Euler's equations
def _euler_components(moments, w, wd):
    """Return the notes' component form of m = I ω̇ + ω × I ω in the principal frame."""
    Ixx, Iyy, Izz = moments
    return np.array([Ixx * wd[0] + (Izz - Iyy) * w[1] * w[2],
                     Iyy * wd[1] + (Ixx - Izz) * w[0] * w[2],
                     Izz * wd[2] + (Iyy - Ixx) * w[0] * w[1]])


def _rot(axis: int, t: float) -> np.ndarray:
    """Return the rotation by t [rad] about the x (0), y (1) or z (2) axis."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R = np.eye(3)
    R[i, i] = R[j, j] = np.cos(t)
    R[i, j], R[j, i] = -np.sin(t), np.sin(t)
    return R


BODY_MOMENTS = (0.02, 0.05, 0.11)  # [kg m²] principal moments of the test body
BODY_RPY = (0.4, -0.9, 2.1)        # principal frame in the body frame (URDF rpy)
R_BP = _rot(2, BODY_RPY[2]) @ _rot(1, BODY_RPY[1]) @ _rot(0, BODY_RPY[0])


def test_euler_equations_in_principal_axes():
    """
    The package's rigid-body wrench 𝒢𝒱̇ − [ad_𝒱]ᵀ𝒢𝒱 of a spinning body is Euler's equations.

    𝒢 about the CoM and 𝒱 = (ω, 0): the moment is I ω̇ + ω × I ω and the force zero; in the
    principal frame of principal_axes it is the notes' component form.
    """
    I_b = R_BP @ np.diag(BODY_MOMENTS) @ R_BP.T
    moments, R = principal_axes(I_b)
    np.testing.assert_allclose(moments, BODY_MOMENTS, rtol=1e-12)
    np.testing.assert_allclose(R @ np.diag(moments) @ R.T, I_b, rtol=0, atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    G = spatial_inertia(3.0, I_b)
    rng = np.random.default_rng(41)
    for _ in range(10):
        w, wd = rng.normal(0.0, 3.0, 3), rng.normal(0.0, 5.0, 3)
        V, Vd = np.concatenate([w, np.zeros(3)]), np.concatenate([wd, np.zeros(3)])
        F = G @ Vd - ad(V).T @ G @ V
        np.testing.assert_allclose(F[3:], 0.0, atol=1e-14)
        np.testing.assert_allclose(R.T @ F[:3], _euler_components(moments, R.T @ w, R.T @ wd),
                                   rtol=1e-12, atol=1e-14)


def test_euler_equations_of_a_body_on_a_gimbal():
    """
    A rigid body whose CoM sits on three intersecting joint axes (z, y, x): a free rotor.

    R_sb = Rz(q1) Ry(q2) Rx(q3); its body angular velocity is ω_b = J_b(q) q̇ with
    J_b = [Rx(q3)ᵀ Ry(q2)ᵀ e_z, Rx(q3)ᵀ e_y, e_x]. Gravity acts at the fixed CoM, so g = 0 and
    τ = J_bᵀ m_b (virtual work m_b·ω_b = τ·q̇) with m_b from the notes' principal-axes form.
    """
    urdf = f"""<robot name="gimbal"><link name="base"/><link name="yaw"/><link name="pitch"/>
  <joint name="q1" type="continuous"><parent link="base"/><child link="yaw"/>
    <origin xyz="0.1 -0.2 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="q2" type="continuous"><parent link="yaw"/><child link="pitch"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="q3" type="continuous"><parent link="pitch"/><child link="body"/>
    <axis xyz="1 0 0"/></joint>
  <link name="body"><inertial><origin rpy="{' '.join(_f(x) for x in BODY_RPY)}"/>
    <mass value="3.0"/><inertia ixx="{BODY_MOMENTS[0]}" ixy="0" ixz="0" iyy="{BODY_MOMENTS[1]}"
    iyz="0" izz="{BODY_MOMENTS[2]}"/></inertial></link>
</robot>"""
    model = RobotModel.from_urdf_string(urdf, gravity=(0.5, -1.0, -G0))

    def jac(q):
        return np.column_stack([_rot(0, q[2]).T @ _rot(1, q[1]).T @ [0, 0, 1],
                                _rot(0, q[2]).T @ [0, 1, 0], [1, 0, 0]])

    rng = np.random.default_rng(42)
    h = 1e-6
    for _ in range(8):
        q = rng.uniform(-1.2, 1.2, 3)  # away from the gimbal lock at q2 = ±π/2
        v, a = rng.normal(0.0, 2.0, 3), rng.normal(0.0, 3.0, 3)
        J = jac(q)
        w = J @ v
        wd = J @ a + (jac(q + h * v) - jac(q - h * v)) / (2 * h) @ v  # J̇ v, O(h²) accurate
        m_b = R_BP @ _euler_components(BODY_MOMENTS, R_BP.T @ w, R_BP.T @ wd)
        np.testing.assert_allclose(model.gravity_torques(q), 0.0, atol=1e-12)
        np.testing.assert_allclose(model.inverse_dynamics(q, v, a), J.T @ m_b, rtol=1e-8,
                                   atol=1e-9)
        I_b = R_BP @ np.diag(BODY_MOMENTS) @ R_BP.T
        np.testing.assert_allclose(model.mass_matrix(q), J.T @ I_b @ J, rtol=1e-12,
                                   atol=1e-14)
