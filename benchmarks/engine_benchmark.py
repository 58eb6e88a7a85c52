"""Engine speed: ms per step, ns per contact-iteration, sweeps per step and the residual reached.

For N ≈ 330, 1320 and 5280 free grains (box L = 80 d √(N/5280), so that H/L stays the paper's)
at (θ = 20°, Bo_g = 0) and (θ = 24°, Bo_g = 30): deposit the packing (cached under
results/benchmarks/packings/), tilt, let the flow develop for ``--warmup-star`` √(H/g), then time
``--steps`` steps. Writes results/benchmarks/engine.csv (one row per case) and prints it.

    python benchmarks/engine_benchmark.py                  # all cases
    python benchmarks/engine_benchmark.py --sizes 330 --steps 200

ns per contact-iteration = wall time / Σ_steps (sweeps × contacts in the solver's list).
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np
import pandas as pd

from chuteflow import __version__
from chuteflow.config import ContactLawConfig, GeometryConfig, SolverConfig
from chuteflow.engine import ContactDynamics
from chuteflow.engine.packing import make_packing, read_packing, write_packing
from chuteflow.engine.solver import DIAGNOSTICS

CASES = [(20.0, 0.0), (24.0, 30.0)]
COL = {name: k for k, name in enumerate(DIAGNOSTICS)}


def packing_for(n_free: int, cache_dir: str):
    geom = GeometryConfig(n_free=n_free, length_d=round(80.0 * math.sqrt(n_free / 5280), 1))
    path = os.path.join(cache_dir, f"packing_n{n_free}_{geom.hash()[:10]}.h5")
    if not os.path.exists(path):
        t0 = time.time()
        write_packing(make_packing(geom, progress=True), path)
        print(f"deposited {n_free} grains in {time.time() - t0:.0f} s")
    return read_packing(path, expect=geom)


def bench(packing, theta_deg, bog, warmup_star, steps, solver):
    geom = packing.geometry
    th = math.radians(theta_deg)
    scene = packing.scene()
    eng = ContactDynamics(scene, (geom.g * math.sin(th), -geom.g * math.cos(th)), 2e-4,
                          ContactLawConfig(bog=bog), solver, d_ref=geom.d_mean, g_abs=geom.g)
    t_unit = math.sqrt(packing.height / geom.g)
    n_warm = int(round(warmup_star * t_unit / 2e-4))
    eng.step(1)  # compile outside the timing
    chunk = 1000
    done = 1
    while done < n_warm:
        eng.step(min(chunk, n_warm - done))
        done += min(chunk, n_warm - done)
    t0 = time.perf_counter()
    diag = eng.step(steps)
    wall = time.perf_counter() - t0
    it = diag[:, COL["iterations"]]
    ncs = diag[:, COL["n_solver_contacts"]]
    return {
        "n_free": packing.n_free, "theta_deg": theta_deg, "bog": bog,
        "L_over_d": packing.box_length / geom.d_mean, "H_over_d": packing.height / geom.d_mean,
        "warmup_star": warmup_star, "steps_timed": steps,
        "mean_velocity_star": float(np.mean(scene.vx[:scene.n_free])
                                    / math.sqrt(geom.g * geom.d_mean)),
        "ms_per_step": 1e3 * wall / steps,
        "ns_per_contact_iteration": 1e9 * wall / float(np.sum(it * ncs)),
        "mean_sweeps": float(it.mean()), "max_sweeps": int(it.max()),
        "steps_at_max_iterations": int(np.sum(it >= solver.max_iterations)),
        "mean_active_contacts": float(diag[:, COL["n_contacts"]].mean()),
        "mean_solver_contacts": float(ncs.mean()),
        "median_quad": float(np.median(diag[:, COL["quad"]])),
        "max_quad": float(diag[:, COL["quad"]].max()),
        "max_violation_over_d": float(diag[:, COL["max_violation"]].max() / geom.d_mean),
        "largest_overlap_over_d": float(diag[:, COL["largest_overlap"]].max() / geom.d_mean),
        "tol": solver.tol,
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[330, 1320, 5280])
    p.add_argument("--steps", type=int, default=500, help="timed steps per case")
    p.add_argument("--warmup-star", type=float, default=10.0,
                   help="flow development before timing, in √(H/g)")
    p.add_argument("--tol", type=float, default=SolverConfig().tol)
    p.add_argument("--out", default=os.path.join("results", "benchmarks", "engine.csv"))
    args = p.parse_args(argv)
    os.makedirs(os.path.join(os.path.dirname(args.out), "packings"), exist_ok=True)
    solver = SolverConfig(tol=args.tol)
    rows = []
    for n in args.sizes:
        packing = packing_for(n, os.path.join(os.path.dirname(args.out), "packings"))
        for theta, bog in CASES:
            row = bench(packing, theta, bog, args.warmup_star, args.steps, solver)
            row.update(machine=f"{platform.processor() or platform.machine()}, "
                               f"{os.cpu_count()} cores", chuteflow=__version__)
            rows.append(row)
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
                  flush=True)
            pd.DataFrame(rows).to_csv(args.out, index=False)
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
