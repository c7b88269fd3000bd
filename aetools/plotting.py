"""Figures of an analysis: signal excerpt, D(dR), D(T), <T>_c with fits, LLE convergence.

Every figure is drawn from the JSON document of :meth:`AnalysisResult.to_dict`, so that
``aetools analyze --plot`` and ``aetools plot result.json`` draw exactly the same thing.
"""

from __future__ import annotations

import json
import logging
import os
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from aeshared.atomic import write_with_fallback
from aetools.errors import InputError, InputNotFoundError, ParameterError

log = logging.getLogger(__name__)

FIGURE_SUFFIXES = {".png", ".pdf", ".svg"}


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend unless ``MPLBACKEND`` names one (figures are
    written to files; no display needed)."""
    import matplotlib

    if os.environ.get("MPLBACKEND") is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def check_figure_suffix(out: Path) -> None:
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise ParameterError(
            f"{out}: figure format must be one of {sorted(FIGURE_SUFFIXES)}, got {out.suffix!r}"
        )


def _save(fig: Any, out: Path) -> Path:
    """Save atomically; when ``out`` cannot be written, keep the figure elsewhere (returned)."""
    fmt = out.suffix.lower().lstrip(".")
    written, _ = write_with_fallback(
        out, lambda tmp: fig.savefig(tmp, dpi=130, bbox_inches="tight", format=fmt)
    )
    return written


def _time_label(d: dict[str, Any]) -> str:
    from aetools.signal import time_label_of

    return time_label_of(d["signal"]["source"])


def zoom_span(d: dict[str, Any]) -> tuple[int, int, str]:
    """The samples ``[start, stop)`` of the excerpt that the zoom panel shows, and its title.

    A record longer than its stored excerpt: the excerpt (its first samples). A record that
    the excerpt holds whole (<= 4000 samples, drawn sample by sample in the record panel): its
    largest event (``aetools.events.extract_events`` at the analysis' ``min_drop``) with half
    its length of context on each side, since the whole record again would show nothing new.
    """
    ex = d["signal_excerpt"]
    v = np.asarray(ex["values"], dtype=float)
    n = int(d["signal"]["n_samples"])
    if v.size < n or v.size < 3:
        return 0, v.size, f"zoom: the first {v.size} of {n} samples"
    from aetools.events import extract_events

    min_drop = (d.get("options") or {}).get("min_drop")
    ev = extract_events(v, min_drop=float(min_drop) if isinstance(min_drop, int | float) else 0.0)
    if not len(ev):
        return 0, v.size, f"zoom: the whole record ({n} samples, no events)"
    big = ev.loc[ev["size"].idxmax()]
    i0, i1 = int(big["i_max"]), int(big["i_min"])
    pad = max(5, (i1 - i0) // 2)
    start, stop = max(0, i0 - pad), min(v.size, i1 + pad + 1)
    title = f"zoom: the largest event (dR = {big['size']:.4g}, samples {i0}..{i1} of {n})"
    return start, stop, title


def _draw_signal(ax: Any, d: dict[str, Any], span: tuple[int, int, str] | None = None) -> None:
    """The zoom panel: the samples of :func:`zoom_span` (their span is shaded on the record)."""
    start, stop, title = zoom_span(d) if span is None else span
    ex = d["signal_excerpt"]
    v = np.asarray(ex["values"], dtype=float)[start:stop]
    t = ex["t0"] + ex["dt"] * np.arange(start, start + v.size)
    ax.plot(t, v, lw=0.6, color="k", marker="." if v.size <= 200 else None, ms=3)
    if v.size:
        ax.set_xlim(t[0], t[-1])
    unit = _time_label(d)
    ax.set_xlabel(f"t ({unit})")
    ax.set_ylabel("R")
    ax.set_title(title, fontsize=9)


def _draw_record(ax: Any, d: dict[str, Any], span: tuple[int, int, str] | None = None) -> None:
    """The whole record as its min/max envelope (every burst visible, however long); the span
    of the zoom panel (:func:`zoom_span`) shaded."""
    env = d.get("signal_envelope")
    unit = _time_label(d)
    n = d["signal"]["n_samples"]
    if not env:  # a JSON of schema < 1.3: only the excerpt is stored
        _draw_signal(ax, d, (0, len(d["signal_excerpt"]["values"]), "the first samples"))
        return
    lo = np.asarray(env["min"], dtype=float)
    hi = np.asarray(env["max"], dtype=float)
    spb = int(env["samples_per_bin"])
    t = env["t0"] + env["dt"] * spb * np.arange(lo.size)
    if spb == 1:
        ax.plot(t, hi, lw=0.6, color="k", label="signal")
    else:
        ax.fill_between(t, lo, hi, step="post", lw=0.3, color="k", label="min/max envelope")
    ex = d["signal_excerpt"]
    start, stop, _ = zoom_span(d) if span is None else span
    if stop - start < n:
        t_a, t_b = (ex["t0"] + ex["dt"] * i for i in (start, stop - 1))
        ax.axvspan(t_a, t_b, color="C1", alpha=0.25, lw=0)
    t_end = env["t0"] + env["dt"] * (n - 1)
    ax.set_xlim(env["t0"], t_end)
    ax.set_xlabel(f"t ({unit})")
    ax.set_ylabel("R")
    how = f"min/max of {spb} samples per bin" if spb > 1 else "every sample"
    ax.set_title(f"whole record: {n} samples ({how}); shaded: the zoom below", fontsize=9)


def _fit_scale(d: dict[str, Any]) -> float:
    """Factor from the fitted subsample to the whole catalogue (1 without subsampling).

    The fitted curves are ``n_in_range * pdf`` of the events that were fitted; with
    ``max_fit_events`` in effect those are a uniform subsample of ``n_fitted`` of the
    ``n_usable`` events, while the points count every event: the expected count of the whole
    catalogue in the fitted range is the subsample's times ``n_usable / n_fitted``.
    """
    fe = (d.get("exponents") or {}).get("fitted_events") or {}
    n_fit, n_all = fe.get("n_events_fitted"), fe.get("n_events_usable")
    if not fe.get("subsampled") or not n_fit or not n_all:
        return 1.0
    return float(n_all) / float(n_fit)


#: Mantissas of the tick candidates on a short log axis, coarsest set first.
_TICK_MANTISSAS = ((1.0,), (1.0, 2.0, 5.0), (1.0, 2.0, 3.0, 5.0), (1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9))


def log_ticks(lo: float, hi: float, max_ticks: int = 4) -> list[float]:
    """Tick positions for a log axis ``[lo, hi]`` spanning less than about a decade: the
    coarsest 1-2-5-like set with at least 2 ticks inside, thinned to ``max_ticks``."""
    ticks: list[float] = []
    for mant in _TICK_MANTISSAS:
        decades = range(int(np.floor(np.log10(lo))) - 1, int(np.ceil(np.log10(hi))) + 1)
        ticks = [m * 10.0**e for e in decades for m in mant]
        ticks = sorted(t for t in ticks if lo <= t * (1 + 1e-9) and t <= hi * (1 + 1e-9))
        if len(ticks) >= 2:
            break
    step = -(-len(ticks) // max_ticks)
    return ticks[::step]


def _readable_log_ticks(ax: Any) -> None:
    """On a log axis spanning less than two decades, put a few 1-2-5 ticks labelled as plain
    numbers, instead of matplotlib's labels at every integer multiple (which overlap: the
    D(dR) panel of a record of 7 events spanned 25 x, and its nine labels ran together)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() != "log":
            continue
        lo, hi = sorted(lim)
        if not (lo > 0 and np.isfinite(hi)) or hi / lo >= 100:
            continue
        axis.set_major_locator(FixedLocator(log_ticks(lo, hi)))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:.3g}"))
        axis.set_minor_formatter(NullFormatter())


