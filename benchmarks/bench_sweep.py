"""Benchmark of ``aetools sweep``: k local dask workers against the same points in one process.

Run: ``python benchmarks/bench_sweep.py [--quick] [--workers K]``.

The points: the k0 case 1(i) preset (``k0_case1i``) over 4 pull velocities x 4 seeds, 200
recorded time units after a 50-unit transient, the default analysis (``--quick``: 2 x 2 points
of 50 units). Both sides are warmed up first (the simulator and the analysis compiled or loaded
from the numba cache, on every worker by the sweep's worker plugin), so the table compares the
steady state; the one-time costs (cluster start, warm-up) are reported apart.

- **serial**: :func:`aetools.sweep.worker.compute_point` on every point, one after another in
  this process (the same function a worker runs; no files written).
- **sweep**: :func:`aetools.sweep.run_sweep` on a ``LocalCluster`` of k single-threaded
  processes started beforehand: scheduling, transfers and one Parquet file per point included.

Both sides run ``--repeat`` times (default 3, ``--quick`` 1), alternately (the serial side
with no cluster in the process; a fresh cluster, warmed up, for each sweep); the table gives each
run and the median. Columns: wall times, speed-up (serial / sweep) against the target 0.9 k,
and where the rest of k x goes:

- **overhead per point** (the issue's scheduler + I/O cost): on each worker, the gaps between
  the end of one task and the start of the next while points were still queued (the rows'
  ``task_start``/``task_end``, the worker's clock): scheduling, transfers and result handling,
  as a percentage of the mean simulation time of a point (target < 2 %);
- **tail**: the time a worker waits at the end for the others' last points (16 points of
  unequal cost on k workers), per point;
- **compute on a worker / serial**: a point's simulate + analyse time on a worker against the
  same in the serial run;
- **client + scheduler + nannies CPU**: this process's CPU time during the sweep (a local
  cluster's scheduler and nannies run in it) over the sweep's wall time;
- the peak resident memory of each worker process (``getrusage``) beside this process's after
  the serial run.
"""

from __future__ import annotations

import os
import resource
import shutil
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from _common import parse_args, script_parser


def make_sweep(quick: bool):
    from aetools.sweep import parse_sweep

    data = {
        "base": "k0_case1i",
        "seeds": [0, 1] if quick else [0, 1, 2, 3],
        "duration": 50.0 if quick else 200.0,
        "transient": 50.0,
        "axes": {"V": [1.48, 2.48] if quick else [1.48, 2.48, 3.48, 4.48]},
    }
    return parse_sweep(data)


def _gaps(df) -> tuple[float, float]:
    """Per point: the mean idle gap between consecutive tasks of a worker, and the mean idle
    time at the end (from a worker's last task end to the sweep's last task end)."""
    gaps, tails = [], []
    t_last = float(df["task_end"].max())
    for _, g in df.sort_values("task_start").groupby("worker"):
        st, en = g["task_start"].to_numpy(), g["task_end"].to_numpy()
        gaps.extend(np.maximum(st[1:] - en[:-1], 0.0))
        tails.append(t_last - en[-1])
    n = len(df)
    return float(np.sum(gaps) / n), float(np.sum(tails) / n)


