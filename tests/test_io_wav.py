"""Round trips through aetools.io.load_wav: every bit depth, extensible headers, channels,
memory mapping. Files are written by hand (struct) so the reader is checked against an
independent writer, and against scipy.io.wavfile.read where scipy reads the format."""

from __future__ import annotations

import struct

import numpy as np
import pytest
import scipy.io.wavfile

from aetools.errors import ColumnNotFoundError, ParameterError
from aetools.io import load_signal, load_wav
from aetools.io.wav import ChannelNotFoundError, read_wav_header

GUID_TAIL = b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"


def write_wav(
    path,
    frames: np.ndarray,
    rate: int,
    *,
    bits: int,
    float_=False,
    extensible=False,
    extra_chunk=False,
):
    """Write ``frames`` (n, channels) of integers or floats as a WAV file, by hand."""
    frames = np.asarray(frames)
    if frames.ndim == 1:
        frames = frames[:, None]
    n, nch = frames.shape
    if bits == 24:
        v = frames.astype("<i4").reshape(-1)
        b = v.view(np.uint8).reshape(-1, 4)[:, :3]
        data = b.tobytes()
    else:
        dt = {8: "u1", 16: "<i2", 32: "<f4" if float_ else "<i4", 64: "<f8"}[bits]
        data = frames.astype(dt).tobytes()
    tag = 3 if float_ else 1
    block = nch * bits // 8
    if extensible:
        fmt = (
            struct.pack("<HHIIHHHHI", 0xFFFE, nch, rate, rate * block, block, bits, 22, bits, 0)
            + struct.pack("<H", tag)
            + GUID_TAIL
        )
    else:
        fmt = struct.pack("<HHIIHH", tag, nch, rate, rate * block, block, bits)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
    if extra_chunk:  # an odd-sized LIST chunk with its pad byte, before data
        info = b"INFOabc"
        body += b"LIST" + struct.pack("<I", len(info)) + info + b"\x00"
    body += b"data" + struct.pack("<I", len(data)) + data
    if len(data) % 2:
        body += b"\x00"
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)
    return path


RNG = np.random.default_rng(42)


def _ints(bits, n=1000, nch=1):
    if bits == 8:
        return RNG.integers(0, 256, size=(n, nch))
    lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1)
    x = RNG.integers(lo, hi, size=(n, nch))
    x[0, :] = lo  # the extremes exercise sign extension
    x[1, :] = hi - 1
    return x


@pytest.mark.parametrize("bits", [8, 16, 24, 32])
@pytest.mark.parametrize("extensible", [False, True])
def test_pcm_roundtrip(tmp_path, bits, extensible):
    x = _ints(bits)
    p = write_wav(tmp_path / "a.wav", x, 48000, bits=bits, extensible=extensible)
    sig = load_wav(p)
    np.testing.assert_array_equal(sig.values, x[:, 0])
    assert sig.dt == pytest.approx(1 / 48000)
    assert sig.source["bits"] == bits and sig.source["extensible"] is extensible
    expected_dtype = {8: np.uint8, 16: np.int16, 24: np.int32, 32: np.int32}[bits]
    assert sig.values.dtype == expected_dtype
    assert isinstance(sig.values, np.memmap) is (bits != 24)
    # peer: scipy reads the same samples; it left-justifies 24-bit in int32 (value * 256),
    # we keep the 24-bit integer scale
    _, ref = scipy.io.wavfile.read(p)
    if bits == 24:
        ref = ref >> 8
    np.testing.assert_array_equal(sig.values, ref)


@pytest.mark.parametrize("bits", [32, 64])
def test_float_roundtrip(tmp_path, bits):
    x = RNG.normal(size=(777, 1))
    p = write_wav(tmp_path / "f.wav", x, 8000, bits=bits, float_=True)
    sig = load_signal(p)
    assert sig.values.dtype == (np.float32 if bits == 32 else np.float64)
    np.testing.assert_array_equal(sig.values, x[:, 0].astype(sig.values.dtype))
    assert sig.source["encoding"] == f"float{bits}"


def test_float_extensible_written_by_scipy_peer(tmp_path):
    x = RNG.normal(size=(500, 3)).astype(np.float32)
    p = tmp_path / "s.wav"
    scipy.io.wavfile.write(p, 22050, x)
    for ch in range(3):
        sig = load_wav(p, channel=ch)
        np.testing.assert_array_equal(sig.values, x[:, ch])
    assert sig.source["n_channels"] == 3 and sig.source["sample_rate"] == 22050


