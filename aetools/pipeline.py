"""The analysis pipeline behind ``aetools analyze``: load, events, distributions, then the
optional stages (exponents and scaling relations, Lyapunov exponent, AE type).

Each stage is a function ``stage(result, opts) -> None`` that fills its field of the
:class:`~aetools.result.AnalysisResult`; a stage that cannot run (too few events, a missing
second stage) records the reason in ``result.skipped`` instead of failing the analysis.
"""

from __future__ import annotations

import logging
import os
import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from aetools.distributions import conditional_mean_duration, log_binned_distribution
from aetools.errors import AEToolsError, ParameterError
from aetools.events import extract_events
from aetools.options import (  # noqa: F401  (the defaults, by their former names)
    DEFAULT_CLASSIFY_MAX_SAMPLES,
    DEFAULT_LLE_MAX_SAMPLES,
    DEFAULT_MAX_FIT_EVENTS,
    AnalysisOptions,
    build,
)
from aetools.result import AnalysisResult
from aetools.signal import Signal

log = logging.getLogger(__name__)

#: Fewest events for which power-law fits are attempted.
MIN_EVENTS_FOR_FITS = 50
#: The AE type of a waveform with at most one hit (the types I-V describe how bursts follow
#: each other: a single transient, or none, has no such sequence) and its event exponents.
ONE_HIT_TYPE = (
    "not classifiable: one hit: no catalogue (a single transient has no sequence of bursts)"
)
NO_HIT_TYPE = "not classifiable: no hits above the threshold"
ONE_HIT_EVENTS = (
    "one hit: the envelope's max-to-min drops are the wiggles of a single transient's coda, "
    "not a population of events"
)


def _stage_exponents(result: AnalysisResult, opts: dict[str, Any]) -> None:
    if result.hits is not None and len(result.hits) == 1:
        result.skipped["exponents"] = ONE_HIT_EVENTS
        return
    if result.n_events < MIN_EVENTS_FOR_FITS:
        result.skipped["exponents"] = (
            f"only {result.n_events} events (at least {MIN_EVENTS_FOR_FITS} needed for fits)"
        )
        return
    from aetools.fits import fit_event_exponents
    from aetools.fits.paper_reading import ReadingOptions
    from aetools.fits.window import WindowOptions

    ev = result.events
    reading = None
    if opts["reading"] == "paper":
        reading = ReadingOptions(
            bins_per_decade=opts["bins_per_decade"], n_boot=opts["n_boot"], seed=opts["seed"]
        )
    result.exponents = fit_event_exponents(
        ev["size"].to_numpy(),
        ev["n_samples"].to_numpy(),
        unit=result.signal.dt,
        seed=opts["seed"],
        n_boot=opts["n_boot"],
        progress=opts["progress"],
        time_label=result.signal.time_label,
        max_events=opts["max_fit_events"],
        windows=WindowOptions() if opts["window"] else None,
        reading=reading,
        relation_exponents=opts["relation_exponents"],
    )
    for step, seconds in result.exponents.timings.items():
        result.timings[f"exponents.{step}"] = seconds


def _leading_float(signal: Signal, max_samples: int) -> np.ndarray:
    return np.asarray(signal.values[: min(signal.n, max_samples)], dtype=np.float64)


def _stage_lyapunov(result: AnalysisResult, opts: dict[str, Any]) -> None:
    """The series LLE and its chaos test (:func:`aetools.chaos.chaos_test`: a positive slope is
    called chaotic only above the same estimator on surrogates of the record)."""
    from aetools.chaos import chaos_test
    from aetools.lyapunov_series import largest_lyapunov_exponent

    x = _leading_float(result.signal, opts["lle_max_samples"])
    with warnings.catch_warnings(record=True) as caught:
        # The convergence warning is part of the result (``lyapunov.warning``): log it once
        # instead of letting it escape to the terminal as a Python warning.
        warnings.simplefilter("always")
        result.lyapunov = largest_lyapunov_exponent(x, dt=result.signal.dt, seed=opts["seed"])
    for w in caught:
        log.info("lyapunov: %s", w.message)
    t = time.perf_counter()
    result.chaos = chaos_test(x, result=result.lyapunov, seed=opts["seed"])
    result.timings["lyapunov.chaos_test"] = time.perf_counter() - t


def _stage_classification(result: AnalysisResult, opts: dict[str, Any]) -> None:
    from aetools.classify import classify_signal

    if result.hits is not None and len(result.hits) <= 1:
        result.skipped["classification"] = ONE_HIT_TYPE if len(result.hits) else NO_HIT_TYPE
        return
    n = min(result.signal.n, opts["classify_max_samples"])
    x = _leading_float(result.signal, n)
    ev = result.events
    if n < result.signal.n:
        ev = ev[ev["i_min"] < n]
    # the series LLE breaks ties only when it is evidence of chaos (its chaos test); the
    # equations' LLE of a simulation always
    lle = None
    if result.chaos is not None and result.chaos.chaotic:
        lle = float(result.lyapunov.lle)
    if result.simulation and result.simulation.get("lle") is not None:
        lle = float(result.simulation["lle"])
    result.classification = classify_signal(x, dt=result.signal.dt, events=ev, lle=lle)