#: Colours of the windows' lines and shading (the widest or lower stage, the upper stage).
WINDOW_COLOURS = {"": "C2", "1": "C2", "2": "C4"}
#: The note under a panel that shows the paper's reading (dashed).
READING_NOTE = (
    "dashed: least-squares slope of the log-binned density, as the paper reads its figures; "
    "biased: see docs/fits-validation.md"
)


def _draw_windows(ax: Any, items: list[dict], scale: float) -> None:
    """Each power-law window shaded, its fitted line drawn over ``[a, b]`` only (``gid``
    ``window`` / ``window 1`` / ``window 2``)."""
    for w in items or []:
        colour = WINDOW_COLOURS.get(w.get("stage", ""), "C2")
        a, b = w["range"]
        ax.axvspan(a, b, color=colour, alpha=0.12, lw=0)
        c = w["curve"]
        y = scale * np.asarray(c["density"], dtype=float)
        text = textwrap.fill(w["label"], 34, break_long_words=False)
        (ln,) = ax.loglog(c["x"], y, "-", color=colour, lw=1.8, label=text)
        ln.set_gid("window" + (f" {w['stage']}" if w.get("stage") else ""))


def _draw_reading(ax: Any, r: dict | None) -> None:
    """The paper's reading, dashed, over its range (``gid`` ``paper reading``); it reads every
    event, so it is not scaled to a subsample."""
    if not r:
        return
    c = r["curve"]
    text = textwrap.fill(r["label"], 34, break_long_words=False)
    (ln,) = ax.loglog(c["x"], c["density"], "--", color="0.35", lw=1.0, label=text, zorder=1.5)
    ln.set_gid("paper reading")


