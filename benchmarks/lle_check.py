"""Is the simulator's largest Lyapunov exponent a method artefact? Two methods, several settings.

For the Table I cases k0_case2i (paper LLE 0.27), k0_case2ii (0.35) and ve_case1ii (0.16):
after the preset's transient, the LLE of the equations from

* the two-trajectory method of the paper (:func:`simulator.lyapunov.lle_run`: a neighbour at
  Euclidean distance d0, pulled back every Delta t, both copies in one Rodas5P system), at
  several d0 and Delta t;
* the tangent-linear equation (:func:`simulator.lyapunov.lle_tangent`: d xi/dt = J(y) xi with
  the analytic banded Jacobian, integrated with the trajectory by scipy's LSODA, an
  independent integrator; no d0, no saturation), at two Delta t.

Every run starts from the same post-transient state and discards its first 10 time units
(alignment with the unstable direction). The table gives the running estimate at a few
times (the convergence history), a batch-means standard error (10 batches) and the wall time.

Usage: ``python benchmarks/lle_check.py [--quick] [--cases a,b] [--json out.json]``
(full: about 40 min on one core; --quick: about 2 min, short runs, not converged).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import numpy as np

from simulator.integrators.base import integrate
from simulator.lyapunov import lle_run, lle_tangent
from simulator.run import build_problem
from simulator.scene import load_scene

PAPER = {"k0_case2i": 0.270, "k0_case2ii": 0.350, "ve_case1ii": 0.160}
CHECKPOINTS = (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0)
DISCARD_TIME = 10.0


def after_transient(name: str):
    """The preset's problem started from its state after ``run.transient`` (as simulate)."""
    scene = load_scene(name)
    prob, _ = build_problem(scene)
    tr = scene.run.transient
    n_tr = max(int(math.ceil(tr)), 1)
    sol = integrate(prob, grid_t0=0.0, dt=tr / n_tr, k_start=0, k_stop=n_tr + 1)
    return dataclasses.replace(prob, y0=sol.y.copy(), t0=sol.t), scene.run.dt


def batch_se(logs: np.ndarray, interval: float, nb: int = 10) -> float:
    m = logs.size // nb
    if m < 1:
        return math.nan
    rates = logs[: m * nb].reshape(nb, m).sum(1) / (m * interval)
    return float(rates.std(ddof=1) / math.sqrt(nb))


def history_at(hist: np.ndarray, interval: float) -> dict:
    out = {}
    for c in CHECKPOINTS:
        k = int(round(c / interval))
        if 1 <= k <= hist.size:
            out[f"{c:g}"] = float(hist[k - 1])
    return out


def two_trajectory(prob, dt, T, interval, d0):
    every = max(int(round(interval / dt)), 1)
    disc = int(round(DISCARD_TIME / (every * dt)))
    n = int(round((T + DISCARD_TIME) / dt))
    t0 = time.perf_counter()
    r = lle_run(  # samples 1..n after t0: renormalised at t0 + k every dt, as lle_tangent
        prob,
        grid_t0=prob.t0,
        dt=dt,
        k_start=1,
        k_stop=n + 1,
        renorm_every=every,
        d0=d0,
        discard=disc,
    )
    wall = time.perf_counter() - t0
    return dict(
        method="two-trajectory",
        d0=d0,
        interval=every * dt,
        T=float(r.history.size * every * dt),
        lle=r.lle,
        se=batch_se(r.logs, every * dt),
        history=history_at(r.history, every * dt),
        wall_s=wall,
    )


def tangent(prob, T, interval):
    disc = int(round(DISCARD_TIME / interval))
    t0 = time.perf_counter()
    r = lle_tangent(prob, duration=T + DISCARD_TIME, interval=interval, discard=disc)
    wall = time.perf_counter() - t0
    return dict(
        method="tangent (LSODA)",
        d0=None,
        interval=interval,
        T=float(r.logs.size * interval),
        lle=r.lle,
        se=batch_se(r.logs, interval),
        history=history_at(r.history, interval),
        wall_s=wall,
        min_v=r.min_v,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (about 2 min)")
    ap.add_argument("--cases", default=",".join(PAPER), help="comma-separated presets")
    ap.add_argument("--json", default=None, help="write the rows to this JSON file")
    ap.add_argument("--long", type=float, default=None, help="length of the main runs")
    a = ap.parse_args()
    t_long = a.long or (100.0 if a.quick else 3000.0)
    t_short = 50.0 if a.quick else 1000.0
    rows = []
    for name in a.cases.split(","):
        prob, dt = after_transient(name)
        runs = [
            ("2traj", t_long, 1.0, 1e-7),
            ("tan", t_long, 1.0, None),
            ("2traj", t_short, 0.1, 1e-7),
            ("2traj", t_short, 1.0, 1e-10),
            ("2traj", t_short, 1.0, 1e-4),
            ("2traj", t_short, 10.0, 1e-7),
            ("tan", t_short, 10.0, None),
        ]
        if a.quick:
            runs = runs[:4]
        for kind, T, iv, d0 in runs:
            row = two_trajectory(prob, dt, T, iv, d0) if kind == "2traj" else tangent(prob, T, iv)
            row["case"] = name
            row["paper"] = PAPER.get(name)
            rows.append(row)
            hist = "  ".join(f"{k}:{v:.4f}" for k, v in row["history"].items())
            print(
                f"{name:11s} {row['method']:16s} d0={row['d0']!s:6s}"
                f" dt_renorm={row['interval']:<5g} T={row['T']:<6g}"
                f" LLE={row['lle']:8.4f} +- {row['se']:.4f}"
                f" (paper {row['paper']})  wall {row['wall_s']:6.1f} s   history {hist}",
                flush=True,
            )
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
