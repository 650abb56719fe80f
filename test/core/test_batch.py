# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
batch.rnea_batch (blocked, SIMD layout) against dynamics.rnea_many and Pinocchio.

Both kernels get the same packed arrays, built from the public ``model.bodies``. Against
rnea_many τ must agree to 1e-12 of the batch's largest |τ| (plus 1e-12 N m); against Pinocchio
(arm7, mapped by joint name) to the 1e-9 relative error of test_pinocchio. Units are SI,
wrenches (m, f) in the tip_link frame.
"""
import json
import os
from pathlib import Path
import subprocess
import sys

from invdyn_ros import RobotModel, StateError
from invdyn_ros.core.kernels import batch
from invdyn_ros.core.kernels import dynamics as dyn
from invdyn_ros.core.kernels.status import BadShape, NonFiniteInput, NonFiniteResult
import numpy as np
from pin_oracle import assert_close, BUNDLED, PinOracle, urdf_text
import pytest

ROOT = Path(__file__).resolve().parents[2]
GRAVITY = (0.0, 4.9, -8.5)    # tilted, so that no axis is special [m/s²]
B = batch.BLOCK
SIZES = [1, 2, B - 1, B, B + 1, 3 * B + 5]
# Sub-models with several root bodies, tips on fixed-joint and mimic-joint links.
CASES = [(name, None, None) for name in BUNDLED] + [
    ('dual_arm', 'chest', 'right_finger_b'),
    ('hand', 'palm', 'thumb_tip'),
    ('hand', None, 'f1_tip'),
    ('arm7', 'link3', 'hand'),
]


def _kernel_args(model: RobotModel, gravity=None, tip: bool = True):
    """Return (fb, ctx) for the kernels; ``tip`` False leaves the tip out of the context."""
    b = model.bodies
    fb = dyn.pack_bodies(b.parent, b.jtype, b.src, b.mul, b.off, b.axis, b.R_home, b.p_home,
                         b.G)
    g = model.gravity if gravity is None else gravity
    ctx = dyn.pack_context(g, b.tip_body if tip else -1, b.T_tip_body)
    return fb, ctx


def _states(rng: np.random.Generator, n: int, size: int, spread: float = 3.5):
    """Return C-contiguous Q [rad | m], V [/s], A [/s²] of shape (size, n)."""
    return (rng.uniform(-spread, spread, (size, n)), rng.normal(0.0, 1.5, (size, n)),
            rng.normal(0.0, 3.0, (size, n)))


def _assert_same(got: np.ndarray, want: np.ndarray, what: str = '') -> None:
    assert got.shape == want.shape, what
    scale = 1.0 + float(np.abs(want).max()) if want.size else 1.0
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale, err_msg=what)


def _model(name: str, base=None, tip=None) -> RobotModel:
    model = RobotModel.from_urdf_string(urdf_text(name), base_link=base, gravity=GRAVITY,
                                        tip_link=tip)
    if tip is None:
        # Any modelled link will do as the tip: the last one (often a fixed tool frame).
        model = RobotModel.from_urdf_string(urdf_text(name), base_link=base, gravity=GRAVITY,
                                            tip_link=model.link_names[-1])
    return model


@pytest.fixture(scope='module')
def arm7() -> RobotModel:
    """Return arm7 with tip tool0 and the tilted gravity."""
    return _model('arm7', None, 'tool0')


@pytest.mark.parametrize('size', SIZES)
def test_arm7_matches_rnea_many(arm7, size):
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(size)
    Q, V, A = _states(rng, arm7.nq, size)
    for W in (rng.normal(0.0, 20.0, (size, 6)), rng.normal(0.0, 20.0, (1, 6)),
              np.zeros((1, 6))):
        _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, W), dyn.rnea_many(fb, ctx, Q, V, A, W),
                     f'N={size}, W {W.shape}')


def test_model_arrays_give_the_model_answers(arm7):
    # What the model's batch path would return once it calls rnea_batch.
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(6)
    Q, V, A = _states(rng, arm7.nq, B + 40)
    W = rng.normal(0.0, 20.0, (len(Q), 6))
    _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, W),
                 arm7.inverse_dynamics(Q, V, A, tip_wrench=W))


def test_one_wrench_row_serves_every_sample(arm7):
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(5)
    Q, V, A = _states(rng, arm7.nq, 2 * B + 3)
    w = rng.normal(0.0, 20.0, (1, 6))
    _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, w),
                 batch.rnea_batch(fb, ctx, Q, V, A, np.repeat(w, len(Q), axis=0)))


@pytest.mark.parametrize('case', CASES, ids=lambda c: f'{c[0]}:{c[1] or "root"}:{c[2] or "-"}')
def test_every_bundled_robot_matches_rnea_many(case):
    name, base, tip = case
    model = _model(name, base, tip)
    fb, ctx = _kernel_args(model)
    rng = np.random.default_rng(len(name))
    Q, V, A = _states(rng, model.nq, 2 * B + 17)
    W = rng.normal(0.0, 5.0, (len(Q), 6))
    _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, W), dyn.rnea_many(fb, ctx, Q, V, A, W),
                 f'{model.summary()}')


@pytest.mark.parametrize('gravity, tip', [((0.0, 0.0, 0.0), False), (GRAVITY, False),
                                          ((1.0, -2.0, 3.0), True)])
def test_other_contexts_and_a_payload(arm7, gravity, tip):
    # A payload's spatial inertia is transformed numerically: 𝒢's structure only to rounding.
    model = arm7.with_payload(2.5, (0.01, -0.02, 0.08), (0.02, 0.001, -0.002, 0.03, 0.0015, 0.01))
    fb, ctx = _kernel_args(model, gravity, tip)
    rng = np.random.default_rng(11)
    Q, V, A = _states(rng, model.nq, B + 9)
    W = rng.normal(0.0, 20.0, (len(Q), 6))
    _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, W), dyn.rnea_many(fb, ctx, Q, V, A, W))


def test_arm7_against_pinocchio():
    xml = urdf_text('arm7')
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')   # default gravity
    oracle = PinOracle(xml, model.joint_names)
    fb, ctx = _kernel_args(model)
    rng = np.random.default_rng(2026)
    Q, V, A = _states(rng, model.nq, B + 3, spread=2.8)
    got = batch.rnea_batch(fb, ctx, Q, V, A, np.zeros((1, 6)))
    assert_close(got, oracle.inverse_dynamics(Q, V, A), 1e-9, 'arm7 rnea_batch', batch=True)
    W = rng.normal(0.0, 20.0, (len(Q), 6))
    assert_close(batch.rnea_batch(fb, ctx, Q, V, A, W),
                 oracle.inverse_dynamics(Q, V, A, 'tool0', W), 1e-9, 'arm7 with tip wrench',
                 batch=True)


def test_far_and_special_angles(arm7):
    # Beyond SIN_LIMIT libm takes over; quadrant boundaries and ±0 test the reduction.
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(8)
    Q, V, A = _states(rng, arm7.nq, 3 * B)
    special = np.concatenate([np.pi / 2 * np.arange(-8, 9), [0.0, -0.0, 1e-300, -1e-300]])
    Q.flat[:special.size] = special
    Q[B:B + 4] = np.array([1.0, -1.0, 1.0, -1.0])[:, None] * batch.SIN_LIMIT * (1 + 1e-12)
    Q[B + 4:B + 8] = rng.uniform(-1e9, 1e9, (4, arm7.nq))
    Q[2 * B:2 * B + 4] = rng.uniform(-batch.SIN_LIMIT, batch.SIN_LIMIT, (4, arm7.nq))
    W = np.zeros((1, 6))
    _assert_same(batch.rnea_batch(fb, ctx, Q, V, A, W), dyn.rnea_many(fb, ctx, Q, V, A, W))


def test_block_sines_stay_within_an_ulp_of_libm():
    S = np.zeros(2 * batch.STRIDE)
    th, sn, cs = (int(o) for o in (batch.O_TH, batch.O_SIN, batch.O_COS))
    rng = np.random.default_rng(3)
    for scale in (1e-8, 1.0, np.pi, 100.0, 1e4, batch.SIN_LIMIT):
        x = rng.uniform(-scale, scale, B)
        x[:5] = np.pi / 4 * np.arange(-2, 3)
        S[th:th + B] = x
        assert batch._sincos(S, B) == 0
        np.testing.assert_allclose(S[sn:sn + B], np.sin(x), rtol=0, atol=2.3e-16)
        np.testing.assert_allclose(S[cs:cs + B], np.cos(x), rtol=0, atol=2.3e-16)


def test_empty_batch(arm7):
    fb, ctx = _kernel_args(arm7)
    Z = np.zeros((0, arm7.nq))
    for W in (np.zeros((1, 6)), np.zeros((0, 6))):
        assert batch.rnea_batch(fb, ctx, Z, Z, Z, W).shape == (0, arm7.nq)


@pytest.mark.parametrize('shapes', [
    ((4, 7), (4, 7), (3, 7), (1, 6)),   # Acc has fewer rows
    ((4, 7), (4, 7), (4, 7), (2, 6)),   # W neither (N, 6) nor (1, 6)
    ((4, 6), (4, 6), (4, 6), (1, 6)),   # a joint column missing
])
def test_mismatched_shapes_are_refused(arm7, shapes):
    # Unlike rnea_many (which reads out of bounds or cycles W), refuse what is not (N, n).
    fb, ctx = _kernel_args(arm7)
    with pytest.raises(BadShape, match='rnea_batch: Q, Vel, Acc must share a shape'):
        batch.rnea_batch(fb, ctx, *(np.zeros(s) for s in shapes))


@pytest.mark.parametrize('where', ['q', 'v', 'a', 'tip_wrench', 'tip_wrench_row'])
@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize('sample', [0, -1])
def test_nonfinite_input_is_refused_and_named(arm7, where, bad, sample):
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(1)
    size = 3 * B + 1
    args = dict(zip(('q', 'v', 'a'), _states(rng, arm7.nq, size)))
    args['tip_wrench'] = rng.normal(size=(1, 6) if where == 'tip_wrench_row' else (size, 6))
    key = 'tip_wrench' if where.startswith('tip') else where
    arr = args[key]
    arr[0 if arr.shape[0] == 1 else sample, -1] = bad
    call = (fb, ctx, args['q'], args['v'], args['a'], args['tip_wrench'])
    for kernel in (batch.rnea_batch, dyn.rnea_many):
        with pytest.raises(NonFiniteInput) as err:
            kernel(*call)
    # RobotModel turns the kernels' exception into a StateError that names the argument.
    with pytest.raises(StateError, match=rf'inverse_dynamics: {key}\b.*contains NaN or inf'):
        arm7._fail(err.value, 'inverse_dynamics', **args)


def test_nonfinite_result_is_reported(arm7):
    fb, ctx = _kernel_args(arm7)
    rng = np.random.default_rng(4)
    Q, V, A = _states(rng, arm7.nq, B + 2)
    V[-1] = 1e200   # finite input, τ overflows
    for kernel in (batch.rnea_batch, dyn.rnea_many):
        with pytest.raises(NonFiniteResult):
            kernel(fb, ctx, Q, V, A, np.zeros((1, 6)))


SCRIPT = """
import json, sys
import numpy as np
{prelude}
from invdyn_ros import RobotModel
from invdyn_ros.core.kernels import batch, dynamics as dyn
out = {{'compiled': batch.HAVE_NUMBA and not {disabled},
        'dispatcher': hasattr(batch.rnea_batch, 'py_func'), 'tau': []}}
