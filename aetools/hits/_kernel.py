"""The numba kernel of :func:`aetools.hits.detect_hits`: one streaming pass over the samples.

The kernel runs over a processing range ``[s, e)`` of global sample indices of a *view* ``x``
that starts at global index ``vs`` and reaches ``lookback`` samples before ``s`` and
``lookahead`` samples after ``e`` (fewer at the recording's ends). Everything a hit needs is
computed in that one pass: the timing rules and the accumulated features while the samples go
by, and the noise RMS before the hit and the three pickers at the hit's start, from the view's
look-back and look-ahead margins. The state between calls (an open hit, the lockout, the
floating threshold's noise level, the previous sample) lives in a small float64 array, so a
recording processed chunk by chunk gives the same hits as one processed whole, and a hit that
straddles a chunk border is found once.

Quirks of vallenae's pickers are reproduced on purpose (the arrays are the same, so are the
picks): Hinkley's trend uses a float32 sample index, the energy ratio is rounded to float32
before its arg-max, AIC is Maeda's formula with vallenae's variance floor. See ``docs/hits.md``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# State vector layout.
S_IN_HIT = 0
S_FIRST = 1
S_LAST = 2
S_PEAK_I = 3
S_PEAK_V = 4
S_FROZEN = 5
S_COUNTS = 6
S_COUNTS_PEAK = 7
S_ESUM = 8
S_ESUM_LAST = 9
S_SSUM = 10
S_SSUM_LAST = 11
S_THR = 12
S_LOCK = 13
S_PREV_END = 14
S_MS = 15
S_VPREV = 16
S_RMS = 17
S_COUNTS_LAST = 18
N_STATE = 19

# Output row layout (float64; indices are exact below 2**53).
O_FIRST = 0
O_LAST = 1
O_PEAK = 2
O_AMP = 3
O_COUNTS = 4
O_COUNTS_PEAK = 5
O_ESUM = 6
O_SSUM = 7
O_RMS = 8
O_AIC = 9
O_HINK = 10
O_ER = 11
O_THR = 12
O_TIMEOUT = 13
N_OUT = 14

#: Samples per block of the idle scan's vectorised test.
_NEAR = 64
_BURST = 64  # samples per block of the in-hit loop
_BLOCK = 1024  # numba's slice max/min vectorise at this size (1024: 5x faster than 256)


def raw_bounds(dtype: np.dtype, zero: float, scale: float, thr: float) -> tuple:
    """The fixed threshold in raw sample units, widened by a relative 1e-9 (candidates are
    confirmed in volts), in the samples' dtype so that the idle scan's reduction vectorises;
    clipped to an integer dtype's range (a clipped bound only adds candidates, all rejected)."""
    dtype = np.dtype(dtype)
    hi = zero + thr / scale * (1.0 - 1e-9)
    lo = zero - thr / scale * (1.0 - 1e-9)
    if dtype.kind in "iub":
        info = np.iinfo(dtype)
        hi_i = min(max(int(np.ceil(hi)), info.min), info.max)
        lo_i = min(max(int(np.floor(lo)), info.min), info.max)
        return dtype.type(hi_i), dtype.type(lo_i)
    # In the samples' float type, rounded towards zero level (wider, never narrower).
    t = dtype.type
    return np.nextafter(t(hi), t(-np.inf)), np.nextafter(t(lo), t(np.inf))


def new_state(noise_ms: float) -> np.ndarray:
    """A fresh state: no open hit, no lockout, the floating threshold's noise mean square."""
    st = np.zeros(N_STATE)
    st[S_PREV_END] = -1.0
    st[S_MS] = noise_ms
    st[S_LOCK] = -1.0
    return st


@njit(cache=True, nogil=True)
def _volts(x, j, zero, scale):
    return (np.float64(x[j]) - zero) * scale


_LN2 = 0.6931471805599453
_SQRT2 = 1.4142135623730951


@njit(cache=True, nogil=True)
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


_F1 = np.float32(1.0)
_F2 = np.float32(2.0)
_F3 = np.float32(1.0 / 3.0)
_F5 = np.float32(1.0 / 5.0)
_F7 = np.float32(1.0 / 7.0)
_F9 = np.float32(1.0 / 9.0)
# A bound on |ln~(v) - ln(v)| of _ln_approx_into for positive normal doubles: the float32
# rounding of the mantissa (2^-24 relative: 6e-8 in the logarithm), of (m - 1) / (m + 1) and of
# the series (~1e-7 together) and the series cut after s^9 (< 8e-10); tests/test_hits.py
# measures the error on 10^6 values from 1e-38 to 1e10 against numpy's log.
LN_APPROX_ERROR = 1e-6


