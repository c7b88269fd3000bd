"""aetools.hits: timing rules, features against vallenae and against the generator's truth."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aetools.errors import ParameterError, ThresholdError
from aetools.hits import HIT_COLUMNS, db_to_volts, detect_hits, synthetic_ae, volts_to_db

vfeat = pytest.importorskip("vallenae.features")
vpick = pytest.importorskip("vallenae.timepicker")

FS = 2e6


@pytest.fixture(scope="module")
def noisy():
    return synthetic_ae(0.06, seed=3, noise_rms=2e-5, rate=400.0)


def test_schema_columns(noisy):
    hits = detect_hits(noisy.values, fs=FS, threshold_db=40.0)
    assert tuple(hits.columns[: len(HIT_COLUMNS)]) == HIT_COLUMNS
    assert len(hits) > 5


def test_clean_bursts_match_the_truth():
    """Noise-free, isolated bursts: every feature equals its definition on the burst alone."""
    s = synthetic_ae(0.05, seed=1, noise_rms=0.0)
    thr = 5e-4
    hits = detect_hits(s.values, fs=FS, threshold=thr, check_noise=False)
    truth = s.features(thr)
    assert len(hits) == len(truth) > 5
    for col in ("i_first", "i_last", "i_peak", "counts", "counts_to_peak"):
        np.testing.assert_array_equal(hits[col].to_numpy(), truth[col].to_numpy(), err_msg=col)
    for col in ("amplitude", "energy", "signal_strength"):
        np.testing.assert_allclose(hits[col], truth[col], rtol=1e-12, err_msg=col)
    # The arrival lies within the first carrier period after the true onset (every burst has
    # A >= 2 x threshold; the rise envelope delays the crossing of the smallest ones).
    onset = s.bursts["onset"].to_numpy()[truth["burst"].to_numpy()]
    lag = hits["time"].to_numpy() - onset
    assert np.all(lag >= 0) and np.all(lag < 1 / 150e3)
    # Almost all of the burst's energy lies between the first and last crossing.
    total = s.bursts["energy"].to_numpy()[truth["burst"].to_numpy()]
    assert np.all(hits["energy"].to_numpy() <= total) and np.median(hits["energy"] / total) > 0.9


@pytest.mark.parametrize("timing", ["hdt", "ddt"])
def test_features_match_vallenae(noisy, timing):
    """Each feature and picker equals vallenae's function on the same samples."""
    x = noisy.values
    kw = dict(pdt=600e-6) if timing == "hdt" else {}  # PDT = HDT: the peak is never frozen
    hits = detect_hits(x, fs=FS, threshold_db=42.0, timing=timing, **kw)
    thr = db_to_volts(42.0)
    pre, post, er, w = 200, 200, 50, 200  # the defaults at 2 MHz, in samples
    assert len(hits) > 5
    for h in hits.itertuples():
        a, b, p = h.i_first, h.i_last, h.i_peak
        hit = x[a : b + 1]
        assert vfeat.peak_amplitude(hit) == h.amplitude
        assert vfeat.peak_amplitude_index(hit) == p - a
        assert vfeat.first_threshold_crossing(hit, thr) == 0
        assert vfeat.duration(hit, thr, FS) == pytest.approx(h.duration, rel=1e-12)
        assert vfeat.rise_time(hit, thr, FS) == pytest.approx(h.rise_time, rel=1e-12)
        assert vfeat.energy(hit, FS) == pytest.approx(h.energy, rel=1e-10)
        assert vfeat.signal_strength(hit, FS) == pytest.approx(h.signal_strength, rel=1e-10)
        # Counts include a positive crossing at the first sample: give vallenae the sample before.
        assert vfeat.counts(x[a - 1 : b + 1], thr) == h.counts
        assert vfeat.counts(x[a - 1 : p + 1], thr) == h.counts_to_peak
        lo = max(a - w, 0 if h.trai == 1 else hits.i_last.iat[h.trai - 2] + 1)
        assert vfeat.rms(x[lo:a]) == pytest.approx(h.rms, rel=1e-10)
        assert vfeat.amplitude_to_db(h.amplitude) == pytest.approx(h.amplitude_db, abs=1e-9)
        win = x[a - pre : a + post]
        i0 = a - pre
        assert (i0 + vpick.aic(win)[1]) / FS == pytest.approx(h.time_aic, abs=1e-12)
        assert (i0 + vpick.hinkley(win, alpha=5)[1]) / FS == pytest.approx(
            h.time_hinkley, abs=1e-12
        )
        assert (i0 + vpick.energy_ratio(win, win_len=er)[1]) / FS == pytest.approx(
            h.time_er, abs=1e-12
        )
        # The pickers find the onset far better than the threshold does (noise 2e-5 V).
    onset_err = {
        c: np.median(np.abs(hits[c].to_numpy() - noisy.bursts["onset"].to_numpy()[: len(hits)]))
        for c in ("time", "time_aic")
    }
    assert onset_err["time_aic"] < onset_err["time"]


