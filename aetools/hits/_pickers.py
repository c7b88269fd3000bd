"""The three onset pickers of :func:`aetools.hits.detect_hits` in numba: AIC (Maeda's formula),
Hinkley's criterion and the energy ratio, on each hit's window ``[first - pretrigger, first +
post)`` of the whole recording, after the scan (:mod:`aetools.hits._kernel`) has found the hits;
:func:`pick_rows` fills the hit table's pick columns, on the caller's threads.

Quirks of vallenae's pickers are reproduced on purpose (the arrays are the same, so are the
picks): Hinkley's trend uses a float32 sample index, the energy ratio is rounded to float32
before its arg-max, AIC is Maeda's formula with vallenae's variance floor. The AIC is screened
with float32 logarithms of a stated error bound and exact logarithms only near the screened
minimum (the pick is the exact arg-min by construction). See ``docs/hits.md``.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir as llvm_ir
from numba import njit, types
from numba.extending import intrinsic

from aetools.hits._kernel import O_AIC, O_ER, O_FIRST, O_HINK, volts

_LN2 = 0.6931471805599453
_SQRT2 = 1.4142135623730951


@njit(cache=True, nogil=True, error_model="numpy")
def _log_inplace(a, n):
    """``a[:n] = ln(a[:n])`` for positive normal doubles, in a loop that vectorises (libm's log
    does not): ``x = m 2^e`` with ``m`` in [sqrt(1/2), sqrt(2)), ``ln m = 2 atanh(s)``, ``s =
    (m - 1) / (m + 1)``, by its series to ``s^21`` (``|s| <= 0.172``: relative error < 1e-15).
    The AIC picker's arg-min is unchanged unless two of its values tie to 1e-15."""
    bits = a.view(np.int64)
    for i in range(n):
        b = bits[i]
        e = ((b >> 52) & 0x7FF) - 1023
        m = (b & 0xFFFFFFFFFFFFF) | 0x3FF0000000000000
        bits[i] = m
        x = a[i]
        big = x > _SQRT2
        if big:
            x = 0.5 * x
            e += 1
        t = (x - 1.0) / (x + 1.0)
        t2 = t * t
        p = 1.0 / 21.0
        p = p * t2 + 1.0 / 19.0
        p = p * t2 + 1.0 / 17.0
        p = p * t2 + 1.0 / 15.0
        p = p * t2 + 1.0 / 13.0
        p = p * t2 + 1.0 / 11.0
        p = p * t2 + 1.0 / 9.0
        p = p * t2 + 1.0 / 7.0
        p = p * t2 + 1.0 / 5.0
        p = p * t2 + 1.0 / 3.0
        p = p * t2 + 1.0
        a[i] = 2.0 * t * p + e * _LN2


def _bitcast(name: str, src, dst, llvm_dst):
    """An intrinsic that reinterprets the bits of a ``src`` scalar as ``dst`` (LLVM's bitcast:
    no memory round trip, so the loops that use it vectorise)."""

    def impl(typingctx, x):
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], llvm_dst)

        return dst(src), codegen

    impl.__name__ = impl.__qualname__ = name
    return intrinsic(impl)


_f32_bits = _bitcast("_f32_bits", types.float32, types.int32, llvm_ir.IntType(32))
_bits_f32 = _bitcast("_bits_f32", types.int32, types.float32, llvm_ir.FloatType())
_f64_bits = _bitcast("_f64_bits", types.float64, types.int64, llvm_ir.IntType(64))
_bits_f64 = _bitcast("_bits_f64", types.int64, types.float64, llvm_ir.DoubleType())


