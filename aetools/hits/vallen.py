"""Hits re-detected in a Vallen ``.tradb`` with the acquisition's own settings.

:func:`detect_tradb_hits` reads a ``.tradb``'s transient records channel by channel and finds
their hits with :func:`aetools.hits.detect_hits` under the settings the acquisition wrote
(:func:`aetools.io.vallen_settings.read_vallen_settings`: the threshold of the records, DDT and
rearm time from the ``.pridb`` beside it, the hit timeout), the noise RMS from the records'
pretriggers, the sample times of the records (a record's first sample is ``pretrigger /
samplerate`` before its trigger), and Vallen's counting rule (:mod:`aetools.hits.counting`).
What it takes from the files and what it leaves at the defaults is in ``attrs`` and in
:func:`format_tradb_summary`.

Layout: records that touch or overlap (a continuous-mode acquisition's pieces) form one
*segment*, scanned as one stream; segments are laid end to end with enough zeros between them
(``DDT + rearm`` or ``HDT + HLT``, plus the pickers' and the RMS window) that no hit, lockout or
window reaches from one into the next, so the zeros of a long pause are never scanned. The hit
times are mapped back to each segment's own first-sample time.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from aetools.errors import ParameterError
from aetools.hits.counting import COUNTING_RULES, recount_half_waves
from aetools.hits.detect import (
    DEFAULT_DDT,
    DEFAULT_PRETRIGGER,
    DEFAULT_REARM,
    DEFAULT_RMS_WINDOW,
    TIMING_PRESETS,
    detect_hits,
    format_hits_line,
)
from aetools.hits.noise import NoiseFloor, noise_from_pretriggers, noise_from_quiet_windows
from aetools.io.vallen import read_tradb_records, record_first_sample
from aetools.io.vallen_settings import (
    VALLEN_TIMEOUT,
    VallenChannelSettings,
    VallenSettings,
    read_vallen_settings,
)
from aetools.signal import Signal

log = logging.getLogger(__name__)

_TIMING_KEYS = ("timing", "preset", "pdt", "hdt", "hlt", "ddt", "rearm_time")
_THRESHOLD_KEYS = ("threshold", "threshold_db", "floating")
_TIME_COLUMNS = ("time", "time_aic", "time_hinkley", "time_er")


def settings_options(
    cs: VallenChannelSettings, continuous: bool, user: dict[str, Any]
) -> tuple[dict[str, Any], list[str]]:
    """``detect_hits`` options from one channel's Vallen settings, overridden by ``user``'s;
    and notes on what came from where."""
    opts: dict[str, Any] = {}
    notes: list[str] = []
    timing_given = any(k in user for k in _TIMING_KEYS)
    if continuous:
        notes.append(
            "continuous mode: the DDT is the record length, not a hit rule; timing "
            + ("as given" if timing_given else "at the defaults")
        )
    elif cs.ddt is not None and not timing_given:
        opts.update(timing="ddt", ddt=cs.ddt, rearm_time=cs.rearm_time or 0.0)
        if cs.pdt:
            notes.append(f"PDT {cs.pdt * 1e6:g} us in the setup: the DDT rule takes the maximum")
    elif not timing_given:
        notes.append("DDT and rearm time not in the files: timing at the defaults")
    if cs.threshold is not None and not any(k in user for k in _THRESHOLD_KEYS):
        opts["threshold"] = cs.threshold
    if not continuous and "max_duration" not in user:
        opts["max_duration"] = cs.max_duration or VALLEN_TIMEOUT
    pre = cs.pretrigger or 0
    if pre and cs.samplerate:
        opts.setdefault("pretrigger", min(DEFAULT_PRETRIGGER, pre / cs.samplerate))
        opts.setdefault("rms_window", min(DEFAULT_RMS_WINDOW, pre / cs.samplerate))
    opts.update(user)
    return opts, notes


def acquisition_options(signal: Signal) -> tuple[dict[str, Any], list[str]]:
    """:func:`detect_hits` options from the acquisition settings of a waveform read from a
    ``.tradb`` (:func:`aetools.io.vallen.load_tradb`: ``source["format"] == "tradb"``): the
    threshold of its records, DDT, rearm time and hit timeout of the ``.pridb`` beside it
    (:func:`settings_options`), and lines saying where they came from. ``({}, [])`` for any
    other signal."""
    src = signal.source
    if src.get("format") != "tradb" or not src.get("path") or src.get("channel") is None:
        return {}, []
    vs = read_vallen_settings(src["path"])
    cs = vs.channel(int(src["channel"]))
    opts, notes = settings_options(cs, bool(vs.continuous_mode), {})
    names = " and ".join(Path(s.split(" (")[0]).name for s in vs.sources) or "the records"
    return opts, [f"acquisition settings from {names}: {cs.describe()}", *vs.notes, *notes]


def _separation(opts: dict[str, Any], fs: float) -> int:
    """Zeros between segments: the hit end and lockout, and the windows before a hit."""
    if opts.get("timing", "hdt") == "ddt":
        end = opts.get("ddt") or DEFAULT_DDT
        lock = opts.get("rearm_time") or DEFAULT_REARM
    else:
        _, hdt, hlt = TIMING_PRESETS[opts.get("preset", "metals")]
        end = opts.get("hdt") if opts.get("hdt") is not None else hdt
        lock = opts.get("hlt") if opts.get("hlt") is not None else hlt
    back = max(opts.get("pretrigger", DEFAULT_PRETRIGGER), opts.get("rms_window", 0.0))
    return int(math.ceil((end + lock + back) * fs)) + 2


def _layout(recs: list[Any], fs: float, sep: int) -> dict[str, Any]:
    """Segments of touching records laid end to end with ``sep`` zeros between them."""
    firsts = [record_first_sample(r) for r in recs]
    seg_of = np.empty(len(recs), dtype=np.int64)
    seg_t0: list[float] = []
    seg_len: list[int] = []
    rec_pos = np.empty(len(recs), dtype=np.int64)  # position inside its segment
    for i, (r, t) in enumerate(zip(recs, firsts, strict=True)):
        pos = int(round((t - seg_t0[-1]) * fs)) if seg_t0 else 0
        if not seg_t0 or pos > seg_len[-1] + 1:
            seg_t0.append(t)
            seg_len.append(0)
            pos = 0
        seg_of[i] = len(seg_t0) - 1
        rec_pos[i] = pos
        seg_len[-1] = max(seg_len[-1], pos + len(r.data))
    offsets = np.concatenate([[0], np.cumsum(np.array(seg_len) + sep)[:-1]]).astype(np.int64)
    y = np.zeros(int(offsets[-1] + seg_len[-1]), dtype=np.float32)
    starts = offsets[seg_of] + rec_pos
    for s, r in zip(starts, recs, strict=True):
        y[s : s + len(r.data)] = r.data
    return {
        "values": y,
        "offsets": offsets,
        "seg_t0": np.array(seg_t0),
        "seg_len": np.array(seg_len, dtype=np.int64),
        "rec_start": starts,
        "rec_end": starts + np.array([len(r.data) for r in recs], dtype=np.int64),
    }


def _channel_noise(recs: list[Any], lay: dict[str, Any], noise: Any) -> NoiseFloor | float:
    """The pooled pretriggers, or (records without one) the quietest windows of the records'
    samples alone, never of the zeros between them."""
    if noise is not None:
        return noise
    pre = [r.data[: r.pretrigger] for r in recs if r.pretrigger]
    if pre:
        return noise_from_pretriggers(pre)
    parts = [lay["values"][o : o + n] for o, n in zip(lay["offsets"], lay["seg_len"], strict=True)]
    return noise_from_quiet_windows(np.concatenate(parts), float(recs[0].samplerate))


def _map_back(hits: pd.DataFrame, lay: dict[str, Any], recs: list[Any], fs: float) -> None:
    """Segment times in place of layout times; each hit's record TRAI."""
    i = hits["i_first"].to_numpy(dtype=np.int64)
    k = np.searchsorted(lay["offsets"], i, side="right") - 1
    shift = lay["seg_t0"][k] - lay["offsets"][k] / fs
    for col in _TIME_COLUMNS:
        hits[col] = hits[col].to_numpy(dtype=np.float64) + shift
    r = np.searchsorted(lay["rec_start"], i, side="right") - 1
    hits["trai"] = np.array([recs[j].trai for j in r], dtype=np.int64)


