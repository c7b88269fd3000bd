"""Catalogue statistics of AE hits: distributions, b-value, waiting times, Omori, productivity.

A table of hits (one row per hit, the columns of :func:`aetools.hits.detect_hits`) is an event
catalogue like an earthquake catalogue, and the statistics of statistical seismology apply
(Baro et al., "Statistical similarity between the compression of a porous material and
earthquakes", PRL 110, 088702, 2013). :func:`catalogue_statistics` computes them all and
:func:`plot_catalogue` draws them. Definitions, formulas and sources: ``docs/catalogue.md``.

Conventions (dB, amplitude and energy exponents)
------------------------------------------------
AE practice takes the "magnitude" of a hit as ``m = A_dB / 20 = log10(A / 1 uV)`` (Pollock
1973; Colombo, Main & Forde 2003; Shiotani et al. 2001), so the Gutenberg-Richter law
``N(>= m) ~ 10^(-b m)`` reads ``N(>= A) ~ A^-b``: the amplitude *density* is
``p(A) ~ A^-(1 + b)``, i.e. the amplitude exponent is ``alpha_A = 1 + b``. If the energy scales
as ``E ~ A^2`` (fixed waveform shape), ``N(>= E) ~ E^(-b/2)`` and the energy density exponent is
``epsilon = 1 + b / 2``. Both are reported next to the directly fitted exponents, so a mismatch
(``E`` not ``~ A^2``, or no power law) is visible rather than assumed away.

"Not determinable"
------------------
A statistic that the catalogue cannot support (too few hits, no span, a degenerate fit) is the
string ``"not determinable: <reason>"`` in place of its number, in the result and the JSON.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize, special, stats

from aetools.distributions import log_binned_distribution, log_edges
from aetools.errors import (
    ColumnNotFoundError,
    EmptyInputError,
    FitError,
    NonFiniteError,
    NonNumericError,
    ParameterError,
)
from aetools.result import to_jsonable

logger = logging.getLogger(__name__)

__all__ = [
    "CatalogueStatistics",
    "catalogue_statistics",
    "not_determinable",
    "plot_catalogue",
    "synthetic_catalogue",
]

#: Columns every catalogue needs (units: s, V, dB_AE, eu = 1e-14 V^2 s, s).
REQUIRED_COLUMNS = ("time", "amplitude", "amplitude_db", "energy", "duration")
#: 1 eu (energy unit of AE systems) in V^2 s.
EU = 1e-14
LOG10E = math.log10(math.e)


def not_determinable(reason: str) -> str:
    """The value of a statistic the catalogue cannot support."""
    return f"not determinable: {reason}"


def _nd(x: Any) -> bool:
    return isinstance(x, str) and x.startswith("not determinable")


# --------------------------------------------------------------------------------------------
# The one call site of the power-law fit engine (aetools.fits): switch engines here.
# --------------------------------------------------------------------------------------------


def _power_law(x: np.ndarray, xmin: float, xmax: float = np.inf) -> dict[str, Any]:
    """ML power law ``p(x) ~ x^-alpha`` on ``[xmin, xmax]`` (``xmax = inf``: unbounded,
    ``alpha = 1 + n / sum log(x / xmin)``) by the fit engine's
    :func:`~aetools.fits.fit_power_law`. Raises :class:`~aetools.errors.FitError` when the
    engine cannot fit."""
    from aetools.fits import fit_power_law

    f = fit_power_law(x, xmin, xmax)
    return {
        "alpha": float(f.alpha),
        "stderr": float(f.stderr),
        "xmin": float(f.xmin),
        "xmax": float(f.xmax),
        "n": int(f.n),
    }


def _tail_law(x: np.ndarray, *, min_events: int, seed: int, n_boot: int = 100):
    """The tail of ``x`` by the fit engine's :func:`~aetools.fits.fit`: the
    Clauset-Shalizi-Newman unbounded power law (``method="csn"``: ``xmin`` by minimal KS
    distance over every distinct value with ``>= min_events`` values above), then every
    candidate law on ``[xmin, max(x)]`` (``method="bounded"``: the nested likelihood-ratio
    tests power law vs exponential cutoff and vs two power laws, Vuong's test against a
    lognormal, the bootstrap goodness of fit). Returns ``(csn, bounded)``
    (:class:`~aetools.fits.DistributionFit`); raises :class:`~aetools.errors.FitError`."""
    from aetools.fits import fit

    csn = fit(x, method="csn", csn_min_tail=min_events, gof_n_boot=0, seed=seed)
    bounded = fit(x, xmin=csn.xmin, n_boot=n_boot, seed=seed)
    return csn, bounded


# --------------------------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------------------------


@dataclass
class DistributionStatistic:
    """Distribution of one hit feature and its power-law fit.

    Attributes
    ----------
    quantity, unit
        Column name and its unit.
    n
        Positive finite values.
    density
        Log-binned normalised density (``counts / (n * width)``): ``centers``, ``density``,
        ``counts``, ``edges``.
    fit
        The tail law (:func:`distribution_statistic`, ``docs/catalogue.md``): ``law``
        (``power_law``, or the law that beat it when the tail bends), ``alpha``, ``stderr``,
        ``ci_low``/``ci_high`` (95 %), ``xmin`` (Clauset-Shalizi-Newman), ``xmax`` (the largest
        event), ``n``, ``ks``, ``criterion`` (the rule and its source), ``bends``,
        ``verdict``, ``tests`` (the engine's p-values), ``gof_p`` and ``curve`` (the fitted
        density over ``[xmin, xmax]``, on the normalisation of ``density``); or "not
        determinable: ..." / "no power law: ...".
    exponent_vs_xmin
        Unbounded ML exponent ``alpha(xmin) = 1 + n / sum log(x / xmin)`` and its SE
        ``(alpha - 1) / sqrt(n)`` against the lower cut-off (Clauset et al. 2009; Baro et al.
        2013, Fig. 1 inset): ``xmin``, ``alpha``, ``stderr``, ``n``.
    """

    quantity: str
    unit: str
    n: int
    density: dict[str, Any] | str
    fit: dict[str, Any] | str
    exponent_vs_xmin: dict[str, Any] | str

    def to_dict(self) -> dict[str, Any]:
        return to_jsonable(self.__dict__)


@dataclass
class CatalogueStatistics:
    """Everything :func:`catalogue_statistics` computes; ``to_dict()`` is JSON-ready.

    Attributes
    ----------
    n_hits
        Hits analysed (after the channel filter).
    channels
        Channels present in the analysed hits (empty when there is no ``channel`` column).
    duration_s
        Observation time ``t_end - t_first`` (s).
    options
        The options the statistics ran with.
    distributions
        ``"energy"``, ``"amplitude"``, ``"duration"`` -> :class:`DistributionStatistic`.
    b_value
        Aki-Utsu b-value from ``amplitude_db`` with binning correction, completeness, SEs,
        the exact discretised MLE, the frequency-magnitude distribution and the exponent
        conventions.
    improved_b
        Shiotani's improved b-value ``Ib`` over a moving window of hits.
    waiting_times
        One entry per energy threshold: raw and rate-rescaled densities, rate, CV, KS test
        against the exponential (Poisson) law.
    omori
        Aftershock rate after mainshocks stacked per mainshock energy class, with Omori-Utsu fit.
    productivity
        Mean number of aftershocks per mainshock energy class and its exponent.
    bath
        Energy ratio mainshock / largest aftershock (Bath's law) and the magnitude gap.
    afra
        AF-RA scatter and the tensile / shear counts.
    notes
        Anything the caller should know (sorted input, several channels, ...).
    """

    n_hits: int
    channels: list[Any]
    duration_s: float
    options: dict[str, Any]
    distributions: dict[str, DistributionStatistic]
    b_value: dict[str, Any]
    improved_b: dict[str, Any]
    waiting_times: dict[str, Any]
    omori: dict[str, Any]
    productivity: dict[str, Any]
    bath: dict[str, Any]
    afra: dict[str, Any]
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return to_jsonable(
            {
                "schema": "aetools.catalogue",
                "schema_version": "1.1",
                "n_hits": self.n_hits,
                "channels": self.channels,
                "duration_s": self.duration_s,
                "options": self.options,
                "distributions": self.distributions,
                "b_value": self.b_value,
                "improved_b": self.improved_b,
                "waiting_times": self.waiting_times,
                "omori": self.omori,
                "productivity": self.productivity,
                "bath": self.bath,
                "afra": self.afra,
                "notes": self.notes,
            }
        )


# --------------------------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------------------------


def _validate(hits: Any, channel: Any) -> tuple[pd.DataFrame, list[str]]:
    if not isinstance(hits, pd.DataFrame):
        raise ParameterError(f"hits must be a pandas DataFrame, got {type(hits).__name__}")
    missing = [c for c in REQUIRED_COLUMNS if c not in hits.columns]
    if missing:
        raise ColumnNotFoundError(
            f"hit table lacks column(s) {', '.join(missing)}; catalogue statistics need "
            f"{', '.join(REQUIRED_COLUMNS)} (units s, V, dB_AE, eu, s)",
            column=missing[0],
        )
    notes: list[str] = []
    df = hits
    if len(df) == 0:
        raise EmptyInputError("the hit table is empty: no hits to analyse")
    if channel is not None:
        if "channel" not in df.columns:
            raise ColumnNotFoundError(
                "channel filter given but the hits have no column", column="channel"
            )
        df = df[df["channel"] == channel]
        if len(df) == 0:
            raise EmptyInputError(f"no hits on channel {channel!r}")
    cols = list(REQUIRED_COLUMNS)
    for c in cols:
        if not pd.api.types.is_numeric_dtype(df[c]):
            raise NonNumericError(f"hit column must be numeric, got dtype {df[c].dtype}", column=c)
    for c in ("time", "amplitude_db", "energy"):
        v = df[c].to_numpy(dtype=float)
        bad = ~np.isfinite(v)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            raise NonFiniteError(f"hit column {c!r} has a non-finite value", row=j, column=c)
    t = df["time"].to_numpy(dtype=float)
    if t.size > 1 and np.any(np.diff(t) < 0):
        df = df.sort_values("time", kind="mergesort")
        notes.append("hits were not in time order: sorted by arrival time")
    if "channel" in df.columns and df["channel"].nunique() > 1 and channel is None:
        notes.append(
            f"{df['channel'].nunique()} channels pooled: one source event recorded on several "
            "channels counts once per channel (pass channel= to analyse one)"
        )
    return df.reset_index(drop=True), notes


# --------------------------------------------------------------------------------------------
# Distributions
# --------------------------------------------------------------------------------------------


def _density_dict(x: np.ndarray, bins_per_decade: int) -> dict[str, Any]:
    d = log_binned_distribution(x, bins_per_decade=bins_per_decade, quantity="x")
    n = max(d.n_total, 1)
    return {
        "edges": d.edges,
        "centers": d.centers,
        "counts": d.counts,
        "density": d.counts / (n * d.widths),
        "n": d.n_total,
    }


#: The rule that chooses the fitted range (JSON ``criterion``, the figure, ``docs/catalogue.md``).
TAIL_CRITERION = (
    "Clauset-Shalizi-Newman: xmin by minimal KS distance over every distinct value with >= {m} "
    "hits above, unbounded ML power law from xmin to the largest event (Clauset, Shalizi & "
    "Newman, SIAM Rev. 51, 661, 2009; as Baro et al., PRL 110, 088702, 2013); the tail "
    "[xmin, largest event] is tested for a bend by the fit engine: nested likelihood-ratio "
    "tests with parametric bootstrap, power law vs exponential cutoff and vs two power laws "
    "(Holm at {level:g}), Vuong's test vs a lognormal, bootstrap KS goodness of fit"
)
#: Appended to the criterion when the tail bends.
BEND_CRITERION = "; the tail bends: the bounded fit of the law that beat the power law is reported"


def _unbounded_curve(alpha: float, xmin: float, xmax: float, weight: float, n_points: int = 60):
    """``weight (alpha - 1) / xmin (x / xmin)^-alpha`` on ``[xmin, xmax]``: the unbounded power
    law's density times the fraction of the data above ``xmin``, comparable with
    :func:`_density_dict`'s density."""
    xs = np.geomspace(xmin, xmax, n_points)
    return {"x": xs, "density": weight * (alpha - 1.0) / xmin * (xs / xmin) ** -alpha}


def _single_law_words(tests: dict[str, float], bounded) -> str:
    """The verdict of an unbending tail; the engine's notes (a lognormal that fits as well, a
    second law that fails the stage rule) are kept, its bounded exponent is not repeated."""
    words = {"cutoff_p": "an exponential cutoff", "two_stage_p": "a second power law"}
    bits = [f"{w} p = {tests[k]:.3g}" for k, w in words.items() if k in tests]
    notes = bounded.verdict.split("; ")[1:]
    return (
        "a single power law from xmin to the largest event"
        + (f" (no extension improves it: {', '.join(bits)})" if bits else "")
        + "".join(f"; {n}" for n in notes)
    )


def _tail_fit(x: np.ndarray, min_events: int, seed: int) -> dict[str, Any] | str:
    """The ``fit`` of :class:`DistributionStatistic`; the rule: :func:`distribution_statistic`."""
    n = x.size
    try:
        csn, bd = _tail_law(x, min_events=min_events, seed=seed)
    except FitError as exc:
        return not_determinable(str(exc))
    xmax = float(np.max(x))
    level = bd.settings.get("level", 0.05)
    criterion = TAIL_CRITERION.format(m=min_events, level=level)
    where = (
        f"above the Clauset-Shalizi-Newman xmin = {csn.xmin:.4g} ({csn.n} of {n} hits, up to "
        f"the largest, {xmax:.4g})"
    )
    if not bd.is_power_law:
        reason = bd.reason or "no law could be fitted"
        if bd.decades < bd.settings.get("min_decades", 1.0) and bd.law is not None:
            return not_determinable(f"{where}: {reason}")
        return f"no power law: {where}: {reason}"
    tests = {}
    for first, second, key in (
        ("power_law", "cutoff", "cutoff_p"),
        ("power_law", "broken", "two_stage_p"),
        ("power_law", "lognormal", "lognormal_vuong_p"),
    ):
        t = bd.test(first, second)
        if t is not None:
            tests[key] = float(t.p_value)
    out: dict[str, Any] = {
        "law": bd.chosen,
        "xmin": float(csn.xmin),
        "xmax": xmax,
        "n": int(csn.n),
        "ks": float(csn.gof_ks),
        "criterion": criterion,
        "bends": bd.chosen != "power_law",
        "verdict": bd.verdict if bd.chosen != "power_law" else _single_law_words(tests, bd),
        "tests": tests,
        "gof_ks": float(bd.gof_ks),
        "gof_p": float(bd.gof_p),
        "parameters": bd.law.parameters(),
    }
    if bd.chosen == "power_law":
        a, se = csn.exponents["alpha"], csn.stderr["alpha"]
        out.update(alpha=a, stderr=se, ci_low=a - 1.96 * se, ci_high=a + 1.96 * se)
        out["parameters"] = {"alpha": a}
        out["curve"] = _unbounded_curve(a, csn.xmin, xmax, csn.n / n)
        return out
    # the tail bends: the exponent below the bend (alpha of the cutoff law, alpha1 of two)
    key = "alpha" if "alpha" in bd.exponents else "alpha1"
    a, se = bd.exponents[key], bd.stderr[key]
    lo, hi = bd.intervals[key]
    out.update(alpha=a, stderr=se, ci_low=lo, ci_high=hi)
    out["criterion"] += BEND_CRITERION
    out["reason"] = f"the tail bends: {bd.verdict}"
    out["unbounded_power_law"] = {"alpha": csn.exponents["alpha"], "stderr": csn.stderr["alpha"]}
    xs = np.geomspace(csn.xmin, xmax, 60)
    out["curve"] = {"x": xs, "density": bd.model_density(xs) / n}
    return out


def distribution_statistic(
    x: np.ndarray,
    quantity: str,
    unit: str,
    *,
    min_events: int = 50,
    bins_per_decade: int = 10,
    xmin_per_decade: int = 5,
    seed: int = 0,
) -> DistributionStatistic:
    """Log-binned density, the tail's power law and the exponent against the lower cut-off, for
    one positive quantity.

    The range is chosen as the AE-catalogue literature does (Baro et al., PRL 110, 088702,
    2013; Clauset, Shalizi & Newman, SIAM Rev. 51, 661, 2009): an unbounded power law from a
    lower cut-off ``xmin`` (minimal KS distance over every distinct value with at least
    ``min_events`` values above; the fit engine's ``method="csn"``) up to the largest event,
    exponent ``alpha = 1 + n / sum log(x / xmin)`` with SE ``(alpha - 1) / sqrt(n)``. Unless
    the tail bends: the fit engine fits every candidate law on ``[xmin, max x]`` and when an
    exponential cutoff or a second power law wins its nested likelihood-ratio test (parametric
    bootstrap), that bounded fit is reported (``bends = True``, ``reason``; ``alpha`` the
    exponent below the bend). A lognormal that beats the power law (Vuong), a rejected
    goodness of fit or a tail of less than a decade is "no power law" / "not determinable".
    Values are treated as continuous (hit durations are whole samples: the continuous MLE is
    accurate above a few samples; Clauset et al. 2009, sec. 3.1).
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x) & (x > 0)]
    n = int(x.size)
    if n == 0:
        r = not_determinable(f"no positive {quantity} values")
        return DistributionStatistic(quantity, unit, 0, r, r, r)
    dens = _density_dict(x, bins_per_decade)
    if n < min_events:
        r = not_determinable(f"{n} hits, a power-law fit needs at least {min_events}")
        return DistributionStatistic(quantity, unit, n, dens, r, r)
    f = _tail_fit(x, min_events, seed)
    xs = np.sort(x)
    top = xs[n - min_events]  # the highest cut-off that leaves min_events values
    if top > xs[0]:
        grid = log_edges(xs[0], top, xmin_per_decade)
        grid = grid[(grid >= xs[0]) & (grid <= top)]
        if grid.size == 0 or grid[0] > xs[0]:
            grid = np.concatenate([[xs[0]], grid])
        rows = []
        for xm in grid:
            try:
                g = _power_law(x, float(xm), np.inf)
            except FitError:
                continue
            rows.append((float(xm), g["alpha"], g["stderr"], g["n"]))
        if rows:
            a = np.array(rows)
            ev = {"xmin": a[:, 0], "alpha": a[:, 1], "stderr": a[:, 2], "n": a[:, 3].astype(int)}
        else:
            ev = not_determinable("no lower cut-off gives a fit")
    else:
        ev = not_determinable(f"the top {min_events} values are all equal")
    return DistributionStatistic(quantity, unit, n, dens, f, ev)


# --------------------------------------------------------------------------------------------
# b-value
# --------------------------------------------------------------------------------------------


def aki_utsu_b(m: np.ndarray, mc: float, dm: float) -> float:
    """Aki-Utsu maximum-likelihood b-value with Utsu's binning correction.

    ``b = log10(e) / (mean(m) - (mc - dm / 2))`` over the magnitudes ``m >= mc`` (binned to
    ``dm``; ``dm = 0`` gives Aki's 1965 estimator of continuous magnitudes).
    """
    return LOG10E / (float(np.mean(m)) - (mc - dm / 2.0))


def discrete_mle_b(m: np.ndarray, mc: float, dm: float) -> float:
    """Exact MLE of b for magnitudes on the grid ``mc + k dm`` (Tinti & Mulargia 1987).

    The binned magnitudes are geometric in ``k`` with ratio ``q = 10^(-b dm)``; the MLE is
    ``b = log10(1 + dm / (mean(m) - mc)) / dm``.
    """
    return math.log10(1.0 + dm / (float(np.mean(m)) - mc)) / dm


def shi_bolt_se(m: np.ndarray, b: float) -> float:
    """Shi & Bolt (1982) standard error ``2.30 b^2 sqrt(sum (m - mean)^2 / (n (n - 1)))``."""
    n = m.size
    return float(math.log(10.0) * b * b * math.sqrt(np.sum((m - m.mean()) ** 2) / (n * (n - 1))))


def _gof_residual(k: np.ndarray, counts: np.ndarray, j: int, dm: float) -> tuple[float, float]:
    """Wiemer & Wyss (2000) goodness of fit R (%) of the GR law fitted from bin ``j`` up."""
    kk, cc = k[j:], counts[j:]
    nc = cc.sum()
    m = kk * dm
    mean_m = float(np.sum(m * cc) / nc)
    b = LOG10E / (mean_m - (m[0] - dm / 2.0))
    cum_obs = np.cumsum(cc[::-1])[::-1]
    cum_syn = nc * 10.0 ** (-b * (m - m[0]))
    return float(100.0 - 100.0 * np.sum(np.abs(cum_obs - cum_syn)) / np.sum(cum_obs)), b


def b_value_statistic(
    amplitude_db: np.ndarray,
    *,
    db_bin: float = 1.0,
    mc_db: float | None = None,
    mc_method: str = "max",
    min_events: int = 50,
) -> dict[str, Any]:
    """b-value of the amplitudes in dB (AE magnitude ``m = A_dB / 20``).

    Method: amplitudes are binned to ``db_bin`` dB (``dm = db_bin / 20``); the magnitude of
    completeness ``m_c`` is the maximum-curvature estimate (the most populated bin; Wiemer &
    Wyss 2000; ``mc_method="maxc"``), the goodness-of-fit estimate (the lowest ``m_c`` whose
    GR fit explains the cumulative counts above it with residual ``R >= 95 %``, else 90 %;
    Wiemer & Wyss 2000; ``"gof"``, falling back to maximum curvature when no level is
    reached), or, by default (``"max"``), the larger of the two: maximum curvature misses a
    gradual roll-off, and the goodness of fit can accept a first bin that a threshold cuts
    in half (a sharp AE threshold inside a bin), which biases b low. On ``m >= m_c``:
    Aki-Utsu ``b = log10(e) / (mean(m) - (m_c - dm/2))``, Shi & Bolt's SE, Aki's ``b/sqrt(n)``
    and the exact discretised MLE (Tinti & Mulargia 1987) as a check of the binning correction.
    """
    if not db_bin > 0:
        raise ParameterError(f"db_bin must be > 0 dB, got {db_bin!r}")
    if mc_method not in ("max", "gof", "maxc"):
        raise ParameterError(f"mc_method must be 'max', 'gof' or 'maxc', got {mc_method!r}")
    a = np.asarray(amplitude_db, dtype=float)
    dm = db_bin / 20.0
    out: dict[str, Any] = {
        "magnitude": "m = amplitude_db / 20 = log10(A / 1 uV)",
        "db_bin": db_bin,
        "dm": dm,
        "n": int(a.size),
    }
    if a.size < min_events:
        r = not_determinable(f"{a.size} hits, the b-value needs at least {min_events}")
        out.update(b=r, mc_db=r)
        return out
    k_all = np.round(a / db_bin).astype(np.int64)
    k = np.arange(k_all.min(), k_all.max() + 1)
    counts = np.bincount(k_all - k_all.min(), minlength=k.size)
    out["fmd"] = {
        "amplitude_db": k * db_bin,
        "counts": counts,
        "cumulative": np.cumsum(counts[::-1])[::-1],
    }
    j_maxc = int(np.argmax(counts))
    out["mc_maxc_db"] = float(k[j_maxc] * db_bin)
    gof_r = []
    for j in range(k.size):
        if counts[j:].sum() < min_events:
            break
        if counts[j] > 0:
            gof_r.append((float(k[j] * db_bin), _gof_residual(k, counts, j, dm)[0]))
    gof: dict[str, Any] | str = not_determinable("no candidate m_c reaches R >= 90 %")
    for level in (95.0, 90.0):
        hit = [g for g in gof_r if g[1] >= level]
        if hit:
            gof = {"mc_db": hit[0][0], "R_percent": hit[0][1], "level_percent": level}
            break
    out["mc_gof"] = gof
    out["gof_residuals"] = {"mc_db": [g[0] for g in gof_r], "R_percent": [g[1] for g in gof_r]}
    if mc_db is not None:
        jc = int(round(mc_db / db_bin)) - int(k[0])
        used = "given"
    elif mc_method in ("gof", "max") and not _nd(gof):
        jc = int(round(gof["mc_db"] / db_bin)) - int(k[0])
        used = "goodness of fit (Wiemer & Wyss 2000)"
        if mc_method == "max" and j_maxc > jc:
            jc = j_maxc
            used = "maximum curvature (above the goodness-of-fit m_c; Wiemer & Wyss 2000)"
        elif mc_method == "max":
            used = "goodness of fit (at or above maximum curvature; Wiemer & Wyss 2000)"
    else:
        jc = j_maxc
        used = "maximum curvature (Wiemer & Wyss 2000)"
    jc = max(jc, 0)
    mc = float((k[0] + jc) * db_bin)
    out["mc_db"] = mc
    out["mc_method"] = used
    sel = k_all >= k[0] + jc
    m = k_all[sel] * dm
    nc = int(m.size)
    out["n_above_mc"] = nc
    if nc < min_events:
        out["b"] = not_determinable(f"{nc} hits above m_c = {mc:g} dB, need {min_events}")
        return out
    if np.all(m == m[0]):
        out["b"] = not_determinable(f"all {nc} hits above m_c in one {db_bin:g} dB bin")
        return out
    b = aki_utsu_b(m, mc / 20.0, dm)
    out.update(
        b=b,
        stderr_shi_bolt=shi_bolt_se(m, b),
        stderr_aki=b / math.sqrt(nc),
        b_discrete_mle=discrete_mle_b(m, mc / 20.0, dm),
        b_uncorrected=aki_utsu_b(m, mc / 20.0, 0.0),
        gr_fit_R_percent=_gof_residual(k, counts, jc, dm)[0] if counts[jc] > 0 else None,
        amplitude_exponent_from_b=1.0 + b,
        energy_exponent_from_b=1.0 + b / 2.0,
        convention=(
            "N(>= m) ~ 10^(-b m), m = A_dB/20: amplitude density exponent alpha_A = 1 + b; "
            "with E ~ A^2 energy density exponent epsilon = 1 + b/2"
        ),
    )
    return out


def improved_b_statistic(
    times: np.ndarray,
    amplitude_db: np.ndarray,
    *,
    window: int = 100,
    step: int | None = None,
    alpha1: float = 1.0,
    alpha2: float = 1.0,
) -> dict[str, Any]:
    """Shiotani's improved b-value over a moving window of ``window`` hits.

    ``Ib = (log10 N(mu - alpha1 sigma) - log10 N(mu + alpha2 sigma)) / ((alpha1 + alpha2) sigma)``
    with ``mu``, ``sigma`` the mean and standard deviation of ``amplitude_db`` in the window and
    ``N(w)`` the number of its hits with amplitude ``>= w`` dB (Shiotani, Fujii, Aoki & Amou
    1994; Shiotani, Yuyama, Li & Ohtsu 2001). ``Ib`` is per dB: for a Gutenberg-Richter
    catalogue ``20 Ib = b`` (``m = A_dB / 20``), reported as ``ib_x20``. Each value is dated at
    the last hit of its window (what is known at that time).
    """
    if window < 10:
        raise ParameterError(f"ib window must be >= 10 hits, got {window}")
    step = max(1, window // 5) if step is None else int(step)
    if step < 1:
        raise ParameterError(f"ib step must be >= 1, got {step}")
    out: dict[str, Any] = {"window": window, "step": step, "alpha1": alpha1, "alpha2": alpha2}
    n = amplitude_db.size
    if n < window:
        out["ib"] = not_determinable(f"{n} hits, fewer than one window of {window}")
        return out
    from numpy.lib.stride_tricks import sliding_window_view

    w = sliding_window_view(amplitude_db, window)[::step]
    mu = w.mean(axis=1)
    sd = w.std(axis=1, ddof=1)
    n1 = np.sum(w >= (mu - alpha1 * sd)[:, None], axis=1)
    n2 = np.sum(w >= (mu + alpha2 * sd)[:, None], axis=1)
    ok = (sd > 0) & (n2 > 0)
    ib = np.full(mu.size, np.nan)
    ib[ok] = (np.log10(n1[ok]) - np.log10(n2[ok])) / ((alpha1 + alpha2) * sd[ok])
    t_end = times[np.arange(mu.size) * step + window - 1]
    out.update(time=t_end, ib=ib, ib_x20=20.0 * ib, n_windows=int(mu.size))
    out["ib_x20_mean"] = (
        float(np.nanmean(20.0 * ib))
        if ok.any()
        else not_determinable("no window with spread in amplitude")
    )
    return out


# --------------------------------------------------------------------------------------------
# Waiting times
# --------------------------------------------------------------------------------------------


def default_energy_thresholds(energy: np.ndarray, min_events: int, max_thresholds: int = 5):
    """The smallest energy, then every decade above it that leaves ``min_events`` hits."""
    e = np.sort(energy[energy > 0])
    if e.size == 0:
        return []
    out = [float(e[0])]
    top = e[max(e.size - min_events, 0)]
    k = math.floor(math.log10(e[0])) + 1
    while 10.0**k <= top:
        out.append(10.0**k)
        k += 1
    if len(out) > max_thresholds:
        idx = np.unique(np.round(np.linspace(0, len(out) - 1, max_thresholds)).astype(int))
        out = [out[i] for i in idx]
    return out


def waiting_time_statistic(
    times: np.ndarray,
    energy: np.ndarray,
    thresholds: list[float],
    *,
    min_events: int = 50,
    bins_per_decade: int = 5,
) -> dict[str, Any]:
    """Waiting-time densities above energy thresholds and their rate-rescaled collapse.

    For each threshold ``E_th`` the waiting times ``tau`` between consecutive hits with
    ``E >= E_th`` and the mean rate ``R = 1 / mean(tau)``; the rescaled density
    ``D(x) = D(tau) / R`` of ``x = R tau`` (Corral 2004; Baro et al. 2013, Fig. 2) collapses
    onto one curve if the process is scale invariant, onto ``exp(-x)`` for a Poisson process.
    Reported: the densities (normalised), ``R``, the coefficient of variation
    ``CV = std(tau) / mean(tau)`` (1 for Poisson), the KS distance of ``x`` to the unit
    exponential with its p-value (which ignores that ``R`` was estimated: a lenient test) and
    the shape ``gamma`` of a gamma law fitted to ``x`` by maximum likelihood (Corral 2004:
    ``D(x) ~ x^(gamma - 1) exp(-gamma x)``; 1 for Poisson, < 1 for clustering).
    """
    rows = []
    for th in thresholds:
        sel = energy >= th
        t = times[sel]
        row: dict[str, Any] = {"energy_threshold": float(th), "n_hits": int(t.size)}
        tau = np.diff(t)
        n_zero = int(np.sum(tau <= 0))
        tau = tau[tau > 0]
        row["n_zero_waiting_times"] = n_zero
        if tau.size < min_events:
            row["rate"] = not_determinable(
                f"{tau.size} positive waiting times above {th:.3g} eu, need {min_events}"
            )
            rows.append(row)
            continue
        rate = 1.0 / float(np.mean(tau))
        x = tau * rate
        ks = stats.kstest(x, "expon")
        # Corral's (2004) fit of the collapsed density: a gamma law of shape gamma (1 for
        # Poisson); x has mean 1, so the scale is 1 / gamma. SE from the Fisher information.
        shape, _, _ = stats.gamma.fit(x, floc=0.0)
        shape_se = math.sqrt(shape / (x.size * (shape * float(special.polygamma(1, shape)) - 1.0)))
        row.update(
            gamma_shape=float(shape),
            gamma_shape_stderr=float(shape_se),
            rate=rate,
            cv=float(np.std(tau, ddof=1) / np.mean(tau)),
            ks_exponential=float(ks.statistic),
            ks_pvalue=float(ks.pvalue),
            raw=_density_dict(tau, bins_per_decade),
            rescaled=_density_dict(x, bins_per_decade),
        )
        rows.append(row)
    return {
        "thresholds": rows,
        "reference": "Poisson process: D(x) = exp(-x), x = R tau",
        "bins_per_decade": bins_per_decade,
    }


# --------------------------------------------------------------------------------------------
# Mainshock-aftershock sequences (Baro et al. 2013)
# --------------------------------------------------------------------------------------------


def next_larger_index(energy: np.ndarray) -> np.ndarray:
    """Index of the next event with strictly larger energy (``n`` if none), by a monotone
    stack in O(n)."""
    n = energy.size
    out = np.full(n, n, dtype=np.int64)
    stack: list[int] = []
    e = energy.tolist()
    for i in range(n):
        ei = e[i]
        while stack and e[stack[-1]] < ei:
            out[stack.pop()] = i
        stack.append(i)
    return out


def _range_max(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``max(values[lo:hi])`` for every pair (``hi > lo``), by a sparse table."""
    table = [values]
    length = 1
    while 2 * length <= values.size:
        prev = table[-1]
        table.append(np.maximum(prev[:-length], prev[length:]))
        length *= 2
    span = hi - lo
    level = np.floor(np.log2(np.maximum(span, 1))).astype(np.int64)
    out = np.empty(lo.size)
    for lv in np.unique(level):
        s = level == lv
        tb = table[lv]
        out[s] = np.maximum(tb[lo[s]], tb[hi[s] - (1 << lv)])
    return out


@dataclass
class _Sequences:
    end: np.ndarray  # one past the last aftershock
    n_as: np.ndarray
    t_obs: np.ndarray  # observation time of each sequence
    censored: np.ndarray  # sequence reached the catalogue's end before it ended


def mainshock_sequences(
    times: np.ndarray, energy: np.ndarray, *, window: float | None = None, t_end: float
) -> _Sequences:
    """Every hit as a mainshock; its aftershocks are the following hits up to (not including)
    the next hit of larger energy (Baro et al. 2013), or up to ``window`` seconds after it.

    A sequence that reaches ``t_end`` before it ends is *censored*: its count is a lower bound.
    """
    n = times.size
    nxt = next_larger_index(energy)
    end = nxt.copy()
    t_stop = np.where(nxt < n, times[np.minimum(nxt, n - 1)], t_end) - times
    censored = nxt >= n
    if window is not None:
        wend = np.searchsorted(times, times + window, side="right")
        end = np.minimum(end, wend)
        censored = censored & (times + window > t_end)
        t_stop = np.minimum(t_stop, window)
    idx = np.arange(n)
    return _Sequences(end=end, n_as=end - idx - 1, t_obs=t_stop, censored=censored)


def _omori_integral(a: np.ndarray, u: np.ndarray, c: float, p: float) -> np.ndarray:
    """``int_a^u (t + c)^-p dt`` (zero where ``u <= a``)."""
    u = np.maximum(u, a)
    la, lu = np.log(a + c), np.log(u + c)
    q = 1.0 - p
    if abs(q) < 1e-9:
        return lu - la
    return np.exp(q * la) * np.expm1(q * (lu - la)) / q


@dataclass
class _LagTable:
    edges: np.ndarray
    counts: np.ndarray  # aftershocks per lag bin
    exposure: np.ndarray  # mainshock-seconds observed per lag bin
    n_full: np.ndarray  # mainshocks observed over the whole bin
    part_bin: np.ndarray  # for mainshocks ending inside a bin: which bin ...
    part_t: np.ndarray  # ... and when


def _lag_table(times, seq: _Sequences, ms: np.ndarray, edges: np.ndarray) -> _LagTable:
    counts = np.zeros(edges.size - 1, dtype=np.int64)
    for c0 in range(0, ms.size, 20000):
        i = ms[c0 : c0 + 20000]
        pos = np.searchsorted(times, times[i, None] + edges[None, :], side="left")
        pos = np.minimum(pos, seq.end[i, None])
        counts += np.diff(pos, axis=1).sum(axis=0)
    T = seq.t_obs[ms]
    lo, hi = edges[:-1], edges[1:]
    exposure = np.clip(T[:, None] - lo[None, :], 0.0, (hi - lo)[None, :]).sum(axis=0)
    n_full = (T[:, None] >= hi[None, :]).sum(axis=0)
    b = np.searchsorted(hi, T, side="right")  # bin in which the observation stops
    part = (b < lo.size) & (T > lo[np.minimum(b, lo.size - 1)])
    return _LagTable(edges, counts, exposure, n_full, b[part], T[part])


def fit_omori(tab: _LagTable, *, min_aftershocks: int = 30) -> dict[str, Any] | str:
    """Omori-Utsu rate ``r(t) = mu + K / (t + c)^p`` fitted by Poisson maximum likelihood on
    the binned, exposure-weighted lags (the binned form of Ogata's 1983 likelihood).

    Each lag bin's expected count is the sum over mainshocks of the integral of ``r(t)`` over
    the part of the bin in which the mainshock was observed. For fixed ``(p, c)`` the
    likelihood is maximised over ``(K, mu >= 0)`` by EM (a two-component Poisson mixture),
    the profile over ``(p, log c)`` by Nelder-Mead from the best point of a grid. The SE of
    ``p`` is from the observed information (numerical Hessian in ``p, log c, log K, log mu``);
    ``mu`` is dropped when it explains under one event, ``c`` is fixed (and so reported) when
    it lies below a tenth of the first lag bin, where the likelihood is flat in it.
    """
    n_tot = int(tab.counts.sum())
    if n_tot < min_aftershocks:
        return not_determinable(f"{n_tot} aftershocks with positive lag, need {min_aftershocks}")
    if np.count_nonzero(tab.counts) < 4:
        return not_determinable("aftershocks in fewer than 4 lag bins")
    lo, hi = tab.edges[:-1], tab.edges[1:]
    nb = tab.counts.astype(float)
    pos = nb > 0
    x_time = tab.exposure  # integral of a constant rate: the background's weight per bin
    sx = float(np.sum(x_time))

    def omori_weight(p: float, c: float) -> np.ndarray:
        y = tab.n_full * _omori_integral(lo, hi, c, p)
        if tab.part_bin.size:
            y = y + np.bincount(
                tab.part_bin,
                weights=_omori_integral(lo[tab.part_bin], tab.part_t, c, p),
                minlength=lo.size,
            )
        return y

    def nll_of(y, K, mu):
        lam = K * y + mu * x_time
        if not np.all(np.isfinite(lam)) or np.any(lam[pos] <= 0):
            return 1e300
        return float(np.sum(lam) - np.sum(nb[pos] * np.log(lam[pos])))

    def profile(p: float, logc: float, with_mu: bool) -> tuple[float, float, float]:
        """min over (K, mu >= 0) of the negative log-likelihood at (p, c).

        With the identity link the fitted total equals the observed one, so
        ``lambda_b = n (w y_b / sum y + (1 - w) x_b / sum x)`` and the likelihood is concave
        in the single weight ``w`` in [0, 1] of the Omori component (safeguarded Newton).
        """
        with np.errstate(all="ignore"):
            y = omori_weight(p, math.exp(logc))
            sy = float(np.sum(y))
            if not (np.isfinite(sy) and sy > 0):
                return 1e300, 0.0, 0.0
            w = 1.0
            if with_mu:
                a, dd, n_p = y[pos] / sy, x_time[pos] / sx, nb[pos]

                def grad(w):
                    mix = w * a + (1.0 - w) * dd
                    return float(np.sum(n_p * (a - dd) / mix)), float(
                        -np.sum(n_p * (a - dd) ** 2 / mix**2)
                    )

                if grad(1.0)[0] < 0:
                    lo_w, hi_w = 0.0, 1.0
                    if grad(0.0)[0] <= 0:
                        w = 0.0
                    else:
                        w = 0.5
                        for _ in range(60):
                            g, h = grad(w)
                            if g > 0:
                                lo_w = w
                            else:
                                hi_w = w
                            wn = w - g / h if h < 0 else 0.5 * (lo_w + hi_w)
                            if not lo_w < wn < hi_w:
                                wn = 0.5 * (lo_w + hi_w)
                            if abs(wn - w) < 1e-12:
                                w = wn
                                break
                            w = wn
            K, mu = n_tot * w / sy, n_tot * (1.0 - w) / sx
            return nll_of(y, K, mu), K, mu

    def fit_pc(with_mu: bool, start=None):
        if start is None:
            best = (np.inf, 1.0, math.log(lo[0]))
            for c_try in np.geomspace(lo[0] / 10.0, hi[-1], 12):
                for p_try in np.linspace(0.2, 3.0, 15):
                    v = profile(p_try, math.log(c_try), with_mu)[0]
                    if v < best[0]:
                        best = (v, p_try, math.log(c_try))
            start = best[1:]
        res = optimize.minimize(
            lambda th: profile(th[0], th[1], with_mu)[0],
            start,
            method="Nelder-Mead",
            options={"xatol": 1e-6, "fatol": 1e-8, "maxfev": 600},
        )
        p, logc = float(res.x[0]), float(res.x[1])
        _, K, mu = profile(p, logc, with_mu)
        return p, logc, K, mu

    notes = []
    p, logc, K, mu = fit_pc(True)
    with_mu = mu * sx >= 1.0
    if not with_mu:
        p, logc, K, mu = fit_pc(False, (p, logc))
        notes.append("background rate mu < 1 event over the exposure: fitted with mu = 0")
    fix_c = math.exp(logc) < 0.1 * lo[0]
    if fix_c:
        notes.append(f"c below a tenth of the first lag bin ({lo[0]:.3g} s): not resolved")
    if not K > 0:
        return not_determinable("no Omori decay: a constant rate explains the lags (K = 0)")
    if not 0.0 < p < 5.0:
        return not_determinable(f"no decaying Omori law (p = {p:.3g})")

    def nll(theta):
        q = dict(zip(free, theta, strict=True))
        lc = q.get("logc", logc)
        if max(abs(lc), abs(q["logK"]), abs(q.get("logmu", 0.0))) > 700:
            return 1e300
        with np.errstate(all="ignore"):
            y = omori_weight(q["p"], math.exp(lc))
            return nll_of(y, math.exp(q["logK"]), math.exp(q["logmu"]) if with_mu else 0.0)

    free = ["p", "logK"] + ([] if fix_c else ["logc"]) + (["logmu"] if with_mu else [])
    vals = {"p": p, "logK": math.log(K), "logc": logc, "logmu": math.log(mu) if mu > 0 else 0.0}
    x0 = np.array([vals[f] for f in free])
    hess = _num_hessian(nll, x0)
    try:
        ok = bool(np.all(np.linalg.eigvalsh(hess) > 0))
        cov = np.linalg.inv(hess) if ok else None
    except np.linalg.LinAlgError:
        ok = False
    if not ok:
        return not_determinable("Omori-Utsu likelihood not curved at its maximum (flat in p)")
    se = np.sqrt(np.diag(cov))
    c = math.exp(logc)
    # Likelihood ratio against a constant rate (K = 0; 3 more parameters). The chi-square
    # reference is approximate (K = 0 is on the boundary, c and p are then unidentified).
    with np.errstate(all="ignore"):
        nll_flat = nll_of(np.zeros_like(x_time), 0.0, n_tot / sx)
        nll_best = nll_of(omori_weight(p, c), K, mu)
    lr = max(0.0, 2.0 * (nll_flat - nll_best))
    lr_p = float(stats.chi2.sf(lr, 3))
    if lr_p > 0.01:
        return not_determinable(
            f"the lags are not distinguishable from a constant rate (likelihood ratio "
            f"p-value {lr_p:.2g} > 0.01; best p would be {p:.2f})"
        )
    t_hi = float(hi[np.flatnonzero(tab.exposure > 0)[-1]])  # beyond: no sequence observed
    t = np.geomspace(lo[0], t_hi, 60)
    return {
        "p": float(p),
        "p_stderr": float(se[free.index("p")]),
        "c": float(c),
        "c_resolved": not fix_c,
        "K": float(K),
        "mu": float(mu),
        "n_aftershocks": n_tot,
        "lr_vs_constant_rate": float(lr),
        "lr_pvalue": lr_p,
        "t_range": [float(lo[0]), t_hi],
        "curve": {"lag": t, "rate": mu + K * (t + c) ** -p},
        "notes": notes,
    }


def _num_hessian(f, x0: np.ndarray) -> np.ndarray:
    k = x0.size
    h = 1e-4 * np.maximum(1.0, np.abs(x0))
    H = np.empty((k, k))
    f0 = f(x0)
    for i in range(k):
        for j in range(i, k):
            ei, ej = np.zeros(k), np.zeros(k)
            ei[i], ej[j] = h[i], h[j]
            if i == j:
                H[i, i] = (f(x0 + ei) - 2 * f0 + f(x0 - ei)) / h[i] ** 2
            else:
                H[i, j] = H[j, i] = (
                    f(x0 + ei + ej) - f(x0 + ei - ej) - f(x0 - ei + ej) + f(x0 - ei - ej)
                ) / (4 * h[i] * h[j])
    return H


def poisson_regression_exponent(counts: np.ndarray, energy: np.ndarray) -> dict[str, Any] | str:
    """Exponent ``alpha`` of ``<N> = K E^alpha`` by Poisson maximum likelihood (IRLS) on the
    individual mainshocks, with the sandwich (robust) SE, valid under overdispersion."""
    if counts.size < 10:
        return not_determinable(f"{counts.size} mainshocks, need 10")
    if counts.sum() == 0:
        return not_determinable("no mainshock has an aftershock")
    x = np.log(energy)
    if np.ptp(x) == 0:
        return not_determinable("all mainshocks have the same energy")
    xc = x - x.mean()
    X = np.column_stack([np.ones_like(xc), xc])
    beta = np.array([math.log(counts.mean()), 0.0])
    for _ in range(100):
        mu = np.exp(X @ beta)
        g = X.T @ (counts - mu)
        H = X.T @ (X * mu[:, None])
        step = np.linalg.solve(H, g)
        beta = beta + step
        if np.max(np.abs(step)) < 1e-10:
            break
    else:
        return not_determinable("Poisson regression did not converge")
    mu = np.exp(X @ beta)
    Hinv = np.linalg.inv(X.T @ (X * mu[:, None]))
    meat = X.T @ (X * ((counts - mu) ** 2)[:, None])
    cov = Hinv @ meat @ Hinv
    e = np.geomspace(energy.min(), energy.max(), 30)
    return {
        "exponent": float(beta[1]),
        "stderr": float(math.sqrt(cov[1, 1])),
        "stderr_poisson": float(math.sqrt(Hinv[1, 1])),
        "n_mainshocks": int(counts.size),
        "energy_range": [float(energy.min()), float(energy.max())],
        "curve": {
            "energy": e,
            "mean_aftershocks": np.exp(beta[0] + beta[1] * (np.log(e) - x.mean())),
        },
    }


def _class_index(energy: np.ndarray, per_decade: int) -> np.ndarray:
    return np.floor(np.log10(energy) * per_decade + 1e-9).astype(np.int64)


def sequence_statistics(
    times: np.ndarray,
    energy: np.ndarray,
    amplitude_db: np.ndarray,
    *,
    t_end: float,
    seed: int = 0,
    window: float | None = None,
    class_per_decade: int = 1,
    mainshock_range: tuple[float, float] | None = None,
    min_mainshocks: int = 5,
    min_aftershocks: int = 30,
    lag_bins_per_decade: int = 5,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Omori rate per mainshock class, productivity and Bath's law (Baro et al. 2013).

    Every hit of positive energy is a mainshock candidate; its aftershocks are the following
    hits until the next one of larger energy (or ``window`` s). Mainshocks are grouped in
    energy classes of ``1 / class_per_decade`` decades. Returns ``(omori, productivity,
    bath)``. The productivity exponent is fitted on the mainshocks with energy in
    ``mainshock_range`` (default: all), and the same is done on a surrogate whose energies are
    shuffled among the hits (seeded): the definition alone makes ``<N_AS>`` grow with ``E``
    (a hit is followed by ~1/P(E' > E) smaller ones before a larger one, a record-breaking
    count), so only the excess over the surrogate is a correlation.
    """
    pos = energy > 0
    t, e, adb = times[pos], energy[pos], amplitude_db[pos]
    n = t.size
    seq = mainshock_sequences(t, e, window=window, t_end=t_end)
    cls = _class_index(e, class_per_decade)
    lo_r, hi_r = (0.0, np.inf) if mainshock_range is None else mainshock_range
    in_range = (e >= lo_r) & (e <= hi_r)

    # Omori: lag bins from the shortest positive inter-hit time to the longest sequence.
    dt = np.diff(t)
    dt = dt[dt > 0]
    omori: dict[str, Any] = {
        "definition": "aftershocks: following hits until the next hit of larger energy"
        + ("" if window is None else f" or {window:g} s"),
        "window_s": window,
        "classes": [],
    }
    tmax = float(np.max(seq.t_obs)) if n else 0.0
    if n < 2 or dt.size == 0 or not tmax > dt.min():
        omori["classes"] = not_determinable("fewer than two hits at distinct times")
        edges = None
    else:
        edges = log_edges(float(dt.min()), tmax, lag_bins_per_decade)
        edges[0] = float(dt.min())  # the first bin starts at the lag resolution
        if edges.size < 3:
            edges = np.geomspace(dt.min(), tmax, 4)

    def omori_group(ms: np.ndarray, label: str, lo_e: float, hi_e: float) -> dict[str, Any]:
        tab = _lag_table(t, seq, ms, edges)
        rate = np.where(tab.exposure > 0, tab.counts / np.maximum(tab.exposure, 1e-300), np.nan)
        g = {
            "label": label,
            "energy_range": [lo_e, hi_e],
            "n_mainshocks": int(ms.size),
            "lag_edges": edges,
            "lag_centers": np.sqrt(edges[:-1] * edges[1:]),
            "counts": tab.counts,
            "exposure_s": tab.exposure,
            "n_at_risk": tab.n_full,
            "rate": rate,
            "rate_err": np.where(tab.counts > 0, rate / np.sqrt(np.maximum(tab.counts, 1)), np.nan),
        }
        g["fit"] = (
            fit_omori(tab, min_aftershocks=min_aftershocks)
            if ms.size >= min_mainshocks
            else not_determinable(f"{ms.size} mainshocks, need {min_mainshocks}")
        )
        return g

    uniq = np.unique(cls) if n else np.array([], dtype=np.int64)
    if edges is not None:
        for cidx in uniq:
            ms = np.flatnonzero(cls == cidx)
            lo_e, hi_e = 10.0 ** (cidx / class_per_decade), 10.0 ** ((cidx + 1) / class_per_decade)
            omori["classes"].append(omori_group(ms, f"[{lo_e:.3g}, {hi_e:.3g}) eu", lo_e, hi_e))
        ms = np.flatnonzero(in_range)
        omori["in_range"] = omori_group(ms, "all mainshocks in range", lo_r, hi_r)

    # Productivity and Bath: complete (uncensored) sequences only.
    done = ~seq.censored
    prod: dict[str, Any] = {
        "definition": "number of aftershocks of each mainshock (complete sequences only)",
        "n_censored": int(np.sum(seq.censored)),
        "mainshock_range": [lo_r, hi_r],
    }
    bath: dict[str, Any] = {
        "mainshock_range": [lo_r, hi_r],
        "definition": "log10(E_mainshock / E_largest aftershock); magnitude gap "
        "(A_dB mainshock - A_dB largest-amplitude aftershock) / 20",
    }
    rng = np.random.default_rng(seed)
    e_shuf = rng.permutation(e)
    seq_shuf = mainshock_sequences(t, e_shuf, window=window, t_end=t_end)
    cls_shuf = _class_index(e_shuf, class_per_decade)

    def class_means(cl, counts, ok, energies):
        """Per class: geometric-mean mainshock energy, count, mean and SE of ``counts``."""
        rows = []
        for cidx in np.unique(cl[ok]):
            s = ok & (cl == cidx)
            m = int(s.sum())
            if m < min_mainshocks:
                continue
            v = counts[s].astype(float)
            rows.append(
                (
                    float(np.exp(np.mean(np.log(energies[s])))),
                    m,
                    v.mean(),
                    v.std(ddof=1) / math.sqrt(m),
                )
            )
        a = np.array(rows) if rows else np.zeros((0, 4))
        return {
            "energy": a[:, 0],
            "n_mainshocks": a[:, 1].astype(int),
            "mean": a[:, 2],
            "stderr": a[:, 3],
        }

    prod["classes"] = class_means(cls, seq.n_as, done, e)
    prod["shuffled_classes"] = class_means(cls_shuf, seq_shuf.n_as, ~seq_shuf.censored, e_shuf)
    sel = done & in_range
    prod["fit"] = poisson_regression_exponent(seq.n_as[sel].astype(float), e[sel])
    sel_s = ~seq_shuf.censored & (e_shuf >= lo_r) & (e_shuf <= hi_r)
    prod["shuffled_fit"] = poisson_regression_exponent(
        seq_shuf.n_as[sel_s].astype(float), e_shuf[sel_s]
    )
    prod["shuffle_seed"] = seed
    f, g = prod["fit"], prod["shuffled_fit"]
    if isinstance(f, dict) and isinstance(g, dict):
        # the part of the exponent that the record-breaking null does not explain
        prod["excess_over_shuffled"] = f["exponent"] - g["exponent"]
        prod["excess_stderr"] = math.hypot(f["stderr"], g["stderr"])

    has = done & (seq.n_as >= 1)
    idx = np.flatnonzero(has)
    if idx.size < min_mainshocks:
        bath["mean_log_ratio"] = not_determinable(
            f"{idx.size} complete sequences with an aftershock, need {min_mainshocks}"
        )
        return omori, prod, bath
    emax = _range_max(e, idx + 1, seq.end[idx])
    amax = _range_max(adb, idx + 1, seq.end[idx])
    r = np.log10(e[idx] / emax)
    gap = (adb[idx] - amax) / 20.0
    bath["n_sequences"] = int(idx.size)
    bath["log_ratio_classes"] = class_means(cls[idx], r, np.ones(idx.size, bool), e[idx])
    bath["gap_classes"] = class_means(cls[idx], gap, np.ones(idx.size, bool), e[idx])
    ir = in_range[idx]
    if ir.sum() >= min_mainshocks:
        bath["mean_log_ratio"] = float(r[ir].mean())
        bath["mean_log_ratio_stderr"] = float(r[ir].std(ddof=1) / math.sqrt(ir.sum()))
        bath["mean_magnitude_gap"] = float(gap[ir].mean())
        bath["mean_magnitude_gap_stderr"] = float(gap[ir].std(ddof=1) / math.sqrt(ir.sum()))
        h, ed = np.histogram(r[ir], bins=min(30, max(5, int(ir.sum() // 20))))
        bath["log_ratio_histogram"] = {"edges": ed, "density": h / (ir.sum() * np.diff(ed))}
    else:
        bath["mean_log_ratio"] = not_determinable(f"{int(ir.sum())} sequences in range")
    return omori, prod, bath


# --------------------------------------------------------------------------------------------
# AF-RA
# --------------------------------------------------------------------------------------------


def afra_statistic(
    df: pd.DataFrame, *, slope: float = 1.0, max_points: int = 20000, seed: int = 0
) -> dict[str, Any]:
    """AF-RA crack classification: average frequency AF (kHz) against RA value (ms/V).

    ``RA = rise_time / amplitude`` and ``AF = counts / duration`` (taken from the columns
    ``ra``, ``average_frequency`` when present). Hits above the line ``AF = slope * RA`` are
    counted as tensile, the others as shear (RILEM TC 212-ACD 2010; JCMS-IIIB5706 2003). The
    standards fix the method, not the slope: it depends on material, sensor and geometry and
    is a convention to state (``slope`` in kHz per ms/V).
    """
    if not slope > 0:
        raise ParameterError(f"afra slope must be > 0 (kHz per ms/V), got {slope!r}")
    out: dict[str, Any] = {
        "slope_khz_per_ms_per_v": slope,
        "rule": "tensile if AF > slope * RA, shear otherwise (AF in kHz, RA in ms/V)",
    }
    if "ra" in df.columns:
        ra = df["ra"].to_numpy(dtype=float)
    elif "rise_time" in df.columns:
        ra = df["rise_time"].to_numpy(dtype=float) / df["amplitude"].to_numpy(dtype=float)
    else:
        out["n_tensile"] = not_determinable("needs column ra or rise_time")
        return out
    if "average_frequency" in df.columns:
        af = df["average_frequency"].to_numpy(dtype=float)
    elif "counts" in df.columns:
        with np.errstate(divide="ignore", invalid="ignore"):
            af = df["counts"].to_numpy(dtype=float) / df["duration"].to_numpy(dtype=float)
    else:
        out["n_tensile"] = not_determinable("needs column average_frequency or counts")
        return out
    ra_ms, af_k = ra * 1e3, af / 1e3
    ok = np.isfinite(ra_ms) & np.isfinite(af_k) & (ra_ms > 0) & (af_k > 0)
    ra_ms, af_k = ra_ms[ok], af_k[ok]
    n = int(ra_ms.size)
    out["n"] = n
    out["n_excluded"] = int(ok.size - n)
    if n == 0:
        out["n_tensile"] = not_determinable("no hit with positive RA and AF")
        return out
    tensile = af_k > slope * ra_ms
    out.update(
        n_tensile=int(tensile.sum()),
        n_shear=int(n - tensile.sum()),
        fraction_tensile=float(tensile.mean()),
    )
    keep = np.arange(n)
    if n > max_points:
        keep = np.sort(np.random.default_rng(seed).choice(n, max_points, replace=False))
    out["points"] = {"ra_ms_per_v": ra_ms[keep], "af_khz": af_k[keep], "subsampled": n > max_points}
    return out


# --------------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------------


def catalogue_statistics(
    hits: pd.DataFrame,
    *,
    seed: int = 0,
    energy_thresholds: list[float] | None = None,
    channel: Any = None,
    db_bin: float = 1.0,
    mc_db: float | None = None,
    mc_method: str = "max",
    ib_window: int = 100,
    ib_step: int | None = None,
    aftershock_window: float | None = None,
    mainshock_range: tuple[float, float] | None = None,
    class_per_decade: int = 1,
    afra_slope: float = 1.0,
    min_events: int = 50,
    bins_per_decade: int = 10,
    t_end: float | None = None,
) -> CatalogueStatistics:
    """Catalogue statistics of a table of AE hits (Baro et al., PRL 110, 088702, 2013).

    Parameters
    ----------
    hits
        One row per hit with columns ``time`` (s), ``amplitude`` (V), ``amplitude_db``
        (dB_AE re 1 uV), ``energy`` (eu = 1e-14 V^2 s), ``duration`` (s); optional
        ``rise_time``, ``counts``, ``ra`` (s/V), ``average_frequency`` (Hz), ``channel``.
        Missing required columns raise :class:`~aetools.errors.ColumnNotFoundError`, NaN in
        ``time``/``amplitude_db``/``energy`` :class:`~aetools.errors.NonFiniteError`.
    seed
        Seed of the energy shuffle (productivity null model) and of the AF-RA subsample.
    energy_thresholds
        Energies (eu) of the waiting-time analysis; default: the smallest energy and every
        decade above it that leaves ``min_events`` hits (at most 5).
    channel
        Analyse the hits of one channel only (default: all, with a note if several).
    db_bin, mc_db, mc_method
        b-value: amplitude bin (dB), a given completeness amplitude (dB), or the estimator
        of ``m_c``: ``"max"`` (the larger of the next two), ``"gof"`` (goodness of fit,
        falling back to maximum curvature), ``"maxc"`` (maximum curvature).
    ib_window, ib_step
        Shiotani's improved b-value: window and step in hits (step default ``window // 5``).
    aftershock_window
        Optional cut (s) of each aftershock sequence; default none (Baro et al.'s definition).
    mainshock_range
        ``(E_lo, E_hi)`` eu of the mainshocks used for the productivity exponent, the pooled
        Omori fit and the Bath averages (default: all).
    class_per_decade
        Mainshock energy classes per decade.
    afra_slope
        AF-RA dividing line ``AF [kHz] = afra_slope * RA [ms/V]``.
    min_events
        Fewest values a distribution fit, a b-value or a waiting-time density needs.
    bins_per_decade
        Log bins per decade of the feature densities.
    t_end
        End of the observation (s); default the last hit (sequences reaching it are censored).

    Returns
    -------
    CatalogueStatistics
    """
    if min_events < 10:
        raise ParameterError(f"min_events must be >= 10, got {min_events}")
    if class_per_decade < 1:
        raise ParameterError(f"class_per_decade must be >= 1, got {class_per_decade}")
    if aftershock_window is not None and not aftershock_window > 0:
        raise ParameterError(f"aftershock_window must be > 0 s, got {aftershock_window!r}")
    if mainshock_range is not None and not (0 <= mainshock_range[0] < mainshock_range[1]):
        raise ParameterError(
            f"mainshock_range must be (lo, hi) with 0 <= lo < hi, got {mainshock_range!r}"
        )
    df, notes = _validate(hits, channel)
    n = len(df)
    t = df["time"].to_numpy(dtype=float)
    e = df["energy"].to_numpy(dtype=float)
    adb = df["amplitude_db"].to_numpy(dtype=float)
    t_last = float(t[-1]) if n else 0.0
    if t_end is None:
        t_end = t_last
    elif n and t_end < t_last:
        raise ParameterError(f"t_end = {t_end!r} s is before the last hit ({t_last:g} s)")
    options = {
        "seed": seed,
        "channel": channel,
        "db_bin": db_bin,
        "mc_db": mc_db,
        "mc_method": mc_method,
        "ib_window": ib_window,
        "ib_step": ib_step,
        "aftershock_window": aftershock_window,
        "mainshock_range": mainshock_range,
        "class_per_decade": class_per_decade,
        "afra_slope": afra_slope,
        "min_events": min_events,
        "bins_per_decade": bins_per_decade,
        "t_end": t_end,
    }
    logger.info("catalogue statistics of %d hits", n)
    dists = {
        "energy": distribution_statistic(
            e, "energy", "eu", min_events=min_events, bins_per_decade=bins_per_decade, seed=seed
        ),
        "amplitude": distribution_statistic(
            df["amplitude"].to_numpy(dtype=float),
            "amplitude",
            "V",
            min_events=min_events,
            bins_per_decade=bins_per_decade,
            seed=seed,
        ),
        "duration": distribution_statistic(
            df["duration"].to_numpy(dtype=float),
            "duration",
            "s",
            min_events=min_events,
            bins_per_decade=bins_per_decade,
            seed=seed,
        ),
    }
    logger.info("b-value, improved b-value, waiting times")
    bval = b_value_statistic(
        adb, db_bin=db_bin, mc_db=mc_db, mc_method=mc_method, min_events=min_events
    )
    if not _nd(bval.get("b")):
        for q in ("amplitude", "energy"):
            f = dists[q].fit
            bval[f"{q}_exponent_fitted"] = f["alpha"] if isinstance(f, dict) else f
    ib = improved_b_statistic(t, adb, window=ib_window, step=ib_step)
    thresholds = (
        default_energy_thresholds(e, min_events)
        if energy_thresholds is None
        else [float(x) for x in energy_thresholds]
    )
    wt = waiting_time_statistic(t, e, thresholds, min_events=min_events)
    logger.info("mainshock sequences: Omori, productivity, Bath")
    omori, prod, bath = sequence_statistics(
        t,
        e,
        adb,
        t_end=t_end,
        seed=seed,
        window=aftershock_window,
        class_per_decade=class_per_decade,
        mainshock_range=mainshock_range,
    )
    afra = afra_statistic(df, slope=afra_slope, seed=seed)
    channels = sorted(df["channel"].unique().tolist()) if "channel" in df.columns else []
    return CatalogueStatistics(
        n_hits=n,
        channels=channels,
        duration_s=float(t_end - t[0]) if n else 0.0,
        options=options,
        distributions=dists,
        b_value=bval,
        improved_b=ib,
        waiting_times=wt,
        omori=omori,
        productivity=prod,
        bath=bath,
        afra=afra,
        notes=notes,
    )


# --------------------------------------------------------------------------------------------
# Synthetic catalogues with known truth
# --------------------------------------------------------------------------------------------


def synthetic_catalogue(
    n_mainshocks: int,
    *,
    seed: int = 0,
    b: float = 1.0,
    rate: float = 1.0,
    threshold_db: float = 40.0,
    max_db: float | None = None,
    mainshock_min_db: float | None = None,
    productivity: tuple[float, float] | None = None,
    omori_p: float = 1.2,
    omori_c: float = 1e-3,
    omori_tmax: float = 10.0,
    aftershock_max_db: float | None = None,
    decay_time: float = 1e-4,
    carrier_hz: float = 150e3,
) -> pd.DataFrame:
    """A seeded hit catalogue with known statistics (the test fixture of this module).

    Mainshocks: Poisson times of ``rate`` per s; amplitudes Gutenberg-Richter in
    ``m = A_dB / 20`` with the given ``b`` above ``threshold_db`` (exponential in dB of rate
    ``b ln10 / 20``) from ``mainshock_min_db`` (default ``threshold_db``), truncated at
    ``max_db``. With ``productivity = (K, alpha)`` each mainshock
    of energy ``E`` has Poisson(``K (E / E_th)^alpha``) aftershocks (``E_th`` the energy at the
    threshold), at lags drawn from the Omori-Utsu density ``~ (t + c)^-p`` on
    ``[0, omori_tmax]``, with GR amplitudes above ``threshold_db`` below
    ``aftershock_max_db`` (default: the mainshock's amplitude). Features of a damped sinusoid
    ``A e^(-t/tau) sin(2 pi f t)`` crossing a threshold at ``threshold_db``: energy
    ``A^2 tau / 4`` (so ``E ~ A^2`` and ``epsilon = 1 + b/2``), duration ``tau ln(A / V_th)``,
    counts ``f * duration``.
    """
    rng = np.random.default_rng(seed)
    beta_db = b * math.log(10.0) / 20.0

    def gr(size, lo, hi):
        if hi is None:
            return lo + rng.exponential(1.0 / beta_db, size)
        hi = np.broadcast_to(np.asarray(hi, dtype=float), (size,))
        u = rng.random(size)
        return lo - np.log1p(-u * (1.0 - np.exp(-beta_db * (hi - lo)))) / beta_db

    t_ms = np.cumsum(rng.exponential(1.0 / rate, n_mainshocks))
    a_ms = gr(n_mainshocks, threshold_db if mainshock_min_db is None else mainshock_min_db, max_db)
    times, adbs = [t_ms], [a_ms]
    v_th = 1e-6 * 10.0 ** (threshold_db / 20.0)

    def energy_eu(adb):
        amp = 1e-6 * 10.0 ** (adb / 20.0)
        return amp**2 * decay_time / 4.0 / EU

    if productivity is not None:
        K, alpha = productivity
        e_th = energy_eu(threshold_db)
        n_as = rng.poisson(K * (energy_eu(a_ms) / e_th) ** alpha)
        parent = np.repeat(np.arange(n_mainshocks), n_as)
        u = rng.random(parent.size)
        q = 1.0 - omori_p
        c = omori_c
        if abs(q) < 1e-9:
            lag = c * np.exp(u * math.log((omori_tmax + c) / c)) - c
        else:
            lag = (c**q + u * ((omori_tmax + c) ** q - c**q)) ** (1.0 / q) - c
        hi = (
            a_ms[parent]
            if aftershock_max_db is None
            else np.minimum(a_ms[parent], aftershock_max_db)
        )
        times.append(t_ms[parent] + lag)
        adbs.append(gr(parent.size, threshold_db, hi))
    t = np.concatenate(times)
    adb = np.concatenate(adbs)
    order = np.argsort(t, kind="mergesort")
    t, adb = t[order], adb[order]
    amp = 1e-6 * 10.0 ** (adb / 20.0)
    duration = decay_time * np.log(amp / v_th) + 1.0 / carrier_hz
    rise = rng.uniform(2e-6, 2e-5, t.size)
    counts = np.maximum(1, np.round(carrier_hz * duration)).astype(np.int64)
    return pd.DataFrame(
        {
            "time": t,
            "amplitude": amp,
            "amplitude_db": adb,
            "duration": duration,
            "rise_time": rise,
            "counts": counts,
            "energy": energy_eu(adb),
            "signal_strength": amp * decay_time * 2.0 / math.pi / 1e-9,  # int |V| dt, nVs
            "rms": np.full(t.size, v_th / 10.0),
            "average_frequency": counts / duration,
            "ra": rise / amp,
            "channel": np.ones(t.size, dtype=np.int64),
        }
    )


# --------------------------------------------------------------------------------------------
# Figure
# --------------------------------------------------------------------------------------------


def plot_catalogue(
    stats: CatalogueStatistics | dict[str, Any],
    out: str | os.PathLike[str],
    *,
    formats: tuple[str, ...] = (".png", ".pdf"),
) -> list[Path]:
    """Draw the catalogue statistics as one multi-panel figure, as PNG and PDF.

    ``out`` names the figure; its suffix (``.png``, ``.pdf`` or none) is replaced by each of
    ``formats``. ``stats`` may also be the JSON document of :meth:`CatalogueStatistics.to_dict`
    (so a saved JSON redraws the same figure). Returns the paths written (atomically).
    """
    from aetools.hits._catalogue_plot import draw

    d = stats.to_dict() if isinstance(stats, CatalogueStatistics) else stats
    out = Path(out)
    if out.suffix.lower() not in ("", ".png", ".pdf"):
        raise ParameterError(f"{out}: catalogue figure must be .png or .pdf, got {out.suffix!r}")
    bad = [f for f in formats if f not in (".png", ".pdf")]
    if bad or not formats:
        raise ParameterError(f"formats must be among ('.png', '.pdf'), got {formats!r}")
    return draw(d, out, formats)
