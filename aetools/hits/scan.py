"""The streaming scan of :func:`aetools.hits.detect_hits`: the kernel (:mod:`aetools.hits.
_kernel`) chunk by chunk over a recording, the pickers (:mod:`aetools.hits._pickers`) on its
hits, and the cut of a recording at quiet gaps into segments scanned on the threads
(``docs/hits.md``, "Streaming, memory and speed").

:func:`scan_hits` is the front door: the rows of every hit, in order, whatever the chunking,
the number of threads or of segments (the serial scan's, row for row). :func:`quiet_gap` and
:func:`quiet_cuts` state where a scan may start from a fresh state.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING

import numba
import numpy as np

from aetools.hits import _kernel as K
from aetools.hits import _pickers as P
from aetools.io.chunks import release

if TYPE_CHECKING:
    from aetools.hits.detect import HitSettings

#: Rows of the kernel's output buffer: a scan call returns when it is full.
_OUT_CAPACITY = 1 << 16


def to_samples(t: float, fs: float) -> int:
    """A time ``t`` (s) in whole samples at ``fs`` (Hz), rounded."""
    return int(round(t * fs))


#: Samples per scan call within a chunk: the hits of each stretch go to the pickers' threads
#: while the scan goes on (the result does not depend on it: the state is carried over).
_SCAN_STRETCH = 2**20


def scan_params(x: np.ndarray, rate: float, st_: HitSettings) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's parameters (``K.P_*``) and the threshold in raw units (``K.raw_bounds``)."""
    max_dur = max(1, to_samples(st_.max_duration, rate))
    rms_win = to_samples(st_.rms_window, rate)
    thr_v = 0.0 if st_.threshold is None else st_.threshold
    par = np.zeros(K.N_PAR)
    par[K.P_ZERO] = st_.zero
    par[K.P_SCALE] = st_.scale
    par[K.P_THR] = thr_v
    par[K.P_FLOAT_FACTOR] = 0.0 if st_.floating is None else st_.floating
    par[K.P_FLOAT_ALPHA] = (
        0.0 if st_.floating is None else 1.0 / max(1.0, st_.float_time_constant * rate)
    )
    par[K.P_HDT] = to_samples(st_.hdt, rate)
    par[K.P_PDT] = -1 if st_.pdt is None else to_samples(st_.pdt, rate)
    par[K.P_HLT] = to_samples(st_.hlt, rate)
    par[K.P_MAX_DUR] = max_dur
    par[K.P_RMS_WIN] = rms_win
    par[K.P_SUM_ZERO] = st_.zero
    if K.exact_sum_domain(x.dtype, st_.zero, max(max_dur, rms_win)):
        # integer sums of (x - zero), exact; to volts once, when a hit is written
        par[K.P_SUM_SCALE] = 1.0
        par[K.P_E2] = st_.scale * st_.scale
        par[K.P_E1] = st_.scale
    else:
        par[K.P_SUM_SCALE] = st_.scale
        par[K.P_E2] = 1.0
        par[K.P_E1] = 1.0
    bounds = np.array(K.raw_bounds(x.dtype, st_.zero, st_.scale, thr_v))
    return par, bounds


def scan_hits(
    x: np.ndarray,
    rate: float,
    st_: HitSettings,
    noise: float,
    chunk: int,
    progress: bool,
    segments: int | None = None,
) -> np.ndarray:
    """The scan's rows (pickers filled in) of the whole recording, in order.

    With a fixed threshold and several threads the recording is cut into ``segments``
    (default: :data:`SEGMENTS_PER_THREAD` per ``numba.get_num_threads()``, each at least
    :data:`MIN_SEGMENT` samples) at quiet gaps (:func:`quiet_cuts`), where the serial scan's
    state is known to be the fresh one; the segments are scanned and picked on the threads, and
    their rows are those of the serial scan. Otherwise (a floating threshold, whose running
    noise level carries the whole history; one thread; no gap found) one serial scan, with the
    pickers on the other threads."""
    n = x.shape[0]
    par, bounds = scan_params(x, rate, st_)
    workers = max(1, numba.get_num_threads())
    if segments is None:
        segments = min(SEGMENTS_PER_THREAD * workers, n // MIN_SEGMENT) if workers > 1 else 1
    cuts = [0, n]
    if segments > 1 and st_.floating is None:
        cuts = quiet_cuts(x, par, bounds, segments)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, unit="sample", unit_scale=True, desc="hits", leave=False)
    try:
        if len(cuts) == 2:
            parts = _scan_serial(x, rate, st_, noise, chunk, par, bounds, bar)
        else:
            parts = _scan_segments(x, rate, st_, chunk, par, bounds, cuts, bar)
    finally:
        if bar is not None:
            bar.close()
    return np.concatenate(parts) if parts else np.empty((0, K.N_OUT))