@njit(cache=True, nogil=True)
def _ln_approx_into(a, out, n):
    """``out[:n] = ln~(a[:n])`` to :data:`LN_APPROX_ERROR` (absolute) for positive normal
    doubles: the exponent exactly, the mantissa's ``2 atanh(s)`` in float32 to ``s^9`` (twice
    the vector lanes of :func:`_log_inplace` and half its terms)."""
    bits = a.view(np.int64)
    obits = out.view(np.int64)
    for i in range(n):
        b = bits[i]
        e = ((b >> 52) & 0x7FF) - 1023
        obits[i] = (b & 0xFFFFFFFFFFFFF) | 0x3FF0000000000000
        x = out[i]
        big = x > _SQRT2
        if big:
            x = 0.5 * x
            e += 1
        m = np.float32(x)
        t = (m - _F1) / (m + _F1)
        t2 = t * t
        p = _F9
        p = p * t2 + _F7
        p = p * t2 + _F5
        p = p * t2 + _F3
        p = p * t2 + _F1
        out[i] = e * _LN2 + np.float64(_F2 * t * p)


@njit(cache=True, nogil=True)
def _min_of(w, lo, hi):
    """``min(w[lo:hi])`` for NaN-free ``w`` (inf if empty), in four independent accumulators
    (numba's ``min`` loop does not vectorise; a minimum does not round, so any order is
    exact)."""
    a0 = a1 = a2 = a3 = np.inf
    k = lo
    while k + 4 <= hi:
        v0, v1, v2, v3 = w[k], w[k + 1], w[k + 2], w[k + 3]
        a0 = v0 if v0 < a0 else a0
        a1 = v1 if v1 < a1 else a1
        a2 = v2 if v2 < a2 else a2
        a3 = v3 if v3 < a3 else a3
        k += 4
    while k < hi:
        v0 = w[k]
        a0 = v0 if v0 < a0 else a0
        k += 1
    a0 = a1 if a1 < a0 else a0
    a2 = a3 if a3 < a2 else a2
    return a2 if a2 < a0 else a0


@njit(cache=True, nogil=True)
def _first_equal(w, lo, hi, m):
    """The first ``k`` in ``[lo, hi)`` with ``w[k] == m`` (-1: none)."""
    for k in range(lo, hi):
        if w[k] == m:
            return k
    return -1


@njit(cache=True, nogil=True)
def _aic_arg_min(la, ra, n, wl, wr):
    """The AIC pick ``argmin_k (k+1) ln la[k] + (n-k-2) ln ra[k]`` over ``k < n - 1`` (its first
    minimum) with the logarithms of :func:`_log_inplace`, without taking them all: the criterion
    is first evaluated with :func:`_ln_approx_into` (``wl``, ``wr``: work buffers of ``n``),
    whose error is at most ``bound = (n - 1) LN_APPROX_ERROR``; only the ``k`` whose
    approximate value is within ``2 bound`` of the approximate minimum can hold the exact one
    (any other exceeds it by more than ``bound``), and those few are evaluated exactly, in
    order. The result is the pick of the exact criterion everywhere."""
    m = n - 1
    _ln_approx_into(la, wl, m)
    _ln_approx_into(ra, wr, m)
    for k in range(m):
        wl[k] = (k + 1.0) * wl[k] + (n - k - 2.0) * wr[k]
    lo = _min_of(wl, 0, m)
    # rounding of the approximate sums (terms below 1e5) is far inside the bound
    lim = lo + 2.0 * (m * LN_APPROX_ERROR + 1e-12 * abs(lo))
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


