"""Hit detection with the AE standard's timing, and the hit features (``docs/hits.md``)."""

from __future__ import annotations

import logging
import math
import os
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numba
import numpy as np
import pandas as pd

from aetools.errors import InputError, ParameterError, ThresholdError
from aetools.hits import _kernel as K
from aetools.hits.noise import (
    NoiseFloor,
    given_noise,
    noise_from_pretriggers,
    noise_from_quiet_windows,
)
from aetools.hits.scan import scan_hits, thread_pool
from aetools.io.chunks import CHUNK
from aetools.options import Options, build
from aetools.signal import Signal

log = logging.getLogger(__name__)

#: dB_AE reference: 1 uV at the sensor (ASTM E1316, EN 1330-9).
DB_AE_REF_V = 1e-6

#: Timing presets in seconds: (PDT, HDT, HLT). The starting values tabulated by Physical
#: Acoustics / MISTRAS (AEwin and DiSP user manuals) for metals (small specimens) and fibre
#: composites; to be tuned on pencil-lead breaks (ASTM E976) of the structure at hand.
TIMING_PRESETS: dict[str, tuple[float, float, float]] = {
    "metals": (300e-6, 600e-6, 1000e-6),
    "composites": (50e-6, 200e-6, 300e-6),
}
#: Vallen's duration discrimination time and rearm time used when ``timing="ddt"`` (our
#: defaults: DDT as the composites' HDT scale, no extra rearm time).
DEFAULT_DDT = 200e-6
DEFAULT_REARM = 0.0
#: Maximum hit duration: Vallen's hit timeout (flag TIMEOUT, "a very long hit > 100 ms").
DEFAULT_MAX_DURATION = 0.1
#: Noise RMS before the hit, and the pickers' window before/after the first crossing.
DEFAULT_RMS_WINDOW = 100e-6
DEFAULT_PRETRIGGER = 100e-6
DEFAULT_PICKER_POST = 100e-6
#: Energy-ratio window (vallenae's default is 100 samples; 25 us = 50 samples at 2 MHz).
DEFAULT_ER_WINDOW = 25e-6
#: Time constant of the floating threshold's running noise mean square.
DEFAULT_FLOAT_TIME_CONSTANT = 10e-3
#: A threshold below this many noise RMS is "below the noise floor" (Gaussian noise crosses
#: 3 sigma in 0.27 % of its samples: thousands of noise hits per second at MHz rates).
NOISE_FLOOR_SIGMAS = 3.0
#: Samples used to estimate the noise level before the scan, in blocks of NOISE_BLOCK.
NOISE_ESTIMATE_SAMPLES = 2**18
NOISE_BLOCK = 256
#: The threshold when none is given: this many robust noise RMS (Gaussian noise exceeds
#: 6 sigma about once in 5e8 samples, i.e. once in ~4 min at 2 MHz).
DEFAULT_THRESHOLD_SIGMAS = 6.0
#: Absolute-energy reference impedance (PAC's "absolute energy" across 10 kOhm).
DEFAULT_IMPEDANCE = 1e4


