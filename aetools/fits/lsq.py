"""Least-squares slopes of ``log D`` against ``log x`` on logarithmic bins.

The literature, the paper included, quotes exponents read as straight-line slopes of the
log-log plot of the unnormalised density ``D(x) = counts / bin width`` (not the raw counts per
logarithmic bin, whose slope is ``1 - alpha``). This module reproduces that: the data are binned
by :func:`aetools.distributions.log_binned_distribution`, the non-empty bins whose centres lie in
the fitted range (and hold at least ``min_count`` events) are kept, and an ordinary
least-squares line ``log10 D = c - alpha log10 x`` is fitted (unweighted, as in the literature).
These slopes are reported *beside* the maximum-likelihood exponents, never instead of them:
binning, the choice of bins and unequal bin variances make them biased and their OLS standard
error too small.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from aetools.distributions import log_binned_distribution
from aetools.errors import ParameterError
from aetools.fits.powerlaw_mle import plain


@dataclass
class LsqSlope:
    """``D(x) ~ x**-exponent`` fitted by OLS over ``n_bins`` bins in ``[xmin, xmax]``.

    ``exponent`` is NaN (and ``stderr`` NaN) when fewer than 3 bins qualify.
    """

    exponent: float
    stderr: float
    intercept: float
    xmin: float
    xmax: float
    n_bins: int
    bins_per_decade: int

    def to_dict(self) -> dict:
        return plain(asdict(self))


def lsq_exponent(
    x: np.ndarray,
    xmin: float,
    xmax: float,
    *,
    discrete: bool = False,
    bins_per_decade: int = 10,
    min_count: int = 1,
) -> LsqSlope:
    """OLS slope of ``log10 D`` vs ``log10 x`` over the bins whose centre is in ``[xmin, xmax]``.

    Parameters
    ----------
    x
        All data (binning uses all of it; only bins inside the range enter the fit).
    xmin, xmax
        The range (e.g. the one the MLE used).
    discrete
        Integer data (durations in samples): integer-snapped bins.
    bins_per_decade
        Bin resolution; more bins resolve more but each is noisier.
    min_count
        Fewest events a bin must hold to enter the fit.
    """
    if not xmax > xmin:
        raise ParameterError(f"need xmax > xmin, got [{xmin}, {xmax}]")
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x) & (x > 0)]
    dist = log_binned_distribution(x, bins_per_decade=bins_per_decade, discrete=discrete)
    c = np.asarray(dist.centers, dtype=float)
    d = np.asarray(dist.density, dtype=float)
    k = np.asarray(dist.counts)
    ok = (k >= max(1, min_count)) & (c >= xmin) & (c <= xmax) & (d > 0)
    nb = int(np.count_nonzero(ok))
    if nb < 3:
        return LsqSlope(
            float("nan"), float("nan"), float("nan"), float(xmin), float(xmax), nb, bins_per_decade
        )
    lx, ly = np.log10(c[ok]), np.log10(d[ok])
    A = np.vstack([np.ones(nb), lx]).T
    coef, res, _, _ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - A @ coef
    s2 = float(resid @ resid) / (nb - 2) if nb > 2 else float("nan")
    cov = s2 * np.linalg.inv(A.T @ A)
    return LsqSlope(
        exponent=float(-coef[1]),
        stderr=float(np.sqrt(cov[1, 1])),
        intercept=float(coef[0]),
        xmin=float(xmin),
        xmax=float(xmax),
        n_bins=nb,
        bins_per_decade=bins_per_decade,
    )
