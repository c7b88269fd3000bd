"""Is a signal an energy-like R(t) or a raw AE waveform? A documented, three-part test.

The max-to-min pipeline assumes a non-negative energy-like signal (the peel-front model's
R_AE, a rectified or RMS AE channel, a count rate). A recorded AE waveform is a signed voltage
oscillating about zero at the sensor's resonance; read as R(t), each half-cycle of the carrier
becomes an "avalanche". :func:`signal_kind` calls a signal a *waveform* when all three hold on
its leading samples (after removing a uint8 WAV's zero level):

1. **signed**: at least :data:`MIN_NEGATIVE_FRACTION` of the non-zero samples are negative (an
   energy signal has none, or a few from baseline noise or an offset; exact zeros, the silence
   of a noiseless or coarsely quantised record, have no sign and are not counted);
2. **zero-mean**: ``|mean| <= MAX_MEAN_OVER_RMS * RMS`` (RMS about zero): a signed signal
   with a large offset is a shifted energy signal, not an oscillation;
3. **oscillating**: at least :data:`MIN_CROSSING_RATE` sign changes per non-zero sample (the
   carrier crosses zero twice a period; a detrended random walk crosses ~sqrt(n) times in n
   samples, i.e. 1e-3 per sample at n = 1e6). Zeros are left out here too: the gaps between a
   ``.tradb``'s transient records are zeros (95 % of a record of 8 hits in 0.16 s), and per
   sample of the whole record its carrier crossed 0.003 times per sample.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numba import njit

from aetools.signal import Signal

MIN_NEGATIVE_FRACTION = 0.2
MAX_MEAN_OVER_RMS = 0.2
MIN_CROSSING_RATE = 0.01
#: Leading samples examined.
KIND_SAMPLES = 2**20


@dataclass(frozen=True)
class SignalKind:
    """The verdict and the statistics behind it."""

    kind: str
    negative_fraction: float
    mean_over_rms: float
    crossing_rate: float
    n_examined: int
    forced: bool = False

    @property
    def is_waveform(self) -> bool:
        return self.kind == "waveform"

    def describe(self) -> str:
        """One line: what was seen, and the path taken."""
        stats = (
            f"{100 * self.negative_fraction:.0f}% negative samples, |mean| = "
            f"{self.mean_over_rms:.2g} RMS, {self.crossing_rate:.3g} zero crossings per "
            "non-zero sample"
        )
        how = "as requested" if self.forced else "detected"
        if self.is_waveform:
            return (
                f"input: a signed, zero-mean oscillating waveform ({stats}; {how}): taking the "
                "waveform path (energy envelope + hits); --signal-kind energy overrides"
            )
        return f"input: an energy-like signal ({stats}; {how})"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def signal_kind(signal: Signal | np.ndarray, *, force: str | None = None) -> SignalKind:
    """Classify ``signal`` as ``"waveform"`` or ``"energy"`` (module docstring: the test).

    ``force`` ("energy" / "waveform") records the statistics but takes the given kind.
    """
    x = signal.values if isinstance(signal, Signal) else np.asarray(signal)
    zero = float(signal.source.get("zero_level", 0)) if isinstance(signal, Signal) else 0.0
    head = np.asarray(x[: min(x.shape[0], KIND_SAMPLES)])
    if head.ndim != 1 or head.dtype.kind not in "iuf":
        head = np.asarray(head, dtype=np.float64).ravel()
    n = head.size
    total, squares, n_signed, n_neg, n_cross = _kind_sums(head, zero)
    rms = float(np.sqrt(squares / n)) if n else 0.0
    neg = n_neg / n_signed if n_signed else 0.0
    mor = abs(total / n) / rms if rms > 0 else float("inf")
    zcr = n_cross / max(n_signed - 1, 1)
    wave = neg >= MIN_NEGATIVE_FRACTION and mor <= MAX_MEAN_OVER_RMS and zcr >= MIN_CROSSING_RATE
    kind = force if force is not None else ("waveform" if wave else "energy")
    return SignalKind(
        kind=kind,
        negative_fraction=neg,
        mean_over_rms=mor,
        crossing_rate=zcr,
        n_examined=n,
        forced=force is not None,
    )


@njit(cache=True, nogil=True)
def _kind_sums(x, zero):
    """One pass over ``x - zero`` (any numeric dtype, no float64 copy): the sum and the sum of
    squares (float64, accumulated in blocks of 4096 and the blocks summed, so that the rounding
    error does not grow with the length), the non-zero and negative counts and the sign changes
    between consecutive non-zero samples (zeros have no sign)."""
    total = 0.0
    squares = 0.0
    n_signed = 0
    n_neg = 0
    n_cross = 0
    last = 0
    n = x.shape[0]
    for b in range(0, n, 4096):
        bt = 0.0
        bs = 0.0
        for i in range(b, min(b + 4096, n)):
            v = float(x[i]) - zero
            bt += v
            bs += v * v
            # branch-free (the signs of noise are unpredictable): nz, ng in {0, 1}
            nz = np.int64(v != 0.0)
            ng = np.int64(v < 0.0)
            sign = nz * (1 - 2 * ng)
            n_signed += nz
            n_neg += ng
            n_cross += np.int64(last * sign < 0)
            last += nz * (sign - last)
        total += bt
        squares += bs
    return total, squares, n_signed, n_neg, n_cross


@dataclass(frozen=True)
class InputPath:
    """Which path an input takes (energy or waveform), why, and what is odd about it.

    Attributes
    ----------
    path
        ``"energy"`` (max-to-min events of R(t) itself) or ``"waveform"`` (hits and an energy
        envelope).
    why
        The statistics that chose the path, in words.
    warning
        For the energy path, when samples are negative: the fraction, and why the input is
        not taken as a waveform; None otherwise.
    kind
        The :class:`SignalKind` behind it.
    """

    path: str
    why: str
    warning: str | None
    kind: SignalKind

    def to_dict(self) -> dict[str, Any]:
        return {"path": self.path, "why": self.why, "warning": self.warning,
                **self.kind.to_dict()}  # fmt: skip


def input_path(signal: Signal | np.ndarray, *, force: str | None = None) -> InputPath:
    """The path of ``signal`` (:func:`signal_kind`) with the reason, and a warning when an
    "energy" has negative samples.

    An energy (R_AE, a rectified or RMS channel, a count rate) is non-negative. Negative samples
    are either a baseline offset (the classifier's noise floor is then taken above the 1 %
    quantile: ``aetools.classify.features.noise_floor``), or a sign error, or a waveform that
    :func:`signal_kind` did not recognise; the warning names the fraction negative and which of
    the three waveform criteria failed, so the user can tell which.
    """
    k = signal_kind(signal, force=force)
    stats = (
        f"{100 * k.negative_fraction:.3g} % negative samples, |mean| = {k.mean_over_rms:.2g} RMS, "
        f"{k.crossing_rate:.3g} zero crossings per non-zero sample"
    )
    how = "as requested" if k.forced else "detected"
    if k.is_waveform:
        return InputPath(
            "waveform",
            f"a signed, zero-mean oscillation ({stats}; {how}): hits and an energy envelope",
            None,
            k,
        )
    warning = None
    if k.negative_fraction > 0:
        criteria = {
            f"signed (>= {100 * MIN_NEGATIVE_FRACTION:.0f} % negative)": (
                k.negative_fraction >= MIN_NEGATIVE_FRACTION
            ),
            f"zero-mean (|mean| <= {MAX_MEAN_OVER_RMS} RMS)": k.mean_over_rms <= MAX_MEAN_OVER_RMS,
            f"oscillating (>= {MIN_CROSSING_RATE} crossings per non-zero sample)": (
                k.crossing_rate >= MIN_CROSSING_RATE
            ),
        }
        failed = [name for name, ok in criteria.items() if not ok]
        why_not = f"not taken as a waveform: not {' nor '.join(failed)}" if failed else "forced"
        all_neg = (
            " (every sample: not an energy; a sign error?)" if k.negative_fraction >= 1 else ""
        )
        warning = (
            f"{100 * k.negative_fraction:.3g} % of the samples are negative{all_neg}: an energy "
            f"is non-negative, so they are read as a baseline offset ({why_not})"
        )
    why = f"an energy-like signal ({stats}; {how}): max-to-min events of the signal itself"
    return InputPath("energy", why, warning, k)