@dataclass(frozen=True)
class HitSettings:
    """The resolved detection settings (seconds and volts), as recorded with the hit table."""

    threshold: float | None
    threshold_db: float | None
    floating: float | None
    float_time_constant: float
    preamp_gain_db: float
    timing: str
    pdt: float | None
    hdt: float
    hlt: float
    max_duration: float
    rms_window: float
    pretrigger: float
    picker_post: float
    er_window: float
    hinkley_alpha: float
    impedance: float
    scale: float
    zero: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def volts_to_db(v: float | np.ndarray, preamp_gain_db: float = 0.0) -> Any:
    """dB_AE at the sensor of a recorded voltage: ``20 log10(v / 1 uV) - gain``."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.asarray(v, dtype=np.float64) / DB_AE_REF_V) - preamp_gain_db


def db_to_volts(db: float, preamp_gain_db: float = 0.0) -> float:
    """Recorded voltage of a level ``db`` in dB_AE at the sensor (inverse of volts_to_db)."""
    return DB_AE_REF_V * 10.0 ** ((db + preamp_gain_db) / 20.0)


def _as_signal(source: Any, fs: float | None, channel: int | None) -> Signal:
    if isinstance(source, Signal):
        return source
    from aetools.io import load_signal

    if isinstance(source, str | os.PathLike) and str(source).lower().endswith(".tradb"):
        from aetools.io.vallen import load_tradb

        return load_tradb(source, channel=channel)
    return load_signal(source, fs=fs, channel=channel or 0)


def default_scale(signal: Signal) -> tuple[float, float, str]:
    """Volts per unit, the zero level and a note: float samples are volts; integer samples are
    taken as a fraction of a 1 V full scale (``1 / 2**(bits - 1)``) unless a scale is given."""
    dt = signal.values.dtype
    zero = float(signal.source.get("zero_level", 0))
    if dt.kind == "f":
        return 1.0, zero, "float samples taken as volts"
    bits = int(signal.source.get("valid_bits") or signal.source.get("bits") or 8 * dt.itemsize)
    return (
        1.0 / 2 ** (bits - 1),
        zero,
        f"{bits}-bit integer samples: full scale taken as 1 V (give a scale factor to volts)",
    )


def estimate_noise_rms(
    values: np.ndarray, zero: float = 0.0, scale: float = 1.0, n: int = NOISE_ESTIMATE_SAMPLES
) -> float:
    """Noise RMS (V) of the leading ``n`` samples, robust to the hits among them (the estimate
    :func:`detect_hits` used until issue 23; it now takes :func:`estimate_noise_floor`, from the
    pretriggers or the quietest windows of the whole record: the leading samples can be a
    transient record's coda or a stream's emission).

    Method: the mean squares of blocks of :data:`NOISE_BLOCK` samples; their lower quartile,
    divided by the lower quartile of ``chi2(m) / m`` (the distribution of a block's mean square
    for Gaussian noise of unit variance), is the noise variance as long as fewer than 3/4 of
    the blocks hold signal. A median absolute deviation would be inflated by every burst's
    sub-threshold tail (12 % on an 80 ms recording at 1000 bursts/s where the tails fill a
    quarter of the time; 7 % on the bundled sample, where they fill 12 %).
    Fewer than 8 blocks: 1.4826 x the median absolute deviation.
    """
    v = (np.asarray(values[: min(len(values), n)], dtype=np.float64) - zero) * scale
    m = NOISE_BLOCK
    nb = v.size // m
    if nb >= 8:
        ms = np.mean((v[: nb * m] ** 2).reshape(nb, m), axis=1)
        # chi2(m) / m lower quartile by Wilson-Hilferty (relative error ~1e-5 at m = 256;
        # scipy.stats would cost seconds to import).
        z = -0.6744897501960817
        q = (1.0 - 2.0 / (9 * m) + z * np.sqrt(2.0 / (9 * m))) ** 3
        return float(np.sqrt(np.quantile(ms, 0.25) / q))
    med = np.median(v)
    mad = float(np.median(np.abs(v - med)))
    return 1.4826 * mad if mad > 0 else float(np.std(v))


def estimate_noise_floor(
    signal: Signal, zero: float = 0.0, scale: float = 1.0, noise: float | NoiseFloor | None = None
) -> NoiseFloor:
    """The noise floor of a recording, from where there is noise (:mod:`aetools.hits.noise`).

    ``noise`` given: that (a value in volts, or a :class:`~aetools.hits.noise.NoiseFloor`).
    Otherwise the pooled pretriggers of the transient records when ``signal.source`` lists
    them (``"pretriggers"``: ``(start, stop)`` sample ranges, as :func:`aetools.io.vallen.
    load_tradb` gives), else the quietest windows of the whole recording.
    """
    if isinstance(noise, NoiseFloor):
        return noise
    if noise is not None:
        return given_noise(float(noise))
    ranges = signal.source.get("pretriggers")
    if ranges:
        x = signal.values
        return noise_from_pretriggers([x[a:b] for a, b in ranges], zero, scale)
    return noise_from_quiet_windows(signal.values, signal.fs, zero, scale)


def _noise_words(attrs: dict[str, Any]) -> str:
    """``noise RMS 2e-05 V = 26.0 dB_AE, quietest 5 % ...`` or the no-quiet-stretch line."""
    floor = attrs.get("noise") or {}
    if floor and not floor.get("determinable", True):
        return floor["source"]
    words = f"noise RMS {attrs['noise_rms']:.3g} V = {attrs['noise_rms_db']:.1f} dB_AE"
    return f"{words}, {floor['source']}" if floor.get("source") else words


def _check_time(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise ParameterError(f"{name} must be a finite time >= 0 s, got {value}")


@dataclass(frozen=True)
class HitLevel(Options):
    """The hit threshold: fixed (``threshold`` in V, or ``threshold_db`` in dB_AE at the
    sensor; default :data:`DEFAULT_THRESHOLD_SIGMAS` x the noise RMS) or ``floating`` (a
    multiple of the running noise RMS, time constant ``float_time_constant`` s, with the fixed
    one as its floor), the ``preamp_gain_db`` that relates the two scales, and the ``noise``
    floor they refer to (the noise RMS in V or a :class:`~aetools.hits.noise.NoiseFloor`;
    None: :func:`estimate_noise_floor` of the recording)."""

    threshold: float | None = None
    threshold_db: float | None = None
    floating: float | None = None
    float_time_constant: float = DEFAULT_FLOAT_TIME_CONSTANT
    preamp_gain_db: float = 0.0
    noise: float | NoiseFloor | None = None

    def __post_init__(self) -> None:
        threshold, threshold_db, floating = self.threshold, self.threshold_db, self.floating
        if threshold is not None and threshold_db is not None:
            raise ParameterError("give the threshold in volts or in dB_AE, not both")
        if threshold is not None and not (math.isfinite(threshold) and threshold > 0):
            raise ParameterError(f"threshold must be a positive voltage, got {threshold}")
        if threshold_db is not None and not math.isfinite(threshold_db):
            raise ParameterError(f"threshold_db must be finite, got {threshold_db}")
        if floating is not None and not (math.isfinite(floating) and floating > 0):
            raise ParameterError(
                f"floating must be a positive multiple of the noise RMS: {floating}"
            )
        _check_time("float time constant", self.float_time_constant)
        if self.noise is not None and not isinstance(self.noise, NoiseFloor):
            given_noise(float(self.noise))  # raises ParameterError unless a positive voltage


@dataclass(frozen=True)
class HitTiming(Options):
    """When a hit ends: ``timing="hdt"`` (PDT/HDT/HLT, defaults from ``preset``) or ``"ddt"``
    (Vallen's DDT and rearm time), and the ``max_duration`` (s) that cuts a hit."""

    timing: Literal["hdt", "ddt"] = "hdt"
    preset: str = "metals"
    pdt: float | None = None
    hdt: float | None = None
    hlt: float | None = None
    ddt: float | None = None
    rearm_time: float | None = None
    max_duration: float = DEFAULT_MAX_DURATION

    def __post_init__(self) -> None:
        if self.timing not in ("hdt", "ddt"):
            raise ParameterError(f"timing must be 'hdt' or 'ddt', got {self.timing!r}")
        if self.preset not in TIMING_PRESETS:
            raise ParameterError(
                f"preset must be one of {sorted(TIMING_PRESETS)}, got {self.preset!r}"
            )
        for name, val in (
            ("PDT", self.pdt),
            ("HDT", self.hdt),
            ("HLT", self.hlt),
            ("DDT", self.ddt),
            ("rearm time", self.rearm_time),
            ("max duration", self.max_duration),
        ):
            _check_time(name, val)
        self.resolved()

    def resolved(self) -> tuple[float | None, float, float]:
        """(PDT, HDT, HLT) in seconds; under DDT timing (None, DDT, rearm time)."""
        p_pdt, p_hdt, p_hlt = TIMING_PRESETS[self.preset]
        if self.timing == "hdt":
            if self.ddt is not None or self.rearm_time is not None:
                raise ParameterError("DDT and rearm time belong to timing='ddt'")
            pdt_s = p_pdt if self.pdt is None else self.pdt
            hdt_s = p_hdt if self.hdt is None else self.hdt
            hlt_s = p_hlt if self.hlt is None else self.hlt
            if pdt_s > hdt_s:
                raise ParameterError(
                    f"PDT ({pdt_s * 1e6:g} us) must not exceed HDT ({hdt_s * 1e6:g} us)"
                )
            return pdt_s, hdt_s, hlt_s
        if self.pdt is not None or self.hdt is not None or self.hlt is not None:
            raise ParameterError("PDT, HDT and HLT belong to timing='hdt'; use ddt, rearm_time")
        return (
            None,
            DEFAULT_DDT if self.ddt is None else self.ddt,
            DEFAULT_REARM if self.rearm_time is None else self.rearm_time,
        )


@dataclass(frozen=True)
class HitWindows(Options):
    """The windows of the features (s): the noise RMS before a hit, the pretrigger, the
    pickers' window after the first crossing and the energy-ratio window; the Hinkley
    criterion's ``hinkley_alpha``."""

    rms_window: float = DEFAULT_RMS_WINDOW
    pretrigger: float = DEFAULT_PRETRIGGER
    picker_post: float = DEFAULT_PICKER_POST
    er_window: float = DEFAULT_ER_WINDOW
    hinkley_alpha: float = 5.0

    def __post_init__(self) -> None:
        for name, val in (
            ("rms window", self.rms_window),
            ("pretrigger", self.pretrigger),
            ("picker window", self.picker_post),
            ("energy-ratio window", self.er_window),
        ):
            _check_time(name, val)
        if self.hinkley_alpha <= 0:
            raise ParameterError(f"hinkley_alpha must be > 0, got {self.hinkley_alpha}")


@dataclass(frozen=True)
class HitOptions(Options):
    """Every option of :func:`detect_hits`: the ``level``, the timing ``rules``, the feature
    ``windows``; ``impedance`` (Ohm, for aJ), ``scale`` (V per sample unit; default
    :func:`default_scale`), ``chunk`` (samples per scan chunk), ``check_noise`` (refuse a
    fixed threshold below the noise floor) and ``check_kind`` (refuse an input that is not a
    raw waveform, :func:`aetools.hits.kind.signal_kind`)."""

    level: HitLevel = field(default_factory=HitLevel)
    rules: HitTiming = field(default_factory=HitTiming)
    windows: HitWindows = field(default_factory=HitWindows)
    impedance: float = DEFAULT_IMPEDANCE
    scale: float | None = None
    chunk: int = CHUNK
    check_noise: bool = True
    check_kind: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.impedance) and self.impedance > 0):
            raise ParameterError(f"impedance must be positive, got {self.impedance}")
        if self.chunk < 1:
            raise ParameterError(f"chunk must be >= 1 sample, got {self.chunk}")
        if self.scale is not None and not (math.isfinite(self.scale) and self.scale > 0):
            raise ParameterError(f"scale must be a positive factor to volts, got {self.scale}")


