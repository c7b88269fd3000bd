"""The parallel scan of detect_hits: segments cut at quiet gaps give the serial scan's hits, row
for row (docs/hits.md "Speed"); the noise windows read without mapping pages; the input check
beside the noise estimate."""

from __future__ import annotations

import mmap
import os

import numpy as np
import pandas as pd
import pytest

from aetools.errors import InputError
from aetools.hits import _kernel as K
from aetools.hits import detect as D
from aetools.hits import detect_hits
from aetools.hits import scan as S
from aetools.hits.noise import _read_windows, noise_from_quiet_windows
from aetools.hits.synthetic_hits import write_synthetic_npy
from aetools.io.chunks import unmapped_reader
from aetools.signal import Signal

FS = 2e6
LSB = 1e-5


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    """4e6 int16 samples of continuous emission (the benchmark's dense recording, shortened):
    2000 bursts per second with overlapping codas."""
    path = tmp_path_factory.mktemp("dense") / "dense.npy"
    write_synthetic_npy(path, 4_000_000, fs=FS, lsb=LSB, seed=1, rate=2000.0, overlap=True)
    return np.load(path, mmap_mode="r")


@pytest.fixture(scope="module")
def sparse(tmp_path_factory):
    path = tmp_path_factory.mktemp("sparse") / "sparse.npy"
    write_synthetic_npy(path, 3_000_000, fs=FS, lsb=LSB, seed=0)
    return np.load(path, mmap_mode="r")


def _settings(x, **kw) -> D.HitSettings:
    h = detect_hits(Signal(np.asarray(x[:200_000]), dt=1 / FS), scale=LSB, **kw)
    return D.HitSettings(**h.attrs["settings"])


