"""Largest Lyapunov exponent through the simulator's integrator."""

from __future__ import annotations

import numpy as np
import pytest

from simulator import terms
from simulator.integrators.base import Problem
from simulator.lyapunov import lle_run
from simulator.run import simulate
from simulator.scene import scene_from_toml


def test_lorenz_largest_exponent():
    """Lorenz (10, 28, 8/3): lambda_1 = 0.906 (Sprott, *Chaos and Time-Series Analysis*)."""
    p = np.array([10.0, 28.0, 8 / 3])
    ip = np.zeros(terms.N_IP, dtype=np.int64)
    prob = Problem(
        terms.KIND_LORENZ, p, ip, np.array([-8.0, 8.0, 27.0]), rtol=1e-8, atol=1e-8, kl=2, ku=2
    )
    r = lle_run(
        prob, grid_t0=0.0, dt=0.1, k_start=0, k_stop=10_001, renorm_every=5, d0=1e-7, seed=1
    )
    assert r.history.size == 2000
    assert r.lle == pytest.approx(0.906, abs=0.03)
    # the history converges: the last quarter moves little
    assert np.ptp(r.history[-500:]) < 0.03
    assert r.solution.obs.size == 10_001


def test_lle_output_of_simulate():
    sc = scene_from_toml("""
[parameters]
N = 6
[initial]
v = 0.9
[run]
duration = 5.0
transient = 0.0
dt = 0.05
[outputs]
lle = true
lle_interval = 0.5
""")
    r = simulate(sc)
    assert r.lle is not None and np.isfinite(r.lle)
    assert r.lle_history.size == 10
    assert r.R_AE.size == 100
    # the reference copy's R_AE equals a run without the LLE, up to the integration error
    # (other step sequence; R_AE squares a difference of nearly equal rates, so its relative
    # error is ~100x the state's rtol = 1e-6)
    sc.outputs.lle = False
    plain = simulate(sc)
    np.testing.assert_allclose(r.R_AE, plain.R_AE, rtol=1e-3, atol=1e-12)