def test_chunk_borders_found_once(noisy):
    whole = detect_hits(noisy.values, fs=FS, threshold_db=40.0)
    for chunk in (777, 4096, 50_000):
        part = detect_hits(noisy.values, fs=FS, threshold_db=40.0, chunk=chunk)
        pd.testing.assert_frame_equal(whole, part, check_exact=False, rtol=1e-12)


def test_parallel_picks_equal_the_serial_kernel(noisy):
    """The pickers run after each chunk on numba's threads (pick_windows); their picks equal
    the serial picker's on each hit's window, with one thread or several."""
    import numba

    from aetools.hits import _pickers as K

    h = detect_hits(noisy.values, fs=FS, threshold_db=40.0)
    n_threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        h1 = detect_hits(noisy.values, fs=FS, threshold_db=40.0)
    finally:
        numba.set_num_threads(n_threads)
    pd.testing.assert_frame_equal(h, h1)
    # the picks of the serial picker on each hit's window of the whole recording
    x = np.asarray(noisy.values, dtype=np.float64)
    pre, post, er = 200, 200, 50  # the defaults at 2 MHz: 100 us, 100 us, 25 us
    first = np.rint(h["time"].to_numpy() * FS).astype(np.int64)
    lo = np.maximum(first - pre, 0)
    hi = np.minimum(first + post, x.size)
    cs, cq, w = np.empty(pre + post + 1), np.empty(pre + post + 1), np.zeros((5, pre + post + 2))
    f32 = np.empty((2, pre + post + 1), np.float32)
    kf = np.arange(pre + post + 2, dtype=np.float64)
    inv = np.zeros(pre + post + 2)
    inv[1:] = 1.0 / kf[1:]
    serial = np.array(
        [
            K._pick(x, a, b, 0.0, 1.0, er, 5.0, cs, cq, inv, kf, w, f32)
            for a, b in zip(lo, hi, strict=True)
        ]
    )
    for j, col in enumerate(("time_aic", "time_hinkley", "time_er")):
        want = np.where(serial[:, j] >= 0, (lo + serial[:, j]) / FS, np.nan)
        np.testing.assert_allclose(h[col].to_numpy(), want, rtol=0, atol=1e-3 / FS)
    assert len(h) >= 10


@pytest.mark.parametrize("pdt", [None, 100e-6, 600e-6])
def test_block_loop_equals_sample_loop(noisy, pdt):
    """The kernel's in-hit blocks (fixed threshold) against its sample-by-sample loop (taken
    whenever the threshold floats; a negligible floating factor leaves it at the fixed one),
    with a PDT that freezes the peak inside the bursts, after them and (DDT) never."""
    kw = dict(timing="ddt") if pdt is None else dict(pdt=pdt)
    thr = db_to_volts(40.0)
    fixed = detect_hits(noisy.values, fs=FS, threshold=thr, **kw)
    serial = detect_hits(noisy.values, fs=FS, threshold=thr, floating=1e-6, **kw)
    assert len(fixed) > 5 and (serial["threshold"] == thr).all()
    pd.testing.assert_frame_equal(fixed, serial, check_exact=False, rtol=1e-12)


def _waveform(samples):
    x = np.zeros(48)
    for i, v in samples.items():
        x[i] = v
    return x


# The worked example of docs/hits.md: fs = 1 MHz (1 sample = 1 us), threshold 1 V.
EXAMPLE = {3: 2.0, 4: -3.0, 6: 1.5, 9: 5.0, 10: -1.2, 20: 1.1, 24: 4.0, 36: 2.0}


def _rows(h):
    return h[["i_first", "i_last", "i_peak"]].values.tolist()


