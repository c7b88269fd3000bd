"""Benchmark: the jitted Rodas5P simulator against scipy's LSODA on the same numba RHS.

Run:  python benchmarks/bench_simulator.py [--quick] [--repeat R]

1. Visco-elastic case 1(i), T time units after a common transient (T = 2000; 200 with
   --quick): ours vs ``solve_ivp(method="LSODA", lband=7, uband=7)`` with the same numba
   right-hand side and the same rtol/atol, in the same run. Prints wall-time medians, the
   ratio, and the statistics of both R_AE signals (mean, and a two-sample KS test of the
   event sizes, events by max-to-min drops).
2. Cost per time unit of the k0 scene and of the VE scene with each effect switched off.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.stats import ks_2samp

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from simulator import terms  # noqa: E402
from simulator.integrators.base import integrate  # noqa: E402
from simulator.run import build_problem, simulate  # noqa: E402
from simulator.scene import load_scene  # noqa: E402


def event_sizes(x: np.ndarray) -> np.ndarray:
    """Max-to-min drop sizes (aetools.events.extract_events when available)."""
    try:
        from aetools.events import extract_events

        ev = extract_events(x)
        for name in ("sizes", "size", "amplitudes"):
            if hasattr(ev, name):
                return np.asarray(getattr(ev, name), dtype=float)
    except Exception:  # noqa: BLE001 - fall back to the local definition
        pass
    d = np.diff(x)
    sizes, acc = [], 0.0
    for step in d:
        if step < 0:
            acc -= step
        elif acc > 0:
            sizes.append(acc)
            acc = 0.0
    if acc > 0:
        sizes.append(acc)
    return np.asarray(sizes)


def run_lsoda(prob, y0, t0, grid):
    def f(t, y):
        out = np.empty_like(y)
        terms.rhs(prob.kind, prob.p, prob.ip, y, out)
        return out

    sol = solve_ivp(
        f,
        (t0, grid[-1]),
        y0,
        method="LSODA",
        lband=prob.kl,
        uband=prob.ku,
        rtol=prob.rtol,
        atol=prob.atol,
        t_eval=grid,
    )
    r = np.array(
        [terms.observe(prob.kind, prob.p, prob.ip, sol.y[:, k]) for k in range(sol.y.shape[1])]
    )
    return r, sol.nfev


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (200 time units)")
    ap.add_argument("--repeat", type=int, default=None, help="repetitions of ours (median)")
    args = ap.parse_args()
    T = 50.0 if args.quick else 2000.0
    rep = args.repeat or (3 if args.quick else 1)
    scene = load_scene("ve_case1i")
    scene.run.transient = 500.0
    print(f"load average: {os.getloadavg()}")
    # common transient state (ours), then both integrators from the same state
    warm = simulate(scene, duration=scene.run.dt)  # also compiles
    y0, t0 = warm.state, warm.t_end
    prob, _ = build_problem(scene)
    prob = dataclasses.replace(prob, y0=y0, t0=t0)
    dt = scene.run.dt
    n = int(round(T / dt))
    times = []
    for _ in range(rep):
        w = time.perf_counter()
        sol = integrate(prob, grid_t0=t0, dt=dt, k_start=1, k_stop=n + 1, chunk_samples=4000)
        times.append(time.perf_counter() - w)
    ours = sol.obs
    w = time.perf_counter()
    grid = t0 + dt * np.arange(1, n + 1)
    ref, nfev_ref = run_lsoda(prob, y0, t0, grid)
    t_lsoda = time.perf_counter() - w
    t_ours = statistics.median(times)
    print(f"\nVE case 1(i), {T:g} time units, rtol={prob.rtol:g}, atol={prob.atol:g}, N=50")
    print(f"{'integrator':<28}{'wall s (median)':>16}{'nfev':>12}{'steps':>10}")
    print(
        f"{'Rodas5P (jitted, ours)':<28}{t_ours:>16.2f}{sol.stats.nfev:>12d}{sol.stats.steps:>10d}"
    )
    print(f"{'scipy LSODA (band 7/7)':<28}{t_lsoda:>16.2f}{nfev_ref:>12d}{'':>10}")
    print(f"speed-up LSODA / ours: {t_lsoda / t_ours:.1f}x")
    s1, s2 = event_sizes(ours), event_sizes(ref)
    ks = ks_2samp(s1, s2)
    print(
        f"mean R_AE: ours {ours.mean():.4e}  LSODA {ref.mean():.4e}  "
        f"ratio {ours.mean() / ref.mean():.3f}"
    )
    print(
        f"event sizes: {s1.size} vs {s2.size} events; KS D = {ks.statistic:.3f}, "
        f"p = {ks.pvalue:.3g}"
    )

    # cost per time unit of scenes / effects
    Tc = 50.0 if args.quick else 200.0
    variants = [("VE, all effects", "ve_case1i", {}), ("k0-model", "k0_case1i", {})]
    for eff in ("ve_stiffness", "ve_term1", "ve_term2", "ve_term3"):
        variants.append((f"VE without {eff}", "ve_case1i", {eff: False}))
    variants.append(("VE with keep_denominator", "ve_case1i", {"keep_denominator": True}))
    variants.append(("VE without roller", "ve_case1i", {"roller": False}))
    print(f"\ncost per time unit ({Tc:g} time units after a 500 transient; each compiled once)")
    print(f"{'variant':<30}{'ms / time unit':>16}{'steps / tu':>12}{'vs VE':>8}")
    base = None
    for label, preset, eff in variants:
        sc = load_scene(preset)
        sc.run.transient = 500.0
        for k, v in eff.items():
            setattr(sc.effects, k, v)
        w0 = simulate(sc, duration=dt)
        pr, _ = build_problem(sc)
        pr = dataclasses.replace(pr, y0=w0.state, t0=w0.t_end)
        nn = int(round(Tc / dt))
        w = time.perf_counter()
        s = integrate(pr, grid_t0=w0.t_end, dt=dt, k_start=1, k_stop=nn + 1)
        el = (time.perf_counter() - w) / Tc * 1e3
        base = base or el
        print(f"{label:<30}{el:>16.2f}{s.stats.steps / Tc:>12.1f}{el / base:>8.2f}")


if __name__ == "__main__":
    main()
