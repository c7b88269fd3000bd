"""The xmin scan of Clauset, Shalizi & Newman (2009, sec. 3.3) for continuous data, jitted.

For every candidate ``xmin`` (a distinct value with enough events above it) the unbounded
continuous power law is fitted in closed form, ``alpha = 1 + m / sum(ln(x_i / xmin))`` (their
eq. 3.1), and its KS distance to the tail, ``max_k max((k+1)/m - F(x_k), F(x_k) - k/m)`` with
``F(x) = 1 - (x / xmin)^(1 - alpha)``, is accumulated over the sorted tail. A candidate stops as
soon as its running distance reaches the best one so far: it cannot win (ties go to the first
candidate, as in the plain loop). The scan is O(n^2) in the worst case, like every exact CSN
scan, but most candidates stop after a few points.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def csn_scan_continuous(xs, first_idx):
    """Best candidate of ``first_idx`` (indices into sorted ``xs`` of each candidate's first
    occurrence) by minimal KS distance. Returns ``(position in first_idx, distance)``, ``(-1,
    inf)`` when no candidate has a finite exponent above 1."""
    n = xs.size
    logs = np.log(xs)
    suffix = np.empty(n + 1)
    suffix[n] = 0.0
    for j in range(n - 1, -1, -1):
        suffix[j] = suffix[j + 1] + logs[j]
    best = np.inf
    best_pos = -1
    for pos in range(first_idx.size):
        i = first_idx[pos]
        m = n - i
        lc = logs[i]
        s = suffix[i] - m * lc
        if not s > 0.0:
            continue
        alpha = 1.0 + m / s
        e = 1.0 - alpha
        d = 0.0
        inv_m = 1.0 / m
        for k in range(m):
            f = 1.0 - np.exp(e * (logs[i + k] - lc))
            a = (k + 1) * inv_m - f
            b = f - k * inv_m
            if a > d:
                d = a
            if b > d:
                d = b
            if d >= best:
                break
        if d < best:
            best = d
            best_pos = pos
    return best_pos, best