def test_worked_example_hdt():
    x = _waveform(EXAMPLE)
    # 8 pulses in 48 samples are no recording (|mean| = 0.21 RMS): check_kind=False
    kw = dict(
        fs=1e6, threshold=1.0, check_noise=False, check_kind=False, pretrigger=0, rms_window=0
    )
    h = detect_hits(x, pdt=2e-6, hdt=4e-6, hlt=5e-6, **kw)
    # Hit 1: 3..10 (gaps 1, 2, 3, 1 <= HDT 4); the peak 3.0 at 4 is frozen at 7 (PDT 2 passed
    # without a higher one), so the 5.0 at 9 does not replace it. Its end is declared at 15
    # (5 > HDT after 10) and the lockout covers 15..19. Hit 2 starts at 20; its peak is frozen
    # at 23, before the 4.0 at 24. It ends at 29, locked out to 33; 36 is hit 3.
    assert _rows(h) == [[3, 10, 4], [20, 24, 20], [36, 36, 36]]
    assert h["amplitude"].tolist() == [3.0, 1.1, 2.0]
    assert h["counts"].tolist() == [3, 2, 1]
    assert h["counts_to_peak"].tolist() == [1, 1, 1]
    assert h["duration"].tolist() == pytest.approx([7e-6, 4e-6, 0.0])
    assert h["rise_time"].tolist() == pytest.approx([1e-6, 0.0, 0.0])
    # A longer lockout (15..24) swallows the 1.1 at 20 and the 4.0 at 24.
    h = detect_hits(x, pdt=2e-6, hdt=4e-6, hlt=10e-6, **kw)
    assert h["i_first"].tolist() == [3, 36]
    # Vallen's rule (DDT 4, no PDT, no rearm time): the peak is the hit's maximum.
    h = detect_hits(x, timing="ddt", ddt=4e-6, **kw)
    assert _rows(h) == [[3, 10, 9], [20, 24, 24], [36, 36, 36]]
    # Maximum duration 6 us: hit 1 is cut at 9 (3..6), the next starts at 9 with no lockout.
    h = detect_hits(x, pdt=2e-6, hdt=4e-6, hlt=5e-6, max_duration=6e-6, **kw)
    assert _rows(h)[:2] == [[3, 6, 4], [9, 10, 9]]
    assert h["timeout"].tolist()[:2] == [True, False]


def test_threshold_db_and_gain():
    x = synthetic_ae(0.02, seed=2).values
    h0 = detect_hits(x, fs=FS, threshold=db_to_volts(45.0))
    h1 = detect_hits(x * 10 ** (34 / 20), fs=FS, threshold_db=45.0, preamp_gain_db=34.0)
    assert len(h0) == len(h1) > 0
    np.testing.assert_allclose(h0["amplitude_db"], h1["amplitude_db"], atol=1e-9)
    np.testing.assert_allclose(h0["energy_aj"], h1["energy_aj"], rtol=1e-9)
    assert volts_to_db(1e-6) == 0.0 and db_to_volts(60.0) == pytest.approx(1e-3)


def test_floating_threshold_follows_the_noise():
    # Sparse bursts: the running RMS outside hits also sees their sub-threshold parts.
    s = synthetic_ae(0.3, seed=4, noise_rms=2e-5, rate=100.0, min_gap=0.0)
    x = s.values.copy()
    x[x.size // 2 :] += np.random.default_rng(0).standard_normal(x.size - x.size // 2) * 6e-5
    h = detect_hits(x, fs=FS, floating=6.0)
    late = h[h["time"] > 0.18]  # 3 time constants (10 ms) after the step at 0.15 s
    early = h[h["time"] < 0.15]
    # The threshold rose with the noise RMS: ~6 x 2e-5 early, ~6 x 6.3e-5 late.
    assert len(early) >= 3 and len(late) >= 3
    assert np.median(early["threshold"]) == pytest.approx(6 * 2e-5, rel=0.15)
    assert np.median(late["threshold"]) == pytest.approx(6 * np.hypot(2e-5, 6e-5), rel=0.15)
    assert not h["timeout"].any()
    # A fixed threshold at the early level drowns in the late noise: the noise crosses it
    # within every HDT, so the late part becomes hits cut at the maximum duration (100 ms).
    fixed = detect_hits(x, fs=FS, threshold=6 * 2e-5)
    assert fixed["timeout"].any()
    assert fixed.loc[fixed["time"] > 0.15, "duration"].sum() > 0.1


def test_no_hits_is_an_answer():
    x = np.random.default_rng(0).standard_normal(100_000) * 1e-5
    h = detect_hits(x, fs=FS, threshold_db=60.0)
    assert len(h) == 0
    assert h.attrs["message"].startswith("no hits above 60.0 dB_AE (noise RMS ")
    assert h.attrs["noise_rms"] == pytest.approx(1e-5, rel=0.03)


def test_noise_estimate_ignores_the_bursts():
    """The first bundled sample's parameters (80 ms at 2 MHz, 1000/s): burst tails fill ~1/4
    of the time; the block-quartile estimate stays within 3 % of the generator's noise RMS (a
    MAD was ~12 % high). The current sample: tests/test_waveform.py."""
    from aetools.hits import estimate_noise_rms

    for seed in (13, 14):
        s = synthetic_ae(0.08, rate=1000.0, min_gap=2e-3, noise_rms=2e-5, seed=seed)
        assert estimate_noise_rms(s.values) == pytest.approx(2e-5, rel=0.03)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(pdt=1e-3, hdt=5e-4), "PDT"),
        (dict(hlt=-1e-6), "HLT"),
        (dict(threshold=1e-3, threshold_db=60.0), "not both"),
        (dict(timing="ddt", hdt=1e-4), "belong"),
    ],
)
def test_bad_parameters(kw, match):
    kw.setdefault("threshold_db", 60.0) if "threshold" not in kw else None
    with pytest.raises(ParameterError, match=match):
        detect_hits(np.zeros(100) + np.arange(100) % 2, fs=FS, **kw)


