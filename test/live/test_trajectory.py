# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Trajectory sampling against closed forms: each spline rule reproduces polynomials of its degree.

A linear spline through samples of a linear function, a cubic Hermite spline through samples
(with slopes) of a cubic, a quintic through samples of a quintic: each is that function exactly,
on every segment of an uneven grid, so positions, velocities and accelerations at random stamps
must equal the polynomial's to rounding.
"""
from invdyn_ros.live.trajectory import build, MAX_POINTS, NS, Rejection, Trajectory
import numpy as np
import pytest

RNG = np.random.default_rng(7)
START = 1_700_000_000 * NS
M = 3


def _poly(degree: int):
    coef = RNG.normal(size=(degree + 1, M))

    def at(t, d=0):
        t = np.asarray(t, dtype=float)[..., None]
        out = np.zeros(t.shape[:-1] + (M,))
        for k in range(d, degree + 1):
            fac = np.prod(np.arange(k - d + 1, k + 1)) if d else 1.0
            out += fac * coef[k] * t ** (k - d)
        return out
    return at


def _grid(k=7):
    return np.cumsum(RNG.uniform(0.05, 0.4, size=k)) - 0.05


def _stamps(t, n=400):
    tau = RNG.uniform(t[0], t[-1], size=n)
    return START + np.round(tau * NS).astype(np.int64), np.round(tau * NS) / NS


@pytest.mark.parametrize('rule, degree, fields', [
    ('linear', 1, 'p'), ('cubic', 3, 'pv'), ('quintic', 5, 'pva')])
def test_spline_reproduces_polynomial(rule, degree, fields):
    f, t = _poly(degree), _grid()
    traj = build(START, t, f(t), f(t, 1) if 'v' in fields else None,
                 f(t, 2) if 'a' in fields else None)
    assert isinstance(traj, Trajectory) and traj.rule == rule
    stamps, tau = _stamps(t)
    s = traj.sample(stamps)
    np.testing.assert_allclose(s.q, f(tau), rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.v, f(tau, 1), rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.a, f(tau, 2), rtol=0, atol=1e-9)
    one = traj.sample(int(stamps[0]))  # one stamp at a time, as the node samples
    np.testing.assert_allclose(one.a, s.a[0], rtol=0, atol=1e-12)


def test_accelerations_only_interpolate_linearly():
    f, t = _poly(1), _grid()
    traj = build(START, t, None, None, f(t))
    stamps, tau = _stamps(t)
    s = traj.sample(stamps)
    assert s.q is None and s.v is None and not traj.has_state
    np.testing.assert_allclose(s.a, f(tau), rtol=0, atol=1e-9)


def test_velocities_only_give_the_slope():
    f, t = _poly(1), _grid()
    traj = build(START, t, None, f(t), None)
    stamps, tau = _stamps(t)
    s = traj.sample(stamps)
    np.testing.assert_allclose(s.v, f(tau), rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.a, f(tau, 1), rtol=0, atol=1e-9)


def test_before_first_and_after_last_point():
    f, t = _poly(5), _grid() + 0.5  # the first point is 0.5 s after the start
    traj = build(START, t, f(t), f(t, 1), f(t, 2))
    before = traj.sample(START)
    np.testing.assert_array_equal(before.q, f(t[0]))
    np.testing.assert_array_equal(before.a, f(t[0], 2))
    after = traj.sample(traj.end_ns + NS // 100)
    np.testing.assert_array_equal(after.q, f(t[-1]))
    assert not after.v.any() and not after.a.any()
    assert not traj.stale(traj.end_ns + NS // 20, timeout=0.1)
    assert traj.stale(traj.end_ns + NS // 5, timeout=0.1)


def test_knots_are_hit_exactly():
    f, t = _poly(3), _grid()
    traj = build(START, t, f(t), f(t, 1), None)
    knots = np.round(t[:-1] * NS)
    s = traj.sample(START + knots.astype(np.int64))
    np.testing.assert_allclose(s.q, f(knots / NS), rtol=0, atol=1e-9)


@pytest.mark.parametrize('case, key', [
    ('not_increasing', 'not_increasing'), ('equal_times', 'not_increasing'),
    ('ragged', 'ragged'), ('nan', 'nonfinite'), ('inf_time', 'nonfinite'),
    ('too_many', 'too_many_points'), ('empty', 'malformed')])
def test_refusals(case, key):
    t = np.array([0.0, 0.1, 0.2])
    p, v = np.zeros((3, M)), np.zeros((3, M))
    if case == 'not_increasing':
        t = np.array([0.0, 0.2, 0.1])
    elif case == 'equal_times':
        t = np.array([0.0, 0.1, 0.1])
    elif case == 'ragged':
        v = np.zeros((2, M))
    elif case == 'nan':
        p[1, 2] = np.nan
    elif case == 'inf_time':
        t = np.array([0.0, np.inf, 0.3])
    elif case == 'too_many':
        t = np.arange(MAX_POINTS + 1) * 1e-3
        p, v = np.zeros((t.size, M)), None
    elif case == 'empty':
        t, p, v = np.zeros(0), np.zeros((0, M)), None
    got = build(START, t, p, v, None)
    assert isinstance(got, Rejection) and got.key == key, got


def test_one_point_is_held():
    traj = build(START, [0.0], None, None, np.array([[1.0, 2.0, 3.0]]))
    s = traj.sample(START + 5 * NS)
    np.testing.assert_array_equal(s.a, [1.0, 2.0, 3.0])
