"""Largest Lyapunov exponent from the equations: two nearby trajectories, renormalised.

Method (paper, sec. 3.2.1; Benettin et al., Meccanica 15, 9 (1980)): evolve a reference
trajectory and a neighbour at Euclidean distance ``d0`` over intervals ``Delta t``; after each
interval record ``log(d(Delta t) / d0)`` and pull the neighbour back to distance ``d0`` along
the evolved difference vector. Then

    lambda = (1 / (K Delta t)) sum_{k=1}^{K} log(d_k(Delta t) / d0).

Both trajectories are integrated as ONE system of twice the size (block-diagonal Jacobian, so
the band is unchanged) by the same integrator as the simulation: they share every step size,
so their discretisation errors are nearly identical and their difference follows the
linearised flow, even with ``d0`` far below the tolerance times the state's size.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .integrators import rodas
from .integrators.base import IntegratorStats, Problem, SampledSolution, integrate
from .terms import IP_NSTATE, IP_PAIR


@dataclasses.dataclass
class LyapunovRun:
    """Samples of the reference trajectory plus the exponent and its convergence history.

    ``history[k]`` is the estimate after ``k + 1`` renormalisations; ``interval`` is
    ``Delta t``; ``state`` the final reference state.
    """

    solution: SampledSolution
    lle: float
    history: np.ndarray
    interval: float

    def to_dict(self) -> dict:
        return {"lle": self.lle, "interval": self.interval, "n_renorm": int(self.history.size)}


def _concat(parts: list[SampledSolution], n: int, status: int, stats: np.ndarray):
    first = parts[0]
    obs = np.concatenate([s.obs for s in parts])
    site = np.concatenate([s.site for s in parts])
    fields = np.concatenate([s.fields for s in parts])[:, :n] if first.fields.size else first.fields
    last = parts[-1]
    return SampledSolution(
        grid_t0=first.grid_t0,
        dt=first.dt,
        k_start=first.k_start,
        k_stop=last.k_stop,
        obs=obs,
        site=site,
        fields=fields,
        y=last.y[:n].copy(),
        t=last.t,
        h=last.h,
        stats=IntegratorStats.from_array(stats),
        status=status,
        where=last.where,
    )


def lle_run(
    problem: Problem,
    *,
    grid_t0: float,
    dt: float,
    k_start: int,
    k_stop: int,
    renorm_every: int,
    d0: float = 1e-7,
    seed: int = 0,
    site_cols: np.ndarray | None = None,
    decim: int = 0,
    on_chunk: Callable[[float], None] | None = None,
) -> LyapunovRun:
    """Integrate ``problem`` with a neighbour, renormalising every ``renorm_every`` samples.

    Sampling as in :func:`simulator.integrators.base.integrate`. ``d0`` is the Euclidean
    distance after each renormalisation (small against the attractor, large against
    round-off); ``seed`` picks the first direction. On a failure or Ctrl-C the partial
    :class:`LyapunovRun` is attached to the exception / returned with the failure status.
    """
    n = problem.y0.size
    rng = np.random.default_rng(seed)
    u = rng.normal(size=n)
    u *= d0 / np.linalg.norm(u)
    z = np.concatenate([problem.y0, problem.y0 + u])
    ip = problem.ip.copy()
    ip[IP_PAIR] = 1
    ip[IP_NSTATE] = n
    t = problem.t0
    h = 0.0
    logs: list[float] = []
    parts: list[SampledSolution] = []
    stats = np.zeros(5, dtype=np.int64)
    k = k_start
    status = rodas.OK

    def _result() -> LyapunovRun:
        interval = renorm_every * dt
        hist = np.cumsum(logs) / (interval * np.arange(1, len(logs) + 1)) if logs else np.zeros(0)
        lle = float(hist[-1]) if hist.size else float("nan")
        sol = _concat(parts, n, status, stats) if parts else None
        return LyapunovRun(solution=sol, lle=lle, history=hist, interval=interval)

    while k < k_stop:
        k_end = min(k + renorm_every, k_stop)
        pr = dataclasses.replace(problem, ip=ip, y0=z, t0=t)
        try:
            seg = integrate(
                pr,
                grid_t0=grid_t0,
                dt=dt,
                k_start=k,
                k_stop=k_end,
                site_cols=site_cols,
                decim=decim,
                h0=h,
                on_chunk=on_chunk,
            )
        except KeyboardInterrupt as exc:
            if getattr(exc, "partial", None) is not None:
                parts.append(exc.partial)
            status = -1
            exc.partial = _result()
            raise
        stats += np.array(list(seg.stats.to_dict().values()), dtype=np.int64)
        parts.append(seg)
        if seg.status != rodas.OK:
            status = seg.status
            return _result()
        z = seg.y.copy()
        t, h = seg.t, seg.h
        diff = z[n:] - z[:n]
        d = float(np.linalg.norm(diff))
        if k_end - k == renorm_every:
            logs.append(np.log(d / d0))
        z[n:] = z[:n] + diff * (d0 / d)
        k = k_end
    return _result()
