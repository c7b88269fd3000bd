"""Every bad input raises its specific exception type with a message naming the file and the
row/column where it applies (library level). ``CASES`` is shared with test_cli_bad_input.py."""

from __future__ import annotations

import logging
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from aetools import errors as E
from aetools.io import load_signal, validate_signal
from aetools.io.csv import CsvFormatError
from aetools.io.wav import ChannelNotFoundError


def wav_bytes(data: bytes, *, nch=1, rate=1000, bits=16, tag=1, declared=None) -> bytes:
    block = nch * bits // 8
    fmt = struct.pack("<HHIIHH", tag, nch, rate, rate * block, block, bits)
    size = len(data) if declared is None else declared
    body = b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt + b"data" + struct.pack("<I", size)
    return b"RIFF" + struct.pack("<I", len(body) + len(data)) + body + data


def _text(name: str, text: str) -> Callable[[Path], Path]:
    def make(d: Path) -> Path:
        p = d / name
        p.write_text(text)
        return p

    return make


def _bytes(name: str, data: bytes) -> Callable[[Path], Path]:
    def make(d: Path) -> Path:
        p = d / name
        p.write_bytes(data)
        return p

    return make


def _missing(d: Path) -> Path:
    return d / "does_not_exist.csv"


def _directory(d: Path) -> Path:
    p = d / "folder.csv"
    p.mkdir()
    return p


def _npy(name: str, arr: np.ndarray) -> Callable[[Path], Path]:
    def make(d: Path) -> Path:
        p = d / name
        np.save(p, arr)
        return p

    return make


@dataclass
class Case:
    """A bad input: how to write it, the options, the error type and what the message says."""

    id: str
    make: Callable[[Path], Path]
    exc: type[Exception]
    says: tuple[str, ...]
    kwargs: dict = field(default_factory=dict)
    row: int | None = None
    column: str | int | None = None

    def cli_args(self) -> list[str]:
        args = []
        for k, v in self.kwargs.items():
            args += [f"--{k.replace('_', '-')}", str(v)]
        return args


