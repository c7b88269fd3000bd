"""Readable text summary of an :class:`~aetools.result.AnalysisResult` (what the CLI prints)."""

from __future__ import annotations

from typing import Any

import numpy as np

from aetools.result import AnalysisResult
from aetools.signal import per_unit


def _g(x: float | None, digits: int = 4) -> str:
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x:.{digits}g}"


def _table(dist: Any, label: str, unit: str = "") -> list[str]:
    """Rows of a binned distribution: centre, edges, raw count and unnormalised density."""
    lines = [
        f"  {label}: log bins; 'count' = raw events per bin, "
        f"'density' = count / bin width (unnormalised D){unit}",
        f"    {'centre':>11} {'from':>11} {'to':>11} {'count':>8} {'density':>11}",
    ]
    edges = np.asarray(dist.edges)
    for i, (c, n, d) in enumerate(zip(dist.centers, dist.counts, dist.density, strict=True)):
        if n == 0:
            continue
        lines.append(
            f"    {_g(c):>11} {_g(edges[i]):>11} {_g(edges[i + 1]):>11} {int(n):>8d} {_g(d):>11}"
        )
    return lines


#: File kinds as the summary names them (``Signal.source["format"]``).
_FORMATS = {
    "csv": "CSV",
    "wav": "WAV",
    "npy": "NPY",
    "npz": "NPZ",
    "tradb": "Vallen .tradb",
    "array": "an array",
    "simulation": "a simulation result",
}


def input_words(src: dict[str, Any]) -> str:
    """The file kind and what of it was read: ``WAV (pcm_s16), channel 0 of 2``, ``CSV, column
    'R_AE'``, ``Vallen .tradb, channel 3, 1 transient record``."""
    fmt = src.get("waveform_format") if src.get("format") == "envelope" else src.get("format")
    words = _FORMATS.get(fmt, str(fmt or "?"))
    if fmt == "wav" and src.get("encoding"):
        words += f" ({src['encoding']})"
    what = []
    if src.get("column") is not None and fmt in ("csv", "npy", "npz"):
        what.append(f"column {src['column']!r}")
    if src.get("channel") is not None and fmt == "wav":
        what.append(f"channel {src['channel']} of {src.get('n_channels', '?')}")
    if fmt == "tradb":
        if src.get("channel") is not None:
            what.append(f"channel {src['channel']}")
        k = src.get("n_records")
        if k is not None:
            what.append(f"{k} transient record{'s' * (k != 1)}")
    return ", ".join([words, *what])


def _waveform_lines(result: AnalysisResult) -> list[str]:
    """The waveform path: the input waveform, what it was taken for, the envelope analysed and
    the hits."""
    from aetools.hits.detect import format_hits_line
    from aetools.hits.kind import SignalKind

    s = result.signal
    src = s.source
    n, fs = src.get("waveform_n_samples"), src.get("waveform_fs")
    kind = SignalKind(**result.signal_kind).describe().removeprefix("input: ")
    lines = [
        f"  input       : {input_words(src)}: {n} samples at {_g(fs, 6)} Hz, duration "
        f"{_g(n / fs if n and fs else None, 6)} s",
        f"  kind        : {kind}",
    ]
    method = {"hilbert": "Hilbert envelope"}.get(src.get("envelope_method"), "mean square")
    lines.append(
        f"  envelope    : {method} in windows of {_g(src.get('envelope_window', 0) * 1e6)} us: "
        f"{s.n} samples at {_g(s.fs, 6)} Hz, duration {_g(s.duration, 6)} s; the signal "
        "analysed below, its max-to-min drops are the events"
    )
    if result.hits is not None:
        lines.append(f"  hits        : {format_hits_line(result.hits)}")
        lines.extend(f"                {n}" for n in result.hits.attrs.get("acquisition", ()))
    return lines


def header_lines(result: AnalysisResult) -> list[str]:
    """What was analysed, input first: the file, its kind, channel or column, its samples and
    rate; on the waveform path then the envelope and the hits."""
    s = result.signal
    src = s.source
    unit = s.time_label
    name = src.get("path") or f"an array of {s.n} samples"
    lines = [f"aetools analysis of {name}"]
    if (result.signal_kind or {}).get("kind") == "waveform" and src.get("format") == "envelope":
        lines += _waveform_lines(result)
    else:
        lines.append(
            f"  input       : {input_words(src)}: {s.n} samples, dt = {_g(s.dt, 6)} {unit}"
            + (f" (fs = {_g(s.fs, 6)} Hz)" if unit == "s" else "")
            + f", duration {_g(s.duration, 6)} {unit}"
        )
    for k in ("n_dropped", "n_interpolated"):
        if src.get(k):
            lines.append(f"  nan policy  : {src[k]} samples {k.split('_')[1]}")
    return lines


