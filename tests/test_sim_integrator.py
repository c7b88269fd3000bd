"""The jitted integrators (Rodas5P, ROS3P) and the banded LU, checked against scipy and
against the methods' order conditions and measured orders of convergence."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm, solve_banded

from simulator import terms
from simulator.integrators import METHODS, OK, Problem, integrate
from simulator.integrators.banded import band_lu, band_solve, dense_to_rowband


@pytest.mark.parametrize("n,kl,ku", [(1, 0, 0), (7, 2, 1), (40, 7, 7), (30, 3, 5)])
def test_band_lu_matches_scipy(n, kl, ku):
    rng = np.random.default_rng(n + kl)
    mat = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            mat[i, j] = rng.normal()
    # a tiny diagonal forces row interchanges
    mat[np.arange(n), np.arange(n)] *= 1e-3
    b = rng.normal(size=n)
    ab = np.zeros((kl + ku + 1, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            ab[ku + i - j, j] = mat[i, j]
    ref = solve_banded((kl, ku), ab, b)
    a = dense_to_rowband(mat, kl, ku)
    piv = np.zeros(n, dtype=np.int64)
    assert band_lu(a, kl, ku, piv) == 0
    x = b.copy()
    band_solve(a, kl, ku, piv, x)
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mat @ x, b, rtol=1e-9, atol=1e-10)


def _lorenz(t, y):
    return [10 * (y[1] - y[0]), y[0] * (28 - y[2]) - y[1], y[0] * y[1] - 8 / 3 * y[2]]


#: Steps for 100x tighter rtol on Lorenz: the step size scales as rtol^(1 / (q + 1)) for an
#: error estimate of order q, so about 100^(1/5) = 2.5 (Rodas5P) and 100^(1/3) = 4.6 (ROS3P).
STEP_RATIO = {"rodas5p": (1.8, 3.5), "ros3p": (3.3, 6.5)}


@pytest.mark.parametrize("method", sorted(METHODS))
def test_lorenz_converges_to_reference(method):
    """Error on the sampling grid falls with rtol, at the rate the error estimate's order
    predicts."""
    p = np.array([10.0, 28.0, 8 / 3])
    ip = np.zeros(terms.N_IP, dtype=np.int64)
    y0 = np.array([1.0, 1.0, 1.0])
    grid = np.arange(301) * 0.01
    ref = solve_ivp(_lorenz, (0, 3), y0, method="DOP853", rtol=1e-13, atol=1e-13, t_eval=grid)
    errs, steps = [], []
    for rtol in (1e-6, 1e-8, 1e-10):
        prob = Problem(
            terms.KIND_LORENZ, p, ip, y0, rtol=rtol, atol=rtol * 1e-2, kl=2, ku=2, method=method
        )
        sol = integrate(
            prob, grid_t0=0.0, dt=0.01, k_start=0, k_stop=301, site_cols=np.array([0, 1, 2])
        )
        assert sol.status == OK
        assert sol.t == pytest.approx(3.0, abs=0)
        errs.append(np.abs(sol.site - ref.y.T).max())
        steps.append(sol.stats.steps)
    assert errs[0] < 2e-2 and errs[2] < 1e-6
    assert errs[0] > errs[1] > errs[2]
    lo, hi = STEP_RATIO[method]
    assert lo < steps[1] / steps[0] < hi


VDP_MU = 30.0
VDP_GRID = np.arange(0, 60.01, 0.5)


@pytest.fixture(scope="module")
def vdp_reference():
    """The reference on the grid: scipy's DOP853 at rtol 1e-11, an explicit method of another
    family than the ones tested (0.8 s; it equals scipy's Radau at rtol 1e-10 with the analytic
    Jacobian, the reference before, to 5.5e-10, which took 25 s of the suite)."""
    mu = VDP_MU
    return solve_ivp(
        lambda t, y: [y[1], mu * ((1 - y[0] ** 2) * y[1] - y[0])],
        (0, 60),
        [2.0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        t_eval=VDP_GRID,
    )


@pytest.mark.parametrize("method", sorted(METHODS))
def test_stiff_van_der_pol_matches_dop853(method, vdp_reference):
    ip = np.zeros(terms.N_IP, dtype=np.int64)
    prob = Problem(
        terms.KIND_VDP,
        np.array([VDP_MU]),
        ip,
        np.array([2.0, 0.0]),
        rtol=1e-8,
        atol=1e-8,
        kl=1,
        ku=1,
        method=method,
    )
    sol = integrate(
        prob, grid_t0=0.0, dt=0.5, k_start=0, k_stop=VDP_GRID.size, site_cols=np.array([0, 1])
    )
    assert sol.status == OK
    np.testing.assert_allclose(sol.site[:, 0], vdp_reference.y[0], atol=1e-4)


def _classical(tab, weights):
    """The classical form (Hairer & Wanner IV.7.4) of a transformed tableau: alpha, beta =
    alpha + Gamma (strictly lower), b for the given transformed weights."""
    s = weights.size
    big_gamma = np.linalg.inv(np.eye(s) / tab.gamma - tab.C)
    alpha = tab.A @ big_gamma
    return alpha, alpha + np.tril(big_gamma, -1), weights @ big_gamma, alpha + big_gamma


def _order_conditions(tab, weights):
    """Residuals of the Rosenbrock order conditions up to order 4 (Hairer & Wanner, *Solving
    ODEs II*, Table IV.7.1), one per rooted tree, in order 1, 2, 3, 3, 4, 4, 4, 4."""
    g = tab.gamma
    alpha, beta, b, _ = _classical(tab, weights)
    a = alpha.sum(1)
    bp = beta.sum(1)
    return np.array(
        [
            b.sum() - 1,
            b @ bp - (0.5 - g),
            b @ a**2 - 1 / 3,
            b @ (beta @ bp) - (1 / 6 - g + g * g),
            b @ a**3 - 1 / 4,
            b @ (a * (alpha @ bp)) - (1 / 8 - g / 3),
            b @ (beta @ a**2) - (1 / 12 - g / 3),
            b @ (beta @ (beta @ bp)) - (1 / 24 - g / 2 + 1.5 * g * g - g**3),
        ]
    )


N_CONDITIONS = {1: 1, 2: 2, 3: 4, 4: 8}


@pytest.mark.parametrize("method", sorted(METHODS))
def test_tableau_satisfies_its_order_conditions(method):
    m = METHODS[method]
    tab = m.tableau
    for weights, order in ((tab.B, m.order), (tab.B - tab.E, m.error_order)):
        res = _order_conditions(tab, weights)
        k = N_CONDITIONS[min(order, 4)]
        assert np.abs(res[:k]).max() < 1e-12, (order, res)
        if order < 4:  # the next order's conditions do not all hold: the order is not higher
            assert np.abs(res[k : N_CONDITIONS[order + 1]]).max() > 1e-3
    # linear problems: R(z) - e^z = O(z^(p+1)) when b^T B^(k-1) 1 = 1/k! for k <= p (B the
    # full coefficient matrix incl. the diagonal gamma); Rodas5P satisfies k = 6 as well
    _, _, b, full = _classical(tab, tab.B)
    lin = [
        b @ np.linalg.matrix_power(full, k - 1) @ np.ones(b.size) * math.factorial(k) - 1
        for k in range(1, 8)
    ]
    p_lin = LINEAR_ORDER[method]
    assert np.abs(lin[:p_lin]).max() < 1e-12 and abs(lin[p_lin]) > 1e-3


#: Order on linear constant-coefficient problems (stability function vs e^z): ROS3P 3,
#: Rodas5P 6 (one more than its order; checked above from the tableau).
LINEAR_ORDER = {"rodas5p": 6, "ros3p": 3}


def _fixed_step(prob, T, n):
    """Integrate with n equal steps h = T / n (rtol = atol = 1: every step is accepted and
    the step is held at hmax = h)."""
    h = T / n
    pr = dataclasses.replace(prob, rtol=1.0, atol=1.0, hmax=h)
    sol = integrate(pr, grid_t0=0.0, dt=T, k_start=0, k_stop=2, h0=h)
    assert sol.status == OK and sol.stats.steps == n and sol.stats.rejected == 0
    return sol.y


def _observed_orders(errs):
    errs = np.asarray(errs)
    return np.log2(errs[:-1] / errs[1:])


@pytest.mark.parametrize("method", sorted(METHODS))
def test_order_on_a_stiff_linear_problem_with_known_solution(method):
    """y' = M y, M = S diag(-1 +- 4i, -1e4) S^-1 (non-normal, one stiff mode): exact
    y(T) = expm(M T) y0; errors at T of n and 2n steps give the observed order."""
    rng = np.random.default_rng(3)
    S = np.eye(3) + 0.3 * rng.standard_normal((3, 3))
    D = np.array([[-1.0, 4.0, 0.0], [-4.0, -1.0, 0.0], [0.0, 0.0, -1e4]])
    M = S @ D @ np.linalg.inv(S)
    y0 = np.array([1.0, -0.5, 2.0])
    T = 2.0
    exact = expm(M * T) @ y0
    prob = Problem(
        terms.KIND_LINEAR,
        M.ravel().copy(),
        np.zeros(terms.N_IP, dtype=np.int64),
        y0,
        kl=2,
        ku=2,
        method=method,
    )
    ns = (40, 80, 160, 320) if method == "ros3p" else (10, 20, 40, 80)
    errs = [np.abs(_fixed_step(prob, T, n) - exact).max() for n in ns]
    orders = _observed_orders(errs)
    # measured: ROS3P 2.91, 2.97, 2.99; Rodas5P 5.9, 6.1, 6.1
    assert orders[-1] == pytest.approx(LINEAR_ORDER[method], abs=0.25)
    assert np.all(orders > LINEAR_ORDER[method] - 0.4)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_order_on_lorenz_with_fixed_steps(method):
    """The nonlinear order: Lorenz over one time unit against DOP853 at rtol 1e-13."""
    y0 = np.array([1.0, 1.0, 1.0])
    exact = solve_ivp(_lorenz, (0, 1), y0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    prob = Problem(
        terms.KIND_LORENZ,
        np.array([10.0, 28.0, 8 / 3]),
        np.zeros(terms.N_IP, dtype=np.int64),
        y0,
        kl=2,
        ku=2,
        method=method,
    )
    ns = (200, 400, 800) if method == "ros3p" else (100, 200, 400)
    orders = _observed_orders([np.abs(_fixed_step(prob, 1.0, n) - exact).max() for n in ns])
    # measured: ROS3P 2.98, 2.99; Rodas5P 4.92, 4.97
    assert orders[-1] == pytest.approx(METHODS[method].order, abs=0.2)


@pytest.mark.parametrize("d", [1e4, 10.0, 0.1])
def test_condensed_solve_matches_full_banded_solve(d):
    from simulator.integrators.condensed import cond_factor, cond_solve, workspace
    from simulator.run import build_problem
    from simulator.scene import load_scene

    scene = load_scene("ve_case1i")
    scene.parameters.N = 7
    prob, nv = build_problem(scene)
    rng = np.random.default_rng(5)
    y = prob.y0.copy()
    y[1::4] = rng.uniform(0.01, 5.0, 7)
    y[2::4] = rng.uniform(-0.1, 0.1, 7)
    y[3::4] = rng.uniform(-0.05, 0.05, 7)
    n, kl = y.size, prob.kl
    f0 = np.empty(n)
    terms.rhs(prob.kind, prob.p, prob.ip, y, f0)
    jac = np.zeros((n, 2 * kl + 1))
    terms.jacobian(prob.kind, prob.p, prob.ip, y, f0, kl, kl, jac, f0, f0, 1e-3)
    # two copies side by side (the LLE pair), the second one different
    jac2 = np.concatenate([jac, 0.5 * jac])
    for i in range(n, 2 * n):  # keep the band structure of copy 2 inside its block
        for o in range(2 * kl + 1):
            j = i - kl + o
            if j < n or j >= 2 * n:
                jac2[i, o] = 0.0
    full = np.zeros((2 * n, 2 * n))
    for i in range(2 * n):
        for j in range(max(0, i - kl), min(2 * n, i + kl + 1)):
            full[i, j] = -jac2[i, j - i + kl]
        full[i, i] += d
    b = rng.normal(size=2 * n)
    ref = np.linalg.solve(full, b)
    cm, cp, coef, rcoef, z, cxa = workspace(7, 2)
    assert cond_factor(jac2, kl, d, 7, 2, cm, cp, coef, rcoef) == 0
    x = b.copy()
    cond_solve(7, 2, cm, cp, coef, rcoef, x, z, cxa)
    np.testing.assert_allclose(x, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
