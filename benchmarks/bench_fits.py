"""Benchmark: range selection + power-law fit on 1e5 events and 200 bootstrap resamples,
aetools.fits against powerlaw 2.0 (``powerlaw.Fit``) on the same data in the same run.

Run: ``PYTHONPATH=. python benchmarks/bench_fits.py [--n 100000] [--boot 200] [--repeat 3]``

Cases
-----
A. CSN xmin selection + unbounded fit: a power-law tail (alpha = 2.5 above 10) on top of
   non-power-law events below 10. Ours: ``select_range(bounded=False)`` (log-spaced candidates,
   10/decade); powerlaw: ``Fit(data)`` (scans every unique value, O(n^2): at n = 1e4 it already
   takes ~15 s, so it runs on the first ``--scan-max`` events, and ours is timed on both).
B. Bounded range [1, 100], true alpha = 1.3: ours ``fit_power_law(x, 1, 100)``; powerlaw
   ``Fit(x, xmin=1, xmax=100)``, which returns the unbounded closed form here (biased).
C. 200 bootstrap resamples of case B's fit: ours ``bootstrap_single`` (Poisson bootstrap, one
   vectorised solve per 25 resamples); powerlaw: ``Fit(resample, xmin=1, xmax=100)`` in a loop.
D. Two-stage fit (alpha1 = 0.55, alpha2 = 2.1, x* = 100 on [1, 1e5]): ours only (powerlaw has
   no broken power law).
E. Bounded [xmin, xmax] selection ("widest" rule) on case B's data; powerlaw can only scan xmin
   with xmax fixed (subsample as in A).
Times are medians over ``--repeat`` runs (powerlaw's slow cases run once when they exceed 20 s).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np


def _median_time(fn, repeat, max_total=20.0):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
        if sum(ts) > max_total:
            break
    return statistics.median(ts), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--boot", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--scan-max",
        type=int,
        default=10_000,
        help="powerlaw's xmin scans (O(n^2)) run on the first SCAN_MAX events",
    )
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import powerlaw

    from aetools.fits import fit_broken_power_law, fit_power_law, select_range
    from aetools.fits.bootstrap import bootstrap_single
    from aetools.fits.sampling import sample_broken_power_law, sample_power_law

    n, rep = args.n, args.repeat
    rng = np.random.default_rng(0)
    rows = []

    # A
    tail = sample_power_law(int(0.8 * n), 2.5, 10.0, seed=1)
    data_a = np.concatenate([tail, rng.uniform(0.5, 10.0, n - tail.size)])
    rng.shuffle(data_a)
    t_ours, sel = _median_time(lambda: select_range(data_a, bounded=False), rep)
    rows.append(
        (
            f"A: xmin selection + unbounded fit, {n}",
            t_ours,
            float("nan"),
            f"alpha {sel.alpha:.4f} xmin {sel.xmin:.3g}",
            "(not run: O(n^2) scan)",
            "alpha 2.5",
        )
    )
    m = min(n, args.scan_max)
    sub = data_a[:m]
    t_ours, sel = _median_time(lambda: select_range(sub, bounded=False), rep)
    t_pl, fa = _median_time(lambda: powerlaw.Fit(sub, verbose=False), rep)
    rows.append(
        (
            f"A: same, first {m} events",
            t_ours,
            t_pl,
            f"alpha {sel.alpha:.4f} xmin {sel.xmin:.3g}",
            f"alpha {fa.power_law.alpha:.4f} xmin {fa.power_law.xmin:.3g}",
            "alpha 2.5",
        )
    )

    # B
    data_b = sample_power_law(n, 1.3, 1.0, 100.0, seed=2)
    t_ours, fb = _median_time(lambda: fit_power_law(data_b, 1.0, 100.0), rep)
    t_pl, pb = _median_time(lambda: powerlaw.Fit(data_b, xmin=1.0, xmax=100.0, verbose=False), rep)
    rows.append(
        (
            "B: bounded fit [1, 100]",
            t_ours,
            t_pl,
            f"alpha {fb.alpha:.4f} +- {fb.stderr:.4f}",
            f"alpha {pb.power_law.alpha:.4f}",
            "alpha 1.3",
        )
    )

    # C
    def ours_boot():
        return bootstrap_single(
            data_b, fit_power_law(data_b, 1.0, 100.0), n_boot=args.boot, seed=0
        )[0]

    def pl_boot():
        r = np.random.default_rng(0)
        a = [
            powerlaw.Fit(
                data_b[r.integers(0, n, n)], xmin=1.0, xmax=100.0, verbose=False
            ).power_law.alpha
            for _ in range(args.boot)
        ]
        return np.quantile(a, [0.025, 0.975])

    t_ours, ci = _median_time(ours_boot, rep)
    t_pl, ci_pl = _median_time(pl_boot, 1)
    rows.append(
        (
            f"C: {args.boot} bootstrap resamples (B)",
            t_ours,
            t_pl,
            f"95% CI [{ci[0]:.4f}, {ci[1]:.4f}]",
            f"95% CI [{ci_pl[0]:.4f}, {ci_pl[1]:.4f}]",
            "alpha 1.3",
        )
    )

    # D
    data_d = sample_broken_power_law(n, 0.55, 2.1, 100.0, 1.0, 1e5, seed=3)
    t_ours, fd = _median_time(lambda: fit_broken_power_law(data_d, 1.0, 1e5), rep)
    rows.append(
        (
            "D: broken fit (profile over x*)",
            t_ours,
            float("nan"),
            f"a1 {fd.alpha1:.3f} a2 {fd.alpha2:.3f} x* {fd.xbreak:.1f}",
            "(no broken law)",
            "0.55, 2.1, 100",
        )
    )
    t_ours, sd = _median_time(lambda: select_range(data_b, method="widest"), rep)
    rows.append(
        (
            f"E: [xmin, xmax] selection (B data), {n}",
            t_ours,
            float("nan"),
            f"[{sd.xmin:.3g}, {sd.xmax:.3g}] alpha {sd.alpha:.4f}",
            "(not run)",
            "alpha 1.3",
        )
    )
    subb = data_b[:m]
    t_ours, sd = _median_time(lambda: select_range(subb, method="widest"), rep)
    t_pl, pe = _median_time(lambda: powerlaw.Fit(subb, xmax=100.0, verbose=False), 1)
    rows.append(
        (
            f"E: same, first {m} (powerlaw: xmin only)",
            t_ours,
            t_pl,
            f"[{sd.xmin:.3g}, {sd.xmax:.3g}] alpha {sd.alpha:.4f}",
            f"xmin {pe.power_law.xmin:.3g} alpha {pe.power_law.alpha:.4f}",
            "alpha 1.3",
        )
    )

    print(f"n = {n} events, {args.boot} bootstrap resamples, medians of up to {rep} runs")
    hdr = f"{'case':44} {'ours [s]':>10} {'powerlaw [s]':>13} {'ratio':>8}  estimates"
    print(hdr)
    print("-" * len(hdr))
    for name, to, tp, eo, ep, truth in rows:
        ratio = tp / to if np.isfinite(tp) else float("nan")
        print(
            f"{name:44} {to:10.4f} {tp:13.4f} {ratio:8.1f}  ours: {eo} | powerlaw: {ep} | "
            f"truth: {truth}"
        )


if __name__ == "__main__":
    main()
