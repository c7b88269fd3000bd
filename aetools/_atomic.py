"""Atomic output files: write to a temporary sibling, then rename over the target."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from aetools.errors import ParameterError


def check_not_input(out: str | os.PathLike[str], inputs: list[str | os.PathLike[str]]) -> None:
    """Refuse an output path that is one of the inputs (nothing is ever overwritten)."""
    out_p = Path(out).resolve()
    for p in inputs:
        if p is not None and Path(p).exists() and Path(p).resolve() == out_p:
            raise ParameterError(f"{out}: refusing to overwrite the input file")


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``target``; on success it replaces ``target`` atomically.

    On an exception the temporary file is removed and ``target`` is left untouched.
    The temporary name keeps the target's suffix so that writers that dispatch on the
    extension (matplotlib's ``savefig``, ``np.savez``) behave as for the target.
    """
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"{target}: directory {parent} does not exist")
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".partial{target.suffix}", dir=parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise
