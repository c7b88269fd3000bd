"""Tests of aetools.events.extract_events: worked examples, a brute-force reference, properties."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aetools.errors import NonFiniteError, ParameterError
from aetools.events import EVENT_COLUMNS, extract_events
from aetools.signal import Signal


def brute_force_events(x, include_partial=False):
    """Independent pure-Python reference for min_drop = 0.

    Collapse runs of equal values, then a run is a maximum if both neighbour runs are lower and
    a minimum if both are higher. Each maximum pairs with the next minimum; the event runs from
    the last sample of the maximum's run to the first sample of the minimum's run. A first run
    higher than the second is a partial maximum, a last run lower than the one before it a
    partial minimum.
    """
    runs = []  # [value, first index, last index]
    for i, v in enumerate(x):
        if runs and runs[-1][0] == v:
            runs[-1][2] = i
        else:
            runs.append([v, i, i])
    kinds = []
    for j, (v, _, _) in enumerate(runs):
        lo = runs[j - 1][0] if j > 0 else None
        hi = runs[j + 1][0] if j + 1 < len(runs) else None
        if lo is not None and hi is not None:
            kinds.append("max" if lo < v > hi else "min" if lo > v < hi else "")
        elif lo is None and hi is not None:
            kinds.append("pmax" if v > hi else "")
        elif hi is None and lo is not None:
            kinds.append("pmin" if v < lo else "")
        else:
            kinds.append("")
    events = []
    for j, kind in enumerate(kinds):
        if kind not in ("max", "pmax"):
            continue
        for m in range(j + 1, len(kinds)):
            if kinds[m] in ("min", "pmin"):
                partial = kind == "pmax" or kinds[m] == "pmin"
                if include_partial or not partial:
                    events.append((runs[j][2], runs[m][1]))
                break
    return events


small_int_arrays = st.lists(st.integers(-20, 20), min_size=0, max_size=40).map(
    lambda v: np.array(v, dtype=np.float64)
)


def _pairs(df):
    return list(zip(df["i_max"].tolist(), df["i_min"].tolist(), strict=True))


# --- worked examples (also in the module docstring and docs/events.md) -----------------------


def test_docstring_example():
    r = [0, 4, 4, 1, 2, 0, 0, 3]
    df0 = extract_events(r)
    assert _pairs(df0) == [(2, 3), (4, 5)]
    assert df0["size"].tolist() == [3.0, 2.0]
    df2 = extract_events(r, min_drop=2)
    assert _pairs(df2) == [(2, 5)]
    assert df2["size"].tolist() == [4.0]
    assert df2["n_samples"].tolist() == [3]
    assert len(extract_events(r, min_drop=5)) == 0


def test_columns_and_dtypes():
    df = extract_events(np.array([0, 3, 1, 2, 0, 1.0]), dt=0.5, t0=10.0)
    assert tuple(df.columns) == EVENT_COLUMNS
    assert df["i_max"].dtype == np.int64 and df["i_min"].dtype == np.int64
    assert df["n_samples"].dtype == np.int64
    for c in ("t_max", "t_min", "size", "duration", "R_max", "R_min"):
        assert df[c].dtype == np.float64
    assert _pairs(df) == [(1, 2), (3, 4)]
    np.testing.assert_allclose(df["t_max"], [10.5, 11.5])
    np.testing.assert_allclose(df["t_min"], [11.0, 12.0])
    np.testing.assert_allclose(df["duration"], df["t_min"] - df["t_max"])
    np.testing.assert_allclose(df["size"], [2.0, 2.0])


def test_plateau_max_last_sample_min_first_sample():
    x = [0, 5, 5, 5, 2, 2, 2, 6]
    df = extract_events(x)
    assert _pairs(df) == [(3, 4)]


def test_plateau_inside_descent_does_not_split():
    x = [0, 9, 7, 7, 7, 3, 8]
    df = extract_events(x)
    assert _pairs(df) == [(1, 5)]
    assert df["n_samples"].tolist() == [4]


def test_partial_events():
    x = [5, 5, 3, 4, 1, 1]  # starts descending (after a plateau), ends descending
    assert len(extract_events(x)) == 0
    df = extract_events(x, include_partial=True)
    assert _pairs(df) == [(1, 2), (3, 4)]
    assert df.attrs["partial_first"] and df.attrs["partial_last"]
    # a single descent is both partial first and partial last
    one = extract_events([3, 2, 1], include_partial=True)
    assert _pairs(one) == [(0, 2)]
    assert len(extract_events([3, 2, 1])) == 0
    # starting with a rise and ending with a rise: nothing partial
    df = extract_events([0, 2, 1, 3])
    assert _pairs(df) == [(1, 2)] and not df.attrs["partial_first"]
    assert not df.attrs["partial_last"]


def test_hysteresis_merges_wiggle_and_drops_small_events():
    # a descent 10 -> 0 with a wiggle (rise of 2 at 6 -> 8) and a small bump of 1 afterwards
    x = [0, 10, 6, 8, 0, 1, 0, 12]
    assert _pairs(extract_events(x)) == [(1, 2), (3, 4), (5, 6)]
    assert _pairs(extract_events(x, min_drop=3)) == [(1, 4)]
    # threshold is inclusive: a rise of exactly min_drop ends the descent
    assert _pairs(extract_events(x, min_drop=2)) == [(1, 2), (3, 4)]


def test_empty_and_short():
    for x in ([], [1.0], [1.0, 1.0], [1.0, 2.0], [2.0, 1.0]):
        assert len(extract_events(x)) == 0
    assert _pairs(extract_events([2.0, 1.0], include_partial=True)) == [(0, 1)]
    assert len(extract_events(np.zeros(1000))) == 0


def test_signal_input_uses_dt_and_t0():
    sig = Signal(values=np.array([0, 2, 1, 3], dtype=np.int16), dt=0.25, t0=1.0)
    df = extract_events(sig)
    np.testing.assert_allclose(df["t_max"], [1.25])
    np.testing.assert_allclose(df["duration"], [0.25])
    assert extract_events(sig, dt=0.25).equals(df)
    with pytest.raises(ParameterError):
        extract_events(sig, dt=1.0)


# --- bad parameters ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_drop": -1.0},
        {"min_drop": float("nan")},
        {"dt": 0.0},
        {"dt": -1.0},
        {"dt": float("inf")},
        {"t0": float("nan")},
        {"min_drop": "abc"},
    ],
)
def test_bad_parameters(kwargs):
    with pytest.raises(ParameterError):
        extract_events([0.0, 1.0, 0.0, 1.0], **kwargs)


def test_bad_shapes_and_dtypes():
    with pytest.raises(ParameterError, match="1-D"):
        extract_events(np.zeros((3, 2)))
    with pytest.raises(ParameterError, match="1-D"):
        extract_events(np.float64(1.0))
    with pytest.raises(ParameterError, match="real"):
        extract_events(np.array([1 + 1j, 2]))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_rejected_with_index(bad):
    x = np.array([0.0, 1.0, 0.0, 2.0, bad, 1.0])
    for h in (0.0, 0.5):
        with pytest.raises(NonFiniteError) as err:
            extract_events(x, min_drop=h)
        assert err.value.row == 4


# --- dtypes, layouts and memory ---------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.float32, np.int16, np.uint8, np.int32, np.int64, ">i2"])
@pytest.mark.parametrize("min_drop", [0.0, 3.0])
def test_any_real_dtype_matches_float64(dtype, min_drop):
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.integers(-5, 6, 3000)) + 200
    x = np.clip(x, 0, 255)
    ref = extract_events(x.astype(np.float64), min_drop=min_drop)
    got = extract_events(x.astype(dtype), min_drop=min_drop)
    pd.testing.assert_frame_equal(got, ref)


def test_bool_input():
    df = extract_events(np.array([0, 1, 0, 1], dtype=bool))
    assert _pairs(df) == [(1, 2)]


@pytest.mark.parametrize("min_drop", [0.0, 2.0])
def test_strided_memmap_channel_in_place(tmp_path, min_drop):
    rng = np.random.default_rng(4)
    n = 2_000_000
    # a smooth two-channel int16 signal: few events, so the output is small
    t = np.arange(n)
    ch1 = np.round(1000 * np.sin(2 * np.pi * t / 5000.0)).astype(np.int16)  # quantised: plateaus
    frames = np.stack([rng.integers(-100, 100, n).astype(np.int16), ch1], axis=1)
    path = tmp_path / "two.raw"
    frames.tofile(path)
    mm = np.memmap(path, dtype=np.int16, mode="r", shape=(n, 2))
    view = mm[:, 1]
    assert not view.flags["C_CONTIGUOUS"]
    ref = extract_events(ch1.astype(np.float64), min_drop=min_drop)
    extract_events(view[:100], min_drop=min_drop)  # compile outside the measurement
    tracemalloc.start()
    got = extract_events(view, min_drop=min_drop)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    pd.testing.assert_frame_equal(got, ref)
    assert len(got) == n // 5000
    # numpy allocations are traced: a float64 copy would be 16 MB, an int16 copy 4 MB
    assert peak < 2 * n, f"peak traced allocation {peak} bytes suggests a copy of the signal"


# --- brute-force reference and properties -----------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(small_int_arrays, st.booleans())
def test_matches_brute_force(x, include_partial):
    df = extract_events(x, include_partial=include_partial)
    assert _pairs(df) == brute_force_events(x.tolist(), include_partial)
    np.testing.assert_array_equal(df["R_max"], x[df["i_max"]])
    np.testing.assert_array_equal(df["R_min"], x[df["i_min"]])


@settings(max_examples=300, deadline=None)
@given(small_int_arrays, st.sampled_from([0.0, 1.0, 2.5, 4.0]), st.booleans())
def test_both_kernels_agree(x, h, include_partial):
    a = extract_events(x, min_drop=h, include_partial=include_partial)
    b = extract_events(x, min_drop=h, include_partial=include_partial, _force_hysteresis=True)
    pd.testing.assert_frame_equal(a, b)
    assert a.attrs == b.attrs


def _local_maxima_count(x):
    """Runs of equal values higher than both neighbouring runs (or than the next run, for the
    first run): the local maxima, counted without pairing them with minima."""
    vals = [v for j, v in enumerate(x.tolist()) if j == 0 or v != x[j - 1]]
    count = 0
    for j, v in enumerate(vals):
        left = vals[j - 1] if j > 0 else -np.inf
        right = vals[j + 1] if j + 1 < len(vals) else np.inf
        count += left < v > right
    return count


@settings(max_examples=300, deadline=None)
@given(small_int_arrays, st.sampled_from([0.0, 1.0, 3.0, 7.5]), st.booleans())
def test_basic_properties(x, h, include_partial):
    df = extract_events(x, min_drop=h, include_partial=include_partial)
    assert (df["size"] > 0).all() and (df["size"] >= h).all()
    assert (df["duration"] > 0).all() and (df["n_samples"] >= 1).all()
    np.testing.assert_array_equal(df["n_samples"], df["i_min"] - df["i_max"])
    np.testing.assert_array_equal(df["size"], df["R_max"] - df["R_min"])
    # no more events than local maxima (partial maxima at the start included)
    assert len(df) <= _local_maxima_count(x)
    # time-ordered and non-overlapping
    i_max, i_min = df["i_max"].to_numpy(), df["i_min"].to_numpy()
    assert (i_max < i_min).all()
    assert (i_max[1:] > i_min[:-1]).all()


@settings(max_examples=300, deadline=None)
@given(small_int_arrays, st.sampled_from([1.0, 2.0, 3.0, 6.0]), st.booleans())
def test_hysteresis_characterisation(x, h, include_partial):
    """Each event is a drop >= h with no rise >= h inside it; consecutive events are
    separated by a rise >= h; R_max / R_min are the extremes between neighbouring events."""
    df = extract_events(x, min_drop=h, include_partial=include_partial)
    i_max, i_min = df["i_max"].to_numpy(), df["i_min"].to_numpy()
    for k in range(len(df)):
        seg = x[i_max[k] : i_min[k] + 1]
        assert seg.max() == seg[0] and seg.min() == seg[-1]
        assert (seg[1:] < seg[0]).all()  # i_max: last sample at the maximum value
        assert (seg[:-1] > seg[-1]).all()  # i_min: first sample at the minimum value
        running_min = np.minimum.accumulate(seg)
        assert (seg - running_min < h).all()  # no rise of h inside the descent
        if k + 1 < len(df):
            rise = x[i_min[k] : i_max[k + 1] + 1]
            assert rise.min() == rise[0] and rise.max() == rise[-1]
            assert rise[-1] - rise[0] >= h
            running_max = np.maximum.accumulate(rise)
            assert (running_max - rise < h).all()  # no drop of h inside the rise


@settings(max_examples=200, deadline=None)
@given(small_int_arrays, st.integers(-1000, 1000), st.sampled_from([0.0, 2.0]))
def test_invariant_under_constant_shift(x, c, h):
    a = extract_events(x, min_drop=h)
    b = extract_events(x + c, min_drop=h)
    assert _pairs(a) == _pairs(b)
    np.testing.assert_array_equal(a["size"], b["size"])


@settings(max_examples=200, deadline=None)
@given(small_int_arrays, st.sampled_from([0.5, 2.0, 4.0, 0.125]), st.sampled_from([0.0, 2.0]))
def test_sizes_scale_with_positive_factor(x, a, h):
    # powers of two: exact in floating point
    e1 = extract_events(x, min_drop=h)
    e2 = extract_events(a * x, min_drop=a * h)
    assert _pairs(e1) == _pairs(e2)
    np.testing.assert_array_equal(e2["size"], a * e1["size"])


@settings(max_examples=300, deadline=None)
@given(small_int_arrays, st.lists(st.sampled_from([0.0, 0.5, 1, 2, 3, 5, 8]), min_size=2))
def test_min_drop_monotone(x, hs):
    counts = [len(extract_events(x, min_drop=h)) for h in sorted(hs)]
    assert all(a >= b for a, b in zip(counts, counts[1:], strict=False))


def test_random_walk_matches_brute_force_large():
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.integers(-2, 3, 20_000)).astype(np.float64)
    for p in (False, True):
        assert _pairs(extract_events(x, include_partial=p)) == brute_force_events(x.tolist(), p)


@pytest.mark.parametrize("seed", range(6))
def test_long_float_signals_with_sparse_plateaus(seed):
    """Long float signals (no equal neighbours except where plateaus are inserted, e.g. at
    multiples of 2048 where a blocked implementation would switch paths) match the brute-force
    reference and the other kernel."""
    rng = np.random.default_rng(seed)
    n = 4 * 2048 + 37
    x = np.cumsum(rng.standard_normal(n))
    if seed % 2:
        x = np.cumsum(np.where(rng.random(n) < 0.9, 1.0, -3.0) * rng.random(n))  # long rises
    for b in (2048, 4096, 6144):
        off = int(rng.integers(-4, 4))
        length = int(rng.integers(1, 5))
        x[b + off : b + off + length] = x[b + off - 1]  # a plateau near the boundary
    x[100:103] = x[99]  # a plateau inside a block
    if seed >= 4:
        x[:5] = x[5] + 10.0  # leading plateau, then a descent: partial first event
    for p in (False, True):
        got = extract_events(x, include_partial=p)
        assert _pairs(got) == brute_force_events(x.tolist(), p)
        ref = extract_events(x, include_partial=p, _force_hysteresis=True)
        pd.testing.assert_frame_equal(got, ref)
    # the same signal quantised to int16 (many equal neighbours: the state-machine path)
    q = np.round(x * 3).astype(np.int16)
    assert _pairs(extract_events(q)) == brute_force_events(q.tolist(), False)
