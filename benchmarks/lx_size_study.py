"""Does l_x grow with θ at Bo_g = 0 on a longer box or a deeper layer? (README, "Not reproduced")

The paper reports l_x (K(l_x)/K(1d) = 0.1, eq. 16) growing with θ at Bo_g = 0 on its 64 d layer.
On the quick preset's layer (330 grains, L = 20 d, H ≈ 16 d) it does not. This script runs
Bo_g = 0 flows from rest on layers that differ in length or depth, two angles each, and
measures l_x and σ with chuteflow.analysis.RunAnalysis (the quick preset's settings) over a
window near the end of each run:

    layer      grains  L     H      θ (deg)   steps   window (√(H/g))   one core each, this machine
    L40_H16    660     40 d  16 d   20, 26    18 000  from 18           3.8 and 2.3 min
    L40_H32    1320    40 d  32 d   19, 23    27 000  from 22           24 and 16 min
    L20_H64    1320    20 d  64 d   18, 22    27 000  from 20           44 and 36 min

(27 000 steps is 30 √(H/g) on the 64 d layer: those flows are still accelerating.)

    python -m benchmarks.lx_size_study                        # every layer, ~2 h on one core
    python -m benchmarks.lx_size_study --layers L40_H16        # one layer
    python -m benchmarks.lx_size_study --layers L40_H32 &     # split over two cores, then
    python -m benchmarks.lx_size_study --layers L20_H64       # rerun without --layers: cached

Writes results/benchmarks/lx_size_study.csv (one row per run: l_x, σ, u_max, I_mid with their
bootstrap errors) and prints it. Runs are cached under results/benchmarks/lx_size_study/; a
cached run is reused only if its config_hash is the one this script would run.
"""
from __future__ import annotations

import math
import os

import h5py
import numpy as np
import pandas as pd

from chuteflow.analysis import Frames, RunAnalysis
from chuteflow.config import geometry_from_dict, run_from_dict
from chuteflow.engine.packing import make_packing, write_packing
from chuteflow.engine.run import Simulation

from .common import parser

# name -> (geometry, angles in degrees, n_steps, analysed window start in √(H/g))
LAYERS = {
    "L40_H16": (dict(n_free=660, length_d=40.0, seed=5), (20.0, 26.0), 18000, 18.0),
    "L40_H32": (dict(n_free=1320, length_d=40.0, seed=1), (19.0, 23.0), 27000, 22.0),
    "L20_H64": (dict(n_free=1320, length_d=20.0, seed=6), (18.0, 22.0), 27000, 20.0),
}
RUN = dict(dt=2e-4, record_every=100, checkpoint_every=4500,
           contact=dict(mu=0.2, k_r=5e-4, bog=0.0), regime=dict(early_stop=False))
QUANTITIES = ["l_x_star", "sigma_eta_star", "u_max_star", "I_mid", "H_star"]


def one_run(layer, theta, root):
    geo, _, n_steps, window = LAYERS[layer]
    geom = geometry_from_dict(geo)
    pack = os.path.join(root, f"packing_{layer}.h5")
    if not os.path.exists(pack):
        write_packing(make_packing(geom), pack)
    out = os.path.join(root, f"{layer}_theta{theta:g}.h5")
    sim = Simulation(pack, run_from_dict(dict(RUN, theta_deg=theta, n_steps=n_steps)), out,
                     expect_geometry=geom)
    cached = False
    if os.path.exists(out):
        with h5py.File(out, "r") as f:
            cached = f.attrs["config_hash"] == sim.hash
    if not cached:
        if os.path.exists(out):
            os.remove(out)
        sim.run()
    with h5py.File(out, "r") as f:
        t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))
        regime = f.attrs["regime"]
    ra = RunAnalysis(block_factor=2.0, n_boot=200, seed=12345).compute(
        Frames.from_h5(out, t_min=window * t_unit))
    row = dict(layer=layer, n_free=geo["n_free"], L_over_d=geo["length_d"], theta_deg=theta,
               n_steps=n_steps, window_start_star=window,
               regime=regime.decode() if isinstance(regime, bytes) else regime)
    for q in QUANTITIES:
        row[q] = ra.scalars[q]
        row[q + "_err"] = ra.scalars.get(q + "_err", np.nan)
    return row


def main(argv=None):
    ap = parser(__doc__, out="", what="output folder")
    ap.add_argument("--layers", nargs="+", default=list(LAYERS), choices=list(LAYERS))
    args = ap.parse_args(argv)
    root = os.path.join(args.out, "lx_size_study")
    os.makedirs(root, exist_ok=True)
    rows = [one_run(layer, th, root) for layer in args.layers for th in LAYERS[layer][1]]
    table = pd.DataFrame(rows)
    table.to_csv(os.path.join(args.out, "lx_size_study.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.round(3).to_string(index=False))


if __name__ == "__main__":
    main()