def _legend_below(ax: Any) -> None:
    """The legend under the panel, where it covers no data point."""
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)


def _draw_distribution(
    ax: Any, dist: dict[str, Any], label: str, fit: dict | None, unit: str = "", scale: float = 1.0
) -> None:
    """D(label) against label; ``unit`` (durations) labels both axes; the fitted curve is
    multiplied by ``scale`` (:func:`_fit_scale`) so that it follows the points. The power-law
    windows are shaded with their lines over their own ranges, the paper's reading dashed;
    the legend sits under the panel and the verdict in its title, off the points."""
    c = np.asarray(dist["centers"], dtype=float)
    dens = np.asarray(dist["density"], dtype=float)
    ok = np.isfinite(dens) & (dens > 0)
    ax.loglog(c[ok], dens[ok], "o", ms=4, mfc="none", color="C0", label="data (density)")
    title = None
    if fit:
        curve = fit.get("curve")
        if curve:
            y = scale * np.asarray(curve["density"], dtype=float)
            # wrapped: a two-stage-with-cutoff label is wider than the panel on one line
            text = textwrap.fill("whole range: " + fit["label"], 34, break_long_words=False)
            (ln,) = ax.loglog(curve["x"], y, "-", color="C3", lw=1.2, label=text)
            ln.set_gid("whole range")
        for xc in fit.get("crossovers") or []:
            if xc is not None:
                ax.axvline(xc, color="C3", ls=":", lw=1)
        rng = fit.get("range")
        if rng:
            ax.axvspan(rng[0], rng[1], color="C3", alpha=0.06, lw=0)
        _draw_windows(ax, fit.get("windows") or [], scale)
        _draw_reading(ax, fit.get("paper_reading"))
        if fit.get("no_power_law"):
            title = "whole range: no power law"
            if fit.get("windows"):
                title += "; shaded: window"
    if title:
        ax.set_title(title, fontsize=8, color="C3")
    from aetools.signal import per_unit

    ax.set_xlabel(f"{label} ({unit})" if unit else label)
    per = f" (per {per_unit(unit)})" if unit else ""
    ax.set_ylabel(f"D({label}): counts / bin width{per}")
    _legend_below(ax)
    _readable_log_ticks(ax)


