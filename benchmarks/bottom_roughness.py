"""The bottom the paper leaves open: glued grains drawn like the free ones
(chuteflow's default) or all of diameter d (the paper's "grains with the same diameter d",
geometry ``bottom: monodisperse``), on the same flows; the slip quantities u_slip, γ̇_b and
λ_slip = u_slip / γ̇_b they set (Sec. V E, eq. 12).

The quick preset's layer (330 grains, L = 20 d), its run settings (18000 steps, analysed from
18 √(H/g)), at Bo_g = 0 and θ ∈ {22°, 24°, 26°}; one packing per bottom (seed 1). Writes
results/benchmarks/bottom_roughness.csv.

    python -m benchmarks.bottom_roughness --bottom polydisperse monodisperse
"""
from __future__ import annotations

import math
import os

import h5py
import pandas as pd

from chuteflow.analysis import Frames, RunAnalysis
from chuteflow.config import geometry_from_dict, run_from_dict
from chuteflow.engine.packing import make_packing, write_packing
from chuteflow.engine.run import simulate

from .common import parser

ROOT = os.path.join("results", "benchmarks", "bottom_roughness")
QUANTITIES = ("u_slip_star", "gdot_b_star", "lambda_slip_star", "u_max_star", "phi_bulk", "Z")


def one(bottom: str, theta: float) -> dict:
    geom = geometry_from_dict(dict(n_free=330, length_d=20.0, seed=1, bottom=bottom))
    pack = os.path.join(ROOT, f"packing_{bottom}.h5")
    if not os.path.exists(pack):
        write_packing(make_packing(geom), pack)
    out = os.path.join(ROOT, f"run_{bottom}_th{theta:g}.h5")
    if not os.path.exists(out):
        cfg = run_from_dict(dict(theta_deg=theta, n_steps=18000, record_every=100,
                                 checkpoint_every=4500,
                                 regime=dict(window_star=8.0, min_time_star=30.0,
                                             steady_rel_change=0.1)))
        simulate(pack, cfg, out, expect_geometry=geom)
    with h5py.File(out, "r") as f:
        t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))
        regime = str(f.attrs["regime"])
    ra = RunAnalysis(block_factor=2.0, n_boot=200, seed=12345).compute(
        Frames.from_h5(out, t_min=18.0 * t_unit))
    row = dict(bottom=bottom, theta_deg=theta, regime=regime)
    for q in QUANTITIES:
        row[q] = ra.scalars[q]
        row[q + "_err"] = ra.scalars.get(q + "_err", float("nan"))
    return row


def main(argv=None):
    p = parser(__doc__, out="bottom_roughness.csv")
    p.add_argument("--bottom", nargs="+", default=["polydisperse", "monodisperse"])
    p.add_argument("--theta", type=float, nargs="+", default=[22.0, 24.0, 26.0])
    a = p.parse_args(argv)
    os.makedirs(ROOT, exist_ok=True)
    rows = [one(b, th) for b in a.bottom for th in a.theta]
    t = pd.DataFrame(rows)
    old = pd.read_csv(a.out) if os.path.exists(a.out) else None
    if old is not None:
        keep = ~old.set_index(["bottom", "theta_deg"]).index.isin(
            t.set_index(["bottom", "theta_deg"]).index)
        t = pd.concat([old[keep], t], ignore_index=True)
    t.sort_values(["bottom", "theta_deg"]).to_csv(a.out, index=False)
    print(t.to_markdown(index=False, floatfmt=".3g"))


if __name__ == "__main__":
    main()