def event_lines(result: AnalysisResult) -> list[str]:
    """The event count and the ranges of sizes and durations."""
    unit = result.signal.time_label
    ev = result.event_summary()
    lines = [
        f"  events      : {ev['count']} max-to-min drops (min drop {result.options['min_drop']:g}"
        + (" auto" if result.options.get("min_drop_auto") else "")
        + ")"
    ]
    auto = result.options.get("min_drop_auto")
    if auto:
        lines.append(
            f"  min drop    : auto = {_g(auto['min_drop'])} (resolution {_g(auto['resolution'])}; "
            f"{auto['reason']})"
        )
    if ev["count"]:
        sz, du, ns = ev["size"], ev["duration"], ev["n_samples"]
        lines.append(
            f"  size dR     : {_g(sz['min'])} .. {_g(sz['max'])} (median {_g(sz['median'])})"
        )
        lines.append(
            f"  duration T  : {_g(du['min'])} .. {_g(du['max'])} {unit} "
            f"({int(ns['min'])} .. {int(ns['max'])} samples, median {_g(du['median'])})"
        )
    return lines


def type_lines(result: AnalysisResult) -> list[str]:
    """The AE type I-V with its confidence (the reason and features are under --verbose)."""
    c = result.classification
    if c is None:
        why = result.skipped.get("classification", "")
        return [f"AE type: {why}"] if why.startswith("not classifiable") else []
    return [c.summary_lines()[0]]


def _interval(ci: dict[str, Any], key: str, scale: float = 1.0) -> str:
    c = ci.get(key)
    if not c or c[0] is None or not np.isfinite(c[0]):
        return ""
    return f" [{_g(c[0] * scale, 3)}, {_g(c[1] * scale, 3)}]"


def law_lines(q: Any, label: str) -> list[str]:
    """The chosen law of one quantity: exponent(s), crossover, 95% intervals, fitted range --
    or "no power law" and why (:func:`aetools.fits.exponent_report.short_law_lines`)."""
    from aetools.fits.exponent_report import short_law_lines

    return short_law_lines(q, label)


#: Indent of the continuation lines of a quantity in the one-screen summary.
_PAD = " " * 16


def exponent_lines(result: AnalysisResult) -> list[str]:
    """The chosen laws of D(dR) and D(T) -- with the power-law window beside a "no power law"
    --, x of dR ~ <T>_c^x and, when asked for, the paper's reading."""
    from aetools.fits.exponent_report import short_reading_lines, short_window_lines

    rep = result.exponents
    if rep is None:
        return []
    lines = []
    for q, label, key in ((rep.size, "size dR", "size"), (rep.duration, "duration T", "duration")):
        if q is not None:
            lines += law_lines(q, label)
            if not q.is_power_law or rep.from_windows:  # the relations' exponents are shown
                lines += short_window_lines(q, _PAD)
            lines += short_reading_lines(q, _PAD)
        elif key in rep.not_fitted:
            lines.append(f"  {label:<12}: not determinable ({rep.not_fitted[key]})")
    where = " over the windows' joint range" if rep.from_windows else ""
    if rep.x is not None and not rep.x.determinable:
        lines.append(f"  {'x':<12}: not determinable on this range{where} ({rep.x.reason})")
    elif rep.x is not None:
        x = rep.x
        ci = f" [{_g(x.ci[0])}, {_g(x.ci[1])}]" if x.ci and np.isfinite(x.ci[0]) else ""
        lines.append(
            f"  {'x':<12}: {x.x:.3f}{ci} (dR ~ <T>_c^x, binned <T>_c, {x.n_bins} bins of "
            f"{x.n_events} events{where})"
        )
    xr = rep.x_reading
    if xr is not None:
        lines.append(f"{_PAD}paper's reading ({xr.label}):")
        if xr.determinable:
            ci = f" [{_g(xr.ci[0], 3)}, {_g(xr.ci[1], 3)}]" if np.isfinite(xr.ci[0]) else ""
            lines.append(f"{_PAD}  x = {xr.x:.3f}{ci} ({xr.n_bins} size bins)")
        else:
            lines.append(f"{_PAD}  not determinable ({xr.reason})")
    c = result.classification
    if c is not None and c.type == "noise-like" and lines:
        # the same rule as the type's: a law of a record without structure is not an avalanche law
        lines.append(
            f"  {'note':<12}: the record is noise-like (no structure beyond its surrogates): "
            "these laws describe its fluctuations, not avalanches"
        )
    return lines


