"""Hit detection + all features on long int16 recordings, sparse and dense: speed against np.diff,
peak memory against the recording's length, and the features against vallenae's functions hit by
hit.

    python benchmarks/bench_hits.py            # 1e8 sparse + 4e7 dense samples (temp .npy files)
    python benchmarks/bench_hits.py --quick    # 1e7 + 4e6 samples (a smoke run: 4e6 int16
                                               # samples stay in the CPU's cache, np.diff too)

Two synthetic recordings (``aetools.hits.synthetic_hits.write_synthetic_npy``: 150 kHz bursts at
2 MHz, int16 with 10 uV per unit, Gaussian noise of 20 uV, threshold 45 dB_AE), memory-mapped:

* **sparse**: 500 bursts per second, each followed by its support and 1 ms of quiet (no overlap),
  the ``metals`` timing (PDT/HDT/HLT 300/600/1000 us);
* **dense** (continuous emission): 2000 bursts per second with overlapping codas (``overlap=True``:
  Poisson onsets, no dead time), the ``composites`` timing (50/200/300 us), ``check_noise=False``
  (the noise estimate of a recording that is never quiet is the emission's, docs/hits.md).

Timings, measured in this run on pages already in the OS page cache (the file fsynced, after
one untimed run of detect_hits on the whole recording), ``--repeat`` times (default 7) with the
two sides alternating (np.diff, detect_hits, np.diff, ...), so that a change of the machine's
load falls on both; the tables give the median and the range:

* ``np.diff`` of the int16 memmap (the issue's yardstick: one read, one write per sample);
* ``detect_hits`` (detection, every feature, the three pickers) on the same memmap;
* vallenae (one run): its feature and picker functions called hit by hit on the hits found (peak
  amplitude and index, first crossing, duration, rise time, energy, signal strength, counts to
  the end and to the peak, RMS before the hit, AIC, Hinkley, energy ratio), each on a float64
  slice in volts, as a user would call them on transient records;
* the CPU time of the pieces in one thread (the least of ``--repeat``): np.diff, the scan
  alone (detection and features, no pickers), the scan of Gaussian noise of the same length
  (the idle scan; the rest of the scan's time is charged to the samples in hits), the pickers
  of all the hits;
* peak RSS of ``detect_hits`` in a fresh process for the full length and a tenth of it, or
  three chunks of 2**22 samples if that is more (pages of a read-only memmap count towards RSS
  while resident; the scan releases each chunk's once its pickers are done, so up to two chunks
  are resident), and the growth of the hit table itself (``memory_usage(deep=True)``).

The load average of the machine (``os.getloadavg``) is printed before and after: on a shared
machine the ratio is only as good as the load it was measured under.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import ROOT, script_parser

FS = 2e6
LSB = 1e-5
THRESHOLD_DB = 45.0
#: The two recordings: the generator's options and detect_hits's.
RECORDINGS = {
    "sparse": dict(
        gen=dict(seed=0),
        detect=dict(preset="metals"),
    ),
    "dense": dict(
        gen=dict(seed=1, rate=2000.0, overlap=True),
        detect=dict(preset="composites", check_noise=False),
    ),
}


def _alternating(fns: dict, repeat: int) -> dict[str, list[float]]:
    """Wall seconds of each of ``fns`` (name -> callable), called in turn ``repeat`` times."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return times