def _draw_conditional(
    ax: Any, cond: dict[str, Any], xline: dict | None, unit: str, xreading: dict | None = None
) -> None:
    c = np.asarray(cond["centers"], dtype=float)
    m = np.asarray(cond["mean_duration"], dtype=float)
    se = np.asarray(cond["stderr"], dtype=float)
    ok = np.isfinite(m) & (m > 0)
    ax.errorbar(
        m[ok],
        c[ok],
        xerr=np.nan_to_num(se[ok]),
        fmt="s",
        ms=3,
        mfc="none",
        color="C0",
        label="data",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    if xline:
        # the reported fit, over the <T>_c range it was fitted on (older JSON: the points')
        tr = xline.get("t_range")
        if tr:
            tt = np.geomspace(tr[0], tr[1], 50)
        else:
            tt = np.geomspace(max(m[ok].min(), 1e-300), m[ok].max(), 50) if ok.any() else None
        if tt is not None:
            ax.plot(tt, xline["C"] * tt ** xline["x"], "-", color="C3", lw=1.6,
                    label=xline["label"], zorder=2.5)  # fmt: skip
    if xreading:
        tt = np.geomspace(xreading["t_range"][0], xreading["t_range"][1], 50)
        (ln,) = ax.plot(tt, xreading["C"] * tt ** xreading["x"], "--", color="0.35", lw=1.0,
                        label=xreading["label"], zorder=1.5)  # fmt: skip
        ln.set_gid("paper reading")
    ax.set_xlabel(f"<T>_c ({unit})")
    ax.set_ylabel("dR")
    _legend_below(ax)
    _readable_log_ticks(ax)


def lle_panel_text(ly: dict[str, Any], chaos: dict[str, Any] | None) -> tuple[str, str | None]:
    """The LLE panel's title and the label of its fitted line (None: no line is drawn).

    The panel says what the summary says (:func:`aetools.report.lle_words`): the line and
    its value only for an estimate the chaos test calls chaotic; "not determinable" and "not
    distinguishable from ..." are drawn as such, with no line and no number. A JSON without a
    chaos test (schema < 2.3): the value when the estimate converged, else "not
    determinable"."""
    if chaos is None:
        if ly.get("converged", True) and ly.get("lle") is not None:
            return "LLE (Rosenstein)", f"slope -> LLE = {ly['lle']:.3g}"
        return "LLE (Rosenstein): not determinable", None
    verdict = chaos.get("verdict") or "not determinable"
    lle, iv = chaos.get("lle"), chaos.get("lle_interval") or [None, None]
    if chaos.get("chaotic") and lle is not None:
        inter = f" [{iv[0]:.3g}, {iv[1]:.3g}]" if None not in iv else ""
        return "LLE (Rosenstein): chaotic", f"slope -> LLE = {lle:.3g}{inter}"
    return f"LLE (Rosenstein): {verdict}", None


def _draw_lle(ax: Any, ly: dict[str, Any], chaos: dict[str, Any] | None = None) -> None:
    title, line_label = lle_panel_text(ly, chaos)
    k = np.asarray(ly.get("k") or [], dtype=float)
    y = np.asarray(ly.get("log_divergence") or [], dtype=float)
    if k.size:
        ax.plot(k, y, ".", ms=3, color="C0", label="<ln d(k)>")
        fr = ly.get("fit_range")
        if line_label and fr and ly.get("lle_per_sample") is not None:
            # fit_range is (start, stop) with stop exclusive (aetools.lyapunov_series): the line
            # spans exactly the fitted points, its intercept is their least-squares one
            kk = np.arange(fr[0], fr[1])
            sel = (k >= fr[0]) & (k < fr[1])
            if sel.any():
                b = np.mean(y[sel] - ly["lle_per_sample"] * k[sel])
                ax.plot(kk, b + ly["lle_per_sample"] * kk, "-", color="C3", label=line_label)
    ax.set_xlabel("k (samples)")
    ax.set_ylabel("mean log divergence")
    wrapped = "\n".join(textwrap.wrap(title, 44))
    ax.set_title(wrapped, fontsize=8 if line_label else 7.5,
                 color="k" if line_label else "C3")  # fmt: skip
    if k.size:
        ax.legend(fontsize=7)


def _annotate_x(ax: Any, ex: dict) -> None:
    """Say in the <T>_c panel's title when x is not determinable or not fitted (no line then),
    and when it was determined over the windows' joint range."""
    xd = ex.get("x")
    text = None
    if xd and not xd.get("determinable", True):
        text = "x not determinable on this range"
    elif ex and xd is None:
        text = "x not fitted"
    elif xd and (ex.get("relation_exponents") or {}).get("from") == "windows":
        ax.set_title("x over the power-law windows' joint range", fontsize=8)
    if text:
        ax.set_title(text.replace("\n", " "), fontsize=8, color="C3", weight="bold")


def _draw_plateau(ax: Any, q: dict | None, symbol: str, label: str) -> None:
    """The ML exponent and its SE against the lower cutoff at the fitted xmax
    (:mod:`aetools.fits.plateau`), with the fitted range's lower end marked."""
    law = (q or {}).get("law") or {}
    pl = law.get("plateau")
    if not pl:
        ax.text(0.5, 0.5, "no plateau view", ha="center", transform=ax.transAxes)
        return
    x = np.asarray(pl["xmin"], dtype=float)
    a = np.asarray([np.nan if v is None else v for v in pl["alpha"]], dtype=float)
    se = np.asarray([np.nan if v is None else v for v in pl["stderr"]], dtype=float)
    ok = np.isfinite(a)
    ax.semilogx(x[ok], a[ok], "o-", ms=3, lw=0.8, color="C0", label=f"ML {symbol}(xmin)")
    ax.fill_between(x[ok], (a - se)[ok], (a + se)[ok], color="C0", alpha=0.2, lw=0, label="+- SE")
    rng = q.get("range") if q else None
    if rng:
        ax.axvline(rng[0], color="C3", ls=":", lw=1, label="fitted xmin")
    pr = pl.get("plateau_range")
    if pr:
        ax.axvspan(pr[0], pr[1], color="C2", alpha=0.1, lw=0, label="plateau")
    if ok.any():
        lo, hi = np.nanpercentile(a[ok], [5, 95])
        pad = 0.3 * max(hi - lo, 0.2)
        ax.set_ylim(lo - pad, hi + pad)
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())  # a short range labels its minor ticks
    ax.set_xlabel(f"lower cutoff of {label}")
    ax.set_ylabel(f"{symbol} on [xmin, {pl['xmax']:.3g}]")
    ax.legend(fontsize=7, loc="best")