#: Segments per thread of a parallel scan (more than one: a thread that finishes a quiet
#: segment takes the next), the fewest samples in a segment, and the fraction of a chunk
#: after which a segment's thread releases its pages (two threads then hold what one serial
#: scan holds; releasing more often cost 10 % of the dense benchmark's time in page-table work).
SEGMENTS_PER_THREAD = 4
MIN_SEGMENT = 2**20
SEGMENT_CHUNK_DIVISOR = 2
#: The largest page-cache folio a fault maps at once (2 MiB: a PMD), released around a
#: segment's pages.
_FOLIO_BYTES = 1 << 21


def quiet_gap(par: np.ndarray) -> int:
    """Samples below the threshold after which the scan's state is the fresh one
    (:func:`~aetools.hits._kernel.new_state`) whatever came before: an open hit has ended (its
    last crossing lies before the gap: it ends HDT after it), its lockout of HLT has run out,
    and the noise-RMS window of the next hit lies inside the gap (it would stop at the previous
    hit's last crossing). Under DDT timing the kernel's HDT and HLT are DDT and rearm time."""
    hdt, hlt, rms_win = (int(par[k]) for k in (K.P_HDT, K.P_HLT, K.P_RMS_WIN))
    return max(hdt + hlt, rms_win) + 2


