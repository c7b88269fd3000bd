"""Samplers checked against CDFs obtained by numerical quadrature / explicit sums."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from aetools.errors import ParameterError
from aetools.fits.sampling import (
    sample_broken_power_law,
    sample_power_law,
    sample_smooth_duration,
)


def _quad_cdf(density, lo, hi):
    total = integrate.quad(
        lambda y: density(np.exp(y)) * np.exp(y), np.log(lo), np.log(hi), limit=200
    )[0]

    def cdf(x):
        x = np.atleast_1d(x)
        return (
            np.array(
                [
                    integrate.quad(
                        lambda y: density(np.exp(y)) * np.exp(y), np.log(lo), np.log(v), limit=200
                    )[0]
                    for v in x
                ]
            )
            / total
        )

    return cdf


@pytest.mark.parametrize("alpha", [0.3, 1.0, 2.2])
def test_bounded_continuous_ks(alpha):
    x = sample_power_law(4000, alpha, 2.0, 5e3, seed=1)
    cdf = _quad_cdf(lambda v: v**-alpha, 2.0, 5e3)
    grid = np.geomspace(2.0, 5e3, 30)
    F = cdf(grid)
    assert stats.kstest(x, lambda v: np.interp(v, grid, F)).pvalue > 1e-3
    assert x.min() >= 2.0 and x.max() <= 5e3


def test_broken_continuous_matches_density():
    a1, a2, xb, lo, hi = 0.55, 2.1, 100.0, 1.0, 1e5

    def dens(v):
        return v**-a1 if v < xb else xb ** (a2 - a1) * v**-a2

    x = sample_broken_power_law(20000, a1, a2, xb, lo, hi, seed=0)
    cdf = _quad_cdf(dens, lo, hi)
    q = np.geomspace(2, 5e4, 12)
    assert np.max(np.abs(cdf(q) - np.searchsorted(np.sort(x), q) / x.size)) < 0.015


def test_discrete_broken_and_bounded_match_sums():
    k = np.arange(1, 2001.0)
    w = np.where(k < 50.5, k**-0.6, 50.5**1.6 * k**-2.2)
    x = sample_broken_power_law(20000, 0.6, 2.2, 50.5, 1.0, 2000.0, discrete=True, seed=2)
    assert np.all(x == np.floor(x))
    F = np.cumsum(w) / w.sum()
    for v in (1, 5, 50, 51, 300):
        assert np.mean(x <= v) == pytest.approx(F[v - 1], abs=0.012)
    y = sample_power_law(20000, 0.8, 1.0, 5e6, discrete=True, seed=3)  # rejection branch
    assert np.all(y == np.floor(y)) and y.max() <= 5e6
    assert np.mean(y <= 1) == pytest.approx(1 / np.sum(np.arange(1, 5e6 + 1) ** -0.8), abs=0.004)


@pytest.mark.parametrize("discrete", [False, True])
def test_smooth_duration_matches_density(discrete):
    beta, ts, lo, hi = 0.4, 200.0, 1.0, 1e5
    t = sample_smooth_duration(20000, beta, ts, lo, hi, discrete=discrete, seed=4)
    if discrete:
        k = np.arange(lo, hi + 1)
        w = k**-beta / (1 + (k / ts) ** 2)
        F = np.cumsum(w) / w.sum()
        for v in (1, 10, 200, 2000):
            assert np.mean(t <= v) == pytest.approx(F[int(v) - 1], abs=0.012)
    else:
        cdf = _quad_cdf(lambda v: v**-beta / (1 + (v / ts) ** 2), lo, hi)
        q = np.array([3.0, 30.0, 200.0, 2000.0])
        assert np.searchsorted(np.sort(t), q) / t.size == pytest.approx(cdf(q), abs=0.012)


def test_seeded_and_errors():
    a = sample_power_law(10, 0.5, 1.0, 10.0, seed=7)
    assert np.array_equal(a, sample_power_law(10, 0.5, 1.0, 10.0, seed=7))
    with pytest.raises(ParameterError):
        sample_power_law(10, 0.5, 1.0)  # unbounded needs alpha > 1
    with pytest.raises(ParameterError):
        sample_broken_power_law(10, 0.5, 2.0, 200.0, 1.0, 100.0)
