"""What a new user reads in the figures (issue 22): verdict labels never over the points, a
zoom panel that shows what the record panel does not, labelled colorbars, a phase diagram
whose title and legend say what is drawn, and progress while the catalogue figure is drawn.

The figures are checked through their artists (bounding boxes in display coordinates, colorbar
labels, legend entries against the markers drawn), as a reader looks at them."""

from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

import aetools  # noqa: E402
from aetools.plotting import analysis_figure  # noqa: E402


def walk(n: int = 3000, seed: int = 3) -> np.ndarray:
    return np.abs(np.cumsum(np.random.default_rng(seed).standard_normal(n)))


@pytest.fixture(scope="module")
def short_record():
    """A record of 3000 samples (the excerpt holds it whole): no power law, x not fitted."""
    res = aetools.analyze(walk(), fs=100.0, n_boot=5, lyapunov=False, classify=False)
    return res, json.loads(json.dumps(res.to_dict()))


def _points(ax) -> np.ndarray:
    """Display coordinates of every marker drawn in ``ax`` (lines with markers, collections)."""
    pts = []
    for line in ax.lines:
        if line.get_marker() in (None, "None", "", " ") or not line.get_visible():
            continue
        xy = np.column_stack([np.asarray(line.get_xdata(), float), line.get_ydata()])
        pts.append(xy[np.isfinite(xy).all(axis=1)])
    for coll in ax.collections:
        off = np.asarray(coll.get_offsets(), dtype=float)
        if off.ndim == 2 and off.shape[0] and coll.get_offset_transform() is ax.transData:
            pts.append(off[np.isfinite(off).all(axis=1)])
    if not pts:
        return np.empty((0, 2))
    return ax.transData.transform(np.vstack(pts))


def _texts(ax) -> list:
    titles = [ax.title, ax._left_title, ax._right_title]
    return [t for t in [*ax.texts, *titles] if t.get_text().strip() and t.get_visible()]


def test_verdict_labels_do_not_cover_points(short_record):
    """'no power law' and 'x not fitted' sat at fixed corners inside the axes, over the points
    when the data reach that corner (a rising density; a <T>_c that falls): each label's box
    must hold no data point, whatever the data."""
    _, d = short_record
    d = json.loads(json.dumps(d))
    for key in ("size_distribution", "duration_distribution"):  # points up to the top right
        dist = d[key]
        c = np.asarray(dist["centers"], dtype=float)
        dist["density"] = list(np.where(np.isfinite(c), c / np.nanmin(c), np.nan))
    cond = d["conditional_mean_duration"]  # points down to the bottom right
    cond["mean_duration"] = cond["mean_duration"][::-1]
    cond["stderr"] = [0.0] * len(cond["stderr"])
    fig = analysis_figure(d)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    checked = 0
    for ax in fig.axes:
        pts = _points(ax)
        for text in _texts(ax):
            if not any(w in text.get_text() for w in ("no power law", "x not")):
                continue
            box = text.get_window_extent(renderer)
            inside = (
                (pts[:, 0] >= box.x0)
                & (pts[:, 0] <= box.x1)
                & (pts[:, 1] >= box.y0)
                & (pts[:, 1] <= box.y1)
            )
            assert not inside.any(), (ax.get_label(), text.get_text(), int(inside.sum()))
            checked += 1
    assert checked >= 3  # both distributions' "no power law" and the <T>_c panel's note


def test_zoom_of_a_short_record_shows_its_largest_event(short_record):
    """A record that the excerpt holds whole (<= 4000 samples) was drawn twice (record and
    zoom); the zoom now shows its largest event, found independently in the result's events."""
    res, d = short_record
    fig = analysis_figure(d)
    ax = {a.get_label(): a for a in fig.axes}
    rec, zoom = ax["record"].get_xlim(), ax["zoom"].get_xlim()
    assert zoom[1] - zoom[0] < 0.1 * (rec[1] - rec[0])
    big = res.events.loc[res.events["size"].idxmax()]
    assert zoom[0] <= big["t_max"] < big["t_min"] <= zoom[1]
    assert "largest event" in ax["zoom"].get_title()


def _colorbars(fig) -> list:
    return [a for a in fig.axes if getattr(a, "_colorbar", None) is not None]


def test_analysis_colorbars_are_labelled(short_record):
    fig = analysis_figure(short_record[1])
    bars = _colorbars(fig)
    assert bars, "the plateau map has a colorbar"
    assert all(b.get_ylabel().strip() or b.get_xlabel().strip() for b in bars)


def _fake_sweep(out, rows, axes=("V", "C_f")):
    """A sweep directory as the engine leaves it: its manifest and one Parquet row per point."""
    (out / "points").mkdir(parents=True)
    (out / "sweep.json").write_text(json.dumps({"axis_order": list(axes), "points": []}))
    for i, row in enumerate(rows):
        pd.DataFrame([{"point_key": f"p{i}", **row}]).to_parquet(out / "points" / f"p{i}.parquet")


def _sweep_figure(tmp_path, monkeypatch, rows):
    from matplotlib.figure import Figure

    from aetools.sweep.plot import plot_sweep

    figs = []
    real = Figure.savefig

    def keep(self, *a, **k):
        figs.append(self)
        return real(self, *a, **k)

    monkeypatch.setattr(Figure, "savefig", keep)
    _fake_sweep(tmp_path / "sw", rows)
    plot_sweep(tmp_path / "sw", tmp_path / "sw.png")
    return figs[-1]


