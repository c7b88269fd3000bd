"""``aetools analyze`` on every bad input of test_bad_input.CASES: exit code 2, one line on
stderr naming the file and the row/column, no traceback."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from aetools.cli import main
from tests.test_bad_input import CASES


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_bad_input_one_line_exit_2(tmp_path, case):
    path = case.make(tmp_path)
    result = CliRunner().invoke(main, ["analyze", str(path), *case.cli_args()])
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert not isinstance(result.exception, Exception) or isinstance(
        result.exception, SystemExit
    ), result.exception
    err = result.stderr
    assert "Traceback" not in err and "Traceback" not in result.stdout
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(f"aetools: error: {path}: "), line
    for fragment in case.says:
        assert fragment in line, (fragment, line)
    if case.row is not None:
        assert f"row {case.row}" in line, line
    if case.column is not None:
        assert f"column {case.column!r}" in line, line
    assert result.stdout == ""  # no partial summary before the error


def test_cli_nan_policy_option_accepts_nan(tmp_path):
    p = tmp_path / "nan.csv"
    p.write_text("t,R\n0,1\n1,3\n2,nan\n3,0\n4,2\n5,1\n6,4\n7,0\n")
    result = CliRunner().invoke(
        main,
        [
            "analyze",
            str(p),
            "--no-fits",
            "--no-lle",
            "--no-classify",
            "--nan-policy",
            "interpolate",
        ],
    )
    assert result.exit_code == 0, (result.stderr, result.exception)


def test_cli_fs_with_time_column_is_exit_2(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("t,R\n0,1\n1,3\n2,2\n")
    result = CliRunner().invoke(main, ["analyze", str(p), "--fs", "10", "--time-column", "t"])
    assert result.exit_code == 2
    assert result.stderr.startswith("aetools: error: ") and "Traceback" not in result.stderr