#: Optional stages in the order they run: (name, option that switches it, function).
STAGES: list[tuple[str, str, Callable[[AnalysisResult, dict[str, Any]], None]]] = [
    ("exponents", "fits", _stage_exponents),
    ("lyapunov", "lyapunov", _stage_lyapunov),
    ("classification", "classify", _stage_classification),
]


#: Waveform path: the energy envelope's window (10 periods of a 100 kHz carrier, the low end
#: of AE sensor bands: the carrier's ripple averages out, a burst's decay of ~100 us does not).
DEFAULT_ENVELOPE_WINDOW = 100e-6


def _check_kind(
    signal: Signal, signal_kind: str, envelope: float | None, waveform_options: Sequence[str] = ()
) -> tuple[Any, Any]:
    """The input's kind and path (:func:`aetools.hits.kind.input_path`: the path, why, and a
    warning naming the fraction of negative samples of an energy)."""
    from aetools.hits.kind import input_path

    path = input_path(signal, force=None if signal_kind == "auto" else signal_kind)
    kind = path.kind
    log.info("%s", kind.describe())
    if path.warning:
        log.warning("input: %s", path.warning)
    if waveform_options and not kind.is_waveform:
        raise ParameterError(
            f"{', '.join(waveform_options)}: only for a raw waveform; the input is "
            f"{kind.describe().removeprefix('input: ')}"
            + (
                "; force the waveform path with signal_kind='waveform' (--signal-kind waveform)"
                if not kind.forced
                else ""
            )
        )
    if envelope is not None and not kind.is_waveform:
        raise ParameterError(
            f"an envelope applies to a waveform; {kind.describe().removeprefix('input: ')}"
            + ("; force it with signal_kind='waveform'" if not kind.forced else "")
        )
    return kind, path


def _waveform_path(
    signal: Signal,
    *,
    envelope: float,
    envelope_method: str,
    threshold: float | None,
    threshold_db: float | None,
    preamp_gain_db: float,
    scale: float | None,
    progress: bool,
) -> tuple[Signal, Any, float]:
    """Hits and the energy envelope of a waveform; returns (envelope, hits, default min_drop)."""
    from aetools.hits.detect import HitTiming, check_timing_resolution, detect_hits
    from aetools.hits.envelope import envelope as energy_envelope

    if signal.source.get("time_unit", "s") != "s":
        raise ParameterError(
            "the input is a raw waveform but has no sampling rate in Hz: give fs (CLI: --fs), "
            "or take it as an energy signal with signal_kind='energy' (--signal-kind energy)"
        )
    try:  # before the work: AE hit timing on a slowly sampled signed signal means nothing
        check_timing_resolution(HitTiming(), signal.fs)
    except ParameterError as exc:
        raise ParameterError(
            f"the input was taken for a raw AE waveform, but {exc}; take it as an energy "
            "signal with signal_kind='energy' (--signal-kind energy)"
        ) from None
    from aetools.hits.vallen import acquisition_options

    # a .tradb's hits at the acquisition's threshold and timing, as `aetools hits` finds them
    acq, acq_notes = acquisition_options(signal)
    levels = {"threshold": threshold, "threshold_db": threshold_db}
    if acq_notes and (threshold is not None or threshold_db is not None):
        acq.pop("threshold", None)
        acq_notes.append("threshold as given")
    hits = detect_hits(
        signal,
        **{**levels, **acq},
        preamp_gain_db=preamp_gain_db,
        scale=scale,
        check_kind=False,  # the path was chosen by (or forced past) the same test
        progress=progress,
    )
    if acq_notes:
        hits.attrs["acquisition"] = acq_notes
    thr_v = hits.attrs["settings"]["threshold"]
    env = energy_envelope(signal, envelope, method=envelope_method, scale=scale)  # type: ignore[arg-type]
    return env, hits, float(thr_v) ** 2


