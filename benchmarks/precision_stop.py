"""The precision stop (run.regime.target_rel_error) on real runs: when it stops a steady run,
and whether the analysis of the stopped run agrees with that of the full-length run.

A run with a precision target is, step for step, the first part of the same run without one
(tests/test_run.py checks this bit for bit), so each full-length run here is simulated once and
the stop is found by applying the engine's own rule (chuteflow.engine.regime.precision_reached)
frame by frame to its record, as the engine does at each record. Both the stopped and the full
run are then analysed from ``--average-from`` √(H/g) on, with the quick preset's bootstrap
settings, and their difference is given in units of the combined error.

Scenes: the quick preset's layer (330 grains, 16 d), from rest, with the quick preset's regime
rule, for ``--n-steps`` steps (default 45000 = 100 √(H/g), 2.5× the quick preset's runs), for
each seed (an independent packing). Writes results/benchmarks/precision_stop.csv.

    python -m benchmarks.precision_stop --seeds 1 2 3
"""
from __future__ import annotations

import math
import os
import time

import h5py
import numpy as np
import pandas as pd

from chuteflow.config import RegimeConfig, run_from_dict
from chuteflow.engine.regime import precision_reached
from chuteflow.engine.run import simulate

from .common import parser
from .flow_states import analysed_scalars, seed_packing

ROOT = os.path.join("results", "benchmarks", "precision_stop")
QUANTITIES = ("u_max_star", "u_slip_star", "gdot_b_star", "phi_bulk", "I_mid", "Z", "Zc",
              "Hc_star_0.01", "sigma_eta_star")
# the quick preset's regime rule (config.yaml)
REGIME = {"window_star": 8.0, "min_time_star": 30.0, "steady_rel_change": 0.1}


def full_run(seed: int, theta: float, bog: float, n_steps: int) -> str:
    packing, geom = seed_packing(seed, ROOT)
    out = os.path.join(ROOT, f"run_seed{seed}_th{theta:g}_bog{bog:g}_n{n_steps}.h5")
    if not os.path.exists(out):
        cfg = run_from_dict(dict(theta_deg=theta, n_steps=n_steps, record_every=100,
                                 checkpoint_every=4500, contact={"bog": bog},
                                 regime=dict(REGIME, early_stop=False)))
        t0 = time.time()
        simulate(packing, cfg, out, expect_geometry=geom)
        print(f"{out}: {time.time() - t0:.0f} s", flush=True)
    return out


def stop_time(path: str, target: float, average_from: float):
    """t* (√(H/g)) of the precision stop on this run's record, or None."""
    with h5py.File(path, "r") as f:
        t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))
        v_unit = math.sqrt(float(f.attrs["g"]) * float(f.attrs["d_mean"]))
        t = f["frames/time"][()] / t_unit
        v = f["frames/vx"][()].mean(axis=1) / v_unit
        n_c = np.diff(f["contacts/offset"][()])
    cfg = RegimeConfig(**REGIME, target_rel_error=target, average_from_star=average_from)
    for k in range(2, t.size + 1):
        if precision_reached(t[:k], v[:k], n_c[:k], cfg) is not None:
            return float(t[k - 1])
    return None


def main(argv=None):
    p = parser(__doc__, out="precision_stop.csv")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--scenes", nargs="+", default=["22,0", "26,7.5"], help="theta,bog")
    p.add_argument("--n-steps", type=int, default=45000)
    p.add_argument("--targets", type=float, nargs="+", default=[0.02, 0.03, 0.05])
    p.add_argument("--average-from", type=float, default=18.0, help="√(H/g)")
    a = p.parse_args(argv)
    os.makedirs(ROOT, exist_ok=True)
    rows = []
    for scene in a.scenes:
        theta, bog = (float(x) for x in scene.split(","))
        for seed in a.seeds:
            path = full_run(seed, theta, bog, a.n_steps)
            with h5py.File(path, "r") as f:
                t_end = float(f["frames/time"][-1]) / math.sqrt(float(f.attrs["height"])
                                                               / float(f.attrs["g"]))
            full = analysed_scalars(path, QUANTITIES, a.average_from)
            for target in a.targets:
                t_stop = stop_time(path, target, a.average_from)
                row = {"theta_deg": theta, "bog": bog, "seed": seed, "target": target,
                       "t_end_star": t_end, "t_stop_star": t_stop,
                       "steps_saved_fraction": (np.nan if t_stop is None
                                                else 1.0 - t_stop / t_end)}
                if t_stop is not None:
                    part = analysed_scalars(path, QUANTITIES, a.average_from, t_stop)
                    for q in QUANTITIES:
                        err = math.hypot(part[q + "_err"], full[q + "_err"])
                        row[q + "_stopped"] = part[q]
                        row[q + "_full"] = full[q]
                        row[q + "_diff_sigma"] = (part[q] - full[q]) / err if err > 0 else 0.0
                rows.append(row)
                print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
                      flush=True)
            pd.DataFrame(rows).to_csv(a.out, index=False)
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