def _vallenae_features(x: np.ndarray, hits, thr: float) -> None:
    from vallenae import features as vf
    from vallenae import timepicker as vt

    pre, post, er, w = 200, 200, 50, 200
    for a, b, p in zip(hits["i_first"], hits["i_last"], hits["i_peak"], strict=True):
        seg = np.asarray(x[max(a - pre, 0) : max(b + 1, a + post)], dtype=np.float64) * LSB
        o = a - max(a - pre, 0)
        hit = seg[o : o + b - a + 1]
        vf.peak_amplitude(hit)
        vf.peak_amplitude_index(hit)
        vf.first_threshold_crossing(hit, thr)
        vf.duration(hit, thr, FS)
        vf.rise_time(hit, thr, FS)
        vf.energy(hit, FS)
        vf.signal_strength(hit, FS)
        vf.counts(seg[o - 1 : o + b - a + 1], thr)
        vf.counts(seg[o - 1 : o + p - a + 1], thr)
        vf.rms(seg[max(o - w, 0) : o])
        win = seg[: o + post]
        vt.aic(win)
        vt.hinkley(win)
        vt.energy_ratio(win, er)


def _vm(key: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return float(line.split()[1]) / 1024  # kB -> MB
    return float("nan")


def _rss_child(path: str, n: int, detect_kw: str) -> None:
    from aetools.hits import detect_hits
    from aetools.signal import Signal

    kw = json.loads(detect_kw)
    mm = np.load(path, mmap_mode="r")
    sig = Signal(mm[:n], dt=1 / FS, source={"time_unit": "s"})
    detect_hits(Signal(mm[:100_000], dt=1 / FS), threshold_db=THRESHOLD_DB, scale=LSB, **kw)
    # Reset the peak-RSS mark (Linux clear_refs 5): ru_maxrss would carry the parent's peak
    # over fork and exec.
    Path("/proc/self/clear_refs").write_text("5")
    base = _vm("VmHWM")
    h = detect_hits(sig, threshold_db=THRESHOLD_DB, scale=LSB, **kw)
    peak = _vm("VmHWM")
    table = float(h.memory_usage(index=True, deep=True).sum()) / 2**20
    print(json.dumps({"n": n, "hits": len(h), "base_mb": base, "peak_mb": peak, "table_mb": table}))


def _measure(name: str, n: int, tmp: str, repeat: int) -> dict:
    """Write recording ``name`` of ``n`` samples and measure it (see the module docstring)."""
    from aetools.hits import db_to_volts, detect_hits
    from aetools.hits.synthetic_hits import write_synthetic_npy
    from aetools.signal import Signal

    spec = RECORDINGS[name]
    path = os.path.join(tmp, f"{name}.npy")
    t = time.perf_counter()
    bursts = write_synthetic_npy(path, n, fs=FS, lsb=LSB, **spec["gen"])
    # written to disk before any timing: the kernel's writeback of the fresh pages would
    # otherwise run during the measurements (it took a core of two here)
    with open(path, "rb+") as f:
        os.fsync(f.fileno())
    print(
        f"{name}: wrote {n:.3g} int16 samples, {len(bursts)} bursts "
        f"({time.perf_counter() - t:.1f} s)"
    )
    kw = dict(threshold_db=THRESHOLD_DB, scale=LSB, **spec["detect"])
    mm = np.load(path, mmap_mode="r")
    sig = Signal(mm, dt=1 / FS, source={"time_unit": "s"})
    np.asarray(mm).sum()  # page cache warm
    # one untimed run of the whole recording: every kernel compiled or loaded from numba's
    # cache (the parallel scan's only run on long recordings), the threads started (a warm-up
    # on a short piece left the first two timed runs 1.3-1.8 x the others)
    detect_hits(sig, **kw)
    hits = None

    def run():
        nonlocal hits
        hits = detect_hits(sig, **kw)

    times = _alternating({"diff": lambda: np.diff(mm), "hits": run}, repeat)
    profile = _profile(np.asarray(mm), hits, kw, repeat)
    thr = db_to_volts(THRESHOLD_DB)
    sub = hits.iloc[1:-1]  # inner hits: the pickers' windows lie inside the recording
    t_vae = _alternating({"v": lambda: _vallenae_features(mm, sub, thr)}, 1)["v"][0]
    head = np.abs(np.asarray(mm[: min(n, 2_000_000)], dtype=np.float64)) * LSB
    rss = []
    for m in (_short(n), n):
        out = subprocess.run(
            [sys.executable, __file__, "--rss-child", path, str(m), json.dumps(spec["detect"])],
            capture_output=True,
            text=True,
            check=True,
            cwd=ROOT,
        )
        rss.append(json.loads(out.stdout.strip().splitlines()[-1]))
    os.remove(path)
    return dict(
        name=name,
        n=n,
        hits=len(hits),
        per_s=len(hits) / (n / FS),
        above=float(np.mean(head >= thr)),
        in_hits=float(hits["duration"].sum() / (n / FS)),
        diff=times["diff"],
        det=times["hits"],
        vae=t_vae,
        vae_hits=len(sub),
        rss=rss,
        profile=profile,
    )


def _cpu(fn, repeat: int) -> float:
    """The least CPU time of this thread over ``repeat`` calls of ``fn`` (the others' load
    only adds to it)."""
    best = float("inf")
    for _ in range(repeat):
        t = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t)
    return best