def quiet_cuts(x: np.ndarray, par: np.ndarray, bounds: np.ndarray, segments: int) -> list[int]:
    """``[0, c_1, ..., n]``: segment borders near ``k n / segments``, each the first sample
    after the first :func:`quiet_gap` of samples below the fixed threshold from there on
    (:func:`~aetools.hits._kernel.quiet_end`); a target with no gap before the next one gives
    no cut. A scan started at a cut with a fresh state finds the hits of the serial scan."""
    n = x.shape[0]
    gap = quiet_gap(par)
    cuts = [0]
    for k in range(1, segments):
        a = max(k * n // segments, cuts[-1])
        b = min(n, (k + 1) * n // segments)
        c = int(K.quiet_end(x, a, b, bounds[0], bounds[1], gap))
        release(x, x[a : max(a, c)])
        if 0 < c < n and c > cuts[-1]:
            cuts.append(c)
    cuts.append(n)
    return cuts


def _look_back(rate: float, st_: HitSettings) -> int:
    """Samples kept before a chunk: the sample before it (counts), the noise RMS window and
    the pickers' pretrigger."""
    return max(to_samples(st_.rms_window, rate), to_samples(st_.pretrigger, rate), 1)


def _scan_range(
    x: np.ndarray,
    s0: int,
    s1: int,
    state: np.ndarray,
    scan_args: tuple,
    chunk: int,
    look_back: int,
    on_rows,
    on_chunk,
) -> list[np.ndarray]:
    """Scan global samples ``[s0, s1)`` chunk by chunk from ``state`` (``scan_args``: the
    kernel's ``out, par, bounds`` and whether ``s1`` ends the recording); ``on_rows(rows)`` for
    each stretch's hits, ``on_chunk(vs, s, e)`` after each chunk ``[s, e)`` of the view that
    starts at ``vs``."""
    out, par, bounds, last = scan_args
    parts: list[np.ndarray] = []
    for s in range(s0, s1, chunk):
        e = min(s1, s + chunk)
        vs = max(0, s - look_back)
        view = x[vs:e]
        g = s
        while True:
            stop = min(e, g + _SCAN_STRETCH)
            final = last and stop == s1
            n_out, g = K.scan(view, vs, g, stop, state, out, par, bounds, final)
            if n_out:
                rows = out[:n_out].copy()
                on_rows(rows)
                parts.append(rows)
            if g >= e and not (final and state[K.S_IN_HIT] != 0.0):
                break
        on_chunk(vs, s, e)
    return parts


def _scan_serial(x, rate, st_, noise, chunk, par, bounds, bar) -> list[np.ndarray]:
    """One scan of the whole recording; the pickers on the other threads (:class:`_Pickers`)."""
    look_back = _look_back(rate, st_)
    state = K.new_state(noise * noise, st_.zero)
    out = np.empty((_OUT_CAPACITY, K.N_OUT))
    picker = _Pickers(x, rate, st_)

    def on_chunk(vs: int, s: int, e: int) -> None:
        # Pages before the next chunk's look-back are not needed again, once the pickers are
        # through with them.
        picker.release_after(x[vs : max(vs, e - look_back)])
        if bar is not None:
            bar.update(e - s)

    try:
        parts = _scan_range(
            x, 0, x.shape[0], state, (out, par, bounds, True), chunk, look_back,
            picker.submit, on_chunk,
        )  # fmt: skip
        picker.finish()
    finally:
        picker.close()
    return parts


def _scan_segments(x, rate, st_, chunk, par, bounds, cuts, bar) -> list[np.ndarray]:
    """The segments ``[cuts[i], cuts[i + 1])`` scanned and picked on the pickers' pool, each
    from a fresh state (:func:`quiet_cuts`); their rows in order."""
    look_back = _look_back(rate, st_)
    n = x.shape[0]
    lock = threading.Lock()
    picker = _Pickers(x, rate, st_)
    pad = _FOLIO_BYTES // x.itemsize

    def segment(s0: int, s1: int) -> list[np.ndarray]:
        state = K.new_state(0.0, st_.zero)
        out = np.empty((_OUT_CAPACITY, K.N_OUT))

        def on_chunk(vs: int, s: int, e: int) -> None:
            # from `pad` before the view: a fault maps the page cache's folio around the page
            # touched, pages before the view included (the serial scan releases a chunk late)
            release(x, x[max(0, vs - pad) : max(vs, e - look_back)])
            if bar is not None:
                with lock:
                    bar.update(e - s)

        parts = _scan_range(
            x, s0, s1, state, (out, par, bounds, s1 == n), chunk, look_back,
            picker.pick, on_chunk,
        )  # fmt: skip
        if s1 < n and state[K.S_IN_HIT] != 0.0:  # pragma: no cover - quiet_gap's guarantee
            raise RuntimeError(f"a hit is open at the quiet cut {s1}")
        return parts

    workers = max(1, numba.get_num_threads())
    chunk = max(1, chunk // SEGMENT_CHUNK_DIVISOR)
    pool = thread_pool(workers)
    futures = [pool.submit(segment, a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    try:
        parts = [rows for f in futures for rows in f.result()]
    finally:
        for f in futures:
            f.cancel() or f.exception()
    # A thread's last pages and the pickers' windows beyond its segment's end lie in the next
    # one, which may have been released already: release around the cuts once all are done.
    for c in cuts[1:-1]:
        release(x, x[max(0, c - pad) : c + pad])
    return parts


class _Pickers:
    """The AIC, Hinkley and energy-ratio columns of the scanned hits' rows, filled in by
    ``numba.get_num_threads()`` worker threads while the scan goes on (the kernels release the
    GIL; one thread: in the caller's, at once), and the release of a chunk's pages once the
    pickers that read them are done.

    Each hit's window is ``[first - pre, first + post)`` of the recording ``x``, clipped to its
    ends, whatever the chunking (:func:`~aetools.hits._kernel.pick_rows`)."""

    def __init__(self, x: np.ndarray, rate: float, st_: HitSettings):
        self.x, self.st = x, st_
        self.pre = to_samples(st_.pretrigger, rate)
        self.post = max(1, to_samples(st_.picker_post, rate))
        self.er_win = max(1, to_samples(st_.er_window, rate))
        self.workers = max(1, numba.get_num_threads())
        self.pool = thread_pool(self.workers) if self.workers > 1 else None
        self.running: list[Future] = []
        self.pending: list[tuple[list[Future], np.ndarray]] = []

    def pick(self, rows: np.ndarray) -> None:
        """Fill in the picks of ``rows`` in this thread."""
        st_ = self.st
        P.pick_rows(
            self.x, rows, self.pre, self.post, st_.zero, st_.scale, self.er_win, st_.hinkley_alpha
        )

    def submit(self, rows: np.ndarray) -> None:
        """Pick the windows of ``rows`` (filled in place), in one part per worker."""
        if self.pool is None:
            self.pick(rows)
            return
        k = len(rows)
        cuts = [k * i // self.workers for i in range(self.workers + 1)]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if b > a:
                self.running.append(self.pool.submit(self.pick, rows[a:b]))

    def release_after(self, part: np.ndarray) -> None:
        """Release the pages of ``part`` once the pickers submitted so far are done; those
        of the chunk before are released now (they wait for them)."""
        for futures, old in self.pending:
            for f in futures:
                f.result()
            release(self.x, old)
        self.pending = [(self.running, part)]
        self.running = []

    def finish(self) -> None:
        self.release_after(self.x[:0])
        self.pending = []

    def close(self) -> None:
        """Wait for this scan's pickers (after an error too: they write into its rows)."""
        for f in self.running + [f for futures, _ in self.pending for f in futures]:
            f.cancel() or f.exception()
        self.running, self.pending = [], []


_POOLS: dict[tuple[int, int], ThreadPoolExecutor] = {}
_POOLS_LOCK = threading.Lock()


def thread_pool(workers: int) -> ThreadPoolExecutor:
    """The thread pool of the scan's segments, the pickers and the input check, of ``workers``
    threads, made once per process (starting threads for each call cost 6 % of a dense
    recording's time) and shared by concurrent calls,
    whose tasks are independent. Keyed by the process id too: a forked child inherits the pool
    but not its threads."""
    key = (os.getpid(), workers)
    with _POOLS_LOCK:
        if key not in _POOLS:
            _POOLS[key] = ThreadPoolExecutor(workers, thread_name_prefix="aetools-pickers")
        return _POOLS[key]