_F1 = np.float32(1.0)
_F_HALF = np.float32(0.5)
_F_SQRT2 = np.float32(_SQRT2)
_F_LN2 = np.float32(_LN2)
#: ln(1 + u) on u in [sqrt(1/2) - 1, sqrt(2) - 1): the degree-6 least-squares Chebyshev fit
#: (near-minimax: 3.5e-6 at most on the interval, measured on 4e5 points), in float32.
_LN_POLY = tuple(
    np.float32(c)
    for c in (
        -7.986612869381737e-07,
        1.000008366028234,
        -0.4998235267586534,
        0.33253109305833006,
        -0.255229350557411,
        0.22038761297951592,
        -0.1376622774114108,
    )
)
_C0, _C1, _C2, _C3, _C4, _C5, _C6 = _LN_POLY
# A bound on |ln~(v) - ln(v)| of _ln_screen_inplace for doubles in [float32's tiny, _SCREEN_MAX]:
# the rounding of v to float32 (2^-24 relative: 6e-8 in the logarithm), the polynomial (3.5e-6)
# and the float32 arithmetic (e ln 2 up to 88: ~1e-5); tests/test_hits.py measures the error on
# 10^6 values over the whole range.
LN_SCREEN_ERROR = 3e-5
#: The largest variance (V^2) the float32 screen takes (float32's largest is 3.4e38); a window
#: whose mean square exceeds it has its criterion evaluated exactly everywhere.
_SCREEN_MAX = 1e37


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def _ln_screen_inplace(a, n):
    """``a[:n] = ln~(a[:n])`` (float32) to :data:`LN_SCREEN_ERROR` (absolute) for values that
    were doubles from float32's tiny to :data:`_SCREEN_MAX` rounded to float32: the exponent
    exactly, the mantissa ``m`` in [sqrt(1/2), sqrt(2)) as the polynomial :data:`_LN_POLY` of
    ``m - 1`` (no division), in float32 vector lanes (8 per AVX2 register). Multiplications and
    additions may be fused ("contract"): the screen's values then depend on the CPU by float32
    roundings, far inside the bound, and the pick (exact by construction) does not."""
    for i in range(n):
        b = _f32_bits(a[i])
        e = (b >> 23) - 127
        m = _bits_f32((b & 0x7FFFFF) | 0x3F800000)
        big = m > _F_SQRT2
        m = m * _F_HALF if big else m
        e = e + 1 if big else e
        u = m - _F1
        p = _C6 * u + _C5
        p = p * u + _C4
        p = p * u + _C3
        p = p * u + _C2
        p = p * u + _C1
        p = p * u + _C0
        a[i] = np.float32(e) * _F_LN2 + p


_INF_KEY = 0x7FF0000000000000  # the key (and the bits) of +inf
_MAGNITUDE = 0x7FFFFFFFFFFFFFFF


@njit(cache=True, nogil=True)
def _min_of(w, lo, hi):
    """``min(w[lo:hi])`` for NaN-free ``w`` (inf if empty), as an integer minimum of the
    doubles' ordered keys (the bits, with the magnitude bits flipped for negative numbers: the
    keys then order as the numbers do, -0 before +0), a reduction that vectorises (numba's
    ``min`` and float selects do not). A minimum does not round: exact. Where -0 and +0 tie for
    the minimum, -0 comes back, equal to +0 for :func:`_first_equal` and for ``<``."""
    y = w[lo:hi]
    m = _INF_KEY
    for k in range(y.size):
        b = _f64_bits(y[k])
        key = b ^ ((b >> 63) & _MAGNITUDE)
        m = key if key < m else m
    return _bits_f64(m ^ ((m >> 63) & _MAGNITUDE))


@njit(cache=True, nogil=True)
def _first_equal(w, lo, hi, m):
    """The first ``k`` in ``[lo, hi)`` with ``w[k] == m`` (-1: none)."""
    for k in range(lo, hi):
        if w[k] == m:
            return k
    return -1


