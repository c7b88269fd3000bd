"""Right-hand sides: the peel-front model (k0 and visco-elastic) and two test systems.

The state is site-major: with the roller, ``y[4 i + (0, 1, 2, 3)] = (X_i, v_i, alpha_i,
omega_i)`` (half bandwidth 7); without the roller (``alpha = omega = 0`` frozen) ``y[2 i + (0,
1)] = (X_i, v_i)`` (half bandwidth 3).

Equations (paper numbers): eq. (localconstraint) for dX/dt, eq. (seqalpha) for d omega/dt,
eq. (sdotv1) for v_c dv/dt, solved per site as the 2x2 linear system in (dv/dt, d omega/dt)
that (seqalpha) and (sdotv1) form (model.md, "Equations"). Without the dropped denominator
``D`` of (sdotv1) (the paper's choice) ``D = 1``; with the roller,

    v_c dv/dt = [G + R g w^2 (c - R l s^2 / L^2) - C_f R^2 g^2 s^2 phi / (1 + g s)] / (D + g s)
    d w/dt    = -v_c dv/dt / R - C_f R g s phi / (1 + g s)

Why one dispatch function instead of a closure per effect set: numba (0.68) does not reuse
its on-disk cache for a function that receives or captures another jitted function (the key
includes the dispatcher's identity; checked: it recompiles in every new process), and the
compile time of the step loop (~10 s) matters more than a branch. So the integrator calls
:func:`rhs` directly, and each effect is an ``if`` on an integer flag: an effect switched off
is skipped (never computed, never multiplied by zero), at the cost of a predictable branch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .model import V_TINY, dphi, phi

# Kinds of system.
KIND_LORENZ = 0
KIND_PEEL = 1  # 4 variables per site (roller dynamics on)
KIND_PEEL_FIXED_ROLLER = 2  # 2 variables per site, alpha = omega = 0
KIND_VDP = 3  # van der Pol, a stiff test problem

# Layout of the float parameter vector ``p`` of the peel model.
P_V, P_VC, P_CF, P_R, P_L, P_GAMMA, P_K0, P_KG0, P_DK, P_TAU = range(10)
N_P = 10
# Layout of the integer vector ``ip``: sizes and effect flags (1 = on).
IP_N, IP_PAIR, IP_NSTATE, IP_VE_K, IP_VE1, IP_VE2, IP_VE3, IP_DEN = range(8)
N_IP = 8

#: Floor of the denominators 1 + g sin(alpha) and D + g sin(alpha) (singular at
#: cos(alpha) = R/l, sin(alpha) < 0, i.e. alpha = -1.47; physical |alpha| < 0.2).
DEN_MIN = 1e-6
#: Cap of the exponent -X/(v tau_a) (positive only for X < 0, never in a physical state).
EXP_MAX = 50.0


@njit(cache=True)
def _peel_rhs(p, ip, y, out, roller):
    n = ip[IP_N]
    nv = 4 if roller else 2
    V = p[P_V]
    vc = p[P_VC]
    Cf = p[P_CF]
    R = p[P_R]
    ll = p[P_L]
    gam = p[P_GAMMA]
    k0 = p[P_K0]
    kg0 = p[P_KG0]
    dk = p[P_DK]
    tau = p[P_TAU]
    ve_k = ip[IP_VE_K] != 0
    ve1 = ip[IP_VE1] != 0
    ve2 = ip[IP_VE2] != 0
    ve3 = ip[IP_VE3] != 0
    keep_den = ip[IP_DEN] != 0
    need_e = ve_k or ve1 or ve2 or ve3 or keep_den
    xd = np.empty(n)
    ss = np.empty(n)
    cc = np.empty(n)
    gg = np.empty(n)
    LL = np.empty(n)
    for i in range(n):
        v = y[nv * i + 1]
        if roller:
            a = y[nv * i + 2]
            w = y[nv * i + 3]
            s = math.sin(a)
            c = math.cos(a)
            L = math.sqrt(ll * ll + R * R - 2.0 * ll * R * c)
            g = ll / L
            ss[i] = s
            cc[i] = c
            gg[i] = g
            LL[i] = L
            xd[i] = (V - v) * vc + R * g * s * w
        else:
            xd[i] = (V - v) * vc
    for i in range(n):
        im = i - 1 if i > 0 else 0
        iq = i + 1 if i < n - 1 else n - 1
        X = y[nv * i]
        v = y[nv * i + 1]
        Xm = y[nv * im]
        Xp = y[nv * iq]
        lapX = Xp - 2.0 * X + Xm
        lapXd = xd[iq] - 2.0 * xd[i] + xd[im]
        ph = phi(v)
        if roller:
            s = ss[i]
            g = gg[i]
            den1 = 1.0 + g * s
            if den1 < DEN_MIN:
                den1 = DEN_MIN
        else:
            den1 = 1.0
        k = k0
        G = 0.0
        D = 1.0
        if need_e:
            vg = v if v > V_TINY else V_TINY
            arg = X / (vg * tau)
            ex = -arg
            if ex > EXP_MAX:
                ex = EXP_MAX
            e = math.exp(ex)
            gX = 0.5 * (Xp - Xm)
            if ve_k:
                k = kg0 + dk * e
            if ve1:
                G += (dk / (2.0 * tau * vc)) * (xd[i] / (vg * vg)) * gX * gX * e * (1.0 - arg)
            if ve2:
                gXd = 0.5 * (xd[iq] - xd[im])
                G += (dk / (tau * vc)) * (X / (vg * vg)) * gX * gXd * e
            if ve3:
                G -= (dk / (2.0 * tau * vg)) * gX * gX * e
            if keep_den:
                D = 1.0 - dk / (2.0 * tau * vc * vc * vg**4) * X * gX * gX * e * (
                    X / tau - 2.0 * vg
                )
        G += X - k * lapX - ph / den1 - gam * lapXd
        if roller:
            c = cc[i]
            L = LL[i]
            w = y[nv * i + 3]
            num = G + R * g * w * w * (c - R * ll * s * s / (L * L))
            num -= Cf * R * R * g * g * s * s * ph / den1
            den = D + g * s
            if abs(den) < DEN_MIN:
                den = DEN_MIN if den >= 0.0 else -DEN_MIN
            vcvdot = num / den
            out[nv * i] = xd[i]
            out[nv * i + 1] = vcvdot / vc
            out[nv * i + 2] = w
            out[nv * i + 3] = -vcvdot / R - Cf * R * g * s * ph / den1
        else:
            if abs(D) < DEN_MIN:
                D = DEN_MIN if D >= 0.0 else -DEN_MIN
            out[nv * i] = xd[i]
            out[nv * i + 1] = G / (D * vc)


@njit(cache=True)
def _lorenz(p, y, out):
    out[0] = p[0] * (y[1] - y[0])
    out[1] = y[0] * (p[1] - y[2]) - y[1]
    out[2] = y[0] * y[1] - p[2] * y[2]


@njit(cache=True)
def _vdp(p, y, out):
    out[0] = y[1]
    out[1] = p[0] * ((1.0 - y[0] * y[0]) * y[1] - y[0])


@njit(cache=True)
def _rhs_one(kind, p, ip, y, out):
    if kind == KIND_PEEL:
        _peel_rhs(p, ip, y, out, True)
    elif kind == KIND_PEEL_FIXED_ROLLER:
        _peel_rhs(p, ip, y, out, False)
    elif kind == KIND_LORENZ:
        _lorenz(p, y, out)
    else:
        _vdp(p, y, out)


@njit(cache=True)
def rhs(kind, p, ip, y, out):
    """dy/dt of system ``kind`` into ``out``; with ``ip[IP_PAIR] = 1`` the state is two
    copies ``[y_a, y_b]`` (two nearby trajectories for the Lyapunov exponent), each of size
    ``ip[IP_NSTATE]``, evolved by the same equations (block-diagonal, same band)."""
    if ip[IP_PAIR] != 0:
        m = ip[IP_NSTATE]
        _rhs_one(kind, p, ip, y[:m], out[:m])
        _rhs_one(kind, p, ip, y[m:], out[m:])
    else:
        _rhs_one(kind, p, ip, y, out)


@njit(cache=True)
def observe(kind, p, ip, y):
    """The scalar output of system ``kind`` at state ``y`` (first copy if paired).

    Peel model: R_AE = gamma_u / (2N) sum_i (Xdot_{i+1} - Xdot_i)^2 (paper eq. (ScDiss), the
    spatial mean of the squared gradient of the displacement rate), Xdot from eq.
    (localconstraint). Test systems: y[0].
    """
    if kind == KIND_PEEL or kind == KIND_PEEL_FIXED_ROLLER:
        n = ip[IP_N]
        roller = kind == KIND_PEEL
        nv = 4 if roller else 2
        V = p[P_V]
        vc = p[P_VC]
        R = p[P_R]
        ll = p[P_L]
        acc = 0.0
        prev = 0.0
        for i in range(n):
            v = y[nv * i + 1]
            xd = (V - v) * vc
            if roller:
                a = y[nv * i + 2]
                w = y[nv * i + 3]
                L = math.sqrt(ll * ll + R * R - 2.0 * ll * R * math.cos(a))
                xd += R * (ll / L) * math.sin(a) * w
            if i > 0:
                acc += (xd - prev) ** 2
            prev = xd
        return p[P_GAMMA] / (2.0 * n) * acc
    return y[0]


@njit(cache=True)
def peel_xdot(kind, p, ip, y):
    """Xdot_i (eq. (localconstraint)) of every site, for a peel state ``y``."""
    n = ip[IP_N]
    roller = kind == KIND_PEEL
    nv = 4 if roller else 2
    out = np.empty(n)
    for i in range(n):
        v = y[nv * i + 1]
        out[i] = (p[P_V] - v) * p[P_VC]
        if roller:
            a = y[nv * i + 2]
            L = math.sqrt(p[P_L] ** 2 + p[P_R] ** 2 - 2.0 * p[P_L] * p[P_R] * math.cos(a))
            out[i] += p[P_R] * (p[P_L] / L) * math.sin(a) * y[nv * i + 3]
    return out


@njit(cache=True)
def fd_jacobian(kind, p, ip, y, f0, kl, ku, jac, ytmp, ftmp, floor):
    """Banded Jacobian by coloured forward differences.

    Columns j with the same ``j mod ncol`` touch disjoint rows, so they are perturbed
    together (Curtis, Powell & Reid 1974): ``ncol = kl + ku + 1`` in general (15 for half
    bandwidth 7); for the peel model, whose sites couple only to nearest neighbours, the same
    variable of every third site can share an evaluation, ``ncol = 3 * nv`` (12 with the
    roller, 6 without). Stored row-band: ``jac[i, j - i + kl]``. The step is
    ``sqrt(eps) max(|y_j|, floor)``.
    """
    n = y.size
    ncol = kl + ku + 1
    if kind == KIND_PEEL:
        ncol = 12
    elif kind == KIND_PEEL_FIXED_ROLLER:
        ncol = 6
    if ncol > n:
        ncol = n
    peel = kind == KIND_PEEL or kind == KIND_PEEL_FIXED_ROLLER
    nv = 4 if kind == KIND_PEEL else 2
    nstate = ip[IP_NSTATE] if ip[IP_PAIR] != 0 else n
    eps = 1.4901161193847656e-08
    for i in range(n):
        ytmp[i] = y[i]
    for c in range(ncol):
        for j in range(c, n, ncol):
            scale = abs(y[j])
            if scale < floor:
                scale = floor
            ytmp[j] = y[j] + eps * scale
        rhs(kind, p, ip, ytmp, ftmp)
        for j in range(c, n, ncol):
            dj = ytmp[j] - y[j]
            ytmp[j] = y[j]
            lo = max(0, j - ku)
            hi = min(n - 1, j + kl)
            if peel:
                # only the sites next to column j's site depend on it: the other rows of
                # the band are zero (and may hold another column's change of the colour)
                jj = j % nstate
                base = j - jj
                s = jj // nv
                for i in range(lo, hi + 1):
                    jac[i, j - i + kl] = 0.0
                lo = max(lo, base + nv * (s - 1))
                hi = min(hi, base + nv * (s + 2) - 1, base + nstate - 1)
            for i in range(lo, hi + 1):
                jac[i, j - i + kl] = (ftmp[i] - f0[i]) / dj


def make_peel_vectors(params: dict, flags: dict, n_sites: int) -> tuple[np.ndarray, np.ndarray]:
    """Pack the scaled parameters and effect flags into the ``(p, ip)`` vectors of :func:`rhs`.

    ``params`` keys: V, v_c, C_f, R, l, gamma_u, k0, kg0, dk, tau_a. ``flags`` keys (bool):
    ve_stiffness, ve_term1, ve_term2, ve_term3, keep_denominator.
    """
    p = np.zeros(N_P)
    p[P_V] = params["V"]
    p[P_VC] = params["v_c"]
    p[P_CF] = params["C_f"]
    p[P_R] = params["R"]
    p[P_L] = params["l"]
    p[P_GAMMA] = params["gamma_u"]
    p[P_K0] = params["k0"]
    p[P_KG0] = params["kg0"]
    p[P_DK] = params["dk"]
    p[P_TAU] = params["tau_a"]
    ip = np.zeros(N_IP, dtype=np.int64)
    ip[IP_N] = n_sites
    ip[IP_VE_K] = int(bool(flags["ve_stiffness"]))
    ip[IP_VE1] = int(bool(flags["ve_term1"]))
    ip[IP_VE2] = int(bool(flags["ve_term2"]))
    ip[IP_VE3] = int(bool(flags["ve_term3"]))
    ip[IP_DEN] = int(bool(flags["keep_denominator"]))
    return p, ip


@njit(cache=True)
def n_colours(kind, n, kl, ku):
    """Number of RHS evaluations of one :func:`fd_jacobian` call."""
    ncol = kl + ku + 1
    if kind == KIND_PEEL:
        ncol = 12
    elif kind == KIND_PEEL_FIXED_ROLLER:
        ncol = 6
    return min(ncol, n)


__all__ = ["rhs", "observe", "fd_jacobian", "dphi", "make_peel_vectors"]
