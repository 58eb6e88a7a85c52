"""Does the rupture-length basis matter? (the paper, Sec. II: ℓ_r = k_r × mean *radius* or mean
*diameter* of the contacting grains.)

Paired runs on the quick preset's layer (330 grains, L = 20 d, H ≈ 16 d), one packing per seed, at
(θ, Bo_g) = (22°, 2.5) and (26°, 7.5): each packing is run once with
``rupture_length_basis: diameter`` (chuteflow's default, ℓ_r = k_r (r_i + r_j)) and once with
``radius`` (half of it), with the quick preset's run and regime settings, and analysed over the
quick steady window (from 18 √(H/g)). For every measured scalar the table gives both values and the
paired difference radius − diameter; the summary gives, per (θ, Bo_g), the mean difference over
seeds with its standard error (scipy.stats.sem) and, for comparison, the seed-to-seed standard
deviation of the diameter runs.

    python -m benchmarks.rupture_length_basis               # 3 seeds x 2 cases x 2 bases
    python -m benchmarks.rupture_length_basis --seeds 1 2   # fewer
    python -m benchmarks.rupture_length_basis --cases 22,2.5 &   # split over two cores, then
    python -m benchmarks.rupture_length_basis --cases 26,7.5     # rerun without --cases: cached

Writes results/benchmarks/rupture_length_basis.csv (one row per run) and
results/benchmarks/rupture_length_basis_summary.csv, and prints the summary. Runs are cached
under results/benchmarks/rupture_length_basis/ (a rerun only analyses).
"""
from __future__ import annotations

import os

import h5py
import numpy as np
import pandas as pd
from scipy import stats

from chuteflow.config import run_from_dict
from chuteflow.engine.run import Simulation

from .common import parser
from .flow_states import analysed_scalars, seed_packing

QUANTITIES = ["u_max_star", "u_slip_star", "gdot_b_star", "phi_bulk", "I_mid", "Z", "Zc",
              "sigma_eta_star", "l_x_star"]
CASES = [(22.0, 2.5), (26.0, 7.5)]
RUN = dict(dt=2e-4, n_steps=18000, record_every=100, checkpoint_every=4500,
           contact=dict(mu=0.2, k_r=5e-4),
           regime=dict(window_star=8.0, min_time_star=30.0, steady_rel_change=0.1))
WINDOW_STAR = 18.0


def one_run(seed, theta, bog, basis, root):
    pack, geom = seed_packing(seed, root)
    out = os.path.join(root, f"seed{seed}_theta{theta:g}_bog{bog:g}_{basis}.h5")
    if not os.path.exists(out):
        cfg = dict(RUN, theta_deg=theta)
        cfg["contact"] = dict(RUN["contact"], bog=bog, rupture_length_basis=basis)
        Simulation(pack, run_from_dict(cfg), out, expect_geometry=geom).run()
    with h5py.File(out, "r") as f:
        regime = f.attrs.get("regime")
    row = dict(seed=seed, theta_deg=theta, Bo_g=bog, basis=basis,
               regime=regime.decode() if isinstance(regime, bytes) else regime)
    row.update(analysed_scalars(out, QUANTITIES, WINDOW_STAR))
    return row


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (theta, bog), s in runs.groupby(["theta_deg", "Bo_g"]):
        dia = s[s.basis == "diameter"].set_index("seed")
        rad = s[s.basis == "radius"].set_index("seed")
        seeds = dia.index.intersection(rad.index)
        for q in QUANTITIES:
            diff = (rad.loc[seeds, q] - dia.loc[seeds, q]).to_numpy(float)
            rows.append(dict(theta_deg=theta, Bo_g=bog, quantity=q, n_seeds=len(seeds),
                             mean_diameter=float(dia.loc[seeds, q].mean()),
                             mean_radius=float(rad.loc[seeds, q].mean()),
                             mean_difference=float(diff.mean()),
                             difference_sem=float(stats.sem(diff)) if len(diff) > 1 else np.nan,
                             seed_std_diameter=float(dia.loc[seeds, q].std(ddof=1))
                             if len(seeds) > 1 else np.nan))
    out = pd.DataFrame(rows)
    out["relative_difference"] = out["mean_difference"] / out["mean_diameter"]
    return out


def main(argv=None):
    ap = parser(__doc__, out="", what="output folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--cases", nargs="+", default=[f"{t:g},{b:g}" for t, b in CASES],
                    help="theta,bog pairs (default: %(default)s)")
    args = ap.parse_args(argv)
    root = os.path.join(args.out, "rupture_length_basis")
    os.makedirs(root, exist_ok=True)
    cases = [tuple(float(v) for v in c.split(",")) for c in args.cases]
    rows = [one_run(seed, th, bog, basis, root) for seed in args.seeds for th, bog in cases
            for basis in ("diameter", "radius")]
    runs = pd.DataFrame(rows)
    runs.to_csv(os.path.join(args.out, "rupture_length_basis.csv"), index=False)
    summ = summarise(runs)
    summ.to_csv(os.path.join(args.out, "rupture_length_basis_summary.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(summ.round(4).to_string(index=False))


if __name__ == "__main__":
    main()