def _resolve_settings(
    path: Path, settings: VallenSettings | str | os.PathLike[str] | bool | None
) -> VallenSettings | None:
    if settings is False:
        return None
    if isinstance(settings, VallenSettings):
        return settings
    if settings is None or settings is True:
        return read_vallen_settings(path)
    return read_vallen_settings(path, pridb=settings)


def detect_tradb_hits(
    path: str | os.PathLike[str],
    *,
    channel: int | None = None,
    settings: VallenSettings | str | os.PathLike[str] | bool | None = None,
    counting: str = "half-waves",
    noise: float | NoiseFloor | None = None,
    **options: Any,
) -> pd.DataFrame:
    """Hits of a ``.tradb``'s transient records, with the acquisition's settings.

    Parameters
    ----------
    path
        The ``.tradb``.
    channel
        One Vallen channel; None: every channel (the ``channel`` column tells them apart).
    settings
        None: read from the files (the ``.pridb`` beside the ``.tradb``, and its records);
        a ``.pridb`` path (CLI ``--settings-from``); a :class:`VallenSettings`; False: none
        (only the records' sampling rate and sample times).
    counting
        ``"half-waves"`` (Vallen's rule, :mod:`aetools.hits.counting`; the crossing counts are
        kept as ``counts_crossings``) or ``"crossings"`` (:func:`detect_hits`'s rule).
    noise
        The noise RMS (V) or a NoiseFloor for every channel; default per channel: the pooled
        pretriggers of its records (records without one: their quietest windows).
    **options
        :func:`detect_hits` options; they override the settings from the files (a threshold
        given replaces the records', a timing given replaces DDT and rearm time).

    Returns
    -------
    pandas.DataFrame
        The hit table (:data:`aetools.hits.HIT_COLUMNS`), in time order; ``time`` and the
        pickers' times on the records' own clock; ``trai`` the TRAI of the record a hit starts
        in. ``attrs``: ``settings``, ``noise``, ``noise_rms``, ``noise_rms_db`` of the first
        channel (for :func:`~aetools.hits.detect.format_hits_line`), ``channels`` (per
        channel: ``settings``, ``noise``, ``vallen`` (the file's settings in words),
        ``notes``, ``n_records``, ``n_segments``, ``n_hits``), ``vallen_settings``,
        ``counting``, ``source``; ``message`` when there are no hits.
    """
    if counting not in COUNTING_RULES:
        raise ParameterError(f"counting must be one of {COUNTING_RULES}, got {counting!r}")
    p = Path(path)
    records = read_tradb_records(p, channel=channel)
    vs = _resolve_settings(p, settings)
    continuous = bool(vs and vs.continuous_mode)
    tables: list[pd.DataFrame] = []
    per: dict[int, dict[str, Any]] = {}
    for ch, recs in records.items():
        fs = float(recs[0].samplerate)
        cs = vs.channel(ch) if vs else VallenChannelSettings(channel=ch)
        cs = _with_records(cs, recs)
        opts, notes = settings_options(cs, continuous, options)
        lay = _layout(recs, fs, _separation(opts, fs))
        sig = Signal(
            values=lay["values"],
            dt=1.0 / fs,
            t0=0.0,
            source={"path": str(p), "format": "tradb", "channel": ch, "time_unit": "s"},
        )
        h = detect_hits(sig, noise=_channel_noise(recs, lay, noise), **opts)
        if counting == "half-waves":
            h = recount_half_waves(h, lay["values"])
        _map_back(h, lay, recs, fs)
        per[ch] = {
            "settings": h.attrs["settings"],
            "noise": h.attrs["noise"],
            "noise_rms": h.attrs["noise_rms"],
            "noise_rms_db": h.attrs["noise_rms_db"],
            "message": h.attrs.get("message"),
            "vallen": cs.describe(),
            "notes": notes,
            "n_records": len(recs),
            "n_segments": int(len(lay["offsets"])),
            "n_hits": int(len(h)),
            "fs": fs,
        }
        tables.append(h)
    out = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()
    out = out.sort_values(["time", "channel"], kind="stable").reset_index(drop=True)
    first = per[next(iter(per))]
    out.attrs.update(
        settings=first["settings"],
        noise=first["noise"],
        noise_rms=first["noise_rms"],
        noise_rms_db=first["noise_rms_db"],
        fs=first["fs"],
        channels=per,
        vallen_settings=None if vs is None else vs.to_dict(),
        counting=counting,
        source={"path": str(p), "format": "tradb"},
    )
    if len(out) == 0:
        out.attrs["message"] = "; ".join(
            f"channel {ch}: {d['message']}" for ch, d in per.items() if d["message"]
        )
    return out