def test_threshold_below_noise_floor():
    x = np.random.default_rng(0).standard_normal(100_000) * 1e-4
    with pytest.raises(ThresholdError, match="below the noise floor"):
        detect_hits(x, fs=FS, threshold=2e-4)


@pytest.mark.parametrize("dtype", [np.int16, np.uint8, np.float32])
def test_raw_unit_scan_is_the_exact_test(dtype):
    """The idle scan compares raw samples (widened bound, confirmed in volts): the hits are
    those of |(x - zero) * scale| >= threshold evaluated in float64, also at the boundary."""
    from aetools.signal import Signal

    rng = np.random.default_rng(1)
    zero = 128.0 if dtype is np.uint8 else 0.0
    raw = rng.integers(-30, 31, 200_000) + zero
    x = raw.astype(dtype)
    scale = 1e-5
    for thr in (18 * scale, 18.5 * scale, 29 * scale):
        sig = Signal(x, dt=1 / FS, source={"time_unit": "s", "zero_level": zero})
        h = detect_hits(
            sig, threshold=thr, scale=scale, check_noise=False, hdt=1 / FS, pdt=0.0, hlt=0.0
        )
        above = np.flatnonzero(np.abs((x.astype(np.float64) - zero) * scale) >= thr)
        # HDT = 1 sample, HLT = 0: each run of consecutive above-threshold samples is a hit.
        starts = above[np.concatenate([[True], np.diff(above) > 1])]
        np.testing.assert_array_equal(h["i_first"].to_numpy(), starts)


def test_series_log_against_numpy():
    """The AIC's vectorisable log (aetools/hits/_kernel.py) against np.log, tiny to huge."""
    from aetools.hits._pickers import _log_inplace

    x = np.concatenate(
        [np.logspace(-38, 30, 20001), np.random.default_rng(0).uniform(0.5, 2.0, 20000)]
    )
    y = x.copy()
    _log_inplace(y, y.size)
    ref = np.log(x)
    assert np.max(np.abs(y - ref) / np.maximum(np.abs(ref), 1.0)) < 1e-15


def test_screening_log_within_its_bound():
    """The float32 logarithm that screens the AIC (aetools/hits/_kernel.py) keeps the error
    bound the exact pick relies on, over doubles from float32's tiny to the screen's largest
    (1e37) rounded to float32, and at the mantissa's switch points (sqrt 2 and powers of 2)."""
    from aetools.hits._pickers import _SCREEN_MAX, LN_SCREEN_ERROR, _ln_screen_inplace

    rng = np.random.default_rng(1)
    v = np.exp(rng.uniform(np.log(1.1754943508222875e-38), np.log(_SCREEN_MAX), 1_000_000))
    e = 2.0 ** np.arange(-126, 122)
    v = np.concatenate([v, e, np.sqrt(2.0) * e, np.nextafter(np.sqrt(2.0), 0.0) * e])
    v = v[(v >= 1.1754943508222875e-38) & (v <= _SCREEN_MAX)]
    out = v.astype(np.float32)
    _ln_screen_inplace(out, out.size)
    err = np.max(np.abs(out - np.log(v)))
    assert err < 0.75 * LN_SCREEN_ERROR, err  # the bound is 3e-5