def _draw_plateau_map(ax: Any, q: dict | None, symbol: str, label: str) -> None:
    """The ML exponent over (xmin, xmax) (NaN cells: too few events or too short a range)."""
    pl = (((q or {}).get("law") or {}).get("plateau") or {}).get("map")
    if not pl:
        ax.text(0.5, 0.5, "no map", ha="center", transform=ax.transAxes)
        return
    a = np.asarray([[np.nan if v is None else v for v in row] for row in pl["alpha"]], float)
    if not np.isfinite(a).any():
        ax.text(0.5, 0.5, "no admissible cell", ha="center", transform=ax.transAxes)
        return
    x0 = np.log10(np.asarray(pl["xmin"], dtype=float))
    x1 = np.log10(np.asarray(pl["xmax"], dtype=float))
    lo, hi = np.nanpercentile(a, [5, 95])
    im = ax.pcolormesh(x0, x1, np.ma.masked_invalid(a), shading="nearest", cmap="viridis",
                       vmin=lo, vmax=hi)  # fmt: skip
    ax.set_xlabel(f"log10 xmin ({label})")
    ax.set_ylabel(f"log10 xmax ({label})")
    ax.set_title(f"{symbol} over (xmin, xmax)", fontsize=9)
    ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.02, label=f"ML {symbol}")


def _has_plateau(ex: dict) -> bool:
    return any(((ex.get(k) or {}).get("law") or {}).get("plateau") for k in ("size", "duration"))


def _record_title(sig: dict[str, Any]) -> str:
    """The figure's name of what was analysed: the file name, else "array of N samples" (the
    waveform's N on the waveform path, whose ``signal`` is the envelope)."""
    src = sig.get("source") or {}
    if src.get("path"):
        return Path(str(src["path"])).name
    n = src.get("waveform_n_samples", sig.get("n_samples"))
    what = "waveform array" if src.get("format") == "envelope" else "array"
    return f"{what} of {n} samples" if n is not None else what


