# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The packed layouts: columns follow from the one table, and packing a model's arrays round-trips.

The derived fields are checked against an independent construction: a spatial inertia built by
``inertia.spatial_inertia_at`` from m [kg], c [m] and I_com [kg m²] must pack to m, h = m c and
I about the body origin, and a revolute (prismatic) axis to the screw (a, 0) ((0, a)).
"""
from pathlib import Path

from invdyn_ros import RobotModel
from invdyn_ros.core.inertia import spatial_inertia_at, steiner
from invdyn_ros.core.kernels import batch, layout
from invdyn_ros.core.kernels.layout import BODY, CONST, CTX, Field, JOINT_TERMS, Layout, ROW
import numpy as np
import pytest

URDF_DIR = Path(__file__).resolve().parents[2] / 'urdf'
# (URDF, tip link, with a payload): every bundled robot, and tips with and without a payload.
CASES = [(p.stem, None, False) for p in sorted(URDF_DIR.glob('*.urdf'))] + [
    ('hand', 'thumb_tip', False), ('hand', 'thumb_tip', True), ('arm7', 'tool0', True)]
INTEGER = ('parent', 'jtype', 'src')


@pytest.mark.parametrize('layout_table', [BODY, CTX, JOINT_TERMS, ROW, CONST],
                         ids=['BODY', 'CTX', 'JOINT_TERMS', 'ROW', 'CONST'])
def test_columns_tile_the_row_in_table_order(layout_table):
    column = 0
    for f in layout_table.fields:
        cols = layout_table.columns(f.name)
        assert (cols.start, cols.stop) == (column, column + int(np.prod(f.shape)))
        column = cols.stop
    assert column == layout_table.width


def test_the_kernels_constants_are_the_tables_columns():
    starts = {'R0': 'R_home', 'P0': 'p_home', 'AX0': 'axis', 'G0': 'G', 'MUL': 'mul',
              'OFF': 'off', 'PARENT': 'parent', 'JTYPE': 'jtype', 'SRC': 'src', 'S0': 'screw',
              'MASS': 'mass', 'H0': 'h', 'I0': 'I'}
    for const, name in starts.items():
        assert getattr(layout, const) == BODY.start(name), const
        assert type(getattr(layout, const)) is int    # numba's compile-time constant
    assert layout.N_FLOAT == BODY.width == 75
    ctx = {'CTX_DV0': 'dV0', 'CTX_RT0': 'R_tip', 'CTX_PT0': 'p_tip', 'CTX_TIP_BODY': 'tip_body'}
    for const, name in ctx.items():
        assert getattr(layout, const) == CTX.start(name), const
    assert layout.N_CTX == CTX.width == 19
    terms = {'ARMATURE': 'armature', 'COULOMB': 'coulomb', 'VISCOUS': 'viscous',
             'OFFSET': 'offset', 'INV_SCALE': 'inv_scale'}
    for const, name in terms.items():
        assert getattr(layout, const) == JOINT_TERMS.start(name), const
    assert layout.N_TERMS == JOINT_TERMS.width == 5
    assert batch.STRIDE == ROW.width * batch.PITCH and batch.N_CONST == CONST.width
    assert batch.C_MASS == CONST.start('mass') and int(batch.O_TH) == ROW.start('th') * batch.PITCH
    # What the batch kernel's loops assume of its tables (copies of 12 twist quantities, one loop
    # over the R(θ) and p(θ) coefficients).
    assert ROW.start('PD') == ROW.start('PV') + 6 and ROW.start('SD') == ROW.start('SV') + 6
    assert CONST.start('A1') - CONST.start('A0') == CONST.start('A2') - CONST.start('A1') == 9
    assert CONST.start('b1') - CONST.start('b0') == CONST.start('b2') - CONST.start('b1') == 3


@pytest.mark.parametrize('name, tip, payload', CASES)
def test_model_arrays_round_trip(name, tip, payload):
    model = RobotModel.from_urdf_file(URDF_DIR / f'{name}.urdf', tip_link=tip)
    if payload:
        model = model.with_payload(2.5, (0.01, -0.02, 0.08),
                                   (0.02, 0.001, -0.002, 0.03, 0.0015, 0.01))
    b = model.bodies
    fb = layout.pack_bodies(b.parent, b.jtype, b.src, b.mul, b.off, b.axis, b.R_home, b.p_home,
                            b.G)
    assert fb.shape == (len(b.parent), BODY.width) and fb.dtype == np.float64
    back = layout.unpack_bodies(fb)
    assert set(back) == set(layout.INPUT_FIELDS)
    for field in layout.INPUT_FIELDS:
        want = np.asarray(getattr(b, field))
        assert back[field].shape == want.shape, field
        assert np.array_equal(back[field], want), field
        assert (back[field].dtype.kind == 'i') == (field in INTEGER), field
    # The derived columns are what packing the unpacked arrays derives again, bit for bit.
    again = layout.pack_bodies(**back)
    assert again.tobytes() == fb.tobytes()
    assert BODY.pack(BODY.unpack(fb), len(fb)).tobytes() == fb.tobytes()


def test_derived_fields_from_an_independent_spatial_inertia():
    rng = np.random.default_rng(4)
    nb = 4
    mass = rng.uniform(0.5, 3.0, nb)
    com = rng.normal(0.0, 0.2, (nb, 3))
    A = rng.normal(size=(nb, 3, 3))
    I_com = A @ A.transpose(0, 2, 1) + 0.1 * np.eye(3)
    G = np.array([spatial_inertia_at(m, c, i) for m, c, i in zip(mass, com, I_com)])
    axis = rng.normal(size=(nb, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    jtype = np.array([layout.REVOLUTE, layout.PRISMATIC, layout.REVOLUTE, layout.PRISMATIC])
    fb = layout.pack_bodies(parent=[-1, 0, 1, 1], jtype=jtype, src=[0, 1, 2, 2],
                            mul=[1, 1, 1, -0.5], off=[0, 0, 0, 0.1], axis=axis,
                            R_home=np.broadcast_to(np.eye(3), (nb, 3, 3)),
                            p_home=rng.normal(size=(nb, 3)), G=G)
    f = BODY.unpack(fb)
    np.testing.assert_allclose(f['mass'], mass, rtol=1e-15)
    np.testing.assert_allclose(f['h'], mass[:, None] * com, rtol=1e-13, atol=1e-15)
    for k in range(nb):
        # I about the body origin: Steiner from the CoM (independent of 𝒢's block layout).
        np.testing.assert_allclose(f['I'][k], steiner(I_com[k], mass[k], -com[k]), rtol=1e-13,
                                   atol=1e-15)
        screw = np.zeros(6)
        screw[3 * jtype[k]:3 * jtype[k] + 3] = axis[k]
        assert np.array_equal(f['screw'][k], screw)
    assert np.array_equal(f['parent'], [-1, 0, 1, 1]) and f['parent'].dtype == np.int64


def test_context_round_trip():
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = (0.1, -0.2, 0.3)
    ctx = layout.pack_context((0.5, -1.0, -9.81), 3, T)
    assert ctx.shape == (CTX.width,)
    f = CTX.unpack(ctx)
    assert np.array_equal(f['dV0'], [0.0, 0.0, 0.0, -0.5, 1.0, 9.81])   # 𝒱̇₀ = (0, −g)
    assert np.array_equal(f['R_tip'], T[:3, :3]) and np.array_equal(f['p_tip'], T[:3, 3])
    assert f['tip_body'] == 3 and f['tip_body'].dtype == np.int64


def test_a_bad_table_or_missing_field_is_refused():
    with pytest.raises(ValueError, match="field 'x' appears twice"):
        Layout((Field('x', (3,), ''), Field('x', (), '')))
    table = Layout((Field('a', (2,), ''), Field('b', (), '', integer=True)))
    with pytest.raises(ValueError, match=r"missing fields \['b'\]"):
        table.pack({'a': [1.0, 2.0]})
    with pytest.raises(ValueError, match=r"unknown fields \['c'\]"):
        table.pack({'a': [1.0, 2.0], 'b': 1, 'c': 0})
    with pytest.raises(ValueError, match='2 columns, expected 3'):
        table.unpack(np.zeros((4, 2)))