@njit(cache=True, nogil=True, error_model="numpy")
def _aic_arg_min(la, ra, n, wl, wr, kf, f32, screen):
    """The AIC pick ``argmin_k (k+1) ln la[k] + (n-k-2) ln ra[k]`` over ``k < n - 1`` (its first
    minimum) with the logarithms of :func:`_log_inplace`, without taking them all: with
    ``screen``, the criterion is first evaluated with :func:`_ln_screen_inplace` on the two
    rows of ``f32`` (``la`` and ``ra`` rounded to float32, the caller's), whose error is at most
    ``bound = (n - 1) LN_SCREEN_ERROR``;
    only the ``k`` whose screened value is within ``2 bound`` of the screened minimum can hold
    the exact one (any other exceeds it by more than ``bound``), and those few are evaluated
    exactly, in order; when there is one, it is the screened minimum itself and needs no
    exact logarithm (98 % of the dense benchmark recording's windows, whose windows hold other
    bursts' codas: 1.02 candidates per window). The result is the pick of the exact criterion
    everywhere. ``wl``, ``wr``: work buffers of ``n``; ``kf[k] = k`` (float64: the loops
    vectorise without integer-to-float conversions). Without ``screen`` (variances beyond
    float32's range) every ``k`` is evaluated exactly."""
    m = n - 1
    nf = kf[n - 2]
    if screen:
        _ln_screen_inplace(f32[0], m)
        _ln_screen_inplace(f32[1], m)
        fl = f32[0]
        fr = f32[1]
        for k in range(m):
            wl[k] = kf[k + 1] * np.float64(fl[k]) + (nf - kf[k]) * np.float64(fr[k])
        lo = _min_of(wl, 0, m)
        # rounding of the screened sums (float64, terms below 1e5) is far inside the bound
        lim = lo + 2.0 * (m * LN_SCREEN_ERROR + 1e-12 * abs(lo))
        c = 0
        for k in range(m):
            c += 1 if wl[k] <= lim else 0
        if c == 1:  # the screened minimum is the only candidate: the exact minimum is there
            return _first_equal(wl, 0, m, lo)
    else:
        lim = np.inf
        for k in range(m):
            wl[k] = -np.inf
    best = np.inf
    i_best = -1
    for k in range(m):
        if wl[k] <= lim:
            wr[0] = la[k]
            wr[1] = ra[k]
            _log_inplace(wr, 2)
            a = (k + 1.0) * wr[0] + (n - k - 2.0) * wr[1]
            if a < best:
                best = a
                i_best = k
    return i_best


@njit(cache=True, nogil=True)
def _cumsums(x, lo, n, zero, scale, cs, cq):
    """``cs[k], cq[k]``: the running sums of ``u`` and ``u^2`` (volts) over ``x[lo:lo+k+1]``,
    in order (vallenae's ``cumsum``); returns the totals."""
    y = x[lo : lo + n]
    s1 = 0.0
    s2 = 0.0
    for k in range(n):
        v = volts(y, k, zero, scale)
        s1 += v
        s2 += v * v
        cs[k] = s1
        cq[k] = s2
    return s1, s2


@njit(cache=True, nogil=True)
def _cumsums2(x, lo_a, lo_b, n, zero, scale, cs_a, cq_a, cs_b, cq_b):
    """:func:`_cumsums` of two windows of ``n`` samples at once: each window's additions in
    its own order (the same numbers), four independent chains instead of two (a running sum is
    bound by the adder's latency, not its throughput)."""
    s1a = 0.0
    s2a = 0.0
    s1b = 0.0
    s2b = 0.0
    ya = x[lo_a : lo_a + n]
    yb = x[lo_b : lo_b + n]
    for k in range(n):
        va = volts(ya, k, zero, scale)
        vb = volts(yb, k, zero, scale)
        s1a += va
        s2a += va * va
        s1b += vb
        s2b += vb * vb
        cs_a[k] = s1a
        cq_a[k] = s2a
        cs_b[k] = s1b
        cq_b[k] = s2b
    return s1a, s2a, s1b, s2b