def analysis_figure(d: dict[str, Any], title: str | None = None) -> Any:
    """The analysis figure of a JSON document (``AnalysisResult.to_dict()``), not saved.

    Panels (``Axes.get_label()``): ``record`` (the whole signal as a min/max envelope),
    ``zoom`` (its first samples; the largest event of a record of <= 4000 samples, which the
    record panel shows whole: :func:`zoom_span`), ``D(dR)``, ``D(T)``, ``<T>_c`` and, when
    computed, ``LLE``. "no power law" and "x not determinable" are panel titles (red), never
    text over the points; colorbars are labelled.
    The title (``fig._suptitle``) is ``title``, by default the input's file name or, for an
    array, "array of N samples"; the AE type follows when classified.
    """
    plt = pyplot()
    ex = d.get("exponents") or {}
    plot_data = ex.get("plot") or {}
    ly = d.get("lyapunov")
    n_panels = 5 if ly else 4
    plateau_row = _has_plateau(ex)
    # constrained layout: each row gets the room its legends (under the panels) need
    fig = plt.figure(
        figsize=(3.6 * (n_panels - 1), 14.5 if plateau_row else 11.0), layout="constrained"
    )
    gs = fig.add_gridspec(
        4 if plateau_row else 3,
        n_panels - 1,
        height_ratios=(1.0, 1.0, 1.6, 1.6) if plateau_row else (1.0, 1.0, 1.6),
    )
    ax_rec = fig.add_subplot(gs[0, :], label="record")
    ax_sig = fig.add_subplot(gs[1, :], label="zoom")
    names = ["D(dR)", "D(T)", "<T>_c", "LLE"][: n_panels - 1]
    axes = [fig.add_subplot(gs[2, i], label=nm) for i, nm in enumerate(names)]
    span = zoom_span(d)
    _draw_record(ax_rec, d, span)
    _draw_signal(ax_sig, d, span)
    unit = _time_label(d)
    scale = _fit_scale(d)
    if d["events"]["count"]:
        _draw_distribution(
            axes[0], d["size_distribution"], "dR", plot_data.get("size"), scale=scale
        )
        _draw_distribution(
            axes[1],
            d["duration_distribution"],
            "T",
            plot_data.get("duration"),
            unit=unit,
            scale=scale,
        )
        _draw_conditional(
            axes[2],
            d["conditional_mean_duration"],
            plot_data.get("x"),
            unit,
            plot_data.get("x_paper_reading"),
        )
    else:
        for ax in axes[:3]:
            ax.text(0.5, 0.5, "no events", ha="center", transform=ax.transAxes)
    if ly:
        _draw_lle(axes[3], ly, d.get("chaos"))
    _annotate_x(axes[2], ex)
    if plateau_row:
        row = [
            fig.add_subplot(gs[3, i], label=nm)
            for i, nm in enumerate(["plateau D(dR)", "plateau D(T)", "map D(dR)"][: n_panels - 1])
        ]
        _draw_plateau(row[0], ex.get("size"), "alpha", "dR")
        _draw_plateau(row[1], ex.get("duration"), "beta", "T")
        if len(row) > 2:
            _draw_plateau_map(row[2], ex.get("size"), "alpha", "dR")
    title = _record_title(d["signal"]) if title is None else title
    cls = d.get("classification")
    if cls:
        kind = cls.get("type")
        if kind in ("I", "II", "III", "IV", "V"):
            title += f"  -  AE type {kind} (confidence {cls.get('confidence', 0):.2f})"
        elif kind == "noise-like":
            title += "  -  noise-like: no AE type"  # the noise test (docs/classifier.md)
        elif kind == "not classifiable":
            title += "  -  too short for an AE type"
        else:
            title += "  -  AE type not determined"  # the stage was skipped or gave no type
    fig.suptitle(title, fontsize=11)
    if _has_reading(plot_data):
        fig.supxlabel(READING_NOTE, fontsize=8)
    return fig


def _has_reading(plot_data: dict) -> bool:
    return bool(
        plot_data.get("x_paper_reading")
        or any((plot_data.get(k) or {}).get("paper_reading") for k in ("size", "duration"))
    )


def plot_analysis_dict(
    d: dict[str, Any], out: str | os.PathLike[str], title: str | None = None
) -> Path:
    """Draw the analysis figure from a JSON document (``AnalysisResult.to_dict()``); returns
    the path written (elsewhere when ``out`` could not be written, see ``_atomic``).
    ``title``: see :func:`analysis_figure`."""
    out = Path(out)
    check_figure_suffix(out)
    plt = pyplot()
    fig = analysis_figure(d, title=title)
    written = _save(fig, out)
    plt.close(fig)
    return written