@njit(cache=True, nogil=True, error_model="numpy")
def _pick(x, lo, hi, zero, scale, er_win, alpha, cs, cq, inv):
    """AIC, Hinkley and energy-ratio picks on ``x[lo:hi]`` (view indices), as vallenae's
    ``timepicker`` functions compute them on the same array; -1 where undefined. ``cs`` and
    ``cq`` are work buffers of at least ``3 (hi - lo)`` samples (cumulative sums, the AIC's
    variances, its work buffers); ``inv[m] = 1.0 / m`` for ``m <= hi - lo`` (the same
    correctly rounded quotients as dividing in the loop, which then vectorises without
    divisions)."""
    n = hi - lo
    if n < 3:
        return -1, -1, -1
    s1 = 0.0
    s2 = 0.0
    for k in range(n):
        v = _volts(x, lo + k, zero, scale)
        s1 += v
        s2 += v * v
        cs[k] = s1
        cq[k] = s2
    # AIC (Maeda 1985): (k+1) log var(x[:k+1]) + (n-k-2) log var(x[k+1:]); vallenae floors the
    # variances at float32's tiny and skips the undefined last index (nanargmin); ln and log10
    # have the same arg-min. Hinkley: cumulative energy minus the trend cq[-1] / (alpha n),
    # with vallenae's float32 sample index; arg-min. Energy ratio (Han et al. 2009): energy of
    # the next er_win samples over the last er_win (this one included), rounded to float32 as
    # vallenae stores it; arg-max, the first maximum (np.argmax), zeros at the edges.
    tiny = 1.1754943508222875e-38  # np.finfo(np.float32).tiny
    # The AIC's left and right variances, in the buffers' second thirds.
    la = cs[n : 2 * n]
    ra = cq[n : 2 * n]
    for k in range(n - 1):
        il = inv[k + 1]  # vallenae: (1 / l_len) * l_squaresum - ((1 / l_len) * l_sum)**2
        ir = inv[n - k - 1]
        la[k] = max(il * cq[k] - (il * cs[k]) ** 2, tiny)
        ra[k] = max(ir * (s2 - cq[k]) - (ir * (s1 - cs[k])) ** 2, tiny)
    i_aic = _aic_arg_min(la, ra, n, cs[2 * n :], cq[2 * n :])
    # Hinkley and energy ratio: the criterion (the ratio negated) into a buffer (a loop that
    # vectorises), its minimum by a vector reduction, then the first index that attains it
    # (np.argmin and np.argmax's tie rule). Over cs[:n] and ra: neither is read after the AIC.
    trend = s2 / (alpha * n)
    hk = cs[:n]
    for k in range(n):
        hk[k] = cq[k] - k * trend  # vallenae's float32 index: the same number for k < 2**24
    i_hink = _first_equal(hk, 0, n, _min_of(hk, 0, n))
    i_er = -1
    if n > 2 * er_win and er_win >= 1:
        er = ra
        for k in range(er_win, n - er_win):
            r = np.float64(np.float32((cq[k + er_win] - cq[k]) / (cq[k] - cq[k - er_win])))
            # negated, for _min_of; NaN (0/0) never wins: as a 0, which never wins either
            er[k] = -r if r == r else 0.0
        top = _min_of(er, er_win, n - er_win)
        i_er = _first_equal(er, er_win, n - er_win, top) if top < 0.0 else 0
    return i_aic, i_hink, i_er


@njit(cache=True, nogil=True)
def _first_candidate(x, j0, j1, hi, lo):
    """First view index in ``[j0, j1)`` with ``x >= hi`` or ``x <= lo`` (raw units), else
    ``j1``. Blocks without one are skipped by their minimum and maximum (a reduction that
    vectorises in the samples' own dtype)."""
    j = j0
    # Serially first: inside a burst the next crossing is a few samples away.
    near = min(j1, j0 + _NEAR)
    while j < near:
        if x[j] >= hi or x[j] <= lo:
            return j
        j += 1
    while j + _BLOCK <= j1:
        blk = x[j : j + _BLOCK]
        if blk.max() >= hi or blk.min() <= lo:
            break
        j += _BLOCK
    while j < j1:
        if x[j] >= hi or x[j] <= lo:
            return j
        j += 1
    return j1


@njit(cache=True, nogil=True, fastmath={"reassoc"})
def _sums(x, j0, j1, zero, scale):
    """Energy and absolute sums (volts) of ``x[j0:j1]``, summed in vector lanes ("reassoc"
    only: the order of the additions changes by rounding, ~1e-16 relative per sample, far
    inside the tests' 1e-10 against vallenae's pairwise sums; no other fast-math rewrite)."""
    q2 = 0.0
    q1 = 0.0
    for k in range(j0, j1):
        w = (np.float64(x[k]) - zero) * scale
        q2 += w * w
        q1 += abs(w)
    return q2, q1


@njit(cache=True, nogil=True, fastmath={"reassoc", "nnan"})
def _max_abs(w, n):
    """``max |w[:n]|`` (exact: a maximum does not round; "nnan": the samples are finite)."""
    m = 0.0
    for k in range(n):
        m = max(m, abs(w[k]))
    return m


