"""The record verdict with a longer transient of ``benchmarks/amplitude_limit.py`` (Protocol C
of docs/classifier.md): the first stationary tail decides, a stationary record keeps cut 0."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from amplitude_limit import CUTS, tail_verdict  # noqa: E402

DT = 0.05  # the simulator's sampling interval; CUTS are in time units


def bursts_with_silence(n, seed, period=250):
    rng = np.random.default_rng(seed)
    ph = np.arange(n) % period
    return np.exp(-0.5 * ((ph - 40) / 8.0) ** 2) + 0.005 * rng.random(n)


def continuous_noise(n, seed, tau=10.0):
    rng = np.random.default_rng(seed)
    a = np.exp(-1 / tau)
    return np.exp(0.6 * lfilter([1.0], [1.0, -a], rng.normal(size=n) * np.sqrt(1 - a * a)))


def test_stationary_record_keeps_its_transient():
    assert tail_verdict(bursts_with_silence(100_000, 0), DT) == ("I", 0.0)


def test_a_transient_regime_is_cut_off():
    # 1500 time units of a continuous irregular signal, then bursts with silence: the whole
    # record's halves disagree; a tail after a longer transient is the bursts alone
    n_tr = int(1500 / DT)
    x = np.concatenate([continuous_noise(n_tr, 1), bursts_with_silence(100_000 - n_tr, 2)])
    verdict, cut = tail_verdict(x, DT)
    assert verdict == "I"
    assert cut in CUTS[1:]