def main() -> None:
    ap = script_parser(__doc__, "4 points of 50 units, 2 workers, one repeat")
    ap.add_argument("--workers", type=int, default=None, help="k (default: cores, quick 2)")
    ap.add_argument("--repeat", type=int, default=None, help="runs of each side (default 3)")
    a = parse_args(ap)
    k = a.workers or (2 if a.quick else os.cpu_count() or 1)
    repeat = a.repeat or (1 if a.quick else 3)
    warnings.simplefilter("ignore")

    from distributed import LocalCluster

    from aetools.sweep import load_results, run_sweep
    from aetools.sweep.worker import compute_point, warm_up

    sweep = make_sweep(a.quick)
    points = sweep.points()
    n = len(points)

    t0 = time.perf_counter()
    warm_up([points[0].scene], sweep.analysis)
    serial_warm = time.perf_counter() - t0

    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    runs = []
    t_start = t_warm = float("nan")
    try:
        for r in range(repeat):
            # the serial side first, with no cluster in this process (its scheduler and
            # nannies would share this process's GIL with the serial run)
            t0 = time.perf_counter()
            serial = [compute_point(p.scene, sweep.analysis, None, False) for p in points]
            t_serial = time.perf_counter() - t0
            t0 = time.perf_counter()
            cluster = LocalCluster(
                n_workers=k, threads_per_worker=1, processes=True, dashboard_address=None
            )
            t_start = time.perf_counter() - t0
            try:
                # warm-up run: registers the worker plugin (compile or cache load per worker)
                t0 = time.perf_counter()
                run_sweep(
                    sweep.with_seeds([99]), tmp / f"warm{r}", scheduler=cluster.scheduler_address
                )
                t_warm = time.perf_counter() - t0
                t0, c0 = time.perf_counter(), time.process_time()
                rep = run_sweep(sweep, tmp / f"out{r}", scheduler=cluster.scheduler_address)
                t_sweep = time.perf_counter() - t0
                cpu_client = time.process_time() - c0
            finally:
                cluster.close()
            df = load_results(tmp / f"out{r}")
            assert rep.computed == n and len(df) == n, rep
            gap, tail = _gaps(df)
            runs.append(
                dict(
                    serial=t_serial,
                    sweep=t_sweep,
                    sim=float(np.mean([x["simulate_s"] for x in serial])),
                    comp_serial=float(np.mean([x["simulate_s"] + x["analyze_s"] for x in serial])),
                    comp_worker=float((df["simulate_s"] + df["analyze_s"]).mean()),
                    gap=gap,
                    tail=tail,
                    client=cpu_client / t_sweep,
                    peaks=df.groupby("worker")["worker_peak_mb"].max().to_dict(),
                )
            )
        serial_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    load = os.getloadavg()[0]
    print(
        f"{n} points ({sweep.duration:g} recorded units after a {sweep.transient:g}-unit "
        f"transient, k0_case1i over V x seeds), k = {k} workers, {os.cpu_count()} cores, "
        f"{repeat} runs of each side alternately, load average {load:.1f} at the end\n"
    )
    print(
        "| run | serial (s) | sweep (s) | speed-up (target >= "
        f"{0.9 * k:.1f} = 0.9 k) | overhead per point (target < 2 % of the simulation) | "
        "tail per point | compute on a worker / serial | client + scheduler + nannies CPU |"
    )
    print("|---|---|---|---|---|---|---|---|")

    def line(name, r):
        sp = r["serial"] / r["sweep"]
        print(
            f"| {name} | {r['serial']:.1f} | {r['sweep']:.1f} | {sp:.2f} ({sp / k:.2f} k) | "
            f"{1e3 * r['gap']:.1f} ms ({100 * r['gap'] / r['sim']:.1f} % of {r['sim']:.2f} s) | "
            f"{1e3 * r['tail']:.0f} ms | {r['comp_worker']:.2f} / {r['comp_serial']:.2f} s "
            f"({r['comp_worker'] / r['comp_serial']:.2f}) | {100 * r['client']:.0f} % of a core |"
        )

    for i, r in enumerate(runs):
        line(str(i + 1), r)
    if len(runs) > 1:
        med = {key: float(np.median([r[key] for r in runs])) for key in runs[0] if key != "peaks"}
        med["serial"] = float(np.median([r["serial"] for r in runs]))
        med["sweep"] = float(np.median([r["sweep"] for r in runs]))
        sps = sorted(r["serial"] / r["sweep"] for r in runs)
        line("median", med)
        print(f"\nspeed-up over the runs: {', '.join(f'{v:.2f}' for v in sps)}")
    print()
    print("| one-time cost | s |")
    print("|---|---|")
    print(f"| cluster start ({k} processes; the last run) | {t_start:.1f} |")
    print(f"| warm-up sweep (plugin on every worker + {len(sweep.axes['V'])} points; last) | "
          f"{t_warm:.1f} |")  # fmt: skip
    print(f"| warm-up in this process (serial side) | {serial_warm:.1f} |")
    print()
    print("| peak resident memory | MB |")
    print("|---|---|")
    peaks: dict = {}
    for r in runs:
        for w, mb in r["peaks"].items():
            peaks[w] = max(peaks.get(w, 0.0), mb)
    for w, mb in peaks.items():
        print(f"| worker {w} | {mb:.0f} |")
    print(f"| this process after the serial runs | {serial_peak:.0f} |")


if __name__ == "__main__":
    main()
