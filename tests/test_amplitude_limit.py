"""The record verdict with a longer transient of ``benchmarks/amplitude_limit.py`` (Protocol C
of docs/classifier.md): the first stationary tail decides, a stationary record keeps cut 0."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from tests.test_classify import periodic_bursts_silence, type_ii

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from amplitude_limit import CUTS, tail_verdict  # noqa: E402

DT = 0.05  # the simulator's sampling interval; CUTS are in time units


def test_stationary_record_keeps_its_transient():
    assert tail_verdict(periodic_bursts_silence(0, n=100_000), DT) == ("I", 0.0)


def test_a_transient_regime_is_cut_off():
    # 1500 time units of a continuous irregular signal, then bursts with silence: the whole
    # record's halves disagree; a tail after a longer transient is the bursts alone
    n_tr = int(1500 / DT)
    x = np.concatenate([type_ii(1, n=n_tr), periodic_bursts_silence(2, n=100_000 - n_tr)])
    verdict, cut = tail_verdict(x, DT)
    assert verdict == "I"
    assert cut in CUTS[1:]