@njit(cache=True, nogil=True)
def _burst_block(x, j0, n, zero, scale, thr, vprev, track_peak, peak_v, w):
    """The in-hit loop's features over ``x[j0:j0+n]`` (view indices) in a few simple loops
    that vectorise, for a block where the hit cannot end and the peak cannot freeze (the
    caller checks): the offset of the last sample with ``|u| >= thr`` (-1: none), the positive
    crossings (``u >= thr`` after ``u < thr``), the energy and absolute sums up to and after
    that sample, and with ``track_peak`` the block's first maximum of ``|u|`` above ``peak_v``
    (offset, value, crossings up to it; offset -1: none). The results are those of the
    sample-by-sample loop; only the sums' rounding differs (their order of addition)."""
    for k in range(n):
        w[k] = (np.float64(x[j0 + k]) - zero) * scale
    last = -1
    for k in range(n):
        last = k if abs(w[k]) >= thr else last
    cross = 1 if (w[0] >= thr) & (vprev < thr) else 0
    for k in range(1, n):
        cross += 1 if (w[k] >= thr) & (w[k - 1] < thr) else 0
    q2a, q1a = _sums(w, 0, last + 1, 0.0, 1.0)
    q2b, q1b = _sums(w, last + 1, n, 0.0, 1.0)
    ip = -1
    mv = peak_v
    cp = 0
    if track_peak and last >= 0:
        m = _max_abs(w, last + 1)
        if m > peak_v:
            mv = m
            ip = 0
            while abs(w[ip]) != m:
                ip += 1
            cp = 1 if (w[0] >= thr) & (vprev < thr) else 0
            for k in range(1, ip + 1):
                cp += 1 if (w[k] >= thr) & (w[k - 1] < thr) else 0
    return last, cross, q2a, q2b, q1a, q1b, ip, mv, cp


@njit(cache=True, nogil=True)
def _emit(out, n_out, st, timeout):
    out[n_out, O_FIRST] = st[S_FIRST]
    out[n_out, O_LAST] = st[S_LAST]
    out[n_out, O_PEAK] = st[S_PEAK_I]
    out[n_out, O_AMP] = st[S_PEAK_V]
    out[n_out, O_COUNTS] = st[S_COUNTS_LAST]
    out[n_out, O_COUNTS_PEAK] = st[S_COUNTS_PEAK]
    out[n_out, O_ESUM] = st[S_ESUM_LAST]
    out[n_out, O_SSUM] = st[S_SSUM_LAST]
    out[n_out, O_RMS] = st[S_RMS]
    out[n_out, O_AIC] = -1.0  # the picks: filled in by the caller (pick_windows)
    out[n_out, O_HINK] = -1.0
    out[n_out, O_ER] = -1.0
    out[n_out, O_THR] = st[S_THR]
    out[n_out, O_TIMEOUT] = 1.0 if timeout else 0.0
    st[S_IN_HIT] = 0.0
    st[S_PREV_END] = st[S_LAST]