@pytest.mark.parametrize("bits", [16, 24])
def test_multichannel_choice_is_a_view(tmp_path, bits):
    x = _ints(bits, n=300, nch=4)
    p = write_wav(tmp_path / "m.wav", x, 1000, bits=bits, extra_chunk=True)
    for ch in range(4):
        sig = load_signal(p, channel=ch)
        np.testing.assert_array_equal(sig.values, x[:, ch])
        assert sig.source["channel"] == ch and sig.source["n_channels"] == 4
    if bits == 16:
        assert isinstance(sig.values, np.memmap) and not sig.values.flags.c_contiguous
        assert sig.values.strides == (8,)  # a strided view of the file, not a copy


def test_channel_out_of_range_names_the_count(tmp_path):
    p = write_wav(tmp_path / "m.wav", _ints(16, 100, 2), 1000, bits=16)
    with pytest.raises(ChannelNotFoundError, match="2 channel") as exc:
        load_wav(p, channel=2)
    assert isinstance(exc.value, ColumnNotFoundError)


def test_fs_contradicting_header(tmp_path):
    p = write_wav(tmp_path / "a.wav", _ints(16, 100), 1000, bits=16)
    assert load_wav(p, fs=1000).dt == pytest.approx(1e-3)
    with pytest.raises(ParameterError, match="1000 Hz"):
        load_wav(p, fs=2000)
    with pytest.raises(ParameterError):
        load_signal(p, column=1)


def test_header_fields(tmp_path):
    p = write_wav(tmp_path / "a.wav", _ints(24, 10, 2), 96000, bits=24, extensible=True)
    info = read_wav_header(p)
    assert (info.n_channels, info.sample_rate, info.bits, info.n_frames) == (2, 96000, 24, 10)
    assert info.encoding == "pcm_s24" and info.extensible


def test_large_int16_is_memmapped_without_float_copy(tmp_path):
    """A 4e6-sample stereo int16 WAV: the values are a strided view of the memory map."""
    n = 4_000_000
    x = np.zeros((n, 2), dtype=np.int16)
    x[:, 1] = (np.arange(n) % 1000).astype(np.int16)
    x[::7, 0] = 5
    p = write_wav(tmp_path / "big.wav", x, 44100, bits=16)
    sig = load_wav(p, channel=1)
    assert sig.values.dtype == np.int16
    assert isinstance(sig.values, np.memmap)
    assert isinstance(sig.values.base, np.memmap)  # view of the (n, 2) map, no copy
    assert not sig.values.flags.owndata and not sig.values.flags.writeable
    assert sig.n == n
    assert int(sig.values[123_456]) == 123_456 % 1000
    mono = load_wav(write_wav(tmp_path / "mono.wav", x[:, 1], 44100, bits=16))
    assert isinstance(mono.values, np.memmap) and mono.values.dtype == np.int16


def test_iter_chunks_releases_pages_without_changing_data(tmp_path):
    """Chunked scans drop pages from the resident set; the data read back are unchanged."""
    from aetools.io.chunks import iter_chunks

    x = RNG.normal(size=(50_000, 2)).astype(np.float32)
    p = write_wav(tmp_path / "f.wav", x, 1000, bits=32, float_=True)
    sig = load_wav(p, channel=1)
    total = sum(float(part.astype(np.float64).sum()) for _, part in iter_chunks(sig.values, 4096))
    assert total == pytest.approx(float(x[:, 1].astype(np.float64).sum()), rel=1e-12)
    np.testing.assert_array_equal(sig.values, x[:, 1])  # still readable after release
    starts = [s for s, _ in iter_chunks(np.arange(10), 4)]
    assert starts == [0, 4, 8]


def test_24bit_conversion_across_chunk_boundaries(tmp_path, monkeypatch):
    from aetools.io import wav

    monkeypatch.setattr(wav, "CHUNK", 7)  # many chunks, last one partial
    x = _ints(24, n=100, nch=3)
    p = write_wav(tmp_path / "c.wav", x, 1000, bits=24)
    for ch in range(3):
        np.testing.assert_array_equal(load_wav(p, channel=ch).values, x[:, ch])