def detect_hits(
    source: str | os.PathLike[str] | np.ndarray | Signal,
    options: HitOptions | None = None,
    *,
    fs: float | None = None,
    channel: int | None = None,
    progress: bool = False,
    **keywords: Any,
) -> pd.DataFrame:
    """Detect AE hits in a signed waveform and compute their features, in one streaming pass.

    Method (``docs/hits.md``): a hit starts at the first sample with ``|u| >= threshold``
    outside the lockout (ASTM E1316 "AE signal start"), and ends when no sample reaches the
    threshold for HDT after its last crossing (the "AE signal end" is that last crossing), or
    when it has lasted ``max_duration``. The peak is the largest ``|u|`` until PDT passes without
    a higher one; after the end, new hits are locked out for HLT. ``timing="ddt"`` is Vallen's
    rule: the hit ends after DDT without a crossing, the peak is the whole hit's maximum (no
    PDT), and the channel rearms after ``rearm_time``. The features (``aetools.hits``'s table)
    are accumulated while the samples pass; the noise RMS before the hit and the AIC, Hinkley
    and energy-ratio picks (on ``[first - pretrigger, first + picker_post)``, as vallenae's
    ``timepicker`` on a transient record) are computed at the hit's start. The recording is
    read in chunks of ``chunk`` samples (memory-mapped files are never loaded whole; the pages
    of each chunk are released), with the state carried over, so a hit that straddles a chunk
    border is found once.

    Parameters
    ----------
    source
        A :class:`~aetools.signal.Signal`, an array (with ``fs``), or a file
        (:func:`aetools.io.load_signal`; ``.tradb`` through vallenae).
    options
        Every option below as a :class:`HitOptions` (its parts :class:`HitLevel`,
        :class:`HitTiming`, :class:`HitWindows` check their values when they are made).
    **keywords
        Any single option by its name, applied on top of ``options``:
        ``detect_hits(signal, threshold_db=45, preset="composites")``. The options:

    threshold, threshold_db
        Fixed threshold in volts (of the samples after ``scale``) or in dB_AE at the sensor
        (re 1 uV, with ``preamp_gain_db``); at most one. With ``floating`` it is the floor.
        Neither and no ``floating``: :data:`DEFAULT_THRESHOLD_SIGMAS` x the noise RMS.
    floating
        Floating threshold: ``floating`` x the running noise RMS (an exponential mean square of
        the samples below the current threshold, time constant ``float_time_constant``, started
        from the noise RMS).
    preamp_gain_db
        Preamplifier gain: dB_AE values are at the sensor, ``20 log10(u / 1 uV) - gain``.
    noise
        The noise RMS (V) or a :class:`~aetools.hits.noise.NoiseFloor`; default
        :func:`estimate_noise_floor`: the pooled pretriggers of transient records (a Signal
        whose ``source["pretriggers"]`` lists their sample ranges, as from a ``.tradb``), else
        the quietest windows of the whole recording.
    timing, preset, pdt, hdt, hlt, ddt, rearm_time, max_duration
        Timing (seconds). ``preset`` ("metals" or "composites", :data:`TIMING_PRESETS`) gives
        PDT, HDT and HLT unless given one by one.
    rms_window
        Noise RMS before the hit: over at most this long before the first crossing, and not
        before the previous hit's last crossing.
    pretrigger, picker_post, er_window, hinkley_alpha
        The pickers' window and parameters (vallenae's ``win_len`` and ``alpha``).
    impedance
        Ohms across which ``energy_aj`` is stated (10 kOhm: PAC's absolute energy).
    scale, fs, channel
        Volts per sample unit (default: float samples are volts, integers a fraction of 1 V
        full scale), sampling rate of an array, channel of a multi-channel file.
    chunk
        Samples per chunk of the streaming pass.
    check_noise
        Refuse a fixed threshold below :data:`NOISE_FLOOR_SIGMAS` x the noise RMS (only when
        the noise is determinable: not in continuous emission).
    check_kind
        Refuse an input that :func:`aetools.hits.kind.signal_kind` does not call a raw
        waveform (a non-negative energy, RMS or count signal: its "hits" would be its own
        bursts above a level in volts it does not have).
    progress
        Show a tqdm bar over the chunks.

    Returns
    -------
    pandas.DataFrame
        One row per hit (columns: :data:`aetools.hits.HIT_COLUMNS` and ``threshold``,
        ``i_first``, ``i_peak``, ``i_last``, ``timeout``). ``attrs`` holds ``settings``
        (:class:`HitSettings` as a dict), ``fs``, ``n_samples``, ``noise_rms`` (V; NaN when not
        determinable), ``noise`` (the :class:`~aetools.hits.noise.NoiseFloor` as a dict: where
        it came from), ``threshold_db`` and, when there are no hits, ``message`` ("no hits
        above X dB_AE (noise RMS Y V)"): an empty table is an answer, and says so.

    Raises
    ------
    InputError
        The input is not a raw waveform (``check_kind``).
    ParameterError
        Both a volt and a dB threshold, PDT > HDT, negative times, a PDT, HDT, HLT or DDT
        shorter than one sampling interval (the rules cannot resolve it).
    ThresholdError
        A fixed threshold below the noise floor.
    """
    opts = build(HitOptions, options, keywords)
    lv, win = opts.level, opts.windows
    threshold, threshold_db, floating = lv.threshold, lv.threshold_db, lv.floating
    preamp_gain_db, scale, chunk = lv.preamp_gain_db, opts.scale, opts.chunk
    pdt_s, hdt_s, hlt_s = opts.rules.resolved()

    signal = _as_signal(source, fs, channel)
    if signal.source.get("time_unit", "s") != "s":
        raise ParameterError(
            "hit timing needs a sampling rate in Hz: give fs (CLI: --fs) or a WAV file"
        )
    x = signal.values
    if x.ndim != 1:
        raise ParameterError(f"a 1-D waveform is needed, got shape {x.shape}")
    rate = signal.fs
    kind_verdict = _kind_check(signal, opts.check_kind)
    try:
        check_timing_resolution(opts.rules, rate)
        d_scale, zero, note = default_scale(signal)
        if scale is None:
            scale = d_scale
            if x.dtype.kind != "f":
                log.info("%s", note)
        floor = estimate_noise_floor(signal, zero, scale, lv.noise)
    except Exception:
        kind_verdict()  # an input that is not a waveform says so first
        raise
    kind_verdict()
    noise = floor.rms
    if threshold_db is not None:
        threshold = db_to_volts(threshold_db, preamp_gain_db)
    elif threshold is None and floating is None:
        if not floor.determinable:
            raise ParameterError(f"{floor.source}: give a threshold (CLI: --threshold)")
        if noise <= 0:
            raise ParameterError("the waveform has no noise to set a threshold from: give one")
        threshold = DEFAULT_THRESHOLD_SIGMAS * noise
        log.info("threshold: %g x noise RMS = %.3g V", DEFAULT_THRESHOLD_SIGMAS, threshold)
    thr_fixed = 0.0 if threshold is None else float(threshold)
    refuse = opts.check_noise and floating is None and floor.determinable and noise > 0
    if refuse and thr_fixed < NOISE_FLOOR_SIGMAS * noise:
        floor_db = volts_to_db(NOISE_FLOOR_SIGMAS * noise, preamp_gain_db)
        raise ThresholdError(
            f"threshold {volts_to_db(thr_fixed, preamp_gain_db):.1f} dB_AE ({thr_fixed:.3g} V) "
            f"is below the noise floor: noise RMS {noise:.3g} V "
            f"({volts_to_db(noise, preamp_gain_db):.1f} dB_AE, {floor.source}); use at least "
            f"{NOISE_FLOOR_SIGMAS:g} x RMS = {floor_db:.1f} dB_AE, or a floating threshold"
        )

    settings = HitSettings(
        threshold=threshold,
        threshold_db=None if threshold is None else float(volts_to_db(threshold, preamp_gain_db)),
        floating=floating,
        float_time_constant=lv.float_time_constant,
        preamp_gain_db=float(preamp_gain_db),
        timing=opts.rules.timing,
        pdt=pdt_s,
        hdt=hdt_s,
        hlt=hlt_s,
        max_duration=opts.rules.max_duration,
        rms_window=win.rms_window,
        pretrigger=win.pretrigger,
        picker_post=win.picker_post,
        er_window=win.er_window,
        hinkley_alpha=float(win.hinkley_alpha),
        impedance=float(opts.impedance),
        scale=float(scale),
        zero=zero,
    )
    rows = scan_hits(x, rate, settings, noise, chunk, progress)
    hits = _hit_table(rows, signal, settings)
    hits.attrs.update(
        settings=settings.to_dict(),
        fs=float(rate),
        t0=float(signal.t0),
        n_samples=int(signal.n),
        noise_rms=float(noise) if floor.determinable else math.nan,
        noise_rms_db=float(volts_to_db(noise, preamp_gain_db)) if floor.determinable else math.nan,
        noise=floor.to_dict(),
        scale_note=note if x.dtype.kind != "f" and scale == d_scale else None,
        source=dict(signal.source),
    )
    if len(hits) == 0:
        if floating is not None:
            what = f"a floating threshold of {floating:g} x noise RMS"
            if threshold is not None:
                what += f" (floor {settings.threshold_db:.1f} dB_AE)"
        else:
            what = f"{settings.threshold_db:.1f} dB_AE"
        hits.attrs["message"] = f"no hits above {what} ({_noise_words(hits.attrs)})"
        log.info("%s", hits.attrs["message"])
    return hits


