# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The velocity-fit acceleration estimate against analytic trajectories, with its error bound."""
from invdyn_ros.bag.check import estimate_acceleration
import numpy as np
import pytest


def _sines(t, amp, w, ph):
    """Return v, a, max|v'''|, max|v''''| of v = sum amp w cos(w t + ph) (per column)."""
    arg = t[:, None, None] * w + ph
    v = (amp * w * np.cos(arg)).sum(axis=1)
    a = (-amp * w ** 2 * np.sin(arg)).sum(axis=1)
    d3 = np.abs(amp * w ** 4).sum(axis=0)
    d4 = np.abs(amp * w ** 5).sum(axis=0)
    return v, a, d3, d4


@pytest.mark.parametrize('rate,jitter,half_window', [
    (1000.0, 0.0, 0.025), (500.0, 0.4, 0.025), (500.0, 0.4, 0.01), (200.0, 0.3, 0.05)])
def test_error_bound_on_uneven_stamps(rate, jitter, half_window):
    """The documented bound 0.13 h^2 max|v'''| + 0.05 h^3 max|v''''| holds at every sample."""
    rng = np.random.default_rng(3)
    count = int(6.0 * rate)
    dt = 1.0 / rate
    t = np.sort(np.arange(count) * dt + jitter * dt * (rng.random(count) - 0.5))
    t = np.delete(t, np.arange(50, count, 37))  # dropped samples: uneven spacing and gaps
    amp = np.array([[0.8, 0.3, 0.5], [0.2, 0.4, 0.1]])
    w = 2 * np.pi * np.array([[0.5, 0.3, 0.9], [1.3, 1.7, 2.1]])
    ph = rng.random((2, 3)) * 2 * np.pi
    v, a, d3, d4 = _sines(t, amp, w, ph)
    est = estimate_acceleration(t, v, half_window)
    bound = 0.13 * half_window ** 2 * d3 + 0.05 * half_window ** 3 * d4
    err = np.abs(est - a)
    assert np.all(err <= bound), f'max error {err.max(axis=0)} > bound {bound}'
    # Not trivially loose: the bound is within a factor 3 of the worst sample.
    assert np.all(err.max(axis=0) >= bound / 3)


def test_exact_for_quadratic_velocity_including_edges():
    """A quadratic v(t) is fitted exactly: the edges are as good as the middle."""
    rng = np.random.default_rng(4)
    t = np.sort(rng.random(400)) * 2.0
    v = 0.3 + 1.5 * t - 0.7 * t ** 2
    est = estimate_acceleration(t, v, 0.05)
    np.testing.assert_allclose(est, 1.5 - 1.4 * t, atol=1e-9)


def test_noise_gain_matches_documentation():
    """Velocity noise s gives ~1.2 s/(h sqrt(n_h)) mid-record, ~12 s/(h sqrt(n_h)) at the ends."""
    rng = np.random.default_rng(5)
    rate, h, s = 1000.0, 0.025, 1e-3
    t = np.arange(20000) / rate
    est = estimate_acceleration(t, s * rng.normal(size=(t.size, 1)), h)[:, 0]
    middle = est[100:-100]
    expected = 1.2 * s / (h * np.sqrt(h * rate))
    assert 0.8 * expected < np.std(middle) < 1.25 * expected
    ends = []
    for seed in range(200):
        noise = np.random.default_rng(seed).normal(size=(200, 2))
        ends.append(estimate_acceleration(t[:200], s * noise, h)[[0, -1]].ravel())
    expected = 12 * s / (h * np.sqrt(h * rate))
    assert 0.75 * expected < np.std(ends) < 1.25 * expected


def test_repeated_stamps_and_bad_input():
    """Repeated stamps stay finite; decreasing stamps or too few samples are refused."""
    t = np.repeat(np.arange(50) * 0.01, 2)
    est = estimate_acceleration(t, 2.0 * t, 0.02)
    np.testing.assert_allclose(est, 2.0, atol=1e-9)
    with pytest.raises(ValueError, match='non-decreasing'):
        estimate_acceleration(np.array([0.0, 0.2, 0.1]), np.zeros(3))
    with pytest.raises(ValueError, match='three distinct'):
        estimate_acceleration(np.array([0.0, 0.0, 0.1]), np.zeros(3))
    with pytest.raises(ValueError, match='half_window'):
        estimate_acceleration(np.arange(5.0), np.zeros(5), 0.0)
