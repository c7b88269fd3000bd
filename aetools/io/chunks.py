"""Chunked scans of (possibly memory-mapped) sample arrays with bounded resident memory.

Reading a memory map brings its pages into the process's resident set (RSS): scanning a 400 MB
float32 WAV once would leave 400 MB resident. :func:`iter_chunks` hands out one chunk at a time
and, for a read-only ``np.memmap``, tells the kernel it no longer needs the pages of the chunk
just processed (``madvise(MADV_DONTNEED)``). The pages stay in the OS page cache, so touching
them again costs a minor fault, not a disk read; the data are never changed (read-only, shared
mapping). Any consumer that streams over ``Signal.values`` (validation, event extraction) can
use it to keep peak RSS at about one chunk.
"""

from __future__ import annotations

import mmap
import os
from collections.abc import Iterator

import numpy as np

#: Samples per chunk: 4 Mi samples keeps per-chunk temporaries at a few tens of MB.
CHUNK = 2**22

_PAGE = mmap.PAGESIZE


def _mapping(values: np.ndarray) -> tuple[mmap.mmap, int] | None:
    """The read-only mmap behind ``values`` and its base address, or None."""
    mm = getattr(values, "_mmap", None)
    if not isinstance(values, np.memmap) or mm is None or getattr(values, "mode", None) != "r":
        return None
    if not hasattr(mmap, "MADV_DONTNEED"):  # pragma: no cover - non-POSIX
        return None
    base = np.frombuffer(mm, dtype=np.uint8).ctypes.data
    return mm, base


def release(values: np.ndarray, part: np.ndarray) -> None:
    """Drop the resident pages under ``part`` (a slice of the read-only memmap ``values``).

    Does nothing for arrays that are not read-only memory maps, or for negative strides.
    """
    found = _mapping(values)
    if found is None or part.size == 0 or any(s < 0 for s in part.strides):
        return
    mm, base = found
    start = part.ctypes.data - base
    span = sum((n - 1) * s for n, s in zip(part.shape, part.strides, strict=True))
    stop = min(start + span + part.itemsize, len(mm))
    start -= start % _PAGE
    if 0 <= start < stop:
        mm.madvise(mmap.MADV_DONTNEED, start, stop - start)


def unmapped_reader(values: np.ndarray):
    """For a contiguous 1-D read-only ``np.memmap`` of a named file: a function ``read(a, b)``
    that returns a copy of ``values[a:b]`` read with ``os.pread``, through the OS page cache
    but without mapping its pages into the process (nothing to release afterwards, and the
    pages already resident stay so); None for other arrays. Close it with ``read.close()``."""
    found = _mapping(values)
    name = getattr(values, "filename", None)
    if found is None or not name or values.ndim != 1 or not values.flags.c_contiguous:
        return None
    _, base = found
    off = int(getattr(values, "offset", 0))
    pos0 = values.ctypes.data - base + (off - off % mmap.ALLOCATIONGRANULARITY)
    try:
        fd = os.open(name, os.O_RDONLY)
    except OSError:
        return None
    size = values.itemsize

    def read(a: int, b: int) -> np.ndarray:
        raw = os.pread(fd, (b - a) * size, pos0 + a * size)
        if len(raw) != (b - a) * size:  # pragma: no cover - the file shrank under the map
            raise OSError(f"short read of {name} at sample {a}")
        return np.frombuffer(raw, dtype=values.dtype)

    read.close = lambda: os.close(fd)  # type: ignore[attr-defined]
    return read


def iter_chunks(
    values: np.ndarray, chunk: int = CHUNK, *, release_pages: bool = True
) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(start, values[start:start + chunk])`` over the first axis.

    Parameters
    ----------
    values
        Any array; a read-only ``np.memmap`` (or a view of one) has each chunk's pages
        released from the resident set once the consumer asks for the next chunk.
    chunk
        Samples per chunk.
    release_pages
        Set False to keep pages resident (e.g. when the caller will re-read them at once).
    """
    n = values.shape[0]
    do_release = release_pages and _mapping(values) is not None
    for start in range(0, n, chunk):
        part = values[start : start + chunk]
        yield start, part
        if do_release:
            release(values, part)