def _check_waveform(signal: Signal) -> None:
    """Refuse an energy-like input (:func:`aetools.hits.kind.signal_kind`) before the scan."""
    from aetools.hits.kind import signal_kind

    kind = signal_kind(signal)
    if not kind.is_waveform:
        seen = kind.describe().removeprefix("input: ")
        raise InputError(
            f"not a raw AE waveform but {seen}: hits are threshold crossings of a signed "
            "sensor voltage oscillating about zero; analyse an energy signal with 'aetools "
            "analyze', or take it as a waveform anyway with check_kind=False (CLI: "
            "--signal-kind waveform)",
            path=signal.source.get("path"),
        )


#: Samples from which the input check runs beside the noise estimate.
_SIDE_BY_SIDE = 2**21


def _kind_check(signal: Signal, check: bool):
    """:func:`_check_waveform` of ``signal`` (with ``check``): at once for a short recording or
    one thread, else started on another thread; returns what to call for its verdict (raises
    its InputError)."""
    workers = max(1, numba.get_num_threads())
    if not check:
        return lambda: None
    if workers == 1 or signal.n < _SIDE_BY_SIDE:
        _check_waveform(signal)
        return lambda: None
    return thread_pool(workers).submit(_check_waveform, signal).result


def check_timing_resolution(rules: HitTiming, rate: float) -> None:
    """Refuse a PDT, HDT, HLT or DDT shorter than one sampling interval (``rate`` in Hz):
    rounded to whole samples it would be 0 (a PDT of 0 takes the first crossing as the peak,
    an HDT of 0 ends every hit at its first sample).

    Raises
    ------
    ParameterError
        Naming the time, the interval and the rate.
    """
    names = ("PDT", "HDT", "HLT") if rules.timing == "hdt" else (None, "DDT", None)
    interval = 1.0 / rate
    for name, value in zip(names, rules.resolved(), strict=True):
        if name is None or value is None or not 0 < value < interval:
            continue
        given = getattr(rules, name.lower()) is not None
        how = "" if given else f" (preset {rules.preset!r})"
        raise ParameterError(
            f"{name} {value * 1e6:g} us{how} is shorter than the sampling interval "
            f"{interval * 1e6:g} us (fs = {rate:g} Hz): hit timing needs a waveform sampled "
            f"faster (AE sensors: MHz), or times of at least one sample"
        )


