"""The noise floor of an AE recording, from where there is noise (``docs/hits.md``).

The noise RMS sets the default threshold (6 x RMS), starts the floating threshold, and refuses
a fixed threshold below 3 x RMS. It has to come from samples that hold noise only:

* **Transient records** (a Vallen ``.tradb``): the pretrigger of each record, the samples
  before the trigger, which the transient recorder keeps exactly for this. A record's other
  samples are its hit and the hit's coda (on vallenae's steel-plate example the block estimate of
  the 98 960-sample record gives 112 uV, where the first half of its 500-sample pretrigger holds
  5.1 uV and the hardware states 5.1 uV). :func:`noise_from_pretriggers` pools the first halves
  of the pretriggers of a channel's records (the second half holds the wave's arrival).
* **A stream** (WAV, NPY, CSV, a continuous-mode ``.tradb``): the quietest windows of the whole
  record (:func:`noise_from_quiet_windows`), not its first samples, which can be emission (the
  bearing example's first seconds run at 110-340 uV over a 6 uV floor at its end).
* **Given** by the user (:func:`given_noise`).

Method of the quiet windows: ``K`` windows of ``m`` samples over the whole record (every window
when there are at most :data:`MAX_WINDOWS`, else 128 runs of 16 adjacent windows spread evenly
over it); their mean squares ``ms``; the
``q`` quantile of ``ms`` (the quietest ``q`` of the windows, default 5 %), divided by the ``q``
quantile of ``chi2(nu) / nu``, is the noise variance. ``nu`` is the windows' effective number of
degrees of freedom, ``m / (1 + 2 sum_k (1 - k/m) rho_k^2)`` (the variance of a mean square of
correlated Gaussian samples; Bendat & Piersol, *Random Data*, 4th ed., 2010, sec. 8.2), with the
autocorrelation ``rho_k`` measured on the quietest windows: band-limited noise has fewer than
``m`` (46 for noise band-passed at 100-450 kHz and sampled at 5 MHz), and the quantile of
``chi2(m) / m`` would put the noise 8 % low there (tested).

**Is there a quiet stretch?** The quietest windows are noise when they spread as stationary
noise does: ``S = ln(ms_q / ms_{q/5}) / ln(Q_nu(q) / Q_nu(q/5))``, the observed log-spread
between the ``q/5`` and ``q`` quantiles over the one of ``chi2(nu) / nu``, is at most
:data:`MAX_SPREAD` (2); or they lie :data:`MIN_SEPARATION` (20 dB) or more below the median
window (a quiet stretch whose noise level drifts a little). Otherwise the answer is "no quiet
stretch: continuous emission": the noise is not determinable, and no threshold is refused on
its account. Measured (``python studies/hardware_check.py``, the table in ``docs/hits.md``):
pure and band-limited noise, the bundled sample, a noise step, bursts overlapping at 2000/s
S = 0.94-1.05; emission then noise S = 1.27 at 38 dB and vallenae's bearing (it runs, then
stops) S = 1.81 at 30 dB: noise floors; the bearing's first 4 s (S = 3.09, 7.9 dB) and bursts
overlapping at 2e4 and 1e5 per second (3.61 and 2.33, 12.6 dB): no quiet stretch. Pure noise
stays below S = 2: at most 1.89 in 200 seeded records each of 12 800, 51 200, 128 000 and
524 288 samples, and 1.19 in 60 of 5.1e6 (the window shrinks to 32 samples to give 500).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numba import njit

from aetools.errors import ParameterError
from aetools.io.chunks import release, unmapped_reader

log = logging.getLogger(__name__)

#: Samples per window of the quiet-window estimate (the detector's noise block); fewer, down to
#: :data:`MIN_WINDOW`, in a record of less than :data:`MIN_WINDOWS` such windows.
WINDOW = 256
MIN_WINDOW = 32
#: Windows wanted for the spread test (with 50-200 windows of 256 samples, pure noise exceeded
#: MAX_SPREAD in ~1 % of records; with 500 or more, in none of 200).
MIN_WINDOWS = 500
#: Fraction of the windows taken as the quietest.
QUIET_FRACTION = 0.05
#: Most windows read (2**19 samples at most), in REGIONS runs of adjacent windows spread
#: evenly over the record.
MAX_WINDOWS = 2048
REGIONS = 128
#: Quietest windows whose autocorrelation gives the effective degrees of freedom.
DOF_WINDOWS = 64
#: Largest spread of the quietest windows, in units of stationary noise's, for a noise floor.
MAX_SPREAD = 2.0
#: A quiet class this far (mean square ratio, 20 dB) below the median window is a quiet stretch
#: whatever its spread (a slowly varying noise level widens it).
MIN_SEPARATION = 100.0
#: The part of a pretrigger taken as noise: its first half. Its end holds the wave's arrival,
#: before the first threshold crossing (vallenae's steel plate: the last 10 us of the 100 us
#: pretriggers run at 12-17 uV, their first halves at 4.0-5.3 uV, the hardware's own noise RMS
#: of the hits is 4.8-5.1 uV).
PRETRIGGER_FRACTION = 0.5
#: A pretrigger louder than this many times the median pretrigger's mean square holds a hit
#: (an earlier hit's coda, a hit in the pretrigger window) and is left out of the pool.
PRETRIGGER_OUTLIER = 10.0


@dataclass(frozen=True)
class NoiseFloor:
    """The noise RMS of a recording and where it came from.

    Attributes
    ----------
    rms
        Noise RMS in volts (of the samples after scaling); NaN when not determinable.
    method
        ``"pretrigger"``, ``"quiet windows"``, ``"given"`` or ``"too short"``.
    determinable
        False when no quiet stretch exists (continuous emission): ``rms`` is then the
        quietest windows' level, reported, but it refuses no threshold.
    source
        One line saying where the noise came from ("pretrigger of 37 records", "quietest 5 %
        of 8192 windows of 256 samples", "no quiet stretch: continuous emission ...").
    n_samples
        Samples that went into the estimate.
    details
        The method's numbers (windows, quantiles, effective degrees of freedom, spread, the
        quietest window's start time and RMS; the records used and left out).
    """

    rms: float
    method: str
    determinable: bool
    source: str
    n_samples: int = 0
    details: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        """``noise RMS 6.9e-06 V (pretrigger of 4 records)`` or the no-quiet-stretch line."""
        if not self.determinable:
            return self.source
        return f"noise RMS {self.rms:.3g} V ({self.source})"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def given_noise(rms: float) -> NoiseFloor:
    """A noise RMS given by the user (volts)."""
    if not (math.isfinite(rms) and rms > 0):
        raise ParameterError(f"the noise RMS must be a positive voltage, got {rms}")
    return NoiseFloor(float(rms), "given", True, f"given: {rms:.3g} V")


def chi2_quantile(p: float, nu: float) -> float:
    """``p`` quantile of ``chi2(nu) / nu`` (``nu`` > 0, not necessarily an integer):
    ``2 P^-1(nu / 2, p) / nu`` with scipy's inverse regularised incomplete gamma function."""
    from scipy.special import gammaincinv

    return float(2.0 * gammaincinv(0.5 * nu, p) / nu)


def noise_from_pretriggers(
    pretriggers: Sequence[np.ndarray], zero: float = 0.0, scale: float = 1.0
) -> NoiseFloor:
    """Noise RMS pooled over the pretriggers of transient records.

    Method: the first :data:`PRETRIGGER_FRACTION` of each pretrigger (its end holds the wave's
    arrival); the mean square of each; records whose mean square exceeds
    :data:`PRETRIGGER_OUTLIER` x the median record's hold a hit and are left out (said in the
    source line); the RMS of all samples of the others. Records without a pretrigger are
    skipped; none at all is an error (:class:`~aetools.errors.ParameterError`).
    """
    parts = [
        (np.asarray(p[: max(1, int(len(p) * PRETRIGGER_FRACTION))], dtype=np.float64) - zero)
        * scale
        for p in pretriggers
        if len(p)
    ]
    if not parts:
        raise ParameterError("the records have no pretrigger samples to take the noise from")
    ms = np.array([float(np.mean(p * p)) for p in parts])
    med = float(np.median(ms))
    keep = ms <= PRETRIGGER_OUTLIER * med if med > 0 else np.ones(ms.size, bool)
    n = int(sum(p.size for p, k in zip(parts, keep, strict=True) if k))
    total = float(sum(float(np.sum(p * p)) for p, k in zip(parts, keep, strict=True) if k))
    rms = math.sqrt(total / n)
    left = int((~keep).sum())
    sizes = sorted({p.size for p in parts})
    what = f"{sizes[0]}" if len(sizes) == 1 else f"{sizes[0]}-{sizes[-1]}"
    n_kept = int(keep.sum())
    src = f"first half of the pretrigger of {n_kept} record{'s' * (n_kept != 1)}"
    src += f" ({what} samples{' each' * (n_kept != 1)})"
    if left:
        src += f"; {left} with a louder pretrigger (a hit in it) left out"
    return NoiseFloor(
        rms,
        "pretrigger",
        True,
        src,
        n,
        {"n_records": len(parts), "n_left_out": left, "record_rms_median": math.sqrt(med)},
    )


@njit(cache=True, nogil=True, fastmath={"reassoc"})
def _mean_squares(x, starts, m, zero, scale, out):  # pragma: no cover - numba
    for w in range(starts.shape[0]):
        s = 0.0
        a = starts[w]
        for i in range(a, a + m):
            v = (np.float64(x[i]) - zero) * scale
            s += v * v
        out[w] = s / m


def _window_starts(nb: int, m: int, max_windows: int) -> np.ndarray:
    """Sample index of each window read: all ``nb`` windows when there are at most
    ``max_windows``, else :data:`REGIONS` runs of ``max_windows / REGIONS`` adjacent windows
    spread evenly over the record (a run is one or two pages of a memory map)."""
    if nb <= max_windows:
        return np.arange(nb, dtype=np.int64) * m
    per = max(1, max_windows // REGIONS)
    first = np.arange(REGIONS, dtype=np.int64) * (nb - per) // (REGIONS - 1)
    return ((first[:, None] + np.arange(per)) * m).ravel()


def _read_windows(values: np.ndarray, m: int, max_windows: int) -> tuple[np.ndarray, np.ndarray]:
    """(window starts, their samples ``(K, m)`` in the samples' dtype) of the windows of
    :func:`_window_starts`, read run by run. A memory map of a file is read with ``pread``
    (:func:`aetools.io.chunks.unmapped_reader`: no page is mapped, none released); of other
    memory maps each run's pages and 1 MiB on either side are released at once (a page fault
    maps more of the page cache than the page touched: 128 runs left 70 MB resident without
    it, +2-3 MB with it)."""
    nb = values.shape[0] // m
    starts = _window_starts(nb, m, max_windows)
    per = nb if nb <= max_windows else max(1, max_windows // REGIONS)  # windows per run
    buf = np.empty((starts.size, m), dtype=values.dtype)
    read = unmapped_reader(values)
    try:
        for b in range(0, starts.size, per):
            a0, a1 = int(starts[b]), int(starts[min(b + per, starts.size) - 1]) + m
            if read is not None:
                buf[b : b + per] = read(a0, a1).reshape(-1, m)
            else:
                buf[b : b + per] = np.asarray(values[a0:a1]).reshape(-1, m)
                _release_around(values, a0, a1)
    finally:
        if read is not None:
            read.close()
    return starts, buf


def _release_around(values: np.ndarray, a: int, b: int) -> None:
    """Release the pages of ``values[a:b]`` of a memory map and 1 MiB on either side."""
    pad = (1 << 20) // values.itemsize
    release(values, values[max(0, a - pad) : b + pad])


def _effective_dof(windows: np.ndarray) -> float:
    """``m / (1 + 2 sum_k (1 - k/m) rho_k^2)`` for lags ``k <= m / 4`` (noise correlates over
    a few to tens of samples), from the windows' pooled autocorrelation, each ``rho_k^2`` less
    its estimation bias ``1 / N_k`` (``N_k`` products pooled at lag ``k``)."""
    n_w, m = windows.shape
    f = np.fft.rfft(windows, 2 * m, axis=1)
    ac = np.fft.irfft(np.abs(f) ** 2, 2 * m, axis=1)[:, :m].sum(axis=0)
    if ac[0] <= 0:
        return float(m)
    k = np.arange(1, m // 4 + 1)
    n_k = n_w * (m - k)
    rho = (ac[k] / n_k) / (ac[0] / (n_w * m))  # per-product correlation at lag k
    rho2 = np.maximum(rho * rho - 1.0 / n_k, 0.0)
    return float(m / (1.0 + 2.0 * np.sum((1.0 - k / m) * rho2)))


def noise_from_quiet_windows(
    values: np.ndarray,
    fs: float,
    zero: float = 0.0,
    scale: float = 1.0,
    *,
    window: int | None = None,
    quiet_fraction: float = QUIET_FRACTION,
) -> NoiseFloor:
    """Noise RMS of the quietest windows of a whole record (method: the module docstring).

    Parameters
    ----------
    values
        Samples (any dtype; memory maps are read window by window).
    fs
        Sampling rate (Hz), for the reported window times.
    zero, scale
        Zero level and volts per unit of the samples.
    window, quiet_fraction
        Samples per window (default :data:`WINDOW`, halved down to :data:`MIN_WINDOW` until the
        record holds :data:`MIN_WINDOWS` windows) and the quantile ``q`` of the quietest
        windows.

    Returns
    -------
    NoiseFloor
        ``method="quiet windows"``; ``determinable`` False when the quietest windows spread
        wider than :data:`MAX_SPREAD` x stationary noise's (continuous emission). ``details``:
        ``window``, ``n_windows``, ``quiet_fraction``, ``nu`` (effective degrees of freedom),
        ``spread``, ``quiet_rms`` (RMS of the ``q`` quantile window), ``median_rms``,
        ``quietest`` (start time in s from the first sample, RMS).
    """
    if not 0 < quiet_fraction < 0.5:
        raise ParameterError(f"quiet_fraction must be in (0, 0.5), got {quiet_fraction}")
    n = int(values.shape[0])
    if window is None:
        window = WINDOW
        while window > MIN_WINDOW and n // window < MIN_WINDOWS:
            window //= 2
    m = int(window)
    if m < 2 or n // m < 8:
        v = (np.asarray(values, dtype=np.float64) - zero) * scale
        med = np.median(v)
        rms = 1.4826 * float(np.median(np.abs(v - med))) or float(np.std(v))
        return NoiseFloor(rms, "too short", True, f"whole record ({n} samples, robust MAD)", n)
    starts, buf = _read_windows(values, m, MAX_WINDOWS)
    ms = np.empty(starts.size)
    _mean_squares(
        buf.reshape(-1),
        np.arange(starts.size, dtype=np.int64) * m,
        m,
        float(zero),
        float(scale),
        ms,
    )
    q = quiet_fraction
    ms_q, ms_lo, ms_med = np.quantile(ms, [q, q / 5.0, 0.5])
    n_dof = max(1, min(DOF_WINDOWS, int(q * ms.size)))
    w = (buf[np.argsort(ms, kind="stable")[:n_dof]].astype(np.float64) - zero) * scale
    nu = max(_effective_dof(w), 1.0)
    floor_ms = ms_q / chi2_quantile(q, nu)
    expected = math.log(chi2_quantile(q, nu) / chi2_quantile(q / 5.0, nu))
    spread = math.log(ms_q / ms_lo) / expected if ms_lo > 0 else math.inf
    i_min = int(np.argmin(ms))
    pct = f"{100 * q:g} %"
    below = 10.0 * math.log10(ms_med / ms_q) if ms_q > 0 else math.inf
    details = {
        "window": m,
        "window_s": m / fs,
        "n_windows": int(ms.size),
        "quiet_fraction": q,
        "nu": nu,
        "spread": spread,
        "max_spread": MAX_SPREAD,
        "separation_db": below,
        "quiet_rms": math.sqrt(ms_q),
        "median_rms": math.sqrt(ms_med),
        "quietest": {"start": float(starts[i_min] / fs), "rms": math.sqrt(float(ms[i_min]))},
    }
    if ms_q <= 0:
        return NoiseFloor(
            0.0, "quiet windows", True, f"quietest {pct} of windows: exactly zero", n, details
        )
    if spread > MAX_SPREAD and ms_med < MIN_SEPARATION * ms_q:
        src = (
            f"no quiet stretch: continuous emission (the quietest {pct} of {ms.size} windows, "
            f"{math.sqrt(ms_q):.3g} V RMS, spread {spread:.1f} x as widely as stationary "
            f"noise, limit {MAX_SPREAD:g}; {below:.1f} dB below the median window, a quiet "
            f"stretch needs {10 * math.log10(MIN_SEPARATION):.0f})"
        )
        return NoiseFloor(math.sqrt(floor_ms), "quiet windows", False, src, n, details)
    src = (
        f"quietest {pct} of {ms.size} windows of {m} samples: {math.sqrt(ms_q):.3g} V, "
        f"{below:.1f} dB below the median window"
    )
    return NoiseFloor(math.sqrt(floor_ms), "quiet windows", True, src, n, details)