def _profile(x: np.ndarray, hits, kw: dict, repeat: int) -> dict:
    """CPU time of the kernel's pieces on the whole recording in this thread: np.diff, the
    scan alone (one call, no pickers), the scan of a noise-only recording of the same length
    (the idle scan), and the pickers of all the hits on one thread."""
    from aetools.hits import _kernel as K
    from aetools.hits import _pickers as P
    from aetools.hits import detect as D
    from aetools.hits import scan as S

    st_ = D.HitSettings(**hits.attrs["settings"])
    par, bounds = S.scan_params(x, FS, st_)
    out = np.empty((max(len(hits), 1) + 1, K.N_OUT))
    noise = np.random.default_rng(0).normal(0.0, 2.0, x.size).astype(np.int16)

    def scan(y):
        K.scan(y, 0, 0, y.size, K.new_state(0.0), out, par, bounds, True)

    rows = out[: len(hits)].copy()
    scan(x)
    rows[:] = out[: len(hits)]
    pre = S.to_samples(st_.pretrigger, FS)
    post = S.to_samples(st_.picker_post, FS)
    er = S.to_samples(st_.er_window, FS)

    def pick():
        P.pick_rows(x, rows, pre, post, st_.zero, st_.scale, er, st_.hinkley_alpha)

    in_hits = int((hits["i_last"] - hits["i_first"] + 1).sum())
    return dict(
        diff=_cpu(lambda: np.diff(x), repeat),
        scan=_cpu(lambda: scan(x), repeat),
        idle=_cpu(lambda: scan(noise), repeat),
        pick=_cpu(pick, repeat),
        in_hits=in_hits,
    )


