"""The numba kernel of :func:`aetools.hits.detect_hits`: one streaming pass over the samples.

:func:`scan` runs over a processing range ``[s, e)`` of global sample indices of a *view* ``x``
that starts at global index ``vs`` and reaches ``lookback`` samples before ``s`` (fewer at the
recording's start). The timing rules and the accumulated features are computed while the
samples go by, and the noise RMS before a hit from the view's look-back; crossings are tested on
the raw samples against the threshold's exact raw bounds (:func:`raw_bounds`), and the sums are
exact integers for samples of up to 16 bits (:func:`exact_sum_domain`). The state between calls
(an open hit, the lockout, the floating threshold's noise level, the previous sample) lives in
a small float64 array, so a recording processed chunk by chunk gives the same hits as one
processed whole, and a hit that straddles a chunk border is found once. The three pickers run
afterwards on each hit's window of the whole recording (:func:`pick_rows`), on the caller's
threads.

Quirks of vallenae's pickers are reproduced on purpose (the arrays are the same, so are the
picks): Hinkley's trend uses a float32 sample index, the energy ratio is rounded to float32
before its arg-max, AIC is Maeda's formula with vallenae's variance floor. See ``docs/hits.md``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
S_XPREV = 16  # the previous sample, raw
S_RMS = 17
S_COUNTS_LAST = 18
S_PEAK_D = 19  # the peak |u| in the sums' units (raw for exact sums, else volts)
N_STATE = 20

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
_HIT_BLOCK = 1024  # at most this many samples per block of the in-hit loop
_BLOCK = 1024  # numba's slice max/min vectorise at this size (1024: 5x faster than 256)


def _bound_type(dtype: np.dtype):
    """The type of the raw threshold bounds for samples of ``dtype``: a wider integer (so that
    a bound one past the dtype's range, "no sample crosses", is representable), or the
    samples' own float type."""
    if dtype.kind in "iub":
        return np.int32 if dtype.itemsize <= 2 else np.int64
    return dtype.type


def raw_bounds(dtype: np.dtype, zero: float, scale: float, thr: float) -> tuple:
    """The fixed threshold in raw sample units, exactly: ``(hi, lo)`` such that for every value
    ``r`` of ``dtype``, ``u = (float64(r) - zero) scale >= thr`` iff ``r >= hi`` and ``u <=
    -thr`` iff ``r <= lo`` (so ``|u| >= thr`` iff ``r >= hi or r <= lo``). ``u`` is monotone in
    ``r`` (a subtraction and a multiplication by ``scale > 0``, each rounded), so the bounds
    exist; they are found from the estimate ``zero +- thr / scale`` by stepping to the exact
    boundary with the same float64 arithmetic as the kernel. A bound past the dtype's range
    (no sample crosses on that side) is one past it, in :func:`_bound_type`."""
    dtype = np.dtype(dtype)

    def u(r):
        return (np.float64(r) - zero) * scale

    if dtype.kind in "iub":
        info = np.iinfo(dtype)
        bt = _bound_type(dtype)
        b_min = max(int(np.iinfo(bt).min), info.min - 1)
        b_max = min(int(np.iinfo(bt).max), info.max + 1)

        def clip(v: float) -> int:
            if not np.isfinite(v):
                return b_max if v > 0 else b_min
            return int(min(max(v, b_min), b_max))

        hi = clip(np.ceil(zero + thr / scale))
        while hi > info.min and u(hi - 1) >= thr:
            hi -= 1
        while hi <= info.max and u(hi) < thr:
            hi += 1
        lo = clip(np.floor(zero - thr / scale))
        while lo < info.max and u(lo + 1) <= -thr:
            lo += 1
        while lo >= info.min and u(lo) > -thr:
            lo -= 1
        return bt(hi), bt(lo)
    t = dtype.type
    inf = t(np.inf)
    with np.errstate(over="ignore"):
        hi = t(zero + thr / scale)
        lo = t(zero - thr / scale)
    while u(np.nextafter(hi, -inf)) >= thr:
        hi = np.nextafter(hi, -inf)
    while u(hi) < thr:
        hi = np.nextafter(hi, inf)
    while u(np.nextafter(lo, inf)) <= -thr:
        lo = np.nextafter(lo, inf)
    while u(lo) > -thr:
        lo = np.nextafter(lo, -inf)
    return t(hi), t(lo)


def exact_sum_domain(dtype: np.dtype, zero: float, n_max: int) -> bool:
    """Whether the hit sums can be taken exactly in integers: samples of at most 16 bits, an
    integer zero level, and ``n_max`` squared deviations ``(r - zero)^2`` summing below
    ``2**53`` (every partial sum is then an integer that float64 holds exactly, in any order).
    Then the kernel sums ``r - zero`` and its square, and multiplies by the scale once."""
    dtype = np.dtype(dtype)
    if dtype.kind not in "iu" or dtype.itemsize > 2 or zero != int(zero):
        return False
    info = np.iinfo(dtype)
    d = max(abs(info.min - int(zero)), abs(info.max - int(zero)))
    return n_max * d * d < 2**53


def new_state(noise_ms: float, zero: float = 0.0) -> np.ndarray:
    """A fresh state: no open hit, no lockout, the floating threshold's noise mean square, and
    a previous sample at the zero level (0 V: below the threshold)."""
    st = np.zeros(N_STATE)
    st[S_PREV_END] = -1.0
    st[S_MS] = noise_ms
    st[S_LOCK] = -1.0
    st[S_XPREV] = zero
    return st


@njit(cache=True, nogil=True)
def volts(x, j, zero, scale):
    return (np.float64(x[j]) - zero) * scale


@njit(cache=True, nogil=True)
def _volts_of(r, zero, scale):
    return (np.float64(r) - zero) * scale


@njit(cache=True, nogil=True)
def _raw_extremes(y, n):
    """``(max, min)`` of ``y[:n]`` (``n >= 1``) in the samples' dtype, by selects (a loop that
    vectorises for integer samples; numba's ``max()`` does not)."""
    mx = y[0]
    mn = y[0]
    for k in range(1, n):
        v = y[k]
        mx = v if v > mx else mx
        mn = v if v < mn else mn
    return mx, mn


@njit(cache=True, nogil=True)
def _first_in(y, hi, lo):
    """The first index of ``y`` with ``y >= hi`` or ``y <= lo`` (raw units), else ``y.size``."""
    for k in range(y.size):
        if y[k] >= hi or y[k] <= lo:
            return k
    return y.size


@njit(cache=True, nogil=True)
def _last_in(y, hi, lo):
    """The last index of ``y`` with ``y >= hi`` or ``y <= lo`` (raw units), else -1: blocks of
    :data:`_NEAR` samples from the end are skipped by their extremes (a burst's coda may leave
    most of an in-hit block below the threshold), the block that holds one is searched."""
    k = y.size
    while k >= _NEAR:
        mx, mn = _raw_extremes(y[k - _NEAR : k], _NEAR)
        if mx >= hi or mn <= lo:
            break
        k -= _NEAR
    j = k - 1
    while j >= 0 and not (y[j] >= hi or y[j] <= lo):
        j -= 1
    return j


@njit(cache=True, nogil=True)
def _first_candidate(x, j0, j1, hi, lo):
    """First view index in ``[j0, j1)`` with ``x >= hi`` or ``x <= lo`` (raw units), else
    ``j1``. After a serial look at the first samples (inside a burst the next crossing is a few
    samples away), blocks of :data:`_BLOCK` samples, then of :data:`_NEAR` inside the block
    that holds one, are skipped by their extremes (:func:`_raw_extremes`, a loop that
    vectorises)."""
    near = min(j1, j0 + _NEAR)
    k = _first_in(x[j0:near], hi, lo)
    if j0 + k < near:
        return j0 + k
    j = near
    while j + _BLOCK <= j1:
        mx, mn = _raw_extremes(x[j : j + _BLOCK], _BLOCK)
        if mx >= hi or mn <= lo:
            break
        j += _BLOCK
    while j + _NEAR <= j1:
        mx, mn = _raw_extremes(x[j : j + _NEAR], _NEAR)
        if mx >= hi or mn <= lo:
            break
        j += _NEAR
    return j + _first_in(x[j:j1], hi, lo)


@njit(cache=True, nogil=True)
def quiet_end(x, a, b, hi, lo, gap):
    """The first ``c`` with ``a + gap <= c <= b`` such that no sample of ``x[c - gap:c]``
    crosses the threshold (``x >= hi or x <= lo``, raw), else -1 (:func:`_first_candidate`
    from one crossing to the next)."""
    p = a
    while p + gap <= b:
        j = _first_candidate(x, p, p + gap, hi, lo)
        if j >= p + gap:
            return p + gap
        p = j + 1
    return -1


@njit(cache=True, nogil=True, fastmath={"reassoc"})
def _sums(x, j0, j1, zero, scale):
    """Sums of ``d^2`` and ``|d|``, ``d = (x - zero) scale``, over ``x[j0:j1]``, in vector lanes.
    With an integer ``zero`` and ``scale = 1`` (:func:`exact_sum_domain`) every partial sum is
    an integer below 2**53: exact in any order. Otherwise ("reassoc" only) the order of the
    additions changes the rounding (~1e-16 relative per sample; no other fast-math rewrite).
    (Loops here index a slice from 0: numba then drops its negative-index test, which would
    keep LLVM from vectorising them.)"""
    y = x[j0:j1]
    q2 = 0.0
    q1 = 0.0
    for k in range(y.size):
        w = (np.float64(y[k]) - zero) * scale
        q2 += w * w
        q1 += abs(w)
    return q2, q1


@njit(cache=True, nogil=True)
def _rises(y, n, hi, yprev):
    """Positive crossings (``y >= hi`` after ``y < hi``, raw) in ``y[:n]``, ``yprev`` before."""
    c = 1 if (y[0] >= hi) & (yprev < hi) else 0
    for k in range(1, n):
        c += 1 if (y[k] >= hi) & (y[k - 1] < hi) else 0
    return c


@njit(cache=True, nogil=True, fastmath={"reassoc"})
def _head(y, n, zero, scale, hi, yprev):
    """In one pass over ``y[:n]`` (``n >= 1``): the sums of :func:`_sums`, the positive
    crossings of :func:`_rises` and the extremes of :func:`_raw_extremes` (a loop that
    vectorises: integer reductions and, "reassoc", float sums)."""
    q2 = 0.0
    q1 = 0.0
    c = 1 if (y[0] >= hi) & (yprev < hi) else 0
    mx = y[0]
    mn = y[0]
    w = (np.float64(y[0]) - zero) * scale
    q2 += w * w
    q1 += abs(w)
    for k in range(1, n):
        v = y[k]
        w = (np.float64(v) - zero) * scale
        q2 += w * w
        q1 += abs(w)
        c += 1 if (v >= hi) & (y[k - 1] < hi) else 0
        mx = v if v > mx else mx
        mn = v if v < mn else mn
    return q2, q1, c, mx, mn


@njit(cache=True, nogil=True)
def _hit_block(x, j0, n, zero, scale, hi, lo, xprev, track_peak, peak_d):
    """The in-hit features over ``x[j0:j0+n]`` (view indices, ``n >= 1``) for a block in which
    the hit cannot end and the peak cannot freeze (the caller sizes it so): the offset of the
    last crossing (``x >= hi or x <= lo``, raw: :func:`raw_bounds`; -1: none), the positive
    crossings (``x >= hi`` after ``x < hi``), the sums of ``d^2`` and ``|d|`` (``d = (x - zero)
    scale``) up to and including that crossing and after it, and with ``track_peak`` the
    block's first maximum of ``|d|`` above ``peak_d`` (offset, value, positive crossings up to
    it; offset -1: none). ``|d|`` is monotone in ``|x - zero|`` on either side of the zero
    level, so the block's largest ``|d|`` is that of its largest or its smallest sample; one
    above the peak is above the threshold (it lies in the head). The values are those of the
    sample-by-sample rule; only the sums' order of addition differs (none, for exact sums).
    (Loops index a slice from 0: numba then drops its negative-index test, which would keep
    LLVM from vectorising them.)"""
    y = x[j0 : j0 + n]
    last = _last_in(y, hi, lo)
    q2t, q1t = _sums(y, last + 1, n, zero, scale)
    ip = -1
    cp = 0
    m = 0.0
    if last < 0:
        return last, 0, 0.0, q2t, 0.0, q1t, ip, m, cp
    # every positive crossing is a crossing: all lie in the head
    q2h, q1h, cross, mx, mn = _head(y, last + 1, zero, scale, hi, xprev)
    if track_peak:
        m = max(abs(_volts_of(mx, zero, scale)), abs(_volts_of(mn, zero, scale)))
        if m > peak_d:
            ip = 0
            while abs(_volts_of(y[ip], zero, scale)) != m:
                ip += 1
            cp = _rises(y, ip + 1, hi, xprev)
    return last, cross, q2h, q2t, q1h, q1t, ip, m, cp


@njit(cache=True, nogil=True)
def _emit(out, n_out, st, timeout, e2, e1):
    out[n_out, O_FIRST] = st[S_FIRST]
    out[n_out, O_LAST] = st[S_LAST]
    out[n_out, O_PEAK] = st[S_PEAK_I]
    out[n_out, O_AMP] = st[S_PEAK_V]
    out[n_out, O_COUNTS] = st[S_COUNTS_LAST]
    out[n_out, O_COUNTS_PEAK] = st[S_COUNTS_PEAK]
    out[n_out, O_ESUM] = st[S_ESUM_LAST] * e2
    out[n_out, O_SSUM] = st[S_SSUM_LAST] * e1
    out[n_out, O_RMS] = st[S_RMS]
    out[n_out, O_AIC] = -1.0  # the picks: filled in by the caller (pick_windows)
    out[n_out, O_HINK] = -1.0
    out[n_out, O_ER] = -1.0
    out[n_out, O_THR] = st[S_THR]
    out[n_out, O_TIMEOUT] = 1.0 if timeout else 0.0
    st[S_IN_HIT] = 0.0
    st[S_PREV_END] = st[S_LAST]


# The scan's parameters (a float64 array; sample counts are exact below 2**53).
P_ZERO = 0
P_SCALE = 1
P_THR = 2  # fixed threshold (V), the floor of a floating one
P_FLOAT_FACTOR = 3  # 0: fixed threshold
P_FLOAT_ALPHA = 4
P_HDT = 5  # samples
P_PDT = 6  # samples, -1: no PDT
P_HLT = 7
P_MAX_DUR = 8
P_RMS_WIN = 9
P_SUM_ZERO = 10  # the sums' units: d = (x - sum_zero) sum_scale
P_SUM_SCALE = 11
P_E2 = 12  # d^2 to V^2
P_E1 = 13  # |d| to V
N_PAR = 14


@njit(cache=True, nogil=True, error_model="numpy")
def scan(x, vs, s, e, st, out, par, bounds, final):
    """Advance the hit state machine over global samples ``[s, e)`` of the view ``x`` (which
    starts at global index ``vs``).

    ``par``: the parameters (``P_*``); ``bounds``: the fixed threshold in raw sample units,
    exactly (:func:`raw_bounds`), so that crossings are tested on the raw samples. The sums are
    taken of ``d = (x - sum_zero) sum_scale``: exact integers for integer samples
    (:func:`exact_sum_domain`; multiplied by the scale once, at the end), volts otherwise.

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
    threshold (the table records the one at the hit's start), sample by sample.
    """
    zero = par[P_ZERO]
    scale = par[P_SCALE]
    thr_fixed = par[P_THR]
    float_factor = par[P_FLOAT_FACTOR]
    float_alpha = par[P_FLOAT_ALPHA]
    hdt = np.int64(par[P_HDT])
    pdt = np.int64(par[P_PDT])
    hlt = np.int64(par[P_HLT])
    max_dur = np.int64(par[P_MAX_DUR])
    rms_win = np.int64(par[P_RMS_WIN])
    sz = par[P_SUM_ZERO]
    ss = par[P_SUM_SCALE]
    e2 = par[P_E2]
    e1 = par[P_E1]
    hi = bounds[0]
    lo_b = bounds[1]
    cap = out.shape[0]
    n_out = 0
    in_hit = st[S_IN_HIT] != 0.0
    xprev = st[S_XPREV]
    ms = st[S_MS]
    lock = np.int64(st[S_LOCK])
    floating = float_factor > 0.0
    g = s
    while g < e:
        if n_out >= cap:
            break
        if not in_hit:
            thr = thr_fixed
            found = False
            if floating:
                while g < e:
                    v = volts(x, g - vs, zero, scale)
                    thr = max(thr_fixed, float_factor * np.sqrt(ms))
                    if abs(v) < thr:
                        ms += float_alpha * (v * v - ms)
                    elif g >= lock:
                        found = True
                        break
                    xprev = x[g - vs]
                    g += 1
            else:
                if g < lock:
                    g = min(lock, e)
                if g < e:
                    g = vs + _first_candidate(x, g - vs, e - vs, hi, lo_b)
                    found = g < e
                if g - 1 >= vs:
                    xprev = x[g - 1 - vs]
            if not found:
                break
            # Start of a hit at g.
            xg = x[g - vs]
            v = volts(x, g - vs, zero, scale)
            d = (np.float64(xg) - sz) * ss
            in_hit = True
            st[S_FIRST] = g
            st[S_LAST] = g
            st[S_PEAK_I] = g
            st[S_PEAK_V] = abs(v)
            st[S_PEAK_D] = abs(d)
            st[S_FROZEN] = 0.0
            c = 1.0 if (v >= thr and _volts_of(xprev, zero, scale) < thr) else 0.0
            st[S_COUNTS] = c
            st[S_COUNTS_LAST] = c
            st[S_COUNTS_PEAK] = c
            st[S_ESUM] = d * d
            st[S_ESUM_LAST] = d * d
            st[S_SSUM] = abs(d)
            st[S_SSUM_LAST] = abs(d)
            st[S_THR] = thr
            # Noise RMS of the rms_win samples before the hit (not reaching into the last one).
            lo = max(g - rms_win, np.int64(st[S_PREV_END]) + 1, vs)
            if g > lo:
                q, _ = _sums(x, lo - vs, g - vs, sz, ss)
                st[S_RMS] = np.sqrt(q * e2 / (g - lo))
            else:
                st[S_RMS] = np.nan
            xprev = xg
            g += 1
            continue
        # Inside a hit: the accumulators live in locals, written back when the loop leaves.
        first = np.int64(st[S_FIRST])
        last = np.int64(st[S_LAST])
        thr = st[S_THR]
        peak_i = np.int64(st[S_PEAK_I])
        peak_v = st[S_PEAK_V]
        peak_d = st[S_PEAK_D]
        frozen = st[S_FROZEN] != 0.0
        counts = st[S_COUNTS]
        counts_last = st[S_COUNTS_LAST]
        counts_peak = st[S_COUNTS_PEAK]
        esum = st[S_ESUM]
        esum_last = st[S_ESUM_LAST]
        ssum = st[S_SSUM]
        ssum_last = st[S_SSUM_LAST]
        stop = min(e, first + max_dur)
        if floating:
            while g < stop:
                if g - last > hdt:
                    break
                xg = x[g - vs]
                v = volts(x, g - vs, zero, scale)
                d = (np.float64(xg) - sz) * ss
                a = abs(v)
                thr = max(thr_fixed, float_factor * np.sqrt(ms))
                if a < thr:
                    ms += float_alpha * (v * v - ms)
                esum += d * d
                ssum += abs(d)
                counts += 1.0 if (v >= thr) & (_volts_of(xprev, zero, scale) < thr) else 0.0
                frozen = frozen | ((pdt >= 0) & (g - peak_i > pdt))
                above = a >= thr
                last = g if above else last
                esum_last = esum if above else esum_last
                ssum_last = ssum if above else ssum_last
                counts_last = counts if above else counts_last
                new_peak = above & (not frozen) & (a > peak_v)
                peak_v = a if new_peak else peak_v
                peak_d = abs(d) if new_peak else peak_d
                peak_i = g if new_peak else peak_i
                counts_peak = counts if new_peak else counts_peak
                xprev = xg
                g += 1
        while not floating and g < stop:
            if g - last > hdt:
                break
            if not frozen and pdt >= 0 and g - peak_i > pdt:
                frozen = True  # PDT passed without a higher peak
            if g - last > _NEAR:
                # A quiet stretch (the tail): jump to the next crossing before the HDT runs
                # out; the samples on the way are below the threshold and only add to the sums
                # (no crossing, no peak). Inside the burst, blocks are faster.
                lim = min(last + hdt + 1, stop)
                j = vs + _first_candidate(x, g - vs, lim - vs, hi, lo_b)
                if j > g:
                    if j < last + hdt + 1 and j < first + max_dur:
                        # a crossing follows within the HDT (or the chunk ends first): the
                        # stretch is part of the hit. Otherwise the hit ends at `last` and its
                        # sums beyond it are never used: not summed.
                        q2, q1 = _sums(x, g - vs, j - vs, sz, ss)
                        esum += q2
                        ssum += q1
                    xprev = x[j - 1 - vs]
                    g = j
                    continue  # the end, the PDT and the maximum duration, tested at g
            # A block in which the hit cannot end (HDT, maximum duration) and the peak cannot
            # freeze (PDT).
            nb = min(_HIT_BLOCK, stop - g, last + hdt + 1 - g)
            if not frozen and pdt >= 0:
                nb = min(nb, peak_i + pdt + 1 - g)
            lb, cb, q2a, q2b, q1a, q1b, ip, md, cp = _hit_block(
                x, g - vs, nb, sz, ss, hi, lo_b, xprev, not frozen, peak_d
            )
            if ip >= 0:
                peak_d = md
                peak_i = g + ip
                peak_v = abs(volts(x, g + ip - vs, zero, scale))
                counts_peak = counts + cp
            counts += cb
            if lb >= 0:
                last = g + lb
                esum_last = esum + q2a
                ssum_last = ssum + q1a
                counts_last = counts
            esum = (esum + q2a) + q2b
            ssum = (ssum + q1a) + q1b
            xprev = x[g + nb - 1 - vs]
            g += nb
        st[S_LAST] = last
        st[S_PEAK_I] = peak_i
        st[S_PEAK_V] = peak_v
        st[S_PEAK_D] = peak_d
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
                _emit(out, n_out, st, False, e2, e1)
                lock = g + hlt
            else:  # maximum duration reached: cut, the next sample may start a new hit
                _emit(out, n_out, st, True, e2, e1)
                lock = g
            n_out += 1
            in_hit = False
    if final and g >= e and in_hit and n_out < cap:
        _emit(out, n_out, st, False, e2, e1)
        n_out += 1
        in_hit = False
    st[S_IN_HIT] = 1.0 if in_hit else 0.0
    st[S_XPREV] = xprev
    st[S_MS] = ms
    st[S_LOCK] = lock
    return n_out, g