def _row(v, cf, seed, kind, lle, alpha1=math.nan):
    return {
        "V": v,
        "C_f": cf,
        "seed": seed,
        "type": kind,
        "error": None,
        "lle_equations": lle,
        "lle_series": math.nan,
        "lle_series_converged": False,
        "alpha1": alpha1,
        "alpha2": math.nan,
    }


def test_phase_diagram_title_legend_and_colorbars(tmp_path, monkeypatch):
    """One seed, every cell chaotic: the title says '1 seed', the legend lists the star and
    no circle or red outline (none is drawn), and every colorbar says what its colours are."""
    rows = [
        _row(1.48, 0.788, 0, "I", 0.2, 1.1),
        _row(1.48, 7.88, 0, "II", 0.4, 1.3),
        _row(4.48, 0.788, 0, "I", 0.1),
        _row(4.48, 7.88, 0, "III", 0.3, 1.2),
    ]
    fig = _sweep_figure(tmp_path, monkeypatch, rows)
    title = fig._suptitle.get_text()
    assert "4 points, 1 seed\n" in title and "1 seeds" not in title
    legend = fig.axes[0].get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert "chaotic (LLE > 0)" in labels
    assert "LLE <= 0" not in labels and "seeds differ" not in labels
    stars = [ln for ln in fig.axes[0].lines if ln.get_marker() == "*"]
    circles = [ln for ln in fig.axes[0].lines if ln.get_marker() == "o"]
    assert len(stars) == 4 and not circles
    bars = _colorbars(fig)
    assert len(bars) == 2  # the LLE and alpha1 maps (alpha2 has no value)
    assert all(b.get_ylabel().strip() for b in bars)


def test_catalogue_figure_shows_progress(tmp_path, capsys):
    """The hit catalogue's figure takes seconds per step (profiled: matplotlib's layout and
    each file): with progress=True a bar on stderr counts the layout and each file."""
    from aetools.hits.catalogue import catalogue_statistics, plot_catalogue
    from aetools.hits.detect import detect_hits

    rng = np.random.default_rng(5)
    fs, n = 1e6, 60_000
    u = 2e-5 * rng.standard_normal(n)  # 22 damped 150 kHz bursts of Pareto amplitudes
    t = np.arange(400) / fs
    for i in range(2_000, n - 1_000, 2_500):
        a = 1e-3 * (1.0 + rng.pareto(1.0))
        u[i : i + 400] += a * np.exp(-t / 4e-5) * np.sin(2 * np.pi * 150e3 * t)
    hits = detect_hits(u, fs=fs)
    stats = catalogue_statistics(hits, seed=0)
    written = plot_catalogue(stats, tmp_path / "cat.png", formats=(".png",), progress=True)
    assert written == [tmp_path / "cat.png"]
    err = capsys.readouterr().err
    assert "catalogue figure" in err and "2/2" in err


def test_phase_diagram_panel_titles_stay_inside_the_figure(tmp_path, monkeypatch):
    """A 3 x 3 grid (docs/sweep-example.png's): the panels are narrower than 'alpha1 (sizes;
    single or 1st stage)' once their colorbars have room; the title was cut at the figure's
    left edge (x0 = -2.6 px on the example sweep's rows; this grid of made-up rows lays out
    a little wider and does not reproduce the cut, so this is a guard). Every title's extent
    must lie within the figure."""
    rows = [
        {**_row(v, cf, s, kind, math.nan, 0.5), "alpha2": 0.2, "lle_series": 0.05}
        for v, kinds in zip((1.48, 2.98, 4.48), ("I IV I", "III V III", "II II V"), strict=True)
        for cf, kind in zip((0.788, 2.5, 7.88), kinds.split(), strict=True)
        for s in (0, 1)
    ]
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = _sweep_figure(tmp_path, monkeypatch, rows)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    box = fig.bbox
    for ax in fig.axes:
        t = ax.title
        if not t.get_text():
            continue
        ext = t.get_window_extent(renderer)
        assert ext.x0 >= box.x0 and ext.x1 <= box.x1, (t.get_text(), ext)


@pytest.mark.parametrize("span", [3.0, 25.0, 60.0, 99.0])
def test_short_log_axes_have_tick_labels_that_do_not_overlap(span):
    """A log axis spanning less than two decades gets a few labels that do not run together
    (matplotlib labels every multiple there: a 25 x span of a 7-event record got nine)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aetools.plotting import _readable_log_ticks

    fig, ax = plt.subplots(figsize=(2.3, 3.0))
    x = np.geomspace(2.1e-8, 2.1e-8 * span, 6)
    ax.loglog(x, 1.0 / x, "o")
    _readable_log_ticks(ax)
    fig.canvas.draw()
    boxes = [
        t.get_window_extent()
        for t in ax.get_xticklabels(which="both")
        if t.get_visible()
        and t.get_text()
        and ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]
    ]
    plt.close(fig)
    assert 2 <= len(boxes) <= 5
    boxes.sort(key=lambda b: b.x0)
    assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:], strict=False))
