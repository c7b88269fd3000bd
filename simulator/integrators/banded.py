"""Banded LU factorisation with partial pivoting, written for ``@njit`` code.

The algorithm is LAPACK's ``dgbtrf``/``dgbtrs`` (Golub & Van Loan, *Matrix Computations*,
alg. 4.3.x; Anderson et al., *LAPACK Users' Guide*): Gaussian elimination with row
interchanges restricted to the ``kl`` rows below the pivot, which widens the upper band of U
from ``ku`` to ``kl + ku``. Cost and memory are linear in ``n``.

Storage ("row-band"): row ``i`` of the matrix is held in ``a[i, :]`` with column ``j`` at
offset ``j - i + kl``. A band matrix with ``kl`` sub- and ``ku`` super-diagonals needs offsets
``0 .. kl + ku``; the factorisation needs ``0 .. 2 kl + ku`` (width ``2 kl + ku + 1``), the
extra ``kl`` columns holding the fill-in caused by pivoting.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def band_lu(a, kl, ku, piv):
    """Factor, in place, the row-band matrix ``a`` (shape ``(n, 2 kl + ku + 1)``).

    On return the upper triangle U sits at offsets ``kl .. 2 kl + ku`` and the multipliers
    of L at offsets ``0 .. kl - 1``; ``piv[k]`` is the row swapped with row ``k`` at step
    ``k``. Returns 0 on success, ``k + 1`` if the pivot of column ``k`` is exactly zero.
    """
    n = a.shape[0]
    for k in range(n):
        rmax = min(k + kl, n - 1)
        p = k
        amax = abs(a[k, kl])
        for r in range(k + 1, rmax + 1):
            val = abs(a[r, k - r + kl])
            if val > amax:
                amax = val
                p = r
        piv[k] = p
        if amax == 0.0:
            return k + 1
        jmax = min(k + kl + ku, n - 1)
        if p != k:
            for j in range(k, jmax + 1):
                tmp = a[k, j - k + kl]
                a[k, j - k + kl] = a[p, j - p + kl]
                a[p, j - p + kl] = tmp
        pivot = a[k, kl]
        for r in range(k + 1, rmax + 1):
            lval = a[r, k - r + kl] / pivot
            a[r, k - r + kl] = lval
            if lval != 0.0:
                for j in range(k + 1, jmax + 1):
                    a[r, j - r + kl] -= lval * a[k, j - k + kl]
    return 0


@njit(cache=True, error_model="numpy")
def band_solve(a, kl, ku, piv, b):
    """Solve ``A x = b`` in place in ``b`` with the factors from :func:`band_lu`."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        bk = b[k]
        if bk != 0.0:
            for r in range(k + 1, min(k + kl, n - 1) + 1):
                b[r] -= a[r, k - r + kl] * bk
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, min(k + kl + ku, n - 1) + 1):
            s -= a[k, j - k + kl] * b[j]
        b[k] = s / a[k, kl]


def dense_to_rowband(mat: np.ndarray, kl: int, ku: int) -> np.ndarray:
    """Copy a dense matrix's band into row-band storage of width ``2 kl + ku + 1`` (tests)."""
    n = mat.shape[0]
    a = np.zeros((n, 2 * kl + ku + 1))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            a[i, j - i + kl] = mat[i, j]
    return a
