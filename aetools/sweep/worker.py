"""What runs on a dask worker: the warm-up plugin and one point (simulate, then analyse).

Workers need no shared file system: a point's task receives its scene, its analysis options
and, when the signal store holds its record, the record's bytes; it returns the row's analysis
columns and, when asked, the bytes of the record it simulated. The client writes every file.
"""

from __future__ import annotations

import asyncio
import dataclasses
import hashlib
import json
import logging
import os
import resource
import signal
import socket
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from aetools.errors import AEToolsError

log = logging.getLogger(__name__)


def _peak_rss_mb() -> float:
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


# glibc's mallopt parameters (malloc.h) and the largest values its dynamic threshold reaches on
# 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX; the trim threshold follows at twice it)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_MMAP_THRESHOLD_MAX = 32 * 2**20
malloc_tuned = False  # set in a worker process by tune_malloc


def tune_malloc() -> bool:
    """Give glibc's allocator back the thresholds it would reach by itself.

    dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (its
    ``distributed.nanny.pre-spawn-environ``, so that idle workers return memory to the
    system). Setting any malloc threshold switches off glibc's dynamic mmap threshold
    (mallopt(3)), so every array above 128 KiB is then mapped and unmapped afresh and its
    pages faulted in again: the analysis of a point ran 20 % slower in such a process
    (1.66 -> 2.01 s per point, docs/sweeps.md "Speed"). Setting the mmap threshold to the
    dynamic maximum (32 MiB) and the trim threshold to twice it restores the steady state of
    a process started without the variable. Returns False where there is no glibc.
    """
    import ctypes
    import ctypes.util

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    global malloc_tuned
    ok = mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_MAX) == 1
    ok &= mallopt(_M_TRIM_THRESHOLD, 2 * _MMAP_THRESHOLD_MAX) == 1
    malloc_tuned = bool(ok)
    return malloc_tuned


def stop_profiler(worker) -> list[str]:
    """Stop the worker's statistical profiler (``distributed.worker.profile``).

    Every 10 ms it takes the GIL to sample the stack of the thread running the task; a point's
    analysis (Python and numpy between the jitted kernels) ran 5-15 % slower with it (1.84 and
    2.02 s per point on a one-worker cluster against 1.70 and 1.76 s without,
    docs/sweeps.md "Speed"). A sweep's points are not profiled; the dashboard's profile page
    stays empty. Returns the names of the periodic callbacks stopped.
    """
    stopped = []
    for name in ("profile", "profile-cycle"):
        pc = worker.periodic_callbacks.pop(name, None)
        if pc is not None:
            pc.stop()
            stopped.append(name)
    return stopped


def warm_up(scenes: list[Any], analysis: dict[str, Any]) -> float:
    """Compile (or load from the numba cache) everything a point of ``scenes`` runs.

    The simulator specialises its right-hand side per set of effect switches (and the
    two-trajectory LLE integrator is a second compiled path), so one short run per distinct
    ``scenes`` entry (callers pass one scene per effect set) compiles them all; a short
    analysis compiles the event extraction and the Lyapunov code. Returns the seconds spent.
    """
    from aetools.pipeline import analyze
    from simulator.run import simulate

    t0 = time.perf_counter()
    for scene in scenes:
        run = dataclasses.replace(scene.run, duration=1.0, transient=1.0)
        tiny = dataclasses.replace(scene, run=run)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                res = simulate(tiny)
            except AEToolsError:
                continue
            opts = dict(analysis, n_boot=min(int(analysis.get("n_boot", 2)), 2))
            try:
                analyze(res.R_AE, fs=1.0 / res.dt, **opts)
            except AEToolsError:
                pass
    return time.perf_counter() - t0


class SweepWorkerSetup(WorkerPlugin):
    """Worker plugin: warm up the simulator and the analysis once per worker process.

    Registered with :meth:`distributed.Client.register_plugin`, it runs on every worker of the
    cluster, including those that join later or that a nanny restarts after a crash, so the
    compile (or cache-load) cost is paid once per worker, not once per point. The warm-up runs
    in the worker's thread pool, not on its event loop, so heartbeats go on meanwhile. It
    first resets the allocator thresholds that dask's nanny sets (:func:`tune_malloc`) and stops
    the worker's statistical profiler (:func:`stop_profiler`).
    """

    def __init__(
        self, scenes: list[Any], analysis: dict[str, Any], ignore_sigint: bool = False
    ) -> None:
        from .keys import signal_fields

        self.ignore_sigint = ignore_sigint

        self.scenes = scenes
        self.analysis = analysis
        self.seconds: float | None = None
        # one plugin per compiled set: a worker that has it is not warmed up again
        paths = sorted({json.dumps([signal_fields(s)["effects"], s.outputs.lle]) for s in scenes})
        digest = hashlib.sha1(json.dumps([paths, analysis], sort_keys=True).encode())
        self.name = f"aetools-sweep-setup-{digest.hexdigest()[:10]}"

    async def setup(self, worker) -> None:  # noqa: D401 (dask's hook)
        if self.ignore_sigint and threading.current_thread() is threading.main_thread():
            # a local cluster's workers share the terminal's process group: Ctrl-C is the
            # client's to handle (it cancels the points in flight and closes the cluster)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        if not tune_malloc():
            log.info("worker %s: malloc thresholds left as they are", worker.address)
        stop_profiler(worker)
        loop = asyncio.get_running_loop()
        self.seconds = await loop.run_in_executor(None, warm_up, self.scenes, self.analysis)
        log.info("worker %s warmed up in %.1f s", worker.address, self.seconds)


def compute_point(
    scene: Any, analysis: dict[str, Any], signal: bytes | None, return_signal: bool
) -> dict[str, Any]:
    """Simulate ``scene`` (unless ``signal`` holds its record) and analyse it.

    Returns ``{"row": columns | None, "error": message | None, "signal": npz bytes | None,
    "simulate_s", "analyze_s", "worker", "peak_mb", "task_start", "task_end"}`` (the last two:
    the worker's wall clock, ``time.time()``, when the task began and ended: the gaps between a
    worker's tasks are the scheduling and transfer time). A scene the integrator cannot run or a
    record the analysis rejects (an :class:`~aetools.errors.AEToolsError`: deterministic, so
    running it again would fail again) gives ``error`` instead of a row; anything else (a bug,
    a lost worker) propagates so that the point stays to be computed.
    """
    from aetools.pipeline import analyze
    from simulator.run import simulate

    from .row import row_from_analysis

    task_start = time.time()
    out: dict[str, Any] = {
        "task_start": task_start,
        "row": None,
        "error": None,
        "signal": None,
        "simulate_s": 0.0,
        "analyze_s": 0.0,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    with tempfile.TemporaryDirectory(prefix="aetools-sweep-") as tmp:
        path = Path(tmp) / "signal.npz"
        try:
            if signal is None:
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)
                    res = simulate(scene)
                res.save(path)
                out["simulate_s"] = time.perf_counter() - t0
                if return_signal:
                    out["signal"] = path.read_bytes()
            else:
                path.write_bytes(signal)
            t0 = time.perf_counter()
            result = analyze(path, **analysis)
            out["row"] = row_from_analysis(result)
            out["analyze_s"] = time.perf_counter() - t0
        except AEToolsError as exc:
            out["error"] = f"{type(exc).__name__}: {exc}"
    out["peak_mb"] = _peak_rss_mb()
    out["task_end"] = time.time()
    return out