def _hit_table(rows: np.ndarray, signal: Signal, st_: HitSettings) -> pd.DataFrame:
    dt = signal.dt
    t0 = signal.t0
    first = rows[:, K.O_FIRST].astype(np.int64)
    last = rows[:, K.O_LAST].astype(np.int64)
    peak = rows[:, K.O_PEAK].astype(np.int64)
    amp = rows[:, K.O_AMP]

    def pick_time(col: int) -> np.ndarray:
        i = rows[:, col]
        return np.where(i >= 0, t0 + i * dt, np.nan)

    duration = (last - first) * dt
    rise = (peak - first) * dt
    counts = rows[:, K.O_COUNTS].astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        avg_f = np.where(duration > 0, counts / np.where(duration > 0, duration, 1.0), np.nan)
        ra = rise / amp
    gain_power = 10.0 ** (st_.preamp_gain_db / 10.0)
    channel = signal.source.get("channel", 0)
    df = pd.DataFrame(
        {
            "time": t0 + first * dt,
            "time_aic": pick_time(K.O_AIC),
            "time_hinkley": pick_time(K.O_HINK),
            "time_er": pick_time(K.O_ER),
            "amplitude": amp,
            "amplitude_db": volts_to_db(amp, st_.preamp_gain_db),
            "duration": duration,
            "rise_time": rise,
            "counts": counts,
            "counts_to_peak": rows[:, K.O_COUNTS_PEAK].astype(np.int64),
            "energy": rows[:, K.O_ESUM] * dt * 1e14,
            "energy_aj": rows[:, K.O_ESUM] * dt / st_.impedance / gain_power * 1e18,
            "signal_strength": rows[:, K.O_SSUM] * dt * 1e9,
            "rms": rows[:, K.O_RMS],
            "average_frequency": avg_f,
            "ra": ra,
            "channel": np.full(len(rows), int(channel or 0), dtype=np.int64),
            "trai": np.arange(1, len(rows) + 1, dtype=np.int64),
            "threshold": rows[:, K.O_THR],
            "i_first": first,
            "i_peak": peak,
            "i_last": last,
            "timeout": rows[:, K.O_TIMEOUT] != 0.0,
        }
    )
    return df