@njit(cache=True, nogil=True, error_model="numpy")
def _variances(cs, cq, s1, s2, n, inv, rinv, la, ra, f32):
    """The AIC's left and right variances (vallenae: ``(1 / l_len) * l_squaresum - ((1 / l_len)
    * l_sum)**2``, floored at float32's tiny as Python's ``max`` does) for ``k < n - 1``, and
    in float32 into the two rows of ``f32`` (for :func:`_aic_arg_min`'s screen); ``inv[m] =
    1.0 / m``, ``rinv[k] = inv[n - k - 1]`` (the same correctly rounded quotients as dividing
    in the loop, which then vectorises: a reversed index does not)."""
    tiny = 1.1754943508222875e-38  # np.finfo(np.float32).tiny
    fl = f32[0]
    fr = f32[1]
    for k in range(n - 1):
        il = inv[k + 1]
        ir = rinv[k]
        a = max(il * cq[k] - (il * cs[k]) ** 2, tiny)
        b = max(ir * (s2 - cq[k]) - (ir * (s1 - cs[k])) ** 2, tiny)
        la[k] = a
        ra[k] = b
        fl[k] = np.float32(a)
        fr[k] = np.float32(b)


@njit(cache=True, nogil=True, error_model="numpy")
def _hinkley_arg_min(cq, s2, n, alpha, kf, hk):
    """Hinkley: the first arg-min of the cumulative energy minus the trend ``k s2 / (alpha
    n)`` (vallenae's float32 sample index: the same number as ``kf[k]`` for ``k < 2**24``)."""
    trend = s2 / (alpha * n)
    for k in range(n):
        hk[k] = cq[k] - kf[k] * trend
    return _first_equal(hk, 0, n, _min_of(hk, 0, n))


@njit(cache=True, nogil=True, error_model="numpy")
def _energy_ratio_arg_max(cq, n, er_win, er):
    """Energy ratio (Han et al. 2009): the first arg-max of the energy of the next ``er_win``
    samples over the last ``er_win`` (this one included), rounded to float32 as vallenae stores
    it; zeros at the edges (so 0 when no ratio is positive), -1 when the window is too short.
    The ratios go negated into ``er`` (a buffer apart from ``cq``: the loop then vectorises)."""
    if not (n > 2 * er_win and er_win >= 1):
        return -1
    for k in range(er_win, n - er_win):
        r = np.float64(np.float32((cq[k + er_win] - cq[k]) / (cq[k] - cq[k - er_win])))
        # negated, for _min_of; NaN (0/0) never wins: as a 0, which never wins either
        er[k] = -r if r == r else 0.0
    top = _min_of(er, er_win, n - er_win)
    return _first_equal(er, er_win, n - er_win, top) if top < 0.0 else 0


@njit(cache=True, nogil=True)
def _picks_of_sums(cs, cq, s1, s2, n, er_win, alpha, inv, kf, w, f32):
    """AIC, Hinkley and energy-ratio picks of a window from its running sums (``cs``, ``cq``:
    :func:`_cumsums`; ``cs`` is overwritten); ``w``: five float64 work rows of ``n``, the last
    holding ``inv[n - k - 1]`` for ``k < n - 1`` (made here unless its last element, the
    length it was made for, is ``n``: windows of one length share it); ``f32``: two float32
    rows."""
    if n < 3:
        return -1, -1, -1
    rinv = w[4]
    if rinv[rinv.size - 1] != n:
        for k in range(n - 1):
            rinv[k] = inv[n - k - 1]
        rinv[rinv.size - 1] = n
    # AIC (Maeda 1985): (k+1) log var(x[:k+1]) + (n-k-2) log var(x[k+1:]); vallenae floors the
    # variances at float32's tiny and skips the undefined last index (nanargmin); ln and log10
    # have the same arg-min.
    la = w[0]
    ra = w[1]
    _variances(cs, cq, s1, s2, n, inv, rinv, la, ra, f32)
    i_aic = _aic_arg_min(la, ra, n, w[2], w[3], kf, f32, s2 < _SCREEN_MAX)
    i_hink = _hinkley_arg_min(cq, s2, n, alpha, kf, cs)
    i_er = _energy_ratio_arg_max(cq, n, er_win, la)
    return i_aic, i_hink, i_er


