"""Regenerate the simulator fixtures: short R_AE outputs of the k0 and VE case 1(i) presets.

Run from the repository root:  PYTHONPATH=. python data/samples/make_sim_samples.py

Writes ``sim_k0_case1i.csv`` and ``sim_ve_case1i.csv`` (header ``t,R_AE``; 300 time units
after the preset's 500-unit transient, dt = 0.05: 6000 rows, ~170 kB each) next to this file.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from simulator.run import simulate  # noqa: E402

HERE = Path(__file__).resolve().parent


def main() -> None:
    for preset in ("k0_case1i", "ve_case1i"):
        res = simulate(preset, duration=300.0, progress=sys.stderr.isatty())
        out = res.save(HERE / f"sim_{preset}.csv")
        print(f"{out.name}: {res.R_AE.size} samples, {os.path.getsize(out) / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
