"""aetools.fits.fit: the front door. Known truth (samples of each law are recognised), "no
power law" answers, and method="csn" against Clauset, Shalizi & Newman (2009), Table 6.1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aetools.errors import FitError, ParameterError
from aetools.fits import fit
from aetools.fits.laws import BrokenPowerLaw, CutoffPowerLaw, Lognormal, PowerLaw

DATA = Path(__file__).parent / "data" / "csn"

# name, discrete, scale, CSN xmin, alpha, alpha's standard error (Table 6.1)
CSN = [
    ("words", True, 1.0, 7, 1.95, 0.02),
    ("terrorism", True, 1.0, 12, 2.4, 0.2),
    ("blackouts", False, 1e3, 230, 2.3, 0.3),
    ("flares", False, 1.0, 323, 1.79, 0.02),
]


@pytest.mark.parametrize(("name", "discrete", "scale", "xmin", "alpha", "se"), CSN)
def test_csn_reproduces_published_values(name, discrete, scale, xmin, alpha, se):
    x = np.loadtxt(DATA / f"{name}.txt") / scale
    r = fit(x, discrete=discrete, method="csn", gof_n_boot=0)
    assert r.xmin == pytest.approx(xmin, rel=1e-9)
    assert abs(r.exponents["alpha"] - alpha) <= se
    assert r.is_power_law and r.chosen == "power_law" and not np.isfinite(r.xmax)


@pytest.mark.parametrize("case", ["flares", "pareto", "floor", "lattice"])
def test_csn_jitted_scan_equals_the_plain_loop(case, monkeypatch):
    """The jitted xmin scan (early stop per candidate) picks the xmin of the plain loop over
    fit_power_law and ks_from_sorted: the published flares data (CSN Table 6.1), a Pareto
    sample, one above a uniform noise floor, and values on a coarse lattice (ties)."""
    import aetools.fits.fitting as F

    rng = np.random.default_rng(7)
    if case == "flares":
        x = np.loadtxt(DATA / "flares.txt")
    else:
        x = (1 - rng.random(3000)) ** (-1 / 0.8) * 10
        if case == "floor":
            x = np.concatenate([x, rng.uniform(1, 10, 1500)])
        elif case == "lattice":
            x = np.round(x, -1) + 10.0
    monkeypatch.setattr(F, "_CSN_JIT_MIN", 0)
    fast = fit(x, method="csn", gof_n_boot=0)
    monkeypatch.setattr(F, "_CSN_JIT_MIN", 10**12)
    plain = fit(x, method="csn", gof_n_boot=0)
    assert fast.xmin == plain.xmin
    assert fast.exponents["alpha"] == plain.exponents["alpha"]


def test_bounded_default_is_not_labelled_csn():
    # the bounded fit on the data range is a different estimator, and says so
    x = np.loadtxt(DATA / "terrorism.txt")
    r = fit(x, discrete=True, xmin=12, n_boot=0, candidates=("power_law",))
    assert r.method == "bounded" and r.xmax == x.max()
    assert "Clauset" not in r.verdict
    from aetools.fits import select_range

    sel = select_range(x, discrete=True)  # bounded grid: a different estimator, labelled so
    assert "bounded grid" in sel.criterion and "method='csn'" in sel.criterion


def _sample(law, n, seed):
    return law.sample(n, seed=seed)


TRUTH = {
    "power_law": PowerLaw(xmin=1.0, xmax=1e4, discrete=False, n=0, loglik=0.0, alpha=1.5),
    "cutoff": CutoffPowerLaw(
        xmin=1.0, xmax=1e5, discrete=False, n=0, loglik=0.0, alpha=1.2, lam=1 / 300
    ),  # fmt: skip
    "broken": BrokenPowerLaw(
        xmin=1.0,
        xmax=1e5,
        discrete=False,
        n=0,
        loglik=0.0,
        alpha1=0.6,
        alpha2=2.2,
        xbreak=100.0,
        n_below=0,
    ),  # fmt: skip
    "lognormal": Lognormal(
        xmin=1.0, xmax=1e4, discrete=False, n=0, loglik=0.0, mu=3.0, sigma=0.8
    ),  # fmt: skip
}


@pytest.mark.parametrize("name", list(TRUTH))
def test_known_truth_is_recognised(name):
    law = TRUTH[name]
    r = fit(_sample(law, 3000, 3), n_boot=40, seed=1)
    assert r.chosen == name, r.verdict
    assert r.is_power_law == (name != "lognormal"), r.reason
    for k, v in law.exponents().items():
        lo, hi = r.intervals[k]
        assert lo <= v <= hi, (k, v, r.intervals)


def test_cutoff_is_not_reported_as_two_power_laws():
    law = TRUTH["cutoff"]
    r = fit(_sample(law, 3000, 8), n_boot=40, seed=2)
    assert r.chosen == "cutoff"
    assert "alpha2" not in r.exponents
    assert r.law.xc == pytest.approx(300, rel=0.3)


def test_rising_density_is_no_power_law():
    law = CutoffPowerLaw(xmin=1.0, xmax=1e3, discrete=False, n=0, loglik=0.0, alpha=-0.5,
                         lam=1 / 100)  # fmt: skip
    r = fit(law.sample(2000, seed=4), n_boot=40)
    assert not r.is_power_law and r.exponents == {}
    assert "rises" in r.reason


def test_short_range_is_no_power_law():
    x = PowerLaw(xmin=1.0, xmax=5.0, discrete=False, n=0, loglik=0, alpha=1.5).sample(2000, seed=1)
    r = fit(x, n_boot=0, candidates=("power_law",))
    assert not r.is_power_law and "decades" in r.reason and r.exponents == {}


def test_two_stage_needs_stages_of_a_decade_and_50_events():
    # a genuine break at x* = 3 on [1, 1e4]: the lower stage spans 0.48 decades
    b = BrokenPowerLaw(xmin=1.0, xmax=1e4, discrete=False, n=0, loglik=0.0, alpha1=0.3,
                       alpha2=2.0, xbreak=3.0, n_below=0)  # fmt: skip
    r = fit(b.sample(3000, seed=5), n_boot=40, candidates=("power_law", "cutoff", "broken"))
    assert r.chosen != "broken"
    assert r.settings["stage_decades"] == 1.0 and r.settings["stage_events"] == 50
    r2 = fit(b.sample(3000, seed=5), n_boot=40, candidates=("power_law", "cutoff", "broken"),
             stage_decades=0.4)  # fmt: skip
    assert r2.chosen == "broken"


def test_bad_arguments():
    with pytest.raises(ParameterError):
        fit([1.0, 2.0, 3.0], method="nope")
    with pytest.raises(ParameterError):
        fit([1.0, 2.0, 3.0], candidates=("gamma",))
    with pytest.raises(FitError):
        fit([3.0, 3.0, 3.0], xmin=3.0, xmax=3.0)
    with pytest.raises(FitError, match="single value"):
        fit(np.full(100, 3.0))


@pytest.mark.slow
@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("name", ["power_law", "cutoff", "broken", "lognormal", "broken_cutoff"])
def test_known_truth_recognised_in_90_percent_of_20_seeds(name, discrete):
    """The issue's bar: at 3000 events at least 90% of the catalogues of each family get the
    true law (and, for the power-law families, a power-law verdict)."""
    from aetools.fits.laws import BrokenCutoffPowerLaw

    law = TRUTH.get(name) or BrokenCutoffPowerLaw(
        xmin=1.0, xmax=1e5, discrete=False, n=0, loglik=0.0, alpha1=0.6, alpha2=1.6,
        xbreak=30.0, lam=1 / 3000, n_below=0,
    )  # fmt: skip
    if discrete:
        law = type(law)(**{**law.__dict__, "discrete": True, "xmax": float(min(law.xmax, 3e4))})
    ok = 0
    for seed in range(20):
        r = fit(law.sample(3000, seed=1000 + seed), discrete=discrete, n_boot=40, seed=seed)
        ok += r.chosen == name and r.is_power_law == (name != "lognormal")
    assert ok >= 18, ok
