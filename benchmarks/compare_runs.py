"""The measured scalars of runs side by side, with their differences in units of their errors.

Reads each run's ``run_scalars.csv`` (the workflow's rule analyse; a run folder or the file), takes
the first as the reference, and for every quantity prints value ± error for each run and
(value − reference) / sqrt(err² + err_ref²). Use it to ask whether one definition, box, bottom or
solver setting moves a quantity beyond its noise, e.g. the paper's 80 d box against deep_steady's
20 d box at one (θ, Bo_g):

    python -m benchmarks.compare_runs results/deep_steady/runs/theta26.0_bog30_e0.00 \\
        results/paper/runs/theta26.0_bog30_e0.00 --out results/benchmarks/box_26_30.csv

Units are the tables' (d, √(g d), √(g/d), dimensionless). The errors are the analysis' block
bootstrap errors of each run's time average; runs from one packing are not independent
realisations, and the bootstrap error of a short window is smaller than the scatter between
realisations (docs/results.md, "Run time against the error"), so |Δ| / σ overstates the
significance; a difference inside ~2 σ is called noise here.
"""
from __future__ import annotations

import math
import os

import pandas as pd

from .common import parser

QUANTITIES = ("H_star", "phi_bulk", "u_max_star", "u_slip_star", "gdot_b_star",
              "lambda_slip_star", "Hc_star_0.01", "Hc_star_0.007", "Hc_star_0.005",
              "Hc_over_H_0.01", "I_mid", "sigma_eta_star", "l_x_star", "Z", "Zc")
CONTEXT = ("run_id", "theta_deg", "Bo_g", "regime", "n_steps_done", "window_start_star",
           "window_end_star", "n_frames")


def read_scalars(path: str) -> pd.Series:
    """The one row of a run's run_scalars.csv (``path``: the file or the run's folder)."""
    f = os.path.join(path, "run_scalars.csv") if os.path.isdir(path) else path
    if not os.path.isfile(f):
        raise FileNotFoundError(f"{path}: no run_scalars.csv (is the run analysed?)")
    table = pd.read_csv(f)
    if len(table) != 1:
        raise ValueError(f"{f}: {len(table)} rows, expected one run")
    return table.iloc[0]


def compare(rows: list[pd.Series], labels: list[str], quantities=QUANTITIES) -> pd.DataFrame:
    """One row per quantity: each run's value and error, and each later run's difference from
    the first in units of the combined error (NaN where an error is missing)."""
    ref = rows[0]
    out = []
    for q in quantities:
        if q not in ref.index:
            continue
        rec = {"quantity": q}
        for label, r in zip(labels, rows):
            rec[label] = float(r.get(q, math.nan))
            rec[f"{label}_err"] = float(r.get(f"{q}_err", math.nan))
        for label, r in zip(labels[1:], rows[1:]):
            v, e = float(r.get(q, math.nan)), float(r.get(f"{q}_err", math.nan))
            e0 = float(ref.get(f"{q}_err", math.nan))
            err = math.hypot(e, e0)  # 0 for a quantity without noise (Z_c at Bo_g = 0)
            rec[f"{label}_minus_{labels[0]}_sigma"] = ((v - float(ref[q])) / err if err > 0
                                                       else math.nan)
            rec[f"{label}_over_{labels[0]}"] = v / float(ref[q]) if float(ref[q]) else math.nan
        out.append(rec)
    return pd.DataFrame(out)


def main(argv=None):
    p = parser(__doc__)
    p.add_argument("runs", nargs="+", help="run folders (or run_scalars.csv files); the first is "
                   "the reference")
    p.add_argument("--labels", nargs="+", help="names of the runs in the table (default: the "
                   "preset folder of each run)")
    p.add_argument("--quantities", nargs="+", default=list(QUANTITIES))
    p.add_argument("--out", help="also write the table here (CSV)")
    a = p.parse_args(argv)
    if len(a.runs) < 2:
        p.error("give at least two runs")
    labels = a.labels or [os.path.normpath(r).split(os.sep)[-3] if os.path.isdir(r)
                          else os.path.normpath(r).split(os.sep)[-4] for r in a.runs]
    if len(labels) != len(a.runs) or len(set(labels)) != len(labels):
        p.error("--labels: one distinct name per run")
    rows = [read_scalars(r) for r in a.runs]
    for label, r in zip(labels, rows):
        print(label + ": " + ", ".join(f"{k} {r.get(k)}" for k in CONTEXT))
    table = compare(rows, labels, a.quantities)
    with pd.option_context("display.width", 220, "display.max_columns", 40,
                           "display.float_format", "{:.4g}".format):
        print(table.to_string(index=False))
    if a.out:
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        table.to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
