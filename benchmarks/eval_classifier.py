"""Evaluate the AE type classifier on the eight Table I presets of the simulator.

Run: ``python benchmarks/eval_classifier.py [--duration T] [--json OUT.json]``.

For each Table I case (``docs/model.md``, "signal" column: the paper's type), simulate the
preset, classify R_AE with :func:`aetools.classify.classify_signal`, estimate the LLE of the
recorded R_AE (Rosenstein, :func:`aetools.lyapunov.largest_lyapunov_exponent`, on at most
``--lle-samples`` samples) and print it beside the paper's equation LLE and, when the
simulator computed it, the simulator's equation LLE. Prints one row per case (with the verdicts
of the two halves of the record, a check that the record is long enough for stable features),
the confusion table (paper type x verdict) and the agreement count. The classifier does not
receive any LLE (verdicts from the signal alone); ``--with-lle`` passes the series LLE in.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from aetools.classify import classify_signal  # noqa: E402
from aetools.lyapunov import largest_lyapunov_exponent  # noqa: E402

TYPES = ("I", "II", "III", "IV", "V", "unclassified")


@dataclass(frozen=True)
class Case:
    model: str  # "kg" (visco-elastic) or "k0"
    V: float
    C_f: float
    m: float
    I: float
    paper_type: str
    paper_lle: float | None  # None: non-chaotic (NC)


#: Table I of the paper (model.md, "Cases in the paper").
CASES = (
    Case("kg", 4.48, 7.88, 1e-2, 1e-4, "II", 0.160),
    Case("k0", 4.48, 7.88, 1e-2, 1e-4, "V", None),
    Case("kg", 1.48, 7.88, 1e-3, 1e-5, "III", 0.040),
    Case("k0", 1.48, 7.88, 1e-3, 1e-5, "I", None),
    Case("kg", 1.48, 0.788, 1e-3, 1e-4, "III", 0.082),
    Case("k0", 1.48, 0.788, 1e-3, 1e-4, "IV", 0.270),
    Case("kg", 4.48, 0.788, 1e-3, 1e-4, "I", 0.008),
    Case("k0", 4.48, 0.788, 1e-3, 1e-4, "II", 0.350),
)


def preset_for(case: Case) -> str:
    """The simulator preset whose parameters are those of ``case`` (matched, not assumed)."""
    from simulator.scene import load_scene, preset_names

    model = "k0" if case.model == "k0" else "visco-elastic"
    # Table I presets first ("..._caseN..."), figure presets with the same parameters last
    for name in sorted(preset_names(), key=lambda nm: "case" not in nm):
        sc = load_scene(name)
        p = sc.parameters
        if (
            sc.model == model
            and math.isclose(p.V, case.V)
            and math.isclose(p.m, case.m)
            and math.isclose(p.I, case.I)
            and math.isclose(sc.constants.C_f, case.C_f, rel_tol=0.01)
        ):
            return name
    raise LookupError(f"no simulator preset for {case}")


def simulate_case(
    case: Case,
    duration: float | None,
    lle: bool,
    cache: Path | None,
    transient: float | None = None,
):
    """Run (or load from ``cache``) the preset of ``case``.

    Returns ``(R_AE, dt, equation_lle, preset_name, sim_seconds)``.
    """
    import dataclasses

    from simulator.run import load_result, simulate
    from simulator.scene import load_scene

    name = preset_for(case)
    scene = load_scene(name)
    if lle:
        scene = dataclasses.replace(scene, outputs=dataclasses.replace(scene.outputs, lle=True))
    if transient is not None:
        scene = dataclasses.replace(scene, run=dataclasses.replace(scene.run, transient=transient))
    dur = scene.run.duration if duration is None else duration
    path = None
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
        tr = "" if transient is None else f"_tr{transient:g}"
        path = cache / f"{name}_T{dur:g}{tr}{'_lle' if lle else ''}.npz"
        if path.exists():
            res = load_result(path)
            return res.R_AE, res.dt, res.lle, name, 0.0
    t0 = time.perf_counter()
    res = simulate(scene, duration=dur, progress=sys.stderr.isatty())
    elapsed = time.perf_counter() - t0
    if path is not None:
        res.save(path)
    return res.R_AE, res.dt, res.lle, name, elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="time units after the transient (default: the preset's)",
    )
    ap.add_argument(
        "--transient",
        type=float,
        default=None,
        help="time units discarded first (default: the preset's)",
    )
    ap.add_argument("--lle-samples", type=int, default=50_000)
    ap.add_argument("--with-lle", action="store_true", help="pass the series LLE to the classifier")
    ap.add_argument(
        "--equation-lle",
        action="store_true",
        help="ask the simulator for the equations' LLE (slower)",
    )
    ap.add_argument("--only", type=int, nargs="*", help="case indices 0-7")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="directory to keep the simulated R_AE (.npz) and reuse it",
    )
    a = ap.parse_args()

    rows = []
    idx = range(len(CASES)) if not a.only else a.only
    for i in idx:
        case = CASES[i]
        r_ae, dt, eq_lle, name, t_sim = simulate_case(
            case, a.duration, a.equation_lle, a.cache, a.transient
        )
        x = np.asarray(r_ae, dtype=np.float64)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            step = max(1, x.size // a.lle_samples)
            lres = largest_lyapunov_exponent(x[::step][: a.lle_samples], dt=dt * step)
        lle_in = lres.lle if a.with_lle and lres.converged else None
        c = classify_signal(x, dt=dt, lle=lle_in)
        halves = [classify_signal(h, dt=dt, lle=lle_in).type for h in np.array_split(x, 2)]
        f = c.features
        rows.append(
            {
                "case": i,
                "preset": name,
                "model": case.model,
                "V": case.V,
                "C_f": case.C_f,
                "m": case.m,
                "I": case.I,
                "paper_type": case.paper_type,
                "verdict": c.type,
                "confidence": c.confidence,
                "reason": c.reason,
                "scores": c.scores,
                "features": c.to_dict()["features"],
                "n_samples": int(x.size),
                "dt": dt,
                "series_lle": lres.lle if lres.converged else None,
                "series_lle_warning": lres.warning,
                "paper_lle": case.paper_lle,
                "equation_lle": eq_lle,
                "sim_seconds": t_sim,
                "halves": halves,
            }
        )
        print(
            f"[{i}] {name}: paper {case.paper_type:>3}  verdict {c.type:>12} "
            f"({c.confidence:.2f})  q={f['quiescent_fraction']:.2f} P={f['periodicity']:.2f} "
            f"Penv={f['envelope_periodicity']:.2f} bpc={f['bursts_per_cycle']:.3g} "
            f"cv={f['cycle_interval_cv']:.2f} tri={f['triangularity']:.2f}  "
            f"LLE series={lres.lle:.3g}{'' if lres.converged else '(nc)'} "
            f"eq={eq_lle if eq_lle is not None else 'n/a'} "
            f"paper={case.paper_lle if case.paper_lle is not None else 'NC'}  "
            f"halves {'/'.join(halves)} [{x.size} samples, {t_sim:.0f} s]",
            flush=True,
        )
        print(f"      {c.reason}", flush=True)

    print()
    print("Confusion table (rows: paper type, columns: verdict)")
    print(f"{'':>6}" + "".join(f"{t:>14}" for t in TYPES))
    for pt in TYPES[:5]:
        counts = [
            sum(1 for r in rows if r["paper_type"] == pt and r["verdict"] == v) for v in TYPES
        ]
        print(f"{pt:>6}" + "".join(f"{n:>14}" for n in counts))
    agree = sum(r["paper_type"] == r["verdict"] for r in rows)
    print(f"\nAgreement with the paper: {agree} of {len(rows)}")
    if a.json:

        def clean(o):
            if isinstance(o, float) and not math.isfinite(o):
                return None
            if isinstance(o, dict):
                return {k: clean(v) for k, v in o.items()}
            return o

        a.json.write_text(json.dumps([clean(r) for r in rows], indent=1))


if __name__ == "__main__":
    main()