def _with_records(cs: VallenChannelSettings, recs: list[Any]) -> VallenChannelSettings:
    """The channel's settings with the pretrigger, rate and threshold of its records."""
    from dataclasses import replace

    pre = {int(r.pretrigger) for r in recs}
    thr = {float(r.threshold) for r in recs if r.threshold is not None}
    return replace(
        cs,
        samplerate=float(recs[0].samplerate),
        pretrigger=next(iter(pre)) if len(pre) == 1 else cs.pretrigger,
        threshold=min(thr) if thr else cs.threshold,
    )


def format_tradb_summary(hits: pd.DataFrame) -> list[str]:
    """Lines for the CLI: the files' settings, then per channel its hits, rule and noise."""
    a = hits.attrs
    lines = []
    vs = a.get("vallen_settings")
    if vs and vs.get("sources"):
        names = " and ".join(Path(s.split(" (")[0]).name for s in vs["sources"])
        mode = " (continuous mode)" if vs.get("continuous_mode") else ""
        lines.append(f"Vallen settings from {names}{mode}")
        lines.extend(f"  note: {n}" for n in vs.get("notes", ()))
    for ch, d in a["channels"].items():
        sub = hits[hits["channel"] == ch]
        sub.attrs = {
            "settings": d["settings"],
            "noise": d["noise"],
            "noise_rms": d["noise_rms"],
            "noise_rms_db": d["noise_rms_db"],
            "message": d["message"],
        }
        lines.append(f"  {d['vallen']}")
        lines.append(f"    {format_hits_line(sub)}")
        lines.extend(f"    note: {n}" for n in d["notes"])
    if a.get("counting") == "half-waves" and len(hits):
        lines.append("  counts: positive half-waves above the threshold (Vallen's rule)")
    return lines