CONFIGS = {
    "composites": dict(threshold_db=45.0, preset="composites", check_noise=False),
    "metals": dict(threshold_db=45.0, preset="metals", check_noise=False),
    "ddt": dict(threshold_db=45.0, timing="ddt", ddt=100e-6, rearm_time=50e-6, check_noise=False),
    "timeouts": dict(
        threshold_db=45.0, preset="composites", max_duration=200e-6, check_noise=False
    ),  # fmt: skip
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
@pytest.mark.parametrize("segments", [2, 7, 23])
def test_segments_give_the_serial_rows(dense, name, segments):
    """Every row (indices, features, picks) of a scan cut into segments equals the serial
    scan's, with chunks that cross the cuts (chunk 300 001 samples)."""
    st_ = _settings(dense, **CONFIGS[name])
    serial = S.scan_hits(dense, FS, st_, 2e-5, 300_001, False, segments=1)
    par, bounds = S.scan_params(dense, FS, st_)
    cuts = S.quiet_cuts(dense, par, bounds, segments)
    assert len(cuts) - 1 >= max(2, segments // 2)  # gaps near most targets: segments are tested
    parallel = S.scan_hits(dense, FS, st_, 2e-5, 300_001, False, segments=segments)
    assert len(serial) > 500
    np.testing.assert_array_equal(parallel, serial)


def test_cuts_follow_the_first_quiet_gap(dense):
    """A cut is the first index after a target with ``quiet_gap`` samples below the threshold
    before it (checked against numpy), and there is none where no gap exists."""
    st_ = _settings(dense, **CONFIGS["composites"])
    par, (hi, lo) = S.scan_params(dense, FS, st_)
    gap = S.quiet_gap(par)
    assert gap == 400 + 600 + 2  # HDT + HLT of the composites preset at 2 MHz, + 2
    x = np.asarray(dense)
    cross = (x >= hi) | (x <= lo)
    n = x.size
    cuts = S.quiet_cuts(dense, par, (hi, lo), 8)
    for k, c in enumerate(cuts[1:-1], start=1):
        a = k * n // 8
        assert not cross[c - gap : c].any()
        run = np.convolve(cross[a:c].astype(np.int64), np.ones(gap, np.int64), "valid")
        assert np.count_nonzero(run == 0) == 1  # the first quiet stretch ends at c
    loud = np.full(50_000, 1000, dtype=np.int16)
    loud[::2] = -1000
    assert S.quiet_cuts(loud, par, (hi, lo), 8) == [0, loud.size]


def test_detect_hits_is_the_same_on_any_number_of_threads(sparse, monkeypatch):
    """The public call, whole: serial (one segment) and the default parallel scan agree on
    the sparse recording; a floating threshold is never cut (its noise level carries over)."""
    sig = Signal(sparse, dt=1 / FS, source={"time_unit": "s"})
    kw = dict(threshold_db=45.0, scale=LSB, preset="metals")
    a = detect_hits(sig, **kw)
    original = S.scan_hits
    monkeypatch.setattr(D, "scan_hits", lambda *args, **k: original(*args, segments=1))
    b = detect_hits(sig, **kw)
    pd.testing.assert_frame_equal(a, b)
    assert len(a) > 300
    calls = []
    monkeypatch.setattr(S, "quiet_cuts", lambda *args: calls.append(args) or [0, args[0].size])
    monkeypatch.setattr(D, "scan_hits", original)
    detect_hits(sig, floating=6.0, scale=LSB, preset="metals")
    assert calls == []


@pytest.mark.parametrize(
    "start, stop", [(0, None), (12_345, None), (3, -7), (1_000_001, 2_000_002)]
)
def test_unmapped_reader_reads_what_the_map_holds(sparse, start, stop):
    view = sparse[start:stop]
    read = unmapped_reader(view)
    assert read is not None
    try:
        for a, b in [(0, 10), (4095, 9000), (view.size - 100, view.size)]:
            np.testing.assert_array_equal(read(a, b), np.asarray(view[a:b]))
    finally:
        read.close()
    assert unmapped_reader(np.asarray(view)) is None


def _resident_pages(x: np.ndarray) -> int:
    """Pages of ``x`` mapped into this process (Linux /proc/self/pagemap, bit 63)."""
    page = mmap.PAGESIZE
    first = x.ctypes.data // page
    last = (x.ctypes.data + x.nbytes - 1) // page
    with open("/proc/self/pagemap", "rb") as f:
        f.seek(first * 8)
        raw = np.frombuffer(f.read((last - first + 1) * 8), dtype=np.uint64)
    return int(np.count_nonzero(raw >> np.uint64(63)))


@pytest.mark.skipif(
    not hasattr(mmap, "MADV_DONTNEED") or not os.path.exists("/proc/self/pagemap"),
    reason="Linux memory maps (madvise, /proc/self/pagemap)",
)
def test_noise_windows_and_the_scan_leave_no_page_mapped(sparse):
    """The quiet windows come by pread: no page of the map becomes resident; their samples
    and the floor equal those of the array in memory. The parallel scan releases every page
    behind it (a fault maps the page cache's folio around the page touched)."""
    from aetools.io.chunks import release

    release(sparse, sparse)
    if _resident_pages(sparse) != 0:
        pytest.skip("this kernel keeps the pages of a released map")
    starts, buf = _read_windows(sparse, 256, 2048)
    assert _resident_pages(sparse) == 0
    s2, b2 = _read_windows(np.asarray(sparse), 256, 2048)
    np.testing.assert_array_equal(starts, s2)
    np.testing.assert_array_equal(buf, b2)
    a = noise_from_quiet_windows(sparse, FS, 0.0, LSB)
    b = noise_from_quiet_windows(np.array(sparse), FS, 0.0, LSB)
    assert a.rms == b.rms and a.source == b.source
    release(sparse, sparse)
    st_ = _settings(sparse, threshold_db=45.0, preset="metals")
    S.scan_hits(sparse, FS, st_, 2e-5, 2**22, False, segments=6)
    # what the scan read is released; 64 pages (256 kB) for the pickers' last windows
    assert _resident_pages(sparse) <= 64


def test_input_check_beside_the_noise_estimate_comes_first():
    """On a long recording (the check runs on another thread) an energy-like input is refused
    with the input check's error, not the noise estimate's or the scan's."""
    rng = np.random.default_rng(0)
    energy = rng.exponential(1.0, D._SIDE_BY_SIDE + 10).astype(np.float32)
    with pytest.raises(InputError, match="not a raw AE waveform"):
        detect_hits(Signal(energy, dt=1 / FS, source={"time_unit": "s"}), threshold=5.0)


def test_quiet_end_kernel():
    x = np.zeros(100, dtype=np.int16)
    x[[10, 30, 31, 70]] = 500
    assert K.quiet_end(x, 0, 100, 100, -100, 20) == 52  # after 10, 30 and 31: [32, 52)
    assert K.quiet_end(x, 0, 100, 100, -100, 40) == -1
    assert K.quiet_end(x, 11, 100, 100, -100, 19) == 30