def analyze(
    source: str | os.PathLike[str] | np.ndarray | Signal | Any,
    options: AnalysisOptions | None = None,
    *,
    progress: bool = False,
    **keywords: Any,
) -> AnalysisResult:
    """Analyse a recorded or simulated AE signal, as ``aetools analyze`` does.

    Parameters
    ----------
    source
        A path (CSV, WAV, NPY, or the simulator's NPZ), an array of samples, a
        :class:`~aetools.signal.Signal`, or a simulation result: ``analyze(simulate(scene))``
        (:class:`simulator.SimulationResult`; its time axis is the model's dimensionless
        "time units", as for its saved NPZ).
    options
        Every option below as an :class:`~aetools.options.AnalysisOptions` (its parts
        :class:`~aetools.options.LoadOptions`, :class:`~aetools.options.EventOptions`,
        :class:`~aetools.options.ExponentOptions`, :class:`~aetools.options.StageOptions`,
        :class:`~aetools.options.WaveformOptions` check their values when they are made);
        default: the defaults below.
    **keywords
        Any single option by its name, applied on top of ``options``:
        ``analyze(path, min_drop=0.0, seed=0)``. The options:

    column, time_column, fs, channel, delimiter, nan_policy, time_unit
        Loading options (``column``, ``time_column``, ``fs``,
        ``channel``, ``delimiter``, ``nan_policy``, ``time_unit``) are those of
        :func:`aetools.io.load_signal`; ``time_unit`` names the unit of the time axis in the
        summary, the JSON and the figures (``docs/input.md``, "Time units").
    min_drop
        Minimum drop (hysteresis) of :func:`aetools.events.extract_events`: wiggles smaller
        than this do not end or make events. 0 keeps every max-to-min drop (the paper's rule),
        the default for an energy signal; on the waveform path the default is the hit
        threshold squared (V^2: an envelope drop as large as a burst that just reaches the
        threshold), so that the noise's ripple in the envelope makes no events.
        ``"auto"``: the noise floor of the signal, estimated by
        :func:`aetools.noise_floor.estimate_min_drop` (twice the resolution, or the largest
        drop range of the quiet stretches when the signal has a separate quiet population);
        the value used is ``options["min_drop"]`` and the estimate ``options["min_drop_auto"]``.
    include_partial
        Keep the first event when the signal starts descending (no proven maximum) and the last
        when it ends descending (no proven minimum); see ``docs/events.md``.
    bins_per_decade
        Resolution of the logarithmic bins of D(dR), D(T) and <T>_c.
    fits, lyapunov, classify
        Switch the optional stages on or off.
    seed
        Seed of every random choice (bootstrap resamples); the same seed gives the same result.
    n_boot
        Bootstrap resamples for confidence intervals of the exponents.
    window
        Search the widest power-law window of sizes and durations beside the whole-range laws
        (default True; :mod:`aetools.fits.window_exponents`): ``exponents.<quantity>.window``
        and ``.windows`` in the JSON, the window's answer beside a "no power law" in the
        summary, shaded on the figure.
    reading
        ``"paper"``: add the paper's reading (least-squares slopes of the log-binned density,
        one and two segments, and of x; :mod:`aetools.fits.paper_reading`), labelled as such
        and never the verdict; default ``"none"``.
    relation_exponents
        ``"windows"`` (default): x and the scaling relations take the windows' exponents, x over
        the windows' joint range, when both sizes and durations have a window, else the
        whole-range ones; ``"whole_range"``: always the whole-range ones.
    lle_max_samples, classify_max_samples
        The Lyapunov and classification stages use at most this many leading samples.
    max_fit_events
        The exponents (fits, x, scaling relations) are computed on a seeded uniform subsample
        of at most this many events; 0 fits all. The distributions and <T>_c always use every
        event. The fit cost grows linearly with the events fitted (~15-20 s at 1e5 with
        ``n_boot = 200`` on a loaded 2-core machine); the summary and JSON
        (``exponents.fitted_events``) state the subsample's size.
    progress
        Show progress bars for long stages.
    signal_kind
        ``"auto"`` (default): :func:`aetools.hits.kind.signal_kind` tells a raw AE waveform
        (signed, zero-mean, oscillating) from an energy-like signal. A waveform takes the
        *waveform path*: its hits (:func:`aetools.hits.detect_hits`, in ``result.hits``) and
        its energy envelope (:func:`aetools.envelope`), which goes through the max-to-min
        pipeline in place of the waveform (``result.signal`` is the envelope). ``"energy"`` /
        ``"waveform"`` force the path. ``result.signal_kind`` records the test's statistics.
    envelope, envelope_method
        Waveform path: the envelope window in seconds (default
        :data:`DEFAULT_ENVELOPE_WINDOW`) and ``"mean_square"`` or ``"hilbert"``.
    threshold, threshold_db, preamp_gain_db, scale
        Waveform path: the hit threshold in volts or dB_AE at the sensor, the preamplifier
        gain, and
        volts per sample unit (see :func:`aetools.hits.detect_hits`; default threshold:
        ``aetools.hits.detect.DEFAULT_THRESHOLD_SIGMAS`` x the robust noise RMS).
    waveform_options
        Names of the caller's options that apply to the waveform path only (the CLI passes
        ``--hits``, ``--envelope``, ... when given): an input that takes the energy path raises
        :class:`~aetools.errors.ParameterError` naming them, before its events are extracted.

    Returns
    -------
    AnalysisResult
        With ``to_dict()`` giving the JSON document (``docs/json-schema.md``).
    """
    from aetools.io import apply_time_unit, load_signal, validate_signal

    o = build(AnalysisOptions, options, keywords)
    ld, ev, ex, st, wf = o.load, o.events, o.exponents, o.stages, o.waveform
    nan_policy, time_unit, min_drop = ld.nan_policy, ld.time_unit, ev.min_drop
    auto_drop = ev.auto_drop
    timings: dict[str, float] = {}
    t = time.perf_counter()
    if isinstance(source, Signal):
        signal = apply_time_unit(validate_signal(source, nan_policy=nan_policy), time_unit)
    else:
        signal = load_signal(source, **ld.keywords())
    timings["load"] = time.perf_counter() - t

    kind, path = _check_kind(signal, wf.signal_kind, wf.envelope, wf.waveform_options)
    hits = None
    if kind.is_waveform:
        t = time.perf_counter()
        signal, hits, wave_drop = _waveform_path(
            signal,
            envelope=DEFAULT_ENVELOPE_WINDOW if wf.envelope is None else wf.envelope,
            envelope_method=wf.envelope_method,
            threshold=wf.threshold,
            threshold_db=wf.threshold_db,
            preamp_gain_db=wf.preamp_gain_db,
            scale=wf.scale,
            progress=progress,
        )
        timings["waveform"] = time.perf_counter() - t
        if min_drop is None:
            min_drop = wave_drop
    elif (
        wf.threshold is not None
        or wf.threshold_db is not None
        or wf.scale is not None
        or (wf.preamp_gain_db)
    ):
        raise ParameterError(
            "threshold, preamp_gain_db and scale apply to the waveform path; this input is "
            f"{kind.describe().removeprefix('input: ')}"
        )
    drop_estimate = None
    if auto_drop:  # the envelope's (waveform path) or the signal's noise floor
        from aetools.noise_floor import estimate_min_drop

        t = time.perf_counter()
        drop_estimate = estimate_min_drop(signal.values)
        min_drop = drop_estimate.min_drop
        timings["min_drop_auto"] = time.perf_counter() - t
    min_drop = 0.0 if min_drop is None else float(min_drop)

    t = time.perf_counter()
    events = extract_events(signal, min_drop=min_drop, include_partial=ev.include_partial)
    timings["events"] = time.perf_counter() - t
    log.info("%d events in %d samples", len(events), signal.n)

    t = time.perf_counter()
    sizes = events["size"].to_numpy()
    n_samples = events["n_samples"].to_numpy()
    bins_per_decade = ev.bins_per_decade
    size_dist = log_binned_distribution(sizes, bins_per_decade=bins_per_decade, quantity="size")
    dur_dist = log_binned_distribution(
        n_samples,
        bins_per_decade=bins_per_decade,
        discrete=True,
        unit=signal.dt,
        quantity="duration",
    )
    cond = conditional_mean_duration(
        sizes, events["duration"].to_numpy(), bins_per_decade=bins_per_decade
    )
    timings["distributions"] = time.perf_counter() - t

    opts = {
        "min_drop": float(min_drop),
        "include_partial": bool(ev.include_partial),
        "bins_per_decade": int(bins_per_decade),
        "nan_policy": nan_policy,
        "seed": int(ex.seed),
        "n_boot": int(ex.n_boot),
        "lle_max_samples": int(st.lle_max_samples),
        "classify_max_samples": int(st.classify_max_samples),
        "max_fit_events": int(ex.max_fit_events),
        "window": bool(ex.window),
        "reading": str(ex.reading),
        "relation_exponents": str(ex.relation_exponents),
        "fits": bool(st.fits),
        "lyapunov": bool(st.lyapunov),
        "classify": bool(st.classify),
        "progress": bool(progress),
    }
    if drop_estimate is not None:
        opts["min_drop_auto"] = drop_estimate.to_dict()
    result = AnalysisResult(
        signal=signal,
        options={k: v for k, v in opts.items() if k != "progress"},
        events=events,
        size_distribution=size_dist,
        duration_distribution=dur_dist,
        conditional=cond,
        simulation=signal.source.get("simulation"),
        timings=timings,
        signal_kind=kind.to_dict(),
        hits=hits,
        input_path={"path": path.path, "why": path.why, "warning": path.warning},
    )
    for name, switch, stage in STAGES:
        if not opts[switch]:
            result.skipped[name] = "switched off"
            continue
        t = time.perf_counter()
        try:
            stage(result, opts)
        except AEToolsError as exc:
            log.info("stage %s not run: %s", name, exc)
            result.skipped[name] = str(exc)
        timings[name] = time.perf_counter() - t
    return result
