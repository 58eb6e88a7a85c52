"""Numerical stability under stress: scenes at and beyond the paper's range, each checked for NaN,
overlaps, constraint violation and non-convergence.

Every scene starts from a deposited packing (benchmarks/flow_states.py, cached) and runs
``--steps`` steps with the default solver (or ``--method``). Scenes:

* ``bog50``, ``bog100``: θ = 26°, Bo_g = 50 and 100 (a whole plug: nothing flows);
* ``theta32``: θ = 32°, Bo_g = 0 (accelerating);
* ``dt_x2``, ``dt_x5``: Δt = 4e-4 s and 1e-3 s at (22°, 0);
* ``e0.8``: e_n = e_t = 0.8 at (22°, 0);
* ``size_ratio3``: d_max/d_min = 3 (its own packing) at (22°, 0);
* ``ejected``: at (22°, 5), one grain thrown up from 20 d above the surface at 10 √(gd);
* ``fast_boundary``: at (22°, 0), ten grains crossing x = L at 50 √(gd);
* ``rest``: θ = 10° (below the angle of repose), 10⁴ steps: no drift, no creep (the largest
  displacement over the second half of the run, after the tilted pile has settled).

For each scene: finite state, largest overlap and largest violation (in d), mean and max
sweeps, fraction of steps at the sweep cap, and the largest grain displacement (in d).
Writes results/benchmarks/stress.csv and prints it.

    python -m benchmarks.stress                 # every scene, 330 grains
    python -m benchmarks.stress --scenes rest --n-free 1320 --length-d 20
"""
from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np
import pandas as pd

from chuteflow.config import ContactLawConfig, SolverConfig
from chuteflow.engine import ContactDynamics
from chuteflow.engine.solver import DIAGNOSTICS

from .common import parser
from .flow_states import packing_for

COL = {name: k for k, name in enumerate(DIAGNOSTICS)}
# name: (θ, Bo_g, e, Δt, steps factor, geometry overrides, perturbation)
SCENES = {
    "bog50": (26.0, 50.0, 0.0, 2e-4, 1, {}, None),
    "bog100": (26.0, 100.0, 0.0, 2e-4, 1, {}, None),
    "theta32": (32.0, 0.0, 0.0, 2e-4, 1, {}, None),
    "dt_x2": (22.0, 0.0, 0.0, 4e-4, 1, {}, None),
    "dt_x5": (22.0, 0.0, 0.0, 1e-3, 1, {}, None),
    "e0.8": (22.0, 0.0, 0.8, 2e-4, 1, {}, None),
    "size_ratio3": (22.0, 0.0, 0.0, 2e-4, 1, {"size_ratio": 3.0}, None),
    "ejected": (22.0, 5.0, 0.0, 2e-4, 1, {}, "ejected"),
    "fast_boundary": (22.0, 0.0, 0.0, 2e-4, 1, {}, "fast_boundary"),
    "rest": (10.0, 0.0, 0.0, 2e-4, 5, {}, None),
}


def perturb(scene, kind, d, g):
    """Put the scene under the named stress (in place)."""
    nf = scene.n_free
    v_unit = math.sqrt(g * d)
    if kind == "ejected":
        top = int(np.argmax(scene.y[:nf]))
        scene.y[top] = scene.y[:nf].max() + 20 * d
        scene.vy[top] = 10 * v_unit
    elif kind == "fast_boundary":
        near = np.argsort(np.abs(scene.x[:nf] - scene.box_length))[:10]
        scene.vx[near] = 50 * v_unit


def run_scene(name, n_free, length_d, steps, method, seed=1):
    theta, bog, e, dt, factor, geo, kind = SCENES[name]
    packing = packing_for(n_free, length_d, seed, geometry=geo)
    geom = packing.geometry
    d, g = geom.d_mean, geom.g
    th = math.radians(theta)
    scene = packing.scene()
    if kind is not None:
        perturb(scene, kind, d, g)
    solver = dataclasses.replace(SolverConfig(), method=method)
    eng = ContactDynamics(scene, (g * math.sin(th), -g * math.cos(th)), dt,
                          ContactLawConfig(bog=bog, e_n=e, e_t=e), solver, d_ref=d, g_abs=g)
    x0, y0 = scene.x.copy(), scene.y.copy()
    n = steps * factor
    nf = scene.n_free

    def displacement(xa, ya):
        dx = (scene.x[:nf] - xa[:nf] + 0.5 * scene.box_length) % scene.box_length \
            - 0.5 * scene.box_length
        return np.hypot(dx, scene.y[:nf] - ya[:nf])

    t0 = time.perf_counter()
    diag = [eng.step(n // 2)]
    xh, yh = scene.x.copy(), scene.y.copy()
    diag.append(eng.step(n - n // 2))
    wall = time.perf_counter() - t0
    diag = np.concatenate(diag)
    disp = displacement(x0, y0)
    disp_half = displacement(xh, yh)
    it = diag[:, COL["iterations"]]
    finite = all(np.all(np.isfinite(getattr(scene, k))) for k in ("x", "y", "vx", "vy", "omega"))
    return dict(scene=name, n_free=nf, theta_deg=theta, bog=bog, e=e, dt=dt, steps=n,
                method=method, finite=finite,
                largest_overlap_over_d=float(np.nanmax(diag[:, COL["largest_overlap"]])) / d,
                largest_violation_over_d=float(np.nanmax(diag[:, COL["max_violation"]])) / d,
                mean_sweeps=float(it.mean()), max_sweeps=int(it.max()),
                fraction_capped=float(np.mean(it >= solver.max_iterations)),
                max_displacement_over_d=float(disp.max() / d),
                max_displacement_second_half_over_d=float(disp_half.max() / d),
                final_mean_velocity_star=float(np.mean(scene.vx[:nf]) / math.sqrt(g * d)),
                ms_per_step=1e3 * wall / n)


def main(argv=None):
    p = parser(__doc__, out="stress.csv")
    p.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    p.add_argument("--n-free", type=int, default=330)
    p.add_argument("--length-d", type=float, default=20.0)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--method", default=SolverConfig().method)
    a = p.parse_args(argv)
    rows = []
    for name in a.scenes:
        rows.append(run_scene(name, a.n_free, a.length_d, a.steps, a.method))
        print(rows[-1], flush=True)
        os.makedirs(os.path.dirname(a.out), exist_ok=True)
        pd.DataFrame(rows).to_csv(a.out, index=False)
    with pd.option_context("display.width", 220, "display.max_columns", 30):
        print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