def plot_analysis(result: Any, out: str | os.PathLike[str], title: str | None = None) -> Path:
    """Draw the analysis figure of an :class:`~aetools.result.AnalysisResult` (``title``: by
    default the input's file name, or "array of N samples")."""
    return plot_analysis_dict(result.to_dict(), out, title=title)


def plot_simulation_npz(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> Path:
    """The paper's figure-2 panels from a simulator NPZ: R_AE against time; when stored, the
    space-time plot of v(r, t) and the (X, v) orbit of the recorded site (log v: the orbit
    spans the slow and fast branches of the peel force)."""
    out = Path(out)
    check_figure_suffix(out)
    plt = pyplot()
    from aeshared import sim_npz

    z = sim_npz.read(path)
    r = np.asarray(z.R_AE, dtype=float)
    dt, t0, v_field, v_dt = z.dt, z.t0, z.v_field, z.field_dt
    site = (z.site_X, z.site_v) if z.site_X is not None and z.site_v is not None else None
    t = t0 + dt * np.arange(r.size)
    n_rows = 1 + (v_field is not None)
    fig = plt.figure(figsize=(13 if site is not None else 10, 3.2 * n_rows))
    gs = fig.add_gridspec(n_rows, 3 if site is not None else 1)
    width = slice(0, 2) if site is not None else slice(0, 1)
    ax_r = fig.add_subplot(gs[0, width])
    ax_r.plot(t, r, lw=0.5, color="k")
    ax_r.set_xlim(t[0], t[-1])
    ax_r.set_xlabel("t (time units)")
    ax_r.set_ylabel("R_AE")
    if v_field is not None:
        ax = fig.add_subplot(gs[1, width], sharex=ax_r)
        tdt = v_dt if v_dt is not None else dt * max(1, r.size // max(v_field.shape[0], 1))
        im = ax.imshow(
            np.log10(np.maximum(v_field.T, 1e-6)),
            aspect="auto",
            origin="lower",
            extent=(t0, t0 + tdt * v_field.shape[0], 0, v_field.shape[1]),
            cmap="viridis",
        )
        ax.set_xlabel("t (time units)")
        ax.set_ylabel("site r")
        cax = ax.inset_axes((1.01, 0.0, 0.015, 1.0))
        fig.colorbar(im, cax=cax, label="log10 v(r, t)")
    if site is not None:
        ax = fig.add_subplot(gs[:, 2])
        ax.semilogy(site[0], np.maximum(site[1], 1e-12), lw=0.5, color="C0")
        ax.set_xlabel("X (recorded site)")
        ax.set_ylabel("v (recorded site)")
        ax.set_title("(X, v) orbit", fontsize=9)
    fig.tight_layout()
    written = _save(fig, out)
    plt.close(fig)
    return written


def plot_file(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> list[Path]:
    """Draw the figures of an analysis JSON or a simulator NPZ; returns the paths written.

    A ``.png`` target also gets a ``.pdf`` twin (and vice versa is not done: PDF only).
    """
    path, out = Path(path), Path(out)
    if not path.is_file():
        raise InputNotFoundError("no such file", path=path)
    if path.suffix.lower() == ".npz":
        written = [plot_simulation_npz(path, out)]
    elif path.suffix.lower() == ".json":
        try:
            d = json.loads(path.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError(f"not an analysis JSON ({exc})", path=path) from None
        if not isinstance(d, dict) or d.get("schema") != "aetools.analysis":
            raise InputError("not an aetools analysis JSON (no 'schema' key)", path=path)
        written = [plot_analysis_dict(d, out)]
    else:
        raise InputError("expected an analysis .json or a simulator .npz", path=path)
    if out.suffix.lower() == ".png":
        pdf = out.with_suffix(".pdf")
        if path.suffix.lower() == ".npz":
            written.append(plot_simulation_npz(path, pdf))
        else:
            written.append(plot_analysis_dict(d, pdf))
    return written