@njit(cache=True, nogil=True)
def _pick(x, lo, hi, zero, scale, er_win, alpha, cs, cq, inv, kf, w, f32):
    """AIC, Hinkley and energy-ratio picks on ``x[lo:hi]`` (view indices), as vallenae's
    ``timepicker`` functions compute them on the same array; -1 where undefined. ``cs``,
    ``cq``: buffers of at least ``hi - lo`` samples; ``w``, ``f32``: five float64 rows of one
    more (zeros at first) and two float32 rows (:func:`_picks_of_sums`); ``inv[m] = 1.0 / m``
    and ``kf[m] = m`` for ``m <= hi - lo``."""
    n = hi - lo
    s1, s2 = _cumsums(x, lo, n, zero, scale, cs, cq)
    return _picks_of_sums(cs, cq, s1, s2, n, er_win, alpha, inv, kf, w, f32)


@njit(cache=True, nogil=True)
def _pick_every(x, lo, hi, zero, scale, er_win, alpha, res, t, nt, inv, kf):
    """The picks of the windows ``t, t + nt, t + 2 nt, ...`` into ``res``, the buffers
    allocated once. Two windows of the same length take their running sums together
    (:func:`_cumsums2`)."""
    m = lo.size
    n_max = inv.size - 2
    cs = np.empty(n_max + 1)
    cq = np.empty(n_max + 1)
    cs_b = np.empty(n_max + 1)
    cq_b = np.empty(n_max + 1)
    w = np.zeros((5, n_max + 2))
    f32 = np.empty((2, n_max + 1), np.float32)
    i = np.int64(t)
    while i < m:
        j = i + nt
        n = hi[i] - lo[i]
        if j < m and hi[j] - lo[j] == n:
            s1, s2, s1b, s2b = _cumsums2(x, lo[i], lo[j], n, zero, scale, cs, cq, cs_b, cq_b)
            res[j, 0], res[j, 1], res[j, 2] = _picks_of_sums(
                cs_b, cq_b, s1b, s2b, n, er_win, alpha, inv, kf, w, f32
            )
            step = 2 * nt
        else:
            s1, s2 = _cumsums(x, lo[i], n, zero, scale, cs, cq)
            step = nt
        res[i, 0], res[i, 1], res[i, 2] = _picks_of_sums(
            cs, cq, s1, s2, n, er_win, alpha, inv, kf, w, f32
        )
        i += step


@njit(cache=True, nogil=True)
def pick_windows(x, lo, hi, zero, scale, er_win, alpha, res):
    """The three picks of :func:`_pick` on the windows ``x[lo[i]:hi[i]]``: ``res[i] = (aic,
    hinkley, energy ratio)`` as indices into the window, -1 where undefined. Releases the GIL:
    the caller runs it on several threads, one share of the windows each."""
    m = lo.size
    n_max = 0
    for i in range(m):
        n_max = max(n_max, hi[i] - lo[i])
    kf = np.arange(n_max + 2).astype(np.float64)
    inv = np.zeros(n_max + 2)
    for k in range(1, inv.size):
        inv[k] = 1.0 / k
    _pick_every(x, lo, hi, zero, scale, er_win, alpha, res, 0, 1, inv, kf)


@njit(cache=True, nogil=True)
def pick_rows(x, rows, pre, post, zero, scale, er_win, alpha):
    """:func:`pick_windows` on the hits of ``rows`` (the scan's output rows, global sample
    indices): each hit's window is ``[first - pre, first + post)`` clipped to the recording,
    and its picks go into the ``O_AIC``, ``O_HINK`` and ``O_ER`` columns as sample indices
    (-1: undefined)."""
    m = rows.shape[0]
    lo = np.empty(m, np.int64)
    hi = np.empty(m, np.int64)
    for i in range(m):
        first = np.int64(rows[i, O_FIRST])
        lo[i] = max(first - pre, 0)
        hi[i] = min(first + post, x.shape[0])
    res = np.empty((m, 3), np.int64)
    pick_windows(x, lo, hi, zero, scale, er_win, alpha, res)
    for i in range(m):
        rows[i, O_AIC] = lo[i] + res[i, 0] if res[i, 0] >= 0 else -1.0
        rows[i, O_HINK] = lo[i] + res[i, 1] if res[i, 1] >= 0 else -1.0
        rows[i, O_ER] = lo[i] + res[i, 2] if res[i, 2] >= 0 else -1.0
