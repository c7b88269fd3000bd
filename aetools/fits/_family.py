"""Normalisers and log-moments of power-law pieces, for any real exponent.

A power-law *piece* is the density ``x**-a`` restricted to ``[lo, hi]``, either continuous
(Lebesgue measure) or discrete (the integers ``lo, lo+1, ..., hi``). Every estimator in
:mod:`aetools.fits` is built on three numbers per piece: the log normaliser ``log Z(a)`` and the
mean and variance of ``log x`` under the piece. Because ``-a`` is the natural parameter of an
exponential family with sufficient statistic ``log x``, ``d log Z / da = -E[log x]`` and
``d^2 log Z / da^2 = Var[log x]``: the score and the Fisher information follow at once.

Continuous pieces use closed forms in ``t = (1 - a) log(hi / lo)`` written so that nothing divides
by ``1 - a``: ``Z = lo**(1-a) * log(hi/lo) * expm1(t)/t``, and ``expm1(t)/t -> 1`` as ``a -> 1``
(series below ``|t| < 1e-2``). Discrete pieces sum the first ``_M0`` integers directly and the
rest by Euler-Maclaurin (integral from the continuous closed forms plus the endpoint, first-
and third-derivative corrections); with ``_M0 = 32`` the truncation error is ~1e-11 relative.
All functions broadcast over arrays of ``a``, ``lo``, ``hi``.
"""

from __future__ import annotations

import numpy as np

_SMALL = 1e-2  # below this |t| the series forms are used
_M0 = 32  # integers summed directly in a discrete piece before Euler-Maclaurin takes over
A_LIMIT = 40.0  # exponents are clipped to [-A_LIMIT, A_LIMIT] inside the moment functions


def log_expm1_ratio(t: np.ndarray) -> np.ndarray:
    """``log(expm1(t) / t)``, finite for every real t (1 at t = 0 -> 0)."""
    t = np.asarray(t, dtype=float)
    s = np.abs(t)
    small = s < _SMALL
    ss = np.where(small, 1.0, s)
    big = np.maximum(t, 0.0) + np.log(-np.expm1(-ss) / ss)
    series = t / 2.0 + t * t / 24.0
    return np.where(small, series, big)


def mean_fraction(t: np.ndarray) -> np.ndarray:
    """Mean of ``y / L`` for the density ``exp(t y / L)`` on ``y in [0, L]``.

    ``g(t) = 1 / (1 - exp(-t)) - 1 / t``; increasing from 0 (t -> -inf) to 1 (t -> +inf),
    ``g(0) = 1/2``, ``g(-t) = 1 - g(t)``.
    """
    t = np.asarray(t, dtype=float)
    s = np.abs(t)
    small = s < _SMALL
    ss = np.where(small, 1.0, s)
    gpos = 1.0 / (-np.expm1(-ss)) - 1.0 / ss
    gpos = np.where(small, 0.5 + s / 12.0 - s**3 / 720.0 + s**5 / 30240.0, gpos)
    return np.where(t >= 0, gpos, 1.0 - gpos)


def var_fraction(t: np.ndarray) -> np.ndarray:
    """Variance of ``y / L`` for the density ``exp(t y / L)`` on ``[0, L]``: ``g'(t)``."""
    t = np.asarray(t, dtype=float)
    s = np.abs(t)
    small = s < _SMALL
    ss = np.where(small, 1.0, s)
    e = np.exp(-ss)
    big = 1.0 / ss**2 - e / (-np.expm1(-ss)) ** 2
    series = 1.0 / 12.0 - s**2 / 240.0 + s**4 / 6048.0
    return np.where(small, series, np.maximum(big, 0.0))


def continuous_moments(a, lo, hi):
    """``(log Z, E[log x], Var[log x])`` of ``x**-a`` on the real interval ``[lo, hi]``.

    ``Z = int_lo^hi x**-a dx``; requires ``0 < lo < hi < inf``.
    """
    a = np.clip(np.asarray(a, dtype=float), -A_LIMIT, A_LIMIT)
    llo = np.log(np.asarray(lo, dtype=float))
    L = np.log(np.asarray(hi, dtype=float)) - llo
    t = (1.0 - a) * L
    logz = (1.0 - a) * llo + np.log(L) + log_expm1_ratio(t)
    mean = llo + L * mean_fraction(t)
    var = L * L * var_fraction(t)
    return logz, mean, var


