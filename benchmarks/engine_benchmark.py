"""Engine speed: ms per step, ns per contact-sweep, sweeps per step and the residual reached,
for each contact solver (``nncg``, ``nesterov`` and ``nlgs``, the reference) from one common flowing
state.

Cases: N ≈ 330, 1320 and 5280 free grains on boxes L = 80 d √(N/5280) (H/L as in the paper) and
1320 grains on L = 20 d (the paper's depth, H ≈ 64 d), at (θ = 20°, Bo_g = 0) and, where given,
(θ = 24°, Bo_g = 30). Each case deposits its packing and lets the flow develop for
``--develop-star`` √(H/g) (benchmarks/flow_states.py, cached; the state is integrated with
``--develop-method``), then every solver times ``--steps`` steps from that same state.
Writes results/benchmarks/engine.csv (one row per case, solver and strips × threads) and prints it;
each row holds the state digest of the free grains after its timed steps
(chuteflow.provenance.state_digest), so that a timing before and after a change to the engine
also tells whether the steps stayed the same bit for bit.

    python -m benchmarks.engine_benchmark                          # every case
    python -m benchmarks.engine_benchmark --cases 330,20,20,0,10,200
    python -m benchmarks.engine_benchmark --methods nncg --parallel 1:1 2:1 2:2 --repeats 3

``--parallel strips:threads ...``: the sweep split into strips (solver.strips) and swept by that
many threads. The virtual machine's speed drifts by up to 1.5× within minutes, so the settings
are timed in turn, ``--repeats`` times, and each row keeps its fastest repeat.

ns per contact-sweep = wall time / Σ_steps (sweeps × contacts in the solver's list): the whole
step's cost spread over the sweeps (so it includes the work outside the sweeps).
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pandas as pd

from chuteflow import __version__
from chuteflow.config import SOLVER_METHODS, SolverConfig
from chuteflow.engine.solver import DIAGNOSTICS
from chuteflow.provenance import state_digest

from .common import machine_label, parser
from .flow_states import flowing_state, make_engine, packing_for
from .timing import timed_steps

# (n_free, L/d, θ (deg), Bo_g, develop for (√(H/g)), steps timed)
CASES = [(330, 20.0, 20.0, 0.0, 10.0, 500), (330, 20.0, 24.0, 30.0, 10.0, 500),
         (1320, 40.0, 20.0, 0.0, 5.0, 200), (1320, 20.0, 20.0, 0.0, 5.0, 200),
         (5280, 80.0, 20.0, 0.0, 1.0, 50), (5280, 80.0, 24.0, 30.0, 1.0, 50)]
COL = {name: k for k, name in enumerate(DIAGNOSTICS)}


def bench(n_free, length_d, theta_deg, bog, develop_star, steps, solver, develop_method):
    packing = packing_for(n_free, length_d)
    state = flowing_state(n_free, length_d, theta_deg, bog, develop_star, method=develop_method)
    geom = packing.geometry
    eng = make_engine(packing, theta_deg, bog, solver)
    diag, wall = timed_steps(eng, state, steps)
    scene = eng.scene
    it = diag[:, COL["iterations"]]
    ncs = diag[:, COL["n_solver_contacts"]]
    return {
        "n_free": n_free, "theta_deg": theta_deg, "bog": bog, "method": solver.method,
        "strips": solver.strips, "threads": solver.threads,
        "L_over_d": packing.box_length / geom.d_mean, "H_over_d": packing.height / geom.d_mean,
        "developed_star": develop_star, "developed_with": develop_method, "steps_timed": steps,
        "mean_velocity_star": float(np.mean(scene.vx[:scene.n_free])
                                    / math.sqrt(geom.g * geom.d_mean)),
        "ms_per_step": 1e3 * wall / steps,
        "wall_s_per_simulated_s": wall / (steps * eng.dt),
        "ns_per_contact_sweep": 1e9 * wall / max(float(np.sum(it * ncs)), 1.0),
        "mean_sweeps": float(it.mean()), "max_sweeps": int(it.max()),
        "fraction_capped": float(np.mean(it >= solver.max_iterations)),
        "mean_active_contacts": float(diag[:, COL["n_contacts"]].mean()),
        "mean_solver_contacts": float(ncs.mean()),
        "median_quad": float(np.median(diag[:, COL["quad"]])),
        "max_quad": float(diag[:, COL["quad"]].max()),
        "max_violation_over_d": float(diag[:, COL["max_violation"]].max() / geom.d_mean),
        "largest_overlap_over_d": float(diag[:, COL["largest_overlap"]].max() / geom.d_mean),
        "tol": solver.tol,
        "state_digest": state_digest(*(getattr(scene, k)[:scene.n_free] for k in
                                       ("x", "y", "angle", "vx", "vy", "omega"))),
    }


def main(argv=None):
    p = parser(__doc__, out="engine.csv")
    p.add_argument("--cases", nargs="+", default=None,
                   help="n_free,L/d,theta,bog[,develop_star,steps] (default: all of CASES)")
    p.add_argument("--methods", nargs="+", default=list(SOLVER_METHODS))
    p.add_argument("--tol", type=float, default=SolverConfig().tol)
    p.add_argument("--develop-method", default="nlgs",
                   help="solver that develops the common flowing state")
    p.add_argument("--parallel", nargs="+", default=["1:1"], metavar="STRIPS:THREADS")
    p.add_argument("--repeats", type=int, default=1)
    args = p.parse_args(argv)
    settings = [(m, *map(int, st.split(":"))) for m in args.methods for st in args.parallel]
    cases = CASES
    if args.cases:
        cases = []
        for c in args.cases:
            v = [float(x) for x in c.split(",")]
            cases.append((int(v[0]), v[1], v[2], v[3], v[4] if len(v) > 4 else 5.0,
                          int(v[5]) if len(v) > 5 else 200))
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    old = pd.read_csv(args.out) if os.path.exists(args.out) else None
    if old is not None:
        for col in ("strips", "threads"):  # rows written before the strips existed
            old[col] = old[col].fillna(1).astype(int) if col in old else 1
    rows = []
    for case in cases:
        best = {}
        for _ in range(args.repeats):
            for setting in settings:
                method, strips, threads = setting
                row = bench(*case, SolverConfig(tol=args.tol, method=method, strips=strips,
                                                threads=threads), args.develop_method)
                if setting not in best or row["ms_per_step"] < best[setting]["ms_per_step"]:
                    best[setting] = row
        for row in best.values():
            row.update(repeats=args.repeats,
                       machine=machine_label(),
                       chuteflow=__version__,
                       date=time.strftime("%Y-%m-%d"))
            rows.append(row)
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
                  flush=True)
            new = pd.DataFrame(rows)
            if old is not None:  # keep the rows of other cases
                key = ["n_free", "L_over_d", "theta_deg", "bog", "method", "strips", "threads",
                       "tol"]
                keep = old.merge(new[key].drop_duplicates(), on=key, how="left",
                                 indicator=True)["_merge"] == "left_only"
                new = pd.concat([old[keep.to_numpy()], new], ignore_index=True)
            new.to_csv(args.out, index=False)
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
