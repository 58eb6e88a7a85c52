"""Markdown tables of the benchmark results, for the README (so that no number is copied by hand).

    python -m benchmarks.tables engine          # results/benchmarks/engine.csv
    python -m benchmarks.tables step_accuracy   # results/benchmarks/step_accuracy_*.csv
    python -m benchmarks.tables runtime_vs_error
    python -m benchmarks.tables adhesion_law
    python -m benchmarks.tables stress
"""
from __future__ import annotations

import glob
import os

import pandas as pd

from .common import parser

B = os.path.join("results", "benchmarks")


def engine() -> str:
    e = pd.read_csv(os.path.join(B, "engine.csv"))
    e["case"] = (e.n_free.astype(str) + " (L " + e.L_over_d.round(0).astype(int).astype(str)
                 + " d, H " + e.H_over_d.round(0).astype(int).astype(str) + " d)")
    e["θ, Bo_g"] = e.theta_deg.map("{:g}°".format) + ", " + e.bog.map("{:g}".format)
    e["capped"] = (100 * e.fraction_capped).round(0).astype(int).astype(str) + " %"
    for col in ("strips", "threads"):  # rows written before the strips existed
        e[col] = e[col].fillna(1).astype(int) if col in e else 1
    if "coarse_slab_d" in e:  # rows of a removed solver option (the slab correction) left out
        e = e[e["coarse_slab_d"].fillna(0.0) == 0.0]
    e = e.sort_values(["n_free", "H_over_d", "theta_deg", "bog", "method", "strips", "threads"])
    e["method"] = (e["method"]
                   + [f", {s} strips × {t} thread{'s' if t > 1 else ''}"
                      if s > 1 or t > 1 else "" for s, t in zip(e.strips, e.threads)])
    cols = {"case": "N free", "θ, Bo_g": "θ, Bo_g", "method": "solver",
            "mean_velocity_star": "V/√(gd)", "ms_per_step": "ms/step",
            "wall_s_per_simulated_s": "s per simulated s", "mean_sweeps": "sweeps/step",
            "ns_per_contact_sweep": "ns per contact-sweep", "capped": "steps at the cap",
            "median_quad": "median Quad", "max_violation_over_d": "largest violation / d"}
    t = e[list(cols)].rename(columns=cols)
    return t.to_markdown(index=False, floatfmt=".3g")


def step_accuracy() -> str:
    out = []
    for path in sorted(glob.glob(os.path.join(B, "step_accuracy_*.csv"))):
        s = pd.read_csv(path)
        s["scene"] = (s.n_free.astype(str) + " grains, " + s.theta_deg.map("{:g}°".format)
                      + ", Bo_g " + s.bog.map("{:g}".format))
        out.append(s[["scene", "setting", "states", "rms_velocity_error_star",
                      "median_max_velocity_error_star", "mean_sweeps", "capped_steps"]])
    return pd.concat(out).to_markdown(index=False, floatfmt=".3g")


def runtime_vs_error() -> str:
    e = pd.read_csv(os.path.join("results", "bench", "runtime_vs_error.csv"))
    z = e.pivot_table(index=["scene", "setting"], columns="quantity", values="error_in_sigma")
    c = e.groupby(["scene", "setting"])[["wall_s_per_simulated_s", "mean_sweeps",
                                         "n_seeds"]].first()
    return c.join(z).reset_index().to_markdown(index=False, floatfmt=".2g")


def adhesion_law() -> str:
    s = pd.read_csv(os.path.join(B, "adhesion_law_summary.csv"))
    s = s[s.quantity.isin(["Z", "Zc", "Zc_eps0.001", "u_slip_star", "u_max_star", "phi_bulk"])]
    s["Δ (± sem)"] = (s.difference.map("{:+.3f}".format) + " ± "
                      + s.difference_sem.map("{:.3f}".format)
                      + " (" + (100 * s.relative_difference).map("{:+.1f}".format) + " %)")
    t = s.pivot_table(index="setting", columns="quantity", values="Δ (± sem)", aggfunc="first",
                      sort=False)
    return t.reset_index().to_markdown(index=False)


def stress() -> str:
    s = pd.read_csv(os.path.join(B, "stress.csv"))
    return s[["scene", "finite", "largest_overlap_over_d", "largest_violation_over_d",
              "mean_sweeps", "max_sweeps", "fraction_capped", "max_displacement_over_d",
              "max_displacement_second_half_over_d",
              "ms_per_step"]].to_markdown(index=False, floatfmt=".3g")


TABLES = {"engine": engine, "step_accuracy": step_accuracy, "runtime_vs_error": runtime_vs_error,
          "adhesion_law": adhesion_law, "stress": stress}


def main(argv=None):
    p = parser(__doc__)
    p.add_argument("table", choices=list(TABLES))
    print(TABLES[p.parse_args(argv).table]())


if __name__ == "__main__":
    main()
