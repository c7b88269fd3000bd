"""Single power-law MLE: bounded (any alpha, through 1), discrete, unbounded; vs powerlaw 2.0."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import integrate, optimize

from aetools.errors import FitError, ParameterError
from aetools.fits.powerlaw_mle import alpha_from_mean_log, fit_power_law, power_law_cdf
from aetools.fits.sampling import sample_power_law


def _brute_mle(x, xmin, xmax, discrete):
    """Independent MLE: maximise the log-likelihood with a quadrature/explicit-sum normaliser."""
    s = np.log(x).sum()
    n = x.size
    if discrete:
        k = np.arange(xmin, xmax + 1.0)

        def nll(a):
            return a * s + n * np.log(np.sum(k**-a))
    else:

        def nll(a):
            z = integrate.quad(lambda y: np.exp((1 - a) * y), np.log(xmin), np.log(xmax))[0]
            return a * s + n * np.log(z)

    return optimize.minimize_scalar(
        nll, bounds=(-3, 6), method="bounded", options={"xatol": 1e-9}
    ).x


@pytest.mark.parametrize("alpha", [-0.3, 0.55, 1.0, 1.3, 2.1])
@pytest.mark.parametrize("discrete", [False, True])
def test_bounded_mle_matches_brute_force(alpha, discrete):
    xmin, xmax = (1.0, 500.0) if discrete else (1.0, 1e3)
    x = sample_power_law(3000, alpha, xmin, xmax, discrete=discrete, seed=3)
    fit = fit_power_law(x, xmin, xmax, discrete=discrete)
    assert fit.alpha == pytest.approx(_brute_mle(x, xmin, xmax, discrete), abs=1e-6)
    assert abs(fit.alpha - alpha) < 4 * fit.stderr


def test_bounded_stderr_is_inverse_fisher_curvature():
    x = sample_power_law(4000, 0.7, 2.0, 2e3, seed=1)
    fit = fit_power_law(x, 2.0, 2e3)
    from aetools.fits.powerlaw_mle import bounded_loglik

    s, n, h = np.log(x).sum(), x.size, 1e-4
    ll = [bounded_loglik(fit.alpha + d, s, n, 2.0, 2e3, False) for d in (-h, 0, h)]
    curv = -(ll[0] - 2 * ll[1] + ll[2]) / h**2
    assert fit.stderr == pytest.approx(1 / np.sqrt(curv), rel=1e-4)
    assert fit.loglik == pytest.approx(float(ll[1]), rel=1e-12)


@pytest.mark.parametrize("discrete", [False, True])
def test_alpha_near_one_finite_and_continuous(discrete):
    """Exponents at 1 and within 1e-6 of 1: the estimator is a smooth function of mean(log x)."""
    xmin, xmax = 1.0, 1000.0
    from aetools.fits._family import piece_moments

    # the mean log that the exact alpha would produce, then invert it
    for a0 in [1 - 1e-6, 1 - 1e-9, 1.0, 1 + 1e-9, 1 + 1e-6]:
        _, m, _ = piece_moments(a0, xmin, xmax, discrete)
        a = alpha_from_mean_log(m, xmin, xmax, discrete)[0]
        assert np.isfinite(a)
        assert a == pytest.approx(a0, abs=1e-9)
    # likelihood continuous across 1 (no jump between 1 - 1e-7, 1, 1 + 1e-7)
    from aetools.fits.powerlaw_mle import bounded_loglik

    ll = [
        float(bounded_loglik(a, 5000.0, 1000, xmin, xmax, discrete))
        for a in (1 - 1e-7, 1.0, 1 + 1e-7)
    ]
    assert abs(ll[0] - ll[1]) < 1e-3 and abs(ll[2] - ll[1]) < 1e-3
    # and data drawn at exactly alpha = 1
    x = sample_power_law(5000, 1.0, xmin, xmax, discrete=discrete, seed=5)
    fit = fit_power_law(x, xmin, xmax, discrete=discrete)
    assert np.isfinite(fit.alpha) and np.isfinite(fit.stderr)
    assert abs(fit.alpha - 1.0) < 4 * fit.stderr


def test_unbounded_continuous_agrees_with_powerlaw():
    import powerlaw

    # powerlaw 2.0 caps its numerical fit at alpha = 3, so stay inside (1.5, 3]
    for alpha, seed in [(1.7, 0), (2.5, 1), (2.9, 2)]:
        x = sample_power_law(5000, alpha, 1.0, seed=seed)
        ours = fit_power_law(x, 1.0, np.inf)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = powerlaw.Fit(x, xmin=1.0, verbose=False).power_law
        assert ours.alpha == pytest.approx(theirs.alpha, abs=1e-3)
        assert ours.stderr == pytest.approx(theirs.standard_err, abs=1e-3)


def test_unbounded_discrete_agrees_with_powerlaw():
    import powerlaw

    x = sample_power_law(5000, 2.3, 1.0, np.inf, discrete=True, seed=4)
    ours = fit_power_law(x, 1.0, np.inf, discrete=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = powerlaw.Fit(
            x, xmin=1, discrete=True, estimate_discrete=False, verbose=False
        ).power_law
    assert ours.alpha == pytest.approx(theirs.alpha, abs=1e-3)
    assert abs(ours.alpha - 2.3) < 4 * ours.stderr


def test_bounded_unbiased_where_powerlaw_xmax_is_not():
    """True alpha 1.3 on [1, 100], 2e4 samples: powerlaw's xmax fit returns the unbounded
    closed form (about 1.56); our bounded MLE is within 3 SE of the truth."""
    import powerlaw

    x = sample_power_law(20000, 1.3, 1.0, 100.0, seed=11)
    ours = fit_power_law(x, 1.0, 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = powerlaw.Fit(x, xmin=1.0, xmax=100.0, verbose=False).power_law.alpha
    assert abs(ours.alpha - 1.3) < 3 * ours.stderr
    assert abs(theirs - 1.3) > 20 * ours.stderr  # powerlaw's estimate is biased, far outside


def test_cdf_matches_empirical():
    x = sample_power_law(20000, 0.55, 1.0, 100.0, seed=2)
    q = np.quantile(x, [0.1, 0.5, 0.9])
    assert power_law_cdf(q, 0.55, 1.0, 100.0) == pytest.approx([0.1, 0.5, 0.9], abs=0.01)
    k = sample_power_law(20000, 0.8, 1.0, 1000.0, discrete=True, seed=2)
    for v in (1.0, 10.0, 300.0):
        assert power_law_cdf(v, 0.8, 1.0, 1000.0, True) == pytest.approx(np.mean(k <= v), abs=0.01)


def test_errors():
    with pytest.raises(FitError):
        fit_power_law([], 1.0, 10.0)
    with pytest.raises(FitError):
        fit_power_law([5.0], 1.0, 10.0)
    with pytest.raises(ParameterError):
        fit_power_law([1.0, 2.0], 3.0, 2.0)
    with pytest.raises(ParameterError):
        fit_power_law([1.0, 2.0], 1.5, 10.0, discrete=True)
    with pytest.raises(FitError):
        fit_power_law([2.0, 2.0, 2.0], 2.0, np.inf)


def test_bootstrap_intervals_cover_and_match_fisher():
    from aetools.fits.bootstrap import bootstrap_single

    x = sample_power_law(5000, 0.8, 1.0, 1e3, seed=8)
    f = fit_power_law(x, 1.0, 1e3)
    (lo, hi), reps = bootstrap_single(x, f, n_boot=300, seed=1)
    assert lo < f.alpha < hi and (f.ci_low, f.ci_high) == (lo, hi)
    assert np.std(reps) == pytest.approx(f.stderr, rel=0.2)  # bootstrap SE ~ Fisher SE
    assert np.array_equal(reps, bootstrap_single(x, f, n_boot=300, seed=1)[1])  # seeded
    xu = sample_power_law(5000, 2.2, 1.0, seed=8)
    fu = fit_power_law(xu, 1.0, np.inf)
    (lo, hi), reps = bootstrap_single(xu, fu, n_boot=200, seed=1)
    assert lo < fu.alpha < hi and np.std(reps) == pytest.approx(fu.stderr, rel=0.25)


def test_lsq_slope_close_to_mle_on_clean_data():
    from aetools.fits.lsq import lsq_exponent

    x = sample_power_law(50000, 0.7, 1.0, 1e4, seed=3)
    s = lsq_exponent(x, 1.0, 1e4)
    assert s.n_bins >= 30 and abs(s.exponent - 0.7) < 0.03
    k = sample_power_law(50000, 1.6, 1.0, 1e4, discrete=True, seed=3)
    sk = lsq_exponent(k, 1.0, 1e4, discrete=True)
    assert abs(sk.exponent - 1.6) < 0.05
    assert np.isnan(lsq_exponent(x, 1.0, 1.5).exponent)  # < 3 bins: no slope
