"""Linear solves with I/(h gamma) - J for the peel model with the roller, by condensation.

In the peel model the rows of dX_i/dt and dalpha_i/dt are local: dX_i/dt = Xdot_i depends on
(v_i, alpha_i, omega_i) only and dalpha_i/dt = omega_i. Eliminating X_i and alpha_i first
(block Gaussian elimination with the pivots M[X_i, X_i] = M[alpha_i, alpha_i] = 1/(h gamma),
never zero) leaves a system in (v_i, omega_i) only, ordered v0 w0 v1 w1 ..., with half
bandwidth 3 instead of 7, factored by the banded LU with partial pivoting of :mod:`banded`.
``ncopy`` independent copies (the paired trajectories of the Lyapunov exponent) are condensed
side by side. Tested against the full banded solve in ``tests/test_sim_integrator.py``.

Row-band storage of the Jacobian as everywhere: ``jac[i, j - i + kl]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .banded import band_lu, band_solve

KC = 3  # half bandwidth of the condensed system
N_COEF = 6  # per site: px, qx, qa, 1/mxx, 1/maa, mxa
N_RCOEF = 6  # per condensed row: M[r, X_j], M[r, a_j] for j = i-1, i, i+1


@njit(cache=True, inline="always", error_model="numpy")
def _m(jac, kl, d, r, c):
    val = -jac[r, c - r + kl]
    if r == c:
        val += d
    return val


def workspace(nsite: int, ncopy: int):
    """Arrays for :func:`cond_factor` / :func:`cond_solve`."""
    m = 2 * nsite * ncopy
    return (
        np.zeros((m, 3 * KC + 1)),
        np.zeros(m, dtype=np.int64),
        np.zeros((nsite * ncopy, N_COEF)),
        np.zeros((m, N_RCOEF)),
        np.zeros(m),
        np.zeros((nsite * ncopy, 2)),
    )


@njit(cache=True, error_model="numpy")
def cond_factor(jac, kl, d, nsite, ncopy, cmat, piv, coef, rcoef):
    """Build and factor the condensed matrix (``cmat``: (2 nsite ncopy, 10)); ``coef`` gets
    the per-site elimination coefficients, ``rcoef`` the couplings needed by the solve.
    Returns band_lu's code (0 = success)."""
    for i in range(cmat.shape[0]):
        for o in range(cmat.shape[1]):
            cmat[i, o] = 0.0
    for cp in range(ncopy):
        off = 4 * nsite * cp
        for i in range(nsite):
            rx = off + 4 * i
            imxx = 1.0 / _m(jac, kl, d, rx, rx)
            imaa = 1.0 / _m(jac, kl, d, rx + 2, rx + 2)
            mxa = _m(jac, kl, d, rx, rx + 2)
            qa = -_m(jac, kl, d, rx + 2, rx + 3) * imaa
            ci = nsite * cp + i
            coef[ci, 0] = -_m(jac, kl, d, rx, rx + 1) * imxx
            coef[ci, 1] = -(_m(jac, kl, d, rx, rx + 3) + mxa * qa) * imxx
            coef[ci, 2] = qa
            coef[ci, 3] = imxx
            coef[ci, 4] = imaa
            coef[ci, 5] = mxa
        for i in range(nsite):
            for rr in range(2):  # 0: v row, 1: w row
                r = off + 4 * i + 1 + 2 * rr
                crow = 2 * (nsite * cp + i) + rr
                for jo in range(3):
                    j = i - 1 + jo
                    if j < 0 or j >= nsite:
                        rcoef[crow, 2 * jo] = 0.0
                        rcoef[crow, 2 * jo + 1] = 0.0
                        continue
                    cj = off + 4 * j
                    ci = nsite * cp + j
                    mX = _m(jac, kl, d, r, cj)
                    ma = _m(jac, kl, d, r, cj + 2)
                    rcoef[crow, 2 * jo] = mX
                    rcoef[crow, 2 * jo + 1] = ma
                    colv = 2 * ci
                    cmat[crow, colv - crow + KC] += _m(jac, kl, d, r, cj + 1) + mX * coef[ci, 0]
                    cmat[crow, colv + 1 - crow + KC] += (
                        _m(jac, kl, d, r, cj + 3) + mX * coef[ci, 1] + ma * coef[ci, 2]
                    )
    return band_lu(cmat, KC, KC, piv)


@njit(cache=True, error_model="numpy")
def cond_solve(nsite, ncopy, cmat, piv, coef, rcoef, b, z, cxa):
    """Solve (d I - J) x = b in place in ``b`` with the factors of :func:`cond_factor`;
    ``z`` (2 nsite ncopy) and ``cxa`` (nsite ncopy, 2) are scratch."""
    for cp in range(ncopy):
        off = 4 * nsite * cp
        for i in range(nsite):
            cj = off + 4 * i
            ci = nsite * cp + i
            ca = b[cj + 2] * coef[ci, 4]
            cxa[ci, 0] = (b[cj] - coef[ci, 5] * ca) * coef[ci, 3]
            cxa[ci, 1] = ca
        for i in range(nsite):
            for rr in range(2):
                r = off + 4 * i + 1 + 2 * rr
                crow = 2 * (nsite * cp + i) + rr
                acc = b[r]
                for jo in range(3):
                    j = i - 1 + jo
                    if j < 0 or j >= nsite:
                        continue
                    ci = nsite * cp + j
                    acc -= rcoef[crow, 2 * jo] * cxa[ci, 0] + rcoef[crow, 2 * jo + 1] * cxa[ci, 1]
                z[crow] = acc
    band_solve(cmat, KC, KC, piv, z)
    for cp in range(ncopy):
        off = 4 * nsite * cp
        for i in range(nsite):
            cj = off + 4 * i
            ci = nsite * cp + i
            v = z[2 * ci]
            w = z[2 * ci + 1]
            b[cj] = cxa[ci, 0] + coef[ci, 0] * v + coef[ci, 1] * w
            b[cj + 1] = v
            b[cj + 2] = cxa[ci, 1] + coef[ci, 2] * w
            b[cj + 3] = w