@njit(cache=True, nogil=True, error_model="numpy")
def scan(
    x,
    vs,
    s,
    e,
    st,
    out,
    zero,
    scale,
    thr_fixed,
    float_factor,
    float_alpha,
    hdt,
    pdt,
    hlt,
    max_dur,
    rms_win,
    final,
    raw_hi_arg,
    raw_lo_arg,
):
    """Advance the hit state machine over global samples ``[s, e)``.

    ``raw_hi_arg``/``raw_lo_arg`` are the fixed threshold in raw sample units, slightly
    widened (:func:`raw_bounds`); the idle scan compares raw samples with them and confirms a
    candidate in volts, so the result is that of the exact test ``|u| >= threshold``.

    Returns ``(n_out, g)``: hits written to ``out`` and the global index reached (``e``, or
    earlier when ``out`` is full: call again from there). With ``final`` and ``g == e`` an open
    hit is closed and written (the recording ended inside it).

    Timing (samples): a hit starts at a sample with ``|u| >= threshold`` outside the lockout;
    it ends at the first sample more than ``hdt`` after its last crossing (then the lockout of
    ``hlt`` samples starts there), or when it has lasted ``max_dur`` (cut, no lockout). The peak
    is frozen once ``pdt`` samples pass without a higher one (``pdt < 0``: never frozen).

    Floating threshold (``float_factor > 0``): ``max(thr_fixed, float_factor sqrt(ms))``, where
    the running noise mean square ``ms`` is an exponential average (weight ``float_alpha``) of
    the samples below the current threshold, in or out of hits, so that it follows a rise of
    the noise instead of locking into one endless hit; crossings are tested against the current
    threshold (the table records the one at the hit's start).
    """
    cap = out.shape[0]
    n_out = 0
    in_hit = st[S_IN_HIT] != 0.0
    vprev = st[S_VPREV]
    ms = st[S_MS]
    lock = np.int64(st[S_LOCK])
    floating = float_factor > 0.0
    wbuf = np.empty(_BURST)
    # Fixed threshold: the idle scan compares raw samples with the threshold in sample units
    # (slightly widened; a candidate is confirmed in volts, so the result is the exact test's).
    cmp_hi = raw_hi_arg
    cmp_lo = raw_lo_arg
    g = s
    while g < e:
        if n_out >= cap:
            break
        if not in_hit:
            thr = thr_fixed
            v = 0.0
            found = False
            if floating:
                while g < e:
                    v = _volts(x, g - vs, zero, scale)
                    thr = max(thr_fixed, float_factor * np.sqrt(ms))
                    if abs(v) < thr:
                        ms += float_alpha * (v * v - ms)
                    elif g >= lock:
                        found = True
                        break
                    vprev = v
                    g += 1
            else:
                if g < lock:
                    g = min(lock, e)
                while g < e:
                    g = vs + _first_candidate(x, g - vs, e - vs, cmp_hi, cmp_lo)
                    if g >= e:
                        break
                    v = _volts(x, g - vs, zero, scale)
                    if abs(v) >= thr:
                        found = True
                        break
                    g += 1
                if g - 1 >= vs:
                    vprev = _volts(x, g - 1 - vs, zero, scale)
            if not found:
                break
            # Start of a hit at g.
            a = abs(v)
            in_hit = True
            st[S_FIRST] = g
            st[S_LAST] = g
            st[S_PEAK_I] = g
            st[S_PEAK_V] = a
            st[S_FROZEN] = 0.0
            c = 1.0 if (v >= thr and vprev < thr) else 0.0
            st[S_COUNTS] = c
            st[S_COUNTS_LAST] = c
            st[S_COUNTS_PEAK] = c
            st[S_ESUM] = v * v
            st[S_ESUM_LAST] = v * v
            st[S_SSUM] = a
            st[S_SSUM_LAST] = a
            st[S_THR] = thr
            # Noise RMS of the rms_win samples before the hit (not reaching into the last one).
            lo = max(g - rms_win, np.int64(st[S_PREV_END]) + 1, vs)
            if g > lo:
                q, _ = _sums(x, lo - vs, g - vs, zero, scale)
                st[S_RMS] = np.sqrt(q / (g - lo))
            else:
                st[S_RMS] = np.nan
            vprev = v
            g += 1
            continue
        # Inside a hit: the accumulators live in locals, written back when the loop leaves.
        first = np.int64(st[S_FIRST])
        last = np.int64(st[S_LAST])
        thr = st[S_THR]
        peak_i = np.int64(st[S_PEAK_I])
        peak_v = st[S_PEAK_V]
        frozen = st[S_FROZEN] != 0.0
        counts = st[S_COUNTS]
        counts_last = st[S_COUNTS_LAST]
        counts_peak = st[S_COUNTS_PEAK]
        esum = st[S_ESUM]
        esum_last = st[S_ESUM_LAST]
        ssum = st[S_SSUM]
        ssum_last = st[S_SSUM_LAST]
        stop = min(e, first + max_dur)
        while g < stop:
            if g - last > hdt:
                break
            if not floating and g - last > _NEAR:
                # A quiet stretch (the tail): jump to the next candidate before the HDT runs
                # out; the samples on the way are below the threshold and only add to the sums
                # (no crossing, no peak). Inside the burst, sample by sample is faster.
                lim = min(last + hdt + 1, stop)
                j = vs + _first_candidate(x, g - vs, lim - vs, cmp_hi, cmp_lo)
                if j > g:
                    if j < last + hdt + 1 and j < first + max_dur:
                        # a sample at or past the threshold follows within the HDT: the
                        # stretch is part of the hit. Otherwise the hit ends at `last` and
                        # its sums beyond it are never used: not summed.
                        q2, q1 = _sums(x, g - vs, j - vs, zero, scale)
                        esum += q2
                        ssum += q1
                    vprev = _volts(x, j - 1 - vs, zero, scale)
                    g = j
                    if g >= lim:
                        continue
            b_end = g + _BURST - 1
            if (
                not floating
                and b_end < stop
                and b_end - last <= hdt
                and (frozen or pdt < 0 or b_end - peak_i <= pdt)
            ):
                # A block in which the hit cannot end and the peak cannot freeze.
                lb, cb, q2a, q2b, q1a, q1b, ip, mv, cp = _burst_block(
                    x, g - vs, _BURST, zero, scale, thr, vprev, not frozen, peak_v, wbuf
                )
                if ip >= 0:
                    peak_v = mv
                    peak_i = g + ip
                    counts_peak = counts + cp
                counts += cb
                if lb >= 0:
                    last = g + lb
                    esum_last = esum + q2a
                    ssum_last = ssum + q1a
                    counts_last = counts
                esum = (esum + q2a) + q2b
                ssum = (ssum + q1a) + q1b
                vprev = wbuf[_BURST - 1]
                g += _BURST
                continue
            v = _volts(x, g - vs, zero, scale)
            a = abs(v)
            if floating:
                thr = max(thr_fixed, float_factor * np.sqrt(ms))
                if a < thr:
                    ms += float_alpha * (v * v - ms)
            # Branch-free (selects): the carrier makes these tests flip every few samples, and
            # mispredicted branches cost more than the arithmetic.
            esum += v * v
            ssum += a
            counts += 1.0 if (v >= thr) & (vprev < thr) else 0.0
            frozen = frozen | ((pdt >= 0) & (g - peak_i > pdt))
            above = a >= thr
            last = g if above else last
            esum_last = esum if above else esum_last
            ssum_last = ssum if above else ssum_last
            counts_last = counts if above else counts_last
            new_peak = above & (not frozen) & (a > peak_v)
            peak_v = a if new_peak else peak_v
            peak_i = g if new_peak else peak_i
            counts_peak = counts if new_peak else counts_peak
            vprev = v
            g += 1
        st[S_LAST] = last
        st[S_PEAK_I] = peak_i
        st[S_PEAK_V] = peak_v
        st[S_FROZEN] = 1.0 if frozen else 0.0
        st[S_COUNTS] = counts
        st[S_COUNTS_LAST] = counts_last
        st[S_COUNTS_PEAK] = counts_peak
        st[S_ESUM] = esum
        st[S_ESUM_LAST] = esum_last
        st[S_SSUM] = ssum
        st[S_SSUM_LAST] = ssum_last
        if g < e:
            if g - last > hdt:
                _emit(out, n_out, st, False)
                lock = g + hlt
            else:  # maximum duration reached: cut, the next sample may start a new hit
                _emit(out, n_out, st, True)
                lock = g
            n_out += 1
            in_hit = False
    if final and g >= e and in_hit and n_out < cap:
        _emit(out, n_out, st, False)
        n_out += 1
        in_hit = False
    st[S_IN_HIT] = 1.0 if in_hit else 0.0
    st[S_VPREV] = vprev
    st[S_MS] = ms
    st[S_LOCK] = lock
    return n_out, g