STEREO = np.arange(20, dtype="<i2").tobytes()
CASES = [
    Case("empty_file", _text("empty.csv", ""), E.EmptyInputError, ("empty",)),
    Case("blank_lines_only", _text("blank.csv", "\n\n  \n"), E.EmptyInputError, ("no data",)),
    Case("header_only", _text("h.csv", "t,R\n"), E.EmptyInputError, ("header only",)),
    Case(
        "non_numeric",
        _text("nn.csv", "t,R\n0,1\n1,abc\n2,3\n"),
        E.NonNumericError,
        ("'abc'", "non-numeric"),
        row=3,
        column="R",
    ),
    Case(
        "non_numeric_after_comment_and_blank_lines",
        _text("nn2.csv", "# header comment\nt,R\n0,1\n\n# gap\n1,2\n2,x7\n"),
        E.NonNumericError,
        ("'x7'",),
        row=7,
        column="R",
    ),
    Case(
        "non_numeric_no_header",
        _text("nn3.txt", "1\n2\n3\n4 5\n5\n"),
        E.NonNumericError,
        ("'4 5'",),
        row=4,
        column=0,
    ),
    Case(
        "non_numeric_time",
        _text("nt.csv", "time,R\n0,1\n1,2\nlater,3\n"),
        E.NonNumericError,
        ("'later'",),
        row=4,
        column="time",
    ),
    Case(
        "nan",
        _text("nan.csv", "t,R\n0,1\n1,2\n2,nan\n3,4\n4,NaN\n5,1\n"),
        E.NonFiniteError,
        ("the first of 2 NaN or infinite", "--nan-policy"),
        row=4,
        column="R",
    ),
    Case(
        "inf",
        _text("inf.csv", "R\n1\n2\n3\n-inf\n2\n"),
        E.NonFiniteError,
        ("1 NaN or infinite", "-inf"),
        row=5,
        column="R",
    ),
    Case(
        "empty_cell",
        _text("cell.csv", "t,R\n0,1\n1,\n2,3\n3,1\n"),
        E.NonFiniteError,
        ("1 NaN",),
        row=3,
        column="R",
    ),
    Case(
        "nan_time",
        _text("nant.csv", "t,R\n0,1\n1,2\nnan,3\n3,4\n"),
        E.NonFiniteError,
        ("time stamp",),
        row=4,
        column="t",
    ),
    Case(
        "non_monotonic_time",
        _text("nm.csv", "t,R\n0,1\n1,2\n2,3\n1.5,1\n4,2\n"),
        E.TimeStampError,
        ("decreasing", "1.5"),
        row=5,
        column="t",
    ),
    Case(
        "duplicate_time",
        _text("dup.csv", "t,R\n0,1\n1,2\n1,3\n2,1\n"),
        E.TimeStampError,
        ("duplicate",),
        row=4,
        column="t",
    ),
    Case(
        "irregular_sampling",
        _text("irr.csv", "t,R\n0,1\n1,2\n2,3\n3.5,1\n4.5,2\n5.5,1\n"),
        E.IrregularSamplingError,
        ("irregular", "tolerance"),
        row=5,
        column="t",
    ),
    Case("single_sample", _text("one.csv", "R\n1.5\n"), E.SignalTooShortError, ("only 1",)),
    Case("two_samples", _text("two.txt", "1\n2\n"), E.SignalTooShortError, ("at least 3",)),
    Case(
        "constant",
        _text("const.csv", "t,R\n0,5\n1,5\n2,5\n3,5\n"),
        E.ConstantSignalError,
        ("constant",),
        column="R",
    ),
    Case(
        "missing_column",
        _text("mc.csv", "t,R\n0,1\n1,2\n2,3\n"),
        E.ColumnNotFoundError,
        ("'X'", "0: 't', 1: 'R'"),
        kwargs={"column": "X"},
    ),
    Case(
        "column_index_out_of_range",
        _text("mi.csv", "0,1\n1,2\n2,3\n"),
        E.ColumnNotFoundError,
        ("index 5", "2 unnamed"),
        kwargs={"column": 5},
    ),
    Case(
        "ambiguous_columns",
        _text("amb.csv", "a,b,c\n1,2,3\n4,5,6\n7,8,9\n"),
        E.ColumnNotFoundError,
        ("3 columns", "--column", "'a'"),
    ),
    Case(
        "ragged_row",
        _text("rag.csv", "t,R\n0,1\n1,2\n2,3,4\n3,1\n"),
        CsvFormatError,
        ("3 fields where the first line has 2",),
        row=4,
    ),
    Case("missing_path", _missing, E.InputNotFoundError, ("no such file",)),
    Case("directory", _directory, E.InputNotFoundError, ("directory",)),
    Case(
        "unsupported_extension",
        _text("data.xlsx", "1\n2\n3\n"),
        E.UnsupportedFormatError,
        ("'.xlsx'", ".csv", ".wav"),
    ),
    Case(
        "wav_not_riff",
        _text("text.wav", "hello, I am not a wav\n"),
        E.WavFormatError,
        ("not a RIFF/WAVE file",),
    ),
    Case(
        "wav_truncated",
        _bytes("trunc.wav", wav_bytes(b"\x01\x00" * 10, declared=1000)),
        E.WavFormatError,
        ("data chunk truncated: header says 1000 bytes, file has 20",),
    ),
    Case(
        "wav_header_cut",
        _bytes("cut.wav", wav_bytes(b"\x01\x00" * 10)[:30]),
        E.WavFormatError,
        ("fmt chunk truncated",),
    ),
    Case(
        "wav_mulaw",
        _bytes("mu.wav", wav_bytes(b"\x01\x02\x03\x04", bits=8, tag=7)),
        E.WavFormatError,
        ("mu-law",),
    ),
    Case(
        "wav_no_samples",
        _bytes("nos.wav", wav_bytes(b"")),
        E.EmptyInputError,
        ("no samples",),
    ),
    Case(
        "wav_channel_out_of_range",
        _bytes("st.wav", wav_bytes(STEREO, nch=2)),
        ChannelNotFoundError,
        ("channel 5", "2 channel(s)"),
        kwargs={"channel": 5},
    ),
    Case(
        "wav_constant",
        _bytes("zero.wav", wav_bytes(b"\x00\x00" * 50)),
        E.ConstantSignalError,
        ("constant",),
    ),
    Case(
        "wav_float_nan",
        _bytes(
            "fnan.wav", wav_bytes(np.array([0, 1, np.nan, 2, 0], "<f4").tobytes(), bits=32, tag=3)
        ),
        E.NonFiniteError,
        ("at sample 2", "1 NaN"),
    ),
    Case("npy_corrupt", _text("bad.npy", "not numpy"), E.UnsupportedFormatError, (".npy",)),
    Case("npz_corrupt", _text("bad.npz", "not a zip"), E.UnsupportedFormatError, ("zip",)),
    Case(
        "wav_no_data_chunk",
        _bytes("nodata.wav", wav_bytes(b"\x01\x00" * 4)[:36]),
        E.WavFormatError,
        ("no data chunk",),
    ),
    Case(
        "npy_too_short",
        _npy("short.npy", np.array([1.0, 2.0])),
        E.SignalTooShortError,
        ("only 2",),
    ),
    Case(
        "npy_nan",
        _npy("nan.npy", np.array([1.0, 2.0, np.inf, 3.0])),
        E.NonFiniteError,
        ("at sample 2",),
    ),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_raises_specific_error(tmp_path, case):
    path = case.make(tmp_path)
    with pytest.raises(case.exc) as info:
        load_signal(path, **case.kwargs)
    err = info.value
    assert isinstance(err, E.InputError)
    msg = str(err)
    assert "\n" not in msg
    assert msg.startswith(str(path) + ": "), msg
    for fragment in case.says:
        assert fragment in msg, (fragment, msg)
    assert err.path == str(path)
    if case.row is not None:
        assert err.row == case.row and f"row {case.row}" in msg, msg
    if case.column is not None:
        assert err.column == case.column and f"column {case.column!r}" in msg, msg


def test_parameter_conflicts(tmp_path):
    p = _text("a.csv", "t,R\n0,1\n1,3\n2,2\n")(tmp_path)
    with pytest.raises(E.ParameterError):
        load_signal(p, fs=10, time_column="t")
    with pytest.raises(E.ParameterError):
        load_signal(p, nan_policy="ignore")
    with pytest.raises(E.ParameterError):
        load_signal(p, fs=-1)
    with pytest.raises(E.ParameterError):
        load_signal(p, channel=1)
    with pytest.raises(E.ParameterError):
        load_signal(np.ones((5, 3)))


# --- NaN policies ---------------------------------------------------------------------------


def test_drop_policy_closes_up_time_axis(tmp_path, caplog):
    p = _text("d.csv", "t,R\n0,nan\n1,1\n2,3\n3,nan\n4,2\n5,5\n")(tmp_path)
    with caplog.at_level(logging.WARNING, logger="aetools.io"):
        sig = load_signal(p, nan_policy="drop")
    np.testing.assert_array_equal(sig.values, [1, 3, 2, 5])
    assert sig.source["n_dropped"] == 2
    assert sig.dt == 1.0 and sig.t0 == 1.0  # the first kept sample
    assert "closed up" in caplog.text


def test_interpolate_policy(tmp_path):
    p = _text("i.csv", "R\nnan\n1\nnan\nnan\n4\n2\ninf\n")(tmp_path)
    sig = load_signal(p, nan_policy="interpolate", fs=10)
    np.testing.assert_allclose(sig.values, [1, 2, 3, 4, 2])
    assert sig.source["n_interpolated"] == 2 and sig.source["n_dropped"] == 2
    assert sig.t0 == pytest.approx(0.1)


def test_policies_on_memmapped_float_wav(tmp_path):
    data = np.array([0, 1, np.nan, 3, 0, 2], "<f4").tobytes()
    p = _bytes("f.wav", wav_bytes(data, bits=32, tag=3))(tmp_path)
    np.testing.assert_allclose(load_signal(p, nan_policy="interpolate").values, [0, 1, 2, 3, 0, 2])
    assert load_signal(p, nan_policy="drop").n == 5


def test_all_nan_is_too_short():
    with pytest.raises(E.SignalTooShortError, match="all 3"):
        validate_signal(np.full(3, np.nan), nan_policy="drop")


def test_validate_signal_on_arrays_names_sample_index():
    with pytest.raises(E.NonFiniteError, match="at sample 3"):
        validate_signal(np.array([0.0, 1, 2, np.nan, 1]))
    with pytest.raises(E.TimeStampError, match="at sample 2"):
        validate_signal(np.array([0.0, 1, 2, 3]), times=np.array([0.0, 1, 1, 2]))
    with pytest.raises(E.ConstantSignalError):
        validate_signal(np.zeros(10, dtype=np.int16))
    with pytest.raises(E.InputError, match="1-D"):
        validate_signal(np.zeros((3, 3)))


def test_irregular_tolerance_is_relative():
    t = np.arange(10) * 0.1
    jitter = t.copy()
    jitter[5] += 0.5e-3 * 0.1  # 0.05 % of dt: within the 0.1 % tolerance
    sig = validate_signal(np.arange(10.0) % 3, times=jitter)
    assert sig.dt == pytest.approx(0.1)
    jitter[5] += 2e-3 * 0.1  # now 0.25 %
    with pytest.raises(E.IrregularSamplingError):
        validate_signal(np.arange(10.0) % 3, times=jitter)


def test_constant_check_is_chunked_and_exact():
    from aetools.io import chunks as validate

    x = np.zeros(3 * validate.CHUNK + 5, dtype=np.int16)
    with pytest.raises(E.ConstantSignalError):
        validate_signal(x)
    x[-1] = 1  # the only variation, in the last partial chunk
    assert validate_signal(x).n == x.size


def test_late_non_numeric_cell_in_large_file_no_pandas_warning(tmp_path):
    """pandas parses big files in chunks and warns about mixed types; we report the cell."""
    import warnings

    lines = ["t,R"] + [f"{i},{i % 7}" for i in range(400_000)]
    lines[390_001] = "390000,oops"
    p = tmp_path / "big.csv"
    p.write_text("\n".join(lines) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(E.NonNumericError) as info:
            load_signal(p)
    assert info.value.row == 390_002 and "'oops'" in str(info.value)