def _aic_pick_exact(la: np.ndarray, ra: np.ndarray, n: int) -> int:
    from aetools.hits._pickers import _log_inplace

    lla, lra = la[: n - 1].copy(), ra[: n - 1].copy()
    _log_inplace(lla, n - 1)
    _log_inplace(lra, n - 1)
    k = np.arange(n - 1)
    return int(np.argmin((k + 1.0) * lla + (n - k - 2.0) * lra))


@pytest.mark.parametrize("case", ["noise", "onset", "flat", "ties", "short"])
def test_aic_screening_gives_the_exact_pick(case):
    """The AIC pick screened by approximate logarithms equals the arg-min of the criterion with
    every exact logarithm (first index on ties), also where many values are within the bound:
    a flat criterion (all variances floored) and a criterion with exact ties."""
    from aetools.hits._pickers import _aic_arg_min

    rng = np.random.default_rng(["noise", "onset", "flat", "ties", "short"].index(case))
    for _ in range(200):
        n = 4 if case == "short" else int(rng.integers(20, 400))
        if case == "flat":
            la = np.full(n, 1.1754943508222875e-38)
            ra = la.copy()
        elif case == "ties":
            la = np.exp(rng.integers(-3, 3, n).astype(float))
            ra = la[::-1].copy()
        else:
            w = rng.normal(0.0, 1e-5, n)
            if case == "onset":
                i0 = int(rng.integers(1, n - 1))
                w[i0:] += 1e-3 * np.sin(0.5 * np.arange(n - i0)) * rng.uniform(0.01, 1)
            cs, cq = np.cumsum(w), np.cumsum(w * w)
            k = np.arange(n - 1)
            la = np.maximum(cq[:-1] / (k + 1) - (cs[:-1] / (k + 1)) ** 2, 1.17549435e-38)
            ra = (cq[-1] - cq[:-1]) / (n - k - 1) - ((cs[-1] - cs[:-1]) / (n - k - 1)) ** 2
            ra = np.maximum(ra, 1.17549435e-38)
            la, ra = np.append(la, 0.0), np.append(ra, 0.0)
        wl, wr = np.empty(n), np.empty(n)
        kf = np.arange(n + 1, dtype=np.float64)
        want = _aic_pick_exact(la, ra, n)
        for screen in (True, False):  # the float32 screen; every k exactly (huge variances)
            f32 = np.stack([la, ra]).astype(np.float32)
            assert _aic_arg_min(la, ra, n, wl, wr, kf, f32, screen) == want


def test_reflections_and_overlaps_of_the_generator():
    """Reflections are part of each burst's truth; overlapping bursts merge into fewer hits."""
    s = synthetic_ae(0.03, seed=6, noise_rms=0.0, reflection_gain=0.5, reflection_delay=40e-6)
    thr = 5e-4
    hits = detect_hits(s.values, fs=FS, threshold=thr, check_noise=False)
    truth = s.features(thr)
    np.testing.assert_array_equal(hits["i_last"], truth["i_last"])
    np.testing.assert_allclose(hits["energy"], truth["energy"], rtol=1e-12)
    plain = synthetic_ae(0.03, seed=6, noise_rms=0.0)
    assert np.all(s.bursts["energy"] > plain.bursts["energy"][: len(s.bursts)].to_numpy() * 1.1)
    dense = synthetic_ae(0.05, seed=7, rate=2000.0, overlap=True)
    onsets = dense.bursts["onset"].to_numpy()
    assert np.any(np.diff(onsets) < dense.bursts["support"].to_numpy()[:-1])
    hits = detect_hits(dense.values, fs=FS, threshold_db=45.0, check_noise=False)
    assert 0 < len(hits) < len(dense.bursts)


def test_concurrent_calls_from_threads(noisy):
    """detect_hits from several Python threads at once (its pickers run on numba's parallel
    layer, serialised by a lock): every call gives the serial table."""
    from concurrent.futures import ThreadPoolExecutor

    ref = detect_hits(noisy.values, fs=FS, threshold_db=40.0)
    with ThreadPoolExecutor(4) as ex:
        outs = list(ex.map(lambda _: detect_hits(noisy.values, fs=FS, threshold_db=40.0), range(6)))
    for o in outs:
        pd.testing.assert_frame_equal(o, ref)