def relation_lines(result: AnalysisResult) -> list[str]:
    """One verdict per scaling relation."""
    rep = result.exponents
    if rep is None or not rep.scaling:
        return []
    basis = rep.relation_basis
    if basis is not None and basis.windows:
        lines = ["  scaling relations with the windows' exponents (satisfied = within 2 sigma):"]
        vals = ", ".join(
            f"{k} = {v:.3f}" for k, v in basis.exponents.items() if v is not None and np.isfinite(v)
        )
        lines.append(f"    ({vals}; x over the windows' joint range)")
        lines += [f"    ({c})" for c in basis.caveats]
    else:
        lines = ["  scaling relations (satisfied = within 2 sigma):"]
    for v in rep.scaling:
        if v.verdict == "not testable":
            lines.append(f"    {v.equation}: not testable")
        else:
            lines.append(f"    {v.equation}: {v.verdict} ({v.n_sigma:.1f} sigma)")
    return lines


#: The chaos test's verdicts in the summary's few words (the reason is in the JSON, ``chaos``).
_CHAOS_WHY = {
    "not distinguishable from noise": "an IAAFT surrogate (linear noise with its spectrum and "
    "values) reaches it",
    "not distinguishable from a periodic signal with cycle-to-cycle noise": "its cycles in "
    "random orders reach it",
}


def lle_words(lyapunov: Any, chaos: Any, per: str) -> str:
    """The series LLE as reported: the chaos test's verdict (:func:`aetools.chaos.chaos_test`)
    first; the estimate and its interval with it, except when it is not determinable."""
    if chaos is None:  # the test did not run (an analysis of an older aetools)
        if getattr(lyapunov, "converged", True):
            return f"{_g(lyapunov.lle)} per {per} (time series, Rosenstein; no chaos test)"
        return (
            "not determinable (time series, Rosenstein: the estimate did not converge; slope "
            f"{_g(lyapunov.lle)} per {per}, see the warning)"
        )
    if chaos.verdict == "not determinable":
        why = (
            f"the estimate did not converge; slope {_g(lyapunov.lle)} per {per}, see the warning"
            if not getattr(lyapunov, "converged", True)
            else chaos.reason
        )
        return f"not determinable (time series, Rosenstein: {why})"
    lo, hi = chaos.lle_interval
    est = f"{_g(chaos.lle)} [{_g(lo)}, {_g(hi)}] per {per}"
    if chaos.chaotic:
        cyc = " and its cycle-shuffled surrogates" if chaos.period is not None else ""
        return f"{est}: chaotic (above its IAAFT surrogates{cyc}; time series, Rosenstein)"
    why = _CHAOS_WHY.get(chaos.verdict, chaos.reason)
    return f"{chaos.verdict} (estimate {est}: {why}; time series, Rosenstein)"


def lle_lines(result: AnalysisResult) -> list[str]:
    """The largest Lyapunov exponent of the series with its chaos test (and of the model
    equations, if stored)."""
    lines = []
    per = per_unit(result.signal.time_label)
    ly = result.lyapunov
    if ly is not None:
        lines.append(f"  {'LLE':<12}: {lle_words(ly, result.chaos, per)}")
    if result.simulation and result.simulation.get("lle") is not None:
        lines.append(f"  {'LLE (model)':<12}: {_g(result.simulation['lle'])} (model equations)")
    return lines


def path_lines(result: AnalysisResult) -> list[str]:
    """The path an energy-like input took and why (the waveform path says so in its kind
    line)."""
    ip = result.input_path
    if not ip or ip.get("path") != "energy":
        return []
    return [f"  path        : energy: {ip['why']}"]