for name, base, tip, size, rows in {cases!r}:
    model = RobotModel.from_urdf_file({urdf!r} + name + '.urdf', base_link=base, tip_link=tip,
                                      gravity=(0.0, 4.9, -8.5))
    b = model.bodies
    fb = dyn.pack_bodies(b.parent, b.jtype, b.src, b.mul, b.off, b.axis, b.R_home, b.p_home,
                         b.G)
    ctx = dyn.pack_context(model.gravity, b.tip_body, b.T_tip_body)
    rng = np.random.default_rng(size)
    Q = rng.uniform(-3.5, 3.5, (size, model.nq))
    V, A = rng.normal(0.0, 1.5, (2, size, model.nq))
    W = rng.normal(0.0, 5.0, (rows, 6))
    out['tau'].append(batch.rnea_batch(fb, ctx, Q, V, A, W).tolist())
    V[-1, 0] = np.nan
    try:
        batch.rnea_batch(fb, ctx, Q, V, A, W)
        out['nan'] = 'accepted'
    except ValueError as err:
        out['nan'] = type(err).__name__
print(json.dumps(out))
"""
INTERPRETED_CASES = [('hand', None, 'f1_tip', 5, 5), ('dual_arm', 'chest', 'right_finger_b', 3, 1)]
BLOCK_NUMBA = "sys.modules['numba'] = None  # import numba now raises ImportError"


@pytest.mark.parametrize('prelude, disabled, env', [
    (BLOCK_NUMBA, False, {}),
    ('', True, {'NUMBA_DISABLE_JIT': '1'}),
], ids=['numba-missing', 'jit-disabled'])
def test_interpreted_kernel_gives_the_same_numbers(prelude, disabled, env):
    code = SCRIPT.format(prelude=prelude, disabled=disabled, cases=INTERPRETED_CASES,
                         urdf=str(ROOT / 'urdf') + os.sep)
    run = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env=dict(os.environ, **env), timeout=600, check=True)
    got = json.loads(run.stdout.strip().splitlines()[-1])
    assert got['compiled'] is False and got['dispatcher'] is False
    assert got['nan'] == NonFiniteInput.__name__
    for (name, base, tip, size, rows), tau in zip(INTERPRETED_CASES, got['tau']):
        model = RobotModel.from_urdf_file(ROOT / 'urdf' / f'{name}.urdf', base_link=base,
                                          tip_link=tip, gravity=GRAVITY)
        fb, ctx = _kernel_args(model)
        rng = np.random.default_rng(size)
        Q = rng.uniform(-3.5, 3.5, (size, model.nq))
        V, A = rng.normal(0.0, 1.5, (2, size, model.nq))
        W = rng.normal(0.0, 5.0, (rows, 6))
        _assert_same(np.array(tau), batch.rnea_batch(fb, ctx, Q, V, A, W), name)