@njit(cache=True, nogil=True, parallel=True)
def pick_windows(x, lo, hi, zero, scale, er_win, alpha, res, n_threads):
    """The three picks of :func:`_pick` on the windows ``x[lo[i]:hi[i]]``, one window per
    iteration of a parallel loop (numba's threads, each with its own work buffers; the windows
    are independent, so the picks are those of the serial kernel): ``res[i] = (aic, hinkley,
    energy ratio)`` as indices into the window, -1 where undefined. ``n_threads``:
    ``numba.get_num_threads()`` of the caller (blocks of windows, one per thread)."""
    m = lo.size
    n_max = 0
    for i in range(m):
        n_max = max(n_max, hi[i] - lo[i])
    inv = np.zeros(n_max + 2)
    for k in range(1, inv.size):
        inv[k] = 1.0 / k
    nt = min(max(n_threads, 1), max(m, 1))
    for t in prange(nt):  # one block of windows per thread, its buffers allocated once
        cs = np.empty(3 * n_max + 3)
        cq = np.empty(3 * n_max + 3)
        for i in range(t, m, nt):
            a, h, e = _pick(x, lo[i], hi[i], zero, scale, er_win, alpha, cs, cq, inv)
            res[i, 0] = a
            res[i, 1] = h
            res[i, 2] = e
