"""Does the surface-grain rule decide how σ depends on Bo_g? (the paper does not define its rule)

chuteflow's rule (chuteflow.analysis.surface) takes the grains "visible from above". This script
measures σ again on a preset's steady campaign runs with the other common rule: the top of each
column of width w (w = 1 d and 2 d), h = max(y_i + r_i) over the attached grains of the column
(grains in flight excluded as in chuteflow's rule), η = h − mean over the columns, σ = std of η
pooled over the analysed window of each run (from runs.csv). It reads the workflow's run files;
it simulates nothing.

    python -m benchmarks.surface_rule_sensitivity                 # results/quick
    python -m benchmarks.surface_rule_sensitivity --preset depth

Writes results/benchmarks/surface_rule_sensitivity_<preset>.csv (one row per run; σ in d) and
prints it.
"""
from __future__ import annotations

import math
import os

import h5py
import numpy as np
import pandas as pd

from chuteflow.analysis import Frames
from chuteflow.analysis.surface import attached_grains

from .common import parser

WIDTHS_D = (1.0, 2.0)


def column_top_sigma(frames: Frames, width_d: float, detach_gap_d: float = 0.25) -> float:
    """σ/d of the column-top surface: columns of width ``width_d`` d, h = max(y + r) of the
    attached free grains in each column and frame, η = h − its mean over the frame's columns."""
    d, L = frames.d_mean, frames.L
    attached = attached_grains(frames, detach_gap_d * d)
    nb = max(1, int(round(L / (width_d * d))))
    etas = []
    for f in range(frames.n_frames):
        x = np.mod(frames.x[f], L)
        top = np.where(attached[f], frames.y[f] + frames.radius, -np.inf)
        col = np.full(nb, -np.inf)
        np.maximum.at(col, np.minimum((x / L * nb).astype(np.int64), nb - 1), top)
        col = col[np.isfinite(col)] / d
        if col.size:
            etas.append(col - col.mean())
    return float(np.concatenate(etas).std()) if etas else float("nan")


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--results", default="results")
    args = ap.parse_args(argv)
    root = os.path.join(args.results, args.preset)
    runs = pd.read_csv(os.path.join(root, "tables", "runs.csv"))
    runs = runs[(runs["study"] == "campaign") & (runs["regime"] == "steady")
                & runs["analysed"].astype(bool)]
    rows = []
    for r in runs.itertuples():
        path = os.path.join(root, "runs", r.run_id, "run.h5")
        with h5py.File(path, "r") as f:
            t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))  # √(H/g), s
        t1 = r.window_end_star
        frames = Frames.from_h5(path, t_min=r.window_start_star * t_unit,
                                t_max=None if not np.isfinite(t1) else t1 * t_unit)
        row = dict(run_id=r.run_id, geometry=r.geometry, theta_deg=r.theta_deg, Bo_g=r.Bo_g,
                   sigma_visible_from_above=r.sigma_eta_star)
        for w in WIDTHS_D:
            row[f"sigma_column_top_{w:g}d"] = column_top_sigma(frames, w)
        rows.append(row)
    out = pd.DataFrame(rows).sort_values(["geometry", "theta_deg", "Bo_g"])
    os.makedirs(os.path.join(args.results, "benchmarks"), exist_ok=True)
    dest = os.path.join(args.results, "benchmarks", f"surface_rule_sensitivity_{args.preset}.csv")
    out.to_csv(dest, index=False)
    print(out.round(3).to_string(index=False))
    print(f"-> {dest}")


if __name__ == "__main__":
    main()