def discrete_moments(a, lo, hi):
    """``(log Z, E[log k], Var[log k])`` of ``k**-a`` on the integers ``lo..hi``.

    Direct sum over the first ``_M0`` integers, Euler-Maclaurin for the rest. Evaluated by the
    jitted kernel of :mod:`aetools.fits._discrete_nb` (the same formulas element by element;
    :func:`discrete_moments_numpy` is the vectorised reference).
    """
    from aetools.fits._discrete_nb import discrete_moments_jit

    a = np.clip(np.asarray(a, dtype=float), -A_LIMIT, A_LIMIT)
    return discrete_moments_jit(a, np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))


def discrete_moments_numpy(a, lo, hi):
    """Vectorised numpy version of :func:`discrete_moments` (the reference of its kernel)."""
    a = np.clip(np.asarray(a, dtype=float), -A_LIMIT, A_LIMIT)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    a, lo, hi = np.broadcast_arrays(a, lo, hi)
    llo = np.log(lo)
    k = lo[..., None] + np.arange(_M0, dtype=float)
    mask = k <= hi[..., None]
    z = np.log(k) - llo[..., None]  # shifted log: z = log(k / lo) >= 0
    w = np.where(mask, np.exp(-a[..., None] * z), 0.0)
    s0 = w.sum(axis=-1)
    s1 = (w * z).sum(axis=-1)
    s2 = (w * z * z).sum(axis=-1)

    tail = hi >= lo + _M0
    if np.any(tail):
        k0 = np.where(tail, lo + _M0, 1.0)
        kh = np.where(tail, hi, 2.0)
        kh = np.where(kh > k0, kh, k0 + 1.0)  # single-point tail handled by the endpoint term
        at = np.where(tail, a, 0.0)
        lz, m, v = continuous_moments(at, k0, kh)
        single = np.where(tail, hi, 2.0) <= k0
        i0 = np.where(single, 0.0, np.exp(lz + at * llo))  # int of (k/lo)**-a dk
        mz = m - llo
        i1 = i0 * mz
        i2 = i0 * (v + mz * mz)

        def f_and_d(kk):
            zz = np.log(kk) - llo
            e = np.exp(-at * zz)
            a2, a3 = at * at, at**3
            f = (e, e * zz, e * zz * zz)
            # D^m g_j with D = d/dz, g_j = e^{-a z} z^j
            d1 = (-at * e, (1.0 - at * zz) * e, (2.0 * zz - at * zz * zz) * e)
            d2 = (a2 * e, (-2.0 * at + a2 * zz) * e, (2.0 - 4.0 * at * zz + a2 * zz * zz) * e)
            d3 = (-a3 * e, (3.0 * a2 - a3 * zz) * e, (-6.0 * at + 6.0 * a2 * zz - a3 * zz * zz) * e)
            fp = tuple(d / kk for d in d1)  # f' = D g / k
            fppp = tuple((d3[j] - 3.0 * d2[j] + 2.0 * d1[j]) / kk**3 for j in range(3))
            return f, fp, fppp

        fa, dpa, dta = f_and_d(k0)
        fb, dpb, dtb = f_and_d(np.where(single, k0, kh))
        half = np.where(single, 0.0, 0.5)
        ints = (i0, i1, i2)
        tails = []
        for j in range(3):
            em = (
                ints[j]
                + half * (fa[j] + fb[j])
                + (dpb[j] - dpa[j]) / 12.0
                - (dtb[j] - dta[j]) / 720.0
            )
            tails.append(np.where(single, fa[j], em))  # single-point tail: just f(k0)
        s0 = s0 + np.where(tail, tails[0], 0.0)
        s1 = s1 + np.where(tail, tails[1], 0.0)
        s2 = s2 + np.where(tail, tails[2], 0.0)

    mz = s1 / s0
    var = np.maximum(s2 / s0 - mz * mz, 0.0)
    logz = np.log(s0) - a * llo
    return logz, llo + mz, var