def warning_lines(result: AnalysisResult) -> list[str]:
    """Everything that qualifies the numbers above: notes, convergence warnings, skips."""
    w = []
    note = result.signal.source.get("time_unit_note")
    if note:
        w.append(note)
    rep = result.exponents
    if rep is not None:
        if rep.subsampled:
            w.append(
                f"exponents fitted on a seeded subsample of {rep.n_events_fitted} of "
                f"{rep.n_events_usable} events (--max-fit-events)"
            )
        for q in (rep.size, rep.duration):
            if q is not None:
                w += [f"{q.quantity}: {n}" for n in q.notes]
        w += list(rep.notes)
        w += [f"{v.equation}: heavy-tailed replicates" for v in rep.scaling if v.heavy_tailed]
    if result.input_path and result.input_path.get("warning"):
        w.append(f"input: {result.input_path['warning']}")
    ly = result.lyapunov
    if ly is not None and getattr(ly, "warning", None):
        w.append(f"LLE: {ly.warning}")
    c = result.classification
    if c is not None and c.halves is not None and not c.stationary:
        w.append(
            f"AE type: the halves of the record are {' / '.join(c.halves)}, not both "
            f"{c.type}: read the type with care"
        )
    w += [
        f"not computed: {k}: {why}"
        for k, why in result.skipped.items()
        if not why.startswith("not classifiable")  # said in the AE type line
    ]
    return ["  warnings:", *(f"    - {x}" for x in w)] if w else []


#: The sections of the short summary, in order; each returns its lines (maybe none).
SUMMARY_SECTIONS = (
    header_lines,
    path_lines,
    event_lines,
    type_lines,
    exponent_lines,
    relation_lines,
    lle_lines,
    warning_lines,
)


def format_summary(result: AnalysisResult, *, verbose: bool = False) -> str:
    """The readable summary ``aetools analyze`` prints.

    By default one screen: the signal, the events, the AE type, the chosen laws with their
    exponents and 95% intervals, x, the scaling-relation verdicts, the LLE and the warnings
    (each from one function of :data:`SUMMARY_SECTIONS`). ``verbose`` (CLI ``--verbose``)
    gives :func:`format_full_summary`: the binned tables, every fit and interval, the
    classification's features.
    """
    if verbose:
        return format_full_summary(result)
    lines: list[str] = []
    for section in SUMMARY_SECTIONS:
        part = section(result)
        if part and lines and section not in (path_lines, event_lines):
            lines.append("")
        lines += part
    return "\n".join(lines)


def format_full_summary(result: AnalysisResult, *, tables: bool = True) -> str:
    """The long summary (``aetools analyze --verbose``): every fit, interval and feature.

    Parameters
    ----------
    result
        The analysis to describe.
    tables
        Include the binned distributions D(dR), D(T) and <T>_c as tables.
    """
    unit = result.signal.time_label
    lines = header_lines(result) + path_lines(result) + event_lines(result)
    ev = result.event_summary()
    if tables and ev["count"]:
        lines.append("")
        lines += _table(result.size_distribution, "D(dR)")
        lines.append("")
        lines += _table(result.duration_distribution, "D(T)", f"; T in {unit}")
        c = result.conditional
        lines.append("")
        lines.append(f"  <T>_c: mean duration per log size bin ({unit}), standard error, count")
        lines.append(f"    {'dR centre':>11} {'<T>_c':>11} {'stderr':>11} {'count':>8}")
        for xc, m, se, n in zip(c.centers, c.mean_duration, c.stderr, c.count, strict=True):
            lines.append(f"    {_g(xc):>11} {_g(m):>11} {_g(se):>11} {int(n):>8d}")
    if result.exponents is not None:
        lines.append("")
        lines += list(result.exponents.summary_lines())
    if result.lyapunov is not None:
        ly = result.lyapunov
        lines.append("")
        per = per_unit(unit)
        value = (
            f"{_g(ly.lle)} per {per}"
            if getattr(ly, "converged", True)
            else f"not determinable (not converged; slope {_g(ly.lle)} per {per})"
        )
        text = f"  LLE (time series, Rosenstein): {value} (m = {ly.emb_dim}, lag = {ly.lag})"
        if getattr(ly, "warning", None):
            text += f"  [warning: {ly.warning}]"
        lines.append(text)
        if result.chaos is not None:
            lines.append(f"  {result.chaos.summary_line()}")
    if result.simulation and result.simulation.get("lle") is not None:
        lines.append(f"  LLE (model equations)         : {_g(result.simulation['lle'])}")
    if result.classification is not None:
        lines.append("")
        lines += list(result.classification.summary_lines())
    if result.skipped:
        lines.append("")
        for k, why in result.skipped.items():
            lines.append(f"  not computed: {k}: {why}")
    return "\n".join(lines)