def write_hits(hits: pd.DataFrame, out: str | os.PathLike[str]) -> None:
    """Write the hit table atomically: ``.parquet`` through pyarrow, anything else as CSV."""
    from pathlib import Path

    from aeshared.atomic import atomic_path

    out = Path(out)
    with atomic_path(out) as tmp:
        if out.suffix.lower() == ".parquet":
            table = hits.copy()
            table.attrs = {}
            table.to_parquet(tmp, engine="pyarrow", index=False)
        else:
            hits.to_csv(tmp, index=False)


def hits_summary(hits: pd.DataFrame) -> dict[str, Any]:
    """JSON-ready summary of a hit table: count, settings, noise, feature ranges, message."""
    a = hits.attrs
    d: dict[str, Any] = {
        "count": int(len(hits)),
        "settings": a.get("settings"),
        "noise_rms": a.get("noise_rms"),
        "noise_rms_db": a.get("noise_rms_db"),
        "noise": a.get("noise"),
        "scale_note": a.get("scale_note"),
        "message": a.get("message"),
        "acquisition": a.get("acquisition"),
    }
    for col in ("amplitude_db", "duration", "energy", "counts", "rise_time"):
        x = hits[col].to_numpy(dtype=np.float64) if len(hits) else np.empty(0)
        d[col] = (
            {"min": float(x.min()), "median": float(np.median(x)), "max": float(x.max())}
            if x.size
            else None
        )
    return d


def format_hits_line(hits: pd.DataFrame) -> str:
    """One line: the hit count and threshold, or the "no hits above ..." answer."""
    a = hits.attrs
    if len(hits) == 0:
        return a.get("message", "no hits")
    st = a["settings"]
    if st.get("floating"):
        thr = f"a floating threshold of {st['floating']:g} x noise RMS"
    else:
        thr = f"{st['threshold_db']:.1f} dB_AE ({st['threshold']:.3g} V)"
    amp = hits["amplitude_db"]
    timing = (
        f"PDT/HDT/HLT {st['pdt'] * 1e6:g}/{st['hdt'] * 1e6:g}/{st['hlt'] * 1e6:g} us"
        if st["timing"] == "hdt"
        else f"DDT {st['hdt'] * 1e6:g} us, rearm {st['hlt'] * 1e6:g} us"
    )
    return (
        f"{len(hits)} above {thr}, {timing}; amplitude {amp.min():.1f} .. {amp.max():.1f} dB_AE "
        f"({_noise_words(a)})"
    )
