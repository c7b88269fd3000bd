"""Round trips through aetools.io.load_npy for .npy and the simulator's .npz."""

from __future__ import annotations

import numpy as np
import pytest

from aetools.errors import ColumnNotFoundError, ParameterError
from aetools.io import load_npy, load_signal

RNG = np.random.default_rng(7)


def test_npy_1d_is_memmapped(tmp_path):
    x = RNG.normal(size=1000).astype(np.float32)
    p = tmp_path / "x.npy"
    np.save(p, x)
    sig = load_signal(p, fs=100.0)
    assert isinstance(sig.values, np.memmap) and sig.values.dtype == np.float32
    np.testing.assert_array_equal(sig.values, x)
    assert sig.dt == pytest.approx(0.01) and sig.source["format"] == "npy"
    assert load_signal(p).source["time_unit"] == "samples"


def test_npy_2d_column_and_time_column(tmp_path):
    t = 0.25 * np.arange(200) + 3.0
    a, b = RNG.normal(size=200), RNG.normal(size=200)
    p = tmp_path / "m.npy"
    np.save(p, np.column_stack([t, a, b]))
    sig = load_npy(p, column=2, time_column=0)
    np.testing.assert_array_equal(sig.values, b)
    assert sig.dt == pytest.approx(0.25) and sig.t0 == pytest.approx(3.0)
    assert isinstance(sig.values.base, np.memmap) or isinstance(sig.values, np.memmap)
    assert load_npy(p, column="1", fs=2.0).dt == 0.5
    with pytest.raises(ColumnNotFoundError, match="column"):
        load_npy(p)
    with pytest.raises(ColumnNotFoundError, match="0..2"):
        load_npy(p, column=3)


def _sim_npz(path, **extra):
    r = np.abs(RNG.normal(size=500))
    np.savez(
        path,
        R_AE=r,
        dt=np.float64(0.002),
        t0=np.float64(10.0),
        scene=np.array("[model]\nkind = 'k0'\n"),
        lle=np.float64(0.31),
        fields=RNG.normal(size=(50, 8)),
        **extra,
    )
    return r


def test_npz_simulator_output(tmp_path):
    p = tmp_path / "sim.npz"
    r = _sim_npz(p, other=RNG.normal(size=500))
    sig = load_signal(p)
    np.testing.assert_array_equal(sig.values, r)
    assert sig.dt == 0.002 and sig.t0 == 10.0
    assert sig.source["column"] == "R_AE" and sig.source["format"] == "npz"
    assert sig.source["simulation"] == {"scene": "[model]\nkind = 'k0'\n", "lle": 0.31}
    other = load_signal(p, column="other")
    assert other.n == 500 and other.dt == 0.002
    with pytest.raises(ColumnNotFoundError, match="R_AE"):
        load_signal(p, column="nope")
    with pytest.raises(ParameterError):
        load_signal(p, fs=10.0)  # the file's dt is authoritative


def test_npz_without_r_ae_uses_only_1d_array(tmp_path):
    p = tmp_path / "a.npz"
    x = RNG.normal(size=64)
    np.savez(p, signal=x, meta=np.float64(1.0))
    sig = load_signal(p, fs=8.0)
    np.testing.assert_array_equal(sig.values, x)
    assert sig.dt == 0.125 and "simulation" not in sig.source
    q = tmp_path / "b.npz"
    np.savez(q, a=x, b=x[::-1])
    with pytest.raises(ColumnNotFoundError, match="choose"):
        load_signal(q)


def test_npz_time_key(tmp_path):
    p = tmp_path / "t.npz"
    x = RNG.normal(size=64)
    np.savez(p, R_AE=x, t=5 + 0.5 * np.arange(64))
    sig = load_signal(p)
    assert sig.dt == pytest.approx(0.5) and sig.t0 == pytest.approx(5)
    assert sig.source["time_column"] == "t"
