"""Rodas5P: an L-stable, stiffly accurate Rosenbrock-Wanner method of order 5(4), jitted.

Method: Steinebach, "Construction of Rosenbrock-Wanner method Rodas5P and numerical benchmarks
within the Julia Differential Equations package", BIT Numer. Math. 63:27 (2023). The
coefficients are in the transformed form of Hairer & Wanner, *Solving ODEs II*, sec. IV.7
(their code RODAS), as tabulated in diffrax's ``_solver/rodas5p.py``: each stage solves

    (I / (h gamma) - J) u_i = f(y + sum_j a_ij u_j) + sum_j (c_ij / h) u_j,

the new solution is ``y + sum_j a_8j u_j + u_8`` and the local error estimate is ``u_8``
(stiffly accurate, embedded order 4). One Jacobian (analytic for the peel model, coloured
finite differences otherwise; banded), one
banded LU and eight banded solves per attempted step; no Newton iteration. For the peel model
with the roller the linear systems are first condensed to (v, omega) (:mod:`condensed`).

Output lands exactly on the sampling grid ``t_k = t0 + k dt`` by cubic Hermite interpolation
between accepted steps (from y, f at both ends; f at the end is reused as the next step's
first stage, so it costs nothing). The step is never forced onto the grid, only onto the end
of the call (``t_stop``), so the grid does not constrain the step size.

The whole step loop is one ``@njit(cache=True)`` function, :func:`advance`; the caller runs it
in chunks of time (Python in between for progress bars, Ctrl-C and partial results). All the
jitted code uses ``error_model="numpy"`` (no Python division-by-zero checks, which block
vectorisation): a division by zero gives inf/NaN, which the error test rejects.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..terms import KIND_PEEL, KIND_PEEL_FIXED_ROLLER, jacobian, observe, rhs
from .banded import band_lu, band_solve
from .condensed import cond_factor, cond_solve

_A_LOWER = (
    (3.0,),
    (2.849394379747939, 0.45842242204463923),
    (-6.954028509809101, 2.489845061869568, -10.358996098473584),
    (2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641),
    (
        -7.502846399306121,
        2.561846144803919,
        -11.627539656261098,
        -0.18268767659942256,
        0.030198172008377946,
    ),
    (
        -7.502846399306121,
        2.561846144803919,
        -11.627539656261098,
        -0.18268767659942256,
        0.030198172008377946,
        1.0,
    ),
    (
        -7.502846399306121,
        2.561846144803919,
        -11.627539656261098,
        -0.18268767659942256,
        0.030198172008377946,
        1.0,
        1.0,
    ),
)
_C_LOWER = (
    (-14.155112264123755,),
    (-17.97296035885952, -2.859693295451294),
    (147.12150275711716, -1.41221402718213, 71.68940251302358),
    (165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306),
    (
        24.854864614690072,
        -3.0009227002832186,
        47.4931110020768,
        5.5814197821558125,
        -0.6610691825249471,
    ),
    (
        30.91273214028599,
        -3.1208243349937974,
        77.79954646070892,
        34.28646028294783,
        -19.097331116725623,
        -28.087943162872662,
    ),
    (
        37.80277123390563,
        -3.2571969029072276,
        112.26918849496327,
        66.9347231244047,
        -40.06618937091002,
        -54.66780262877968,
        -9.48861652309627,
    ),
)
GAMMA = 0.21193756319429014
N_STAGES = 8


def _embed(rows) -> np.ndarray:
    out = np.zeros((N_STAGES, N_STAGES))
    for i, row in enumerate(rows):
        out[i + 1, : i + 1] = row
    return out


A_TAB = _embed(_A_LOWER)
C_TAB = _embed(_C_LOWER)
#: Weights of the new solution: the last row of A plus the last stage.
B_SOL = np.append(np.array(_A_LOWER[-1]), 1.0)

# status codes returned by advance()
OK = 0
MAX_STEPS = 1
UNDERFLOW = 2
NONFINITE = 3

# indices into the stats vector
S_STEPS, S_REJECTED, S_NFEV, S_NJEV, S_NLU = range(5)


@njit(cache=True, error_model="numpy")
def _put(info, t, h, k_next):
    # also returned, but written here too: after a Ctrl-C the return value is lost
    info[1] = t
    info[2] = h
    info[3] = k_next


@njit(cache=True, error_model="numpy")
def _record(
    kind, p, ip, yi, k, k_base, out_obs, site_cols, out_site, decim, field_base, out_field, nstate
):
    out_obs[k - k_base] = observe(kind, p, ip, yi)
    for j in range(site_cols.size):
        out_site[k - k_base, j] = yi[site_cols[j]]
    if decim > 0 and k % decim == 0:
        row = k // decim - field_base
        for j in range(nstate):
            out_field[row, j] = yi[j]


@njit(cache=True, error_model="numpy")
def _record_due(
    kind,
    p,
    ip,
    y,
    t,
    grid_t0,
    grid_dt,
    k_next,
    k_end,
    k_base,
    out_obs,
    site_cols,
    out_site,
    decim,
    field_base,
    out_field,
    nstate,
):  # pragma: no cover - compiled
    """Record the grid samples due at or before ``t`` from the state ``y`` at ``t``; returns
    the index of the next sample."""
    while k_next < k_end:
        if grid_t0 + k_next * grid_dt > t:
            break
        _record(
            kind,
            p,
            ip,
            y,
            k_next,
            k_base,
            out_obs,
            site_cols,
            out_site,
            decim,
            field_base,
            out_field,
            nstate,
        )
        k_next += 1
    return k_next


@njit(cache=True, error_model="numpy")
def _first_nonpositive_v(kind, y):  # pragma: no cover - compiled
    """Index of the first peel velocity ``v <= 0`` (or NaN) in ``y``, -1 if none (and for
    problems other than the peel model). Site-major layout; a paired LLE state repeats it."""
    if kind == KIND_PEEL:
        nv = 4
    elif kind == KIND_PEEL_FIXED_ROLLER:
        nv = 2
    else:
        return -1
    for i in range(1, y.shape[0], nv):
        if not y[i] > 0.0:
            return i
    return -1


@njit(cache=True, error_model="numpy")
def advance(
    kind,
    p,
    ip,
    y,
    f0,
    t,
    h,
    t_stop,
    rtol,
    atol,
    kl,
    ku,
    hmax,
    fd_floor,
    grid_t0,
    grid_dt,
    k_next,
    k_end,
    k_base,
    out_obs,
    site_cols,
    out_site,
    decim,
    field_base,
    out_field,
    max_steps,
    stats,
    info,
):
    """Integrate from ``t`` to ``t_stop`` (or for ``max_steps`` accepted steps).

    ``y`` (state) and ``f0`` (= f(y)) are updated in place. Samples ``k_next <= k < k_end``
    with ``t_k = grid_t0 + k grid_dt <= t_stop`` are written to ``out_obs[k - k_base]``
    (observable), ``out_site[k - k_base, :] = y[site_cols]`` and, every ``decim``-th sample,
    ``out_field[k // decim - field_base, :] = y[:nstate]``.

    Returns ``(status, t, h, k_next)``, also written to ``info[1:4]`` (kept consistent with
    ``y`` after every accepted step, so an interrupted caller can still read them); on
    failure ``info[0]`` is the index of the worst (or first non-finite) component.
    """
    n = y.size
    nstate = ip[2] if ip[1] != 0 else n
    W = 2 * kl + ku + 1
    jac = np.zeros((n, kl + ku + 1))
    lu = np.zeros((n if kind != 1 else 1, W))
    piv = np.zeros(n, dtype=np.int64)
    u = np.zeros((N_STAGES, n))
    ytmp = np.empty(n)
    ftmp = np.empty(n)
    ynew = np.empty(n)
    f1 = np.empty(n)
    yi = np.empty(n)
    b = np.empty(n)
    A = A_TAB
    C = C_TAB
    B = B_SOL
    # the peel model with the roller: condensed (v, omega) solves, see condensed.py
    condense = kind == 1
    nsite = ip[0]
    ncopy = 2 if ip[1] != 0 else 1
    mc = 2 * nsite * ncopy if condense else 1
    cmat = np.zeros((mc, 10))
    cpiv = np.zeros(mc, dtype=np.int64)
    coef = np.zeros((nsite * ncopy if condense else 1, 6))
    rcoef = np.zeros((mc, 6))
    zc = np.zeros(mc)
    cxa = np.zeros((nsite * ncopy if condense else 1, 2))
    # samples at the current time
    k_next = _record_due(
        kind,
        p,
        ip,
        y,
        t,
        grid_t0,
        grid_dt,
        k_next,
        k_end,
        k_base,
        out_obs,
        site_cols,
        out_site,
        decim,
        field_base,
        out_field,
        nstate,
    )
    if h <= 0.0:
        d0 = 0.0
        d1 = 0.0
        for i in range(n):
            sc = atol + rtol * abs(y[i])
            d0 += (y[i] / sc) ** 2
            d1 += (f0[i] / sc) ** 2
        d0 = math.sqrt(d0 / n)
        d1 = math.sqrt(d1 / n)
        h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        if h > hmax:
            h = hmax
    steps_here = 0
    need_jac = True
    rejected_last = False
    have_prev = False
    h_acc = h
    err_acc = 1.0
    while t < t_stop:
        if steps_here >= max_steps:
            _put(info, t, h, k_next)
            return MAX_STEPS, t, h, k_next
        last = False
        hsave = h
        hmin = 1e-14 * max(abs(t), 1.0)
        if t + 1.01 * h >= t_stop:
            h = t_stop - t
            last = True
            if h < hmin:
                # a rounding-size remainder: the state is the state at t_stop
                t = t_stop
                h = hsave
                break
        if not h >= hmin:  # also catches a NaN step size (a NaN state gives d0/d1 = NaN)
            _put(info, t, hsave, k_next)
            return NONFINITE if h != h else UNDERFLOW, t, h, k_next
        if need_jac:
            stats[S_NFEV] += jacobian(kind, p, ip, y, f0, kl, ku, jac, ytmp, ftmp, fd_floor)
            stats[S_NJEV] += 1
            need_jac = False
        inv = 1.0 / (h * GAMMA)
        stats[S_NLU] += 1
        if condense:
            sing = cond_factor(jac, kl, inv, nsite, ncopy, cmat, cpiv, coef, rcoef)
        else:
            for i in range(n):
                for o in range(W):
                    lu[i, o] = 0.0
                for o in range(kl + ku + 1):
                    lu[i, o] = -jac[i, o]
                lu[i, kl] += inv
            sing = band_lu(lu, kl, ku, piv)
        if sing != 0:
            h *= 0.5
            stats[S_REJECTED] += 1
            continue
        finite = True
        for s in range(N_STAGES):
            if s == 0:
                for i in range(n):
                    b[i] = f0[i]
            else:
                # stage combinations, contiguous inner loops (vectorisable)
                for i in range(n):
                    ytmp[i] = y[i]
                for j in range(s):
                    a = A[s, j]
                    if a != 0.0:
                        for i in range(n):
                            ytmp[i] += a * u[j, i]
                rhs(kind, p, ip, ytmp, ftmp)
                stats[S_NFEV] += 1
                for i in range(n):
                    b[i] = ftmp[i]
                for j in range(s):
                    ch = C[s, j] / h
                    for i in range(n):
                        b[i] += ch * u[j, i]
            if condense:
                cond_solve(nsite, ncopy, cmat, cpiv, coef, rcoef, b, zc, cxa)
            else:
                band_solve(lu, kl, ku, piv, b)
            for i in range(n):
                u[s, i] = b[i]
        err = 0.0
        worst = 0
        wmax = -1.0
        for i in range(n):
            ynew[i] = y[i]
        for j in range(N_STAGES):
            bj = B[j]
            for i in range(n):
                ynew[i] += bj * u[j, i]
        for i in range(n):
            acc = ynew[i]
            if not math.isfinite(acc):
                if finite:
                    worst = i
                finite = False
            sc = atol + rtol * max(abs(y[i]), abs(acc))
            e = (u[N_STAGES - 1, i] / sc) ** 2
            if e > wmax:
                wmax = e
                worst = i if finite else worst
            err += e
        err = math.sqrt(err / n)
        if not finite or not math.isfinite(err):
            stats[S_REJECTED] += 1
            h *= 0.25
            info[0] = worst
            if not h >= hmin:
                _put(info, t, h, k_next)
                return NONFINITE, t, h, k_next
            continue
        if err <= 1.0:
            bad_v = _first_nonpositive_v(kind, ynew)
            if bad_v >= 0:
                # outside the model's domain (phi has fractional powers of v): reject, so a
                # trajectory never continues on the guarded extension below v = 0
                stats[S_REJECTED] += 1
                rejected_last = True
                info[0] = bad_v
                h *= 0.5
                if not h >= hmin:
                    _put(info, t, h, k_next)
                    return UNDERFLOW, t, h, k_next
                continue
            rhs(kind, p, ip, ynew, f1)
            stats[S_NFEV] += 1
            t_new = t_stop if last else t + h
            # samples in (t, t_new]
            while k_next < k_end:
                tk = grid_t0 + k_next * grid_dt
                if tk > t_new:
                    break
                th = (tk - t) / h
                if th >= 1.0:
                    for i in range(n):
                        yi[i] = ynew[i]
                else:
                    t2 = th * th
                    t3 = t2 * th
                    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
                    h10 = t3 - 2.0 * t2 + th
                    h01 = -2.0 * t3 + 3.0 * t2
                    h11 = t3 - t2
                    for i in range(n):
                        yi[i] = h00 * y[i] + h10 * h * f0[i] + h01 * ynew[i] + h11 * h * f1[i]
                _record(
                    kind,
                    p,
                    ip,
                    yi,
                    k_next,
                    k_base,
                    out_obs,
                    site_cols,
                    out_site,
                    decim,
                    field_base,
                    out_field,
                    nstate,
                )
                k_next += 1
            t = t_new
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = f1[i]
            _put(info, t, h, k_next)
            stats[S_STEPS] += 1
            steps_here += 1
            need_jac = True
            # predictive (Gustafsson) controller as in Hairer & Wanner's RODAS
            quot = max(err, 1e-10) ** 0.2 / 0.9
            if have_prev:
                gus = (h_acc / h) * (max(err, 1e-10) ** 2 / err_acc) ** 0.2 / 0.9
                if gus < 1.0 / 6.0:
                    gus = 1.0 / 6.0
                if gus > 5.0:
                    gus = 5.0
                if gus > quot:
                    quot = gus
            if quot < 1.0 / 6.0:
                quot = 1.0 / 6.0
            if quot > 5.0:
                quot = 5.0
            have_prev = True
            h_acc = h
            err_acc = max(1e-2, err)
            fac = 1.0 / quot
            if rejected_last and fac > 1.0:
                fac = 1.0
            rejected_last = False
            h = h * fac
            if last and h < hsave:
                h = hsave
            if h > hmax:
                h = hmax
        else:
            stats[S_REJECTED] += 1
            rejected_last = True
            info[0] = worst
            fac = 0.9 * err ** (-0.2)
            if fac < 0.2:
                fac = 0.2
            h = h * fac
    # samples exactly at t_stop after a rounding-size remainder
    k_next = _record_due(
        kind,
        p,
        ip,
        y,
        t,
        grid_t0,
        grid_dt,
        k_next,
        k_end,
        k_base,
        out_obs,
        site_cols,
        out_site,
        decim,
        field_base,
        out_field,
        nstate,
    )
    _put(info, t, h, k_next)
    return OK, t, h, k_next
