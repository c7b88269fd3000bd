"""Checks on an input path before any reader opens it."""

from __future__ import annotations

import os
from pathlib import Path

from aetools.errors import InputNotFoundError


def check_file(path: str | os.PathLike) -> Path:
    """Return ``path`` as a :class:`Path` if it names an existing, readable regular file.

    Raises
    ------
    InputNotFoundError
        The path does not exist, is a directory, or cannot be read.
    """
    p = Path(path)
    if not p.exists():
        raise InputNotFoundError("no such file", path=p)
    if p.is_dir():
        raise InputNotFoundError("is a directory, not a file", path=p)
    if not os.access(p, os.R_OK):
        raise InputNotFoundError("file is not readable (permission denied)", path=p)
    return p