def piece_log_norm(a, lo, hi, discrete: bool):
    """``log Z`` only (cheaper than :func:`piece_moments` for continuous pieces)."""
    if discrete:
        return discrete_moments(a, lo, hi)[0]
    a = np.clip(np.asarray(a, dtype=float), -A_LIMIT, A_LIMIT)
    llo = np.log(np.asarray(lo, dtype=float))
    L = np.log(np.asarray(hi, dtype=float)) - llo
    return (1.0 - a) * llo + np.log(L) + log_expm1_ratio((1.0 - a) * L)


def piece_moments(a, lo, hi, discrete: bool):
    """Dispatch to :func:`continuous_moments` or :func:`discrete_moments`."""
    if discrete:
        return discrete_moments(a, lo, hi)
    return continuous_moments(a, lo, hi)


def trunc_cdf(x, a, lo, hi):
    """CDF at ``x`` of the continuous piece ``x**-a`` on ``[lo, hi]``, stable for every a."""
    x = np.clip(np.asarray(x, dtype=float), lo, hi)
    L = np.log(hi / lo)
    s = np.log(x / lo) / L
    t = (1.0 - a) * L
    if abs(t) < 1e-12:
        return s
    if t > 0:
        return np.exp(t * (s - 1.0)) * (-np.expm1(-t * s)) / (-np.expm1(-t))
    return np.expm1(t * s) / np.expm1(t)


def trunc_ppf(u, a, lo, hi):
    """Inverse of :func:`trunc_cdf` (``u`` in [0, 1])."""
    u = np.asarray(u, dtype=float)
    L = np.log(hi / lo)
    t = (1.0 - a) * L
    if abs(t) < 1e-12:
        y = u * L
    elif t > 0:
        y = L + np.log(u + (1.0 - u) * np.exp(-t)) / (1.0 - a)
    else:
        y = np.log1p(u * np.expm1(t)) / (1.0 - a)
    return np.clip(lo * np.exp(y), lo, hi)


def discrete_cdf(k, a: float, kmin: float, kmax: float) -> np.ndarray:
    """CDF ``P(K <= k)`` of ``k**-a`` on the integers ``kmin..kmax`` for many ``k`` at once.

    The first ``_M0`` integers are summed directly (one cumulative sum shared by all ``k``); the
    rest by Euler-Maclaurin, so the cost does not grow with ``kmax - kmin``.
    """
    k = np.floor(np.clip(np.asarray(k, dtype=float), kmin, kmax))
    a = float(np.clip(a, -A_LIMIT, A_LIMIT))
    llo = np.log(kmin)
    head = kmin + np.arange(min(_M0, int(kmax - kmin) + 1), dtype=float)
    cw = np.cumsum(np.exp(-a * (np.log(head) - llo)))

    def partial(kk):
        kk = np.asarray(kk, dtype=float)
        inhead = kk < kmin + head.size
        idx = np.clip((kk - kmin).astype(np.int64), 0, head.size - 1)
        out = cw[idx]
        if head.size == _M0 and np.any(~inhead):
            k0 = kmin + _M0
            kt = np.where(inhead, k0 + 1.0, np.maximum(kk, k0 + 1.0))
            lz, _, _ = continuous_moments(a, k0, kt)
            integ = np.exp(lz + a * llo)
            f0 = np.exp(-a * (np.log(k0) - llo))
            ft = np.exp(-a * (np.log(kt) - llo))
            c3 = -a * (a + 1.0) * (a + 2.0)  # third derivative = c3 f / k^3 for f = (k/lo)^-a
            tail = (
                integ
                + 0.5 * (f0 + ft)
                + (-a * ft / kt + a * f0 / k0) / 12.0
                - c3 * (ft / kt**3 - f0 / k0**3) / 720.0
            )
            tail = np.where(kk == k0, f0, tail)
            out = np.where(inhead, out, cw[-1] + tail)
        return out

    return partial(k) / partial(np.array(kmax))
