"""Which discrete choice moves Z, Z_c and u_slip of a cohesive flow? (docs/contact-law.md)

The scene of the comparison with LMGC90: the quick preset's layer (330 grains, L = 20 d,
H ≈ 16 d) at θ = 26°, Bo_g = 5, from rest, one packing per seed (independent realisations).
Settings, one knob at a time from chuteflow's default, and LMGC90's law in full:

* ``default``: θ_MJ = 1, adhesion_onset = contact, open_contact_bound = end_of_step;
* ``theta0.5``: θ_MJ = 0.5 (LMGC90's scheme), chuteflow's law;
* ``theta0.5_wet``: θ_MJ = 0.5, adhesion_onset = wet_thickness;
* ``theta0.5_next``: θ_MJ = 0.5, open_contact_bound = next_prediction;
* ``lmgc90``: θ_MJ = 0.5, wet_thickness and next_prediction (IQS_WET_DS_CLB as read);
* ``wet``: θ_MJ = 1, wet_thickness;
* ``tol1e-5``: the default law at Quad < 1e-5.

Each run: 18000 steps, analysed from 18 √(H/g) as the quick preset does. Reported per setting:
the seed mean of Z, Z_c, u_slip, u_max, φ and their paired difference from ``default`` with its
standard error over seeds (scipy.stats.sem). Z_c is also counted with a tensile threshold: a
contact is tensile when fn < −ε F_c (F_c = Bo_g m_ij g) for ε ∈ {0, 1e-6, 1e-3, 1e-2}, to show how
many tensile contacts are numerical zeros.

    python -m benchmarks.adhesion_law                 # 3 seeds x 7 settings
    python -m benchmarks.adhesion_law --seeds 1 --settings default lmgc90

Writes results/benchmarks/adhesion_law.csv (per run) and adhesion_law_summary.csv.
"""
from __future__ import annotations

import math
import os

import h5py
import numpy as np
import pandas as pd
from scipy import stats

from chuteflow.config import run_from_dict
from chuteflow.engine.run import Simulation

from .common import parser
from .flow_states import analysed_scalars, seed_packing

THETA, BOG = 26.0, 5.0
RUN = dict(dt=2e-4, n_steps=18000, record_every=100, checkpoint_every=4500, theta_deg=THETA,
           contact=dict(mu=0.2, k_r=5e-4, bog=BOG),
           regime=dict(window_star=8.0, min_time_star=30.0, steady_rel_change=0.1,
                       early_stop=False))
WINDOW_STAR = 18.0
SETTINGS = {
    "default": ({}, {}),
    "theta0.5": ({"theta_mj": 0.5}, {}),
    "theta0.5_wet": ({"theta_mj": 0.5}, {"adhesion_onset": "wet_thickness"}),
    "theta0.5_next": ({"theta_mj": 0.5, "open_contact_bound": "next_prediction"}, {}),
    "lmgc90": ({"theta_mj": 0.5, "open_contact_bound": "next_prediction"},
               {"adhesion_onset": "wet_thickness"}),
    "wet": ({}, {"adhesion_onset": "wet_thickness"}),
    "tol1e-5": ({"tol": 1e-5, "max_iterations": 20000}, {}),
}
QUANTITIES = ["Z", "Zc", "Z_bonded", "u_slip_star", "u_max_star", "phi_bulk", "I_mid"]
EPS = [0.0, 1e-6, 1e-3, 1e-2]


def tensile_counts(path, t_min):
    """Z_c (per free grain, the analysis's per_grain convention) with fn < −ε F_c."""
    with h5py.File(path, "r") as f:
        t = f["frames/time"][()]
        off = f["contacts/offset"][()]
        fn = f["contacts/fn"][()]
        i = f["contacts/i"][()]
        j = f["contacts/j"][()]
        mass = f["grains/mass"][()]
        nf = int(f.attrs["n_free"])
        g = float(f.attrs["g"])
    fc = BOG * 2.0 / (1.0 / mass[i] + 1.0 / mass[j]) * g
    weight = np.where(j >= nf, 1.0, 2.0)
    frames = np.repeat(np.arange(len(t)), np.diff(off))
    keep = t[frames] >= t_min
    out = {}
    for eps in EPS:
        sel = keep & (fn < -eps * fc)
        out[f"Zc_eps{eps:g}"] = float(np.bincount(frames[sel], weight[sel], len(t))[t >= t_min]
                                      .mean() / nf)
    return out


def one_run(seed, setting, root):
    pack, geom = seed_packing(seed, root)
    out = os.path.join(root, f"seed{seed}_{setting}.h5")
    solver, contact = SETTINGS[setting]
    if not os.path.exists(out):
        cfg = dict(RUN, solver=dict(solver), contact=dict(RUN["contact"], **contact))
        Simulation(pack, run_from_dict(cfg), out, expect_geometry=geom).run()
    with h5py.File(out, "r") as f:
        height, g = float(f.attrs["height"]), float(f.attrs["g"])
    row = dict(seed=seed, setting=setting, **analysed_scalars(out, QUANTITIES, WINDOW_STAR))
    row.update(tensile_counts(out, WINDOW_STAR * math.sqrt(height / g)))
    return row


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    ref = runs[runs.setting == "default"].set_index("seed")
    rows = []
    for setting, s in runs.groupby("setting", sort=False):
        s = s.set_index("seed")
        seeds = s.index.intersection(ref.index)
        for q in QUANTITIES + [f"Zc_eps{e:g}" for e in EPS]:
            diff = (s.loc[seeds, q] - ref.loc[seeds, q]).to_numpy(float)
            base = float(ref.loc[seeds, q].mean())
            rows.append(dict(setting=setting, quantity=q, n_seeds=len(seeds),
                             mean=float(s.loc[seeds, q].mean()), default=base,
                             difference=float(diff.mean()),
                             difference_sem=float(stats.sem(diff)) if len(diff) > 1 else np.nan,
                             relative_difference=float(diff.mean()) / base if base else np.nan))
    return pd.DataFrame(rows)


def main(argv=None):
    ap = parser(__doc__, out="", what="output folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    a = ap.parse_args(argv)
    root = os.path.join(a.out, "adhesion_law")
    os.makedirs(root, exist_ok=True)
    rows = []
    for seed in a.seeds:
        for setting in a.settings:
            rows.append(one_run(seed, setting, root))
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in rows[-1].items()
                   if not k.endswith("_err")}, flush=True)
            pd.DataFrame(rows).to_csv(os.path.join(a.out, "adhesion_law.csv"), index=False)
    summ = summarise(pd.DataFrame(rows))
    summ.to_csv(os.path.join(a.out, "adhesion_law_summary.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_rows", 200):
        print(summ.round(4).to_string(index=False))


if __name__ == "__main__":
    main()
