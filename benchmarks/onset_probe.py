"""Does a pile flow from rest at (θ, Bo_g)? A cheap probe of the phase diagram (Fig. 3a).

The packing (benchmarks/flow_states.py: deposited as the workflow does; by default the deep
preset's, 1320 grains on L = 20 d, H ≈ 64 d) is tilted to θ with adhesion Bo_g and integrated
from rest with the default solver, in chunks of 0.5 √(H/g), tracking V = the mean x velocity of
the free grains in √(gd). The probe stops as soon as the answer is clear:

* ``flows``    V ≥ 0.5 √(gd) at t ≥ 5 √(H/g) (a pile at rest creeps at ~1e-3);
* ``no_flow``  t ≥ 20 √(H/g) and V < 0.01 √(gd) (the workflow's no-flow threshold) over the
               last 10 √(H/g);
* ``undetermined`` otherwise, at t = ``--max-star``.

It does not say whether a flow is steady or accelerating (that takes a full run); it says which
side of the onset the point is on, at the cost of a few minutes per flowing point and about one
per pile that stays at rest.

    python -m benchmarks.onset_probe --points 0,16 15,20 30,24 50,26
    python -m benchmarks.onset_probe --n-free 1114 --seed 2 --e 0.5 --points 30,24.5  # appendix

Writes results/benchmarks/onset_probe.csv (one row per point) and prints it.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pandas as pd

from chuteflow.config import ContactLawConfig, SolverConfig

from .common import parser
from .flow_states import make_engine, packing_for

FLOWS_V_STAR = 0.5
FLOWS_AFTER_STAR = 5.0
NO_FLOW_V_STAR = 0.01
NO_FLOW_AFTER_STAR = 20.0
NO_FLOW_WINDOW_STAR = 10.0


def probe(packing, theta_deg: float, bog: float, max_star: float, e: float = 0.0) -> dict:
    """The onset verdict of (θ in degrees, Bo_g) on ``packing`` (module docstring), with the
    restitution coefficients e_n = e_t = ``e`` (as in the paper's appendix)."""
    geom = packing.geometry
    eng = make_engine(packing, theta_deg, bog, SolverConfig(),
                      contact=ContactLawConfig(bog=bog, e_n=e, e_t=e))
    t_unit = math.sqrt(packing.height / geom.g)
    v_unit = math.sqrt(geom.g * geom.d_mean)
    chunk = max(1, int(round(0.5 * t_unit / eng.dt)))
    nf = eng.scene.n_free
    times, speeds, sweeps = [], [], []
    verdict = "undetermined"
    t0 = time.perf_counter()
    step = 0
    while step * eng.dt < max_star * t_unit:
        d = eng.step(chunk)
        step += chunk
        sweeps.append(float(d[:, 0].mean()))
        t = step * eng.dt / t_unit
        v = float(np.mean(eng.scene.vx[:nf])) / v_unit
        times.append(t)
        speeds.append(v)
        if t >= FLOWS_AFTER_STAR and v >= FLOWS_V_STAR:
            verdict = "flows"
            break
        recent = np.asarray(speeds)[np.asarray(times) > t - NO_FLOW_WINDOW_STAR]
        if t >= NO_FLOW_AFTER_STAR and np.all(np.abs(recent) < NO_FLOW_V_STAR):
            verdict = "no_flow"
            break
    return {"theta_deg": theta_deg, "Bo_g": bog, "e": e, "seed": geom.seed,
            "verdict": verdict, "t_star": times[-1],
            "V_star": speeds[-1], "V_star_at_5": float(np.interp(5.0, times, speeds)),
            "mean_sweeps": float(np.mean(sweeps)), "wall_s": time.perf_counter() - t0,
            "H_over_d": packing.height / geom.d_mean,
            "L_over_d": packing.box_length / geom.d_mean}


def main(argv=None):
    p = parser(__doc__, out="onset_probe.csv")
    p.add_argument("--points", nargs="+", required=True, help="Bo_g,theta(deg) pairs")
    p.add_argument("--n-free", type=int, default=1320)
    p.add_argument("--length-d", type=float, default=20.0)
    p.add_argument("--seed", type=int, default=1, help="packing seed (deep_steady's appendix: 2)")
    p.add_argument("--e", type=float, default=0.0, help="restitution e_n = e_t")
    p.add_argument("--max-star", type=float, default=40.0)
    a = p.parse_args(argv)
    points = []
    for spec in a.points:
        bog, theta = (float(v) for v in spec.split(","))
        if bog < 0 or not 0 < theta < 90:
            p.error(f"--points {spec}: Bo_g must be >= 0 and theta in (0, 90) degrees")
        points.append((bog, theta))
    if not 0.0 <= a.e <= 1.0:
        p.error(f"--e {a.e}: the restitution coefficient must be in [0, 1]")
    packing = packing_for(a.n_free, a.length_d, a.seed)
    rows = []
    for bog, theta in points:
        rows.append(probe(packing, theta, bog, a.max_star, a.e))
        print(pd.DataFrame(rows[-1:]).to_string(index=False, header=len(rows) == 1),
              flush=True)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    df = pd.DataFrame(rows)
    if os.path.exists(a.out):  # keep the points probed before, the new verdicts replace theirs
        old = pd.read_csv(a.out)
        if "e" not in old:  # a file from before the restitution option: every point at e = 0
            old["e"] = 0.0
        key = ["theta_deg", "Bo_g", "e"]
        old = old[~old.set_index(key).index.isin(df.set_index(key).index)]
        df = pd.concat([old, df], ignore_index=True)
    df.sort_values(["Bo_g", "theta_deg", "e"]).to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
