"""The pore pressure row by row after a P_inj step on a wet layer at rest:
how the step enters the layer, not only what reaches its top.

    build/venv/bin/python bench/fluid_rows_after_step.py [--seed 1] [--k-c 3e-8] [--spacing 2] [--ramp 0]
        [--coupling central|compact] [--grid wall_rows|cells]

A 600-grain layer (l/h = 1) is prepared at tau = 0 and left at rest for up
to ten diffusion times (at most 2000 t0 each) while the top pressure's drift
is printed; then P_inj rises by 0.05 sigma_n (over ``--ramp`` t0) and the
row means of the pressure rise are printed as fractions of the step, row 0
the bottom (Dirichlet) row, with the layer's swelling [d̄] and kinetic
energy [E·d̄³]. At a very low permeability (--k-c 1e-12: nothing diffuses
within the watch) every change is the skeleton's doing (docs/fluid.md, "An
odd-even mode of the coupling").
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client_py"))

from gouge import Server  # noqa: E402

WATCH = [20, 80, 100, 200, 400, 400, 800, 1600, 3200]  # sample intervals after the step [t0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--k-c", type=float, default=3e-8)
    ap.add_argument("--spacing", type=float, default=2.0)
    ap.add_argument("--ramp", type=float, default=0.0)
    ap.add_argument("--coupling", default="central", choices=["central", "compact"])
    ap.add_argument("--grid", default="wall_rows", choices=["wall_rows", "cells"])
    ap.add_argument("--cache", default=str(ROOT / "build" / "cache"))
    args = ap.parse_args()
    scene = {"name": "rows-after-step", "grains": {"interior": 600, "aspect": 1.0, "seed": args.seed},
             "fluid": {"k_c": args.k_c, "spacing": args.spacing, "coupling": args.coupling, "grid": args.grid}, "load": {"tau_over_sigma_n": 0.0}}
    with Server(scene=scene, cache=args.cache) as s, s.client(timeout=600) as c:
        q = c.query()
        sigma_n, t_diff = float(q.sigma_n), float(q.diffusion_time)
        step = 0.05 * sigma_n
        print(f"t_diff = {t_diff:.4g} t0, layer {q.thickness:.4f} d̄ thick, tau = {q.tau:g} E")
        for k in range(10):
            c.run(duration=min(t_diff, 2000.0), timeout=None)
            q = c.query()
            print(f"at rest, {k + 1:2d} x {min(t_diff, 2000.0):.4g} t0: P_top - P_inj = "
                  f"{(q.top_pressure - q.p_inj) / step:+.2e} of the step, kinetic energy {q.kinetic_energy:.2g}")
        before = np.array(c.pressure_grid()["pressure"])
        h0 = float(q.thickness)
        c.set_load(p_inj=float(q.p_inj) + step, ramp=args.ramp or None)
        t = 0.0
        for dt in WATCH:
            c.run(duration=dt, timeout=None)
            t += dt
            rows = ((np.array(c.pressure_grid()["pressure"]) - before) / step).mean(axis=1)
            q = c.query()
            print(f"t = {t:5.0f} t0: rows " + " ".join(f"{r:+.2f}" for r in rows) +
                  f" | swelling {q.thickness - h0:+.5f} d̄, kinetic energy {q.kinetic_energy:.2g}")


if __name__ == "__main__":
    main()