def _short(n: int) -> int:
    """The shorter length of the RSS comparison: a tenth, but at least three chunks when the
    recording has six (up to two chunks are resident while their pickers run)."""
    from aetools.io.chunks import CHUNK

    return max(n // 10, 3 * CHUNK) if n >= 6 * CHUNK else n // 10


def _spread(ts: list[float]) -> str:
    return f"{statistics.median(ts):.3f} s ({min(ts):.3f}-{max(ts):.3f})"


def _table(r: dict) -> None:
    n = r["n"]
    d, h = statistics.median(r["diff"]), statistics.median(r["det"])
    pair = [a / b for a, b in zip(r["diff"], r["det"], strict=True)]
    t_vae_all = r["vae"] * r["hits"] / max(r["vae_hits"], 1)
    print()
    print(
        f"| {r['name']}: {n:.0e} int16 samples, {r['hits']} hits ({r['per_s']:.0f} per s; "
        f"{100 * r['above']:.0f} % of samples above the threshold, {100 * r['in_hits']:.0f} % "
        f"of the time in hits) | median (range) over {len(r['det'])} runs |"
    )
    print("| --- | --- |")
    print(f"| np.diff | {_spread(r['diff'])}, {n / d / 1e6:.0f} Msamples/s |")
    print(
        f"| detect_hits (detection + all features + pickers) | {_spread(r['det'])}, "
        f"{n / h / 1e6:.0f} Msamples/s |"
    )
    print(
        f"| **throughput ratio detect_hits / np.diff** (of the medians; per run) | "
        f"**{d / h:.2f}** ({min(pair):.2f}-{max(pair):.2f}) |"
    )
    p = r["profile"]
    k = r["hits"]
    idle_ns = 1e9 * p["idle"] / n
    extra = p["scan"] - p["idle"] * (1 - p["in_hits"] / n)  # beyond the idle scan's
    hit_ns = 1e9 * extra / max(p["in_hits"], 1)
    print(
        f"| CPU of the pieces, one thread (least of {len(r['det'])}): np.diff | "
        f"{1e3 * p['diff']:.1f} ms ({1e9 * p['diff'] / n:.2f} ns per sample) |"
    )
    print(
        f"| scan (detection + features, no pickers) | {1e3 * p['scan']:.1f} ms: idle "
        f"{idle_ns:.2f} ns per sample (noise only); the rest {1e6 * extra / max(k, 1):.2f} us "
        f"per hit, {hit_ns:.2f} ns per sample in hits ({p['in_hits']:.3g}) |"
    )
    print(
        f"| pickers (AIC, Hinkley, energy ratio) | {1e3 * p['pick']:.1f} ms "
        f"({1e6 * p['pick'] / max(k, 1):.2f} us per hit) |"
    )
    print(
        f"| vallenae features + pickers hit by hit ({r['vae_hits']} hits, one run) | "
        f"{r['vae']:.2f} s ({1e6 * r['vae'] / max(r['vae_hits'], 1):.0f} us per hit) |"
    )
    print(
        f"| **vallenae hit by hit / detect_hits** (ours includes detection) | "
        f"**{t_vae_all / h:.1f}** |"
    )
    for m in r["rss"]:
        print(
            f"| peak RSS, {m['n']:.0e} samples ({m['hits']} hits) | {m['peak_mb']:.0f} MB "
            f"(after imports {m['base_mb']:.0f} MB) |"
        )
    growth = r["rss"][1]["peak_mb"] - r["rss"][0]["peak_mb"]
    table = r["rss"][1]["table_mb"] - r["rss"][0]["table_mb"]
    times = r["rss"][1]["n"] / r["rss"][0]["n"]
    print(
        f"| **peak RSS growth, x{times:.3g} length** | **{growth:+.0f} MB** (the hit table's "
        f"own growth: {table:+.1f} MB) |"
    )


def main() -> None:
    ap = script_parser(__doc__, "1e7 sparse and 4e6 dense samples instead of 1e8 and 4e7")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--n", type=float, help="sparse samples (overrides --quick)")
    ap.add_argument("--n-dense", type=float, help="dense samples (overrides --quick)")
    ap.add_argument("--only", choices=sorted(RECORDINGS), help="measure one recording")
    ap.add_argument("--rss-child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.rss_child:
        _rss_child(args.rss_child[0], int(args.rss_child[1]), args.rss_child[2])
        return
    sizes = {
        "sparse": int(args.n or (1e7 if args.quick else 1e8)),
        "dense": int(args.n_dense or (4e6 if args.quick else 4e7)),
    }
    load0 = os.getloadavg()
    results = []
    with tempfile.TemporaryDirectory(prefix="bench_hits_") as tmp:
        for name in RECORDINGS:
            if args.only in (None, name):
                results.append(_measure(name, sizes[name], tmp, args.repeat))
    load1 = os.getloadavg()
    for r in results:
        _table(r)
    print()
    print(
        f"load average (1, 5, 15 min) before: {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f}, "
        f"after: {load1[0]:.1f} {load1[1]:.1f} {load1[2]:.1f} ({os.cpu_count()} cores)"
    )


if __name__ == "__main__":
    main()
