"""AE signal type I-V from the signal alone (paper, "Summary of the model acoustic energy
profiles"; ``docs/classifier.md``).

>>> from aetools.classify import classify_signal
>>> c = classify_signal(r_ae, dt=0.01)          # doctest: +SKIP
>>> c.type, c.confidence, c.reason              # doctest: +SKIP
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from aetools.classify.decide import TYPE_NAMES, TYPES, Classification, decide, score_types
from aetools.classify.features import compute_features

logger = logging.getLogger(__name__)

#: Shortest half-record :func:`classify_signal` classifies for its stationarity check.
MIN_HALF_SAMPLES = 200

__all__ = [
    "TYPES",
    "TYPE_NAMES",
    "Classification",
    "classify_signal",
    "compute_features",
    "decide",
    "score_types",
]


def classify_signal(
    values: ArrayLike,
    *,
    dt: float = 1.0,
    events: pd.DataFrame | None = None,
    lle: float | None = None,
    check_halves: bool = True,
) -> Classification:
    """Classify an acoustic-energy signal R_AE(t) as AE type I-V or "unclassified".

    Method: :func:`compute_features` (noise floor, quiescent fraction, bursts and cycles,
    autocorrelation periodicity of the signal and of its envelope, cycle regularity, bursts
    per cycle, envelope triangularity, trend) then the rule table of :func:`decide`
    (``docs/classifier.md``). ``O(N log N)``.

    Parameters
    ----------
    values
        R_AE samples (non-negative acoustic energy; quiescent = near zero), uniformly sampled.
    dt
        Sampling interval; periods, durations and rates in the features are in its unit.
    events
        Optional max-to-min events of the signal (``aetools.events.extract_events``): adds
        ``event_rate`` and ``events_per_cycle`` to the features (not used by the rules).
    lle
        Optional largest Lyapunov exponent: a positive value (chaos) halves the type V score,
        a non-positive one the type II score (a physical tie-breaker).
    check_halves
        Also classify the first and the second half of the record on their own (features
        recomputed, same ``lle``; about twice the cost) and report them in ``halves``: a
        record whose halves get another verdict than the whole is not stationary over its
        length (a regime change, a drifting amplitude that moves the noise floor), and the
        reason says so. The verdict and confidence of the whole record are not changed.
        Skipped for records shorter than ``2 * MIN_HALF_SAMPLES``.

    Returns
    -------
    Classification
        ``type``, ``confidence`` in [0, 1], ``features``, ``reason``, ``scores``, ``halves``.
    """
    feats = compute_features(values, dt=dt, events=events, lle=lle)
    c = decide(feats)
    x = np.asarray(values, dtype=float).ravel()
    if check_halves and x.size >= 2 * MIN_HALF_SAMPLES:
        halves = tuple(
            decide(compute_features(part, dt=dt, events=None, lle=lle)).type
            for part in np.array_split(x, 2)
        )
        c.halves = halves
        if not c.stationary:
            c.reason += (
                f" The two halves of the record alone are {halves[0]} and {halves[1]}: the"
                " verdict does not hold on each half (the record is not stationary: a change of"
                " regime or of amplitude; or the halves are too short for stable features)."
            )
    logger.info("AE type %s (confidence %.2f): %s", c.type, c.confidence, c.reason)
    return c
