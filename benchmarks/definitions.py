"""The definitions the paper leaves open, measured both ways on a preset's
own runs: how much each choice moves the numbers it enters.

* **The Rumpf k** (eq. 19): the mean over runs of μ_s φ Z/π (chuteflow's table), and the same
  prediction fitted like the other τ_c routes, τ_c* = k Bo_g through the origin over the runs
  (a Bo_g²-weighted mean); each with the measured φ_bulk and μ0 and with the paper's φ = 0.82 and
  μ_s = μ0 = 0.25.
* **φ in eqs. (10)–(11), (17):** every k route with each run's φ_bulk (chuteflow's default) and
  with the paper's φ = 0.82 for all flows (the fits' ``phi`` setting).
* **H_c:** a layer difference ΔV/V placed at the boundary of its two layers (chuteflow's) or at
  the centre of the lower one, and H the flow height of the φ profile (chuteflow's) or the
  packing's height; both move H_c by a fixed amount where there is a plug, so they are applied to
  the tables' H_c and the fits redone.
* **Z:** a grain–bottom contact counted once (a free grain's contact, chuteflow's default) or
  twice (as a contact between two grains), or not at all; the adhesive contacts of Z_c as those
  pulling (fn < 0, default) or those bonded (a bond may carry a compressive force). Measured by
  chuteflow.analysis.Coordination on each run's analysed window; the effect on the Rumpf k.

Reads results/<preset>/tables/runs.csv and results/<preset>/runs/<id>/run.h5; writes
results/benchmarks/definitions_<preset>.csv and prints it as a Markdown table.

    python -m benchmarks.definitions --preset quick
"""
from __future__ import annotations

import math
import os

import h5py
import numpy as np
import pandas as pd
import yaml

from chuteflow import fits, model
from chuteflow.analysis import Coordination, Frames

from .common import parser

PAPER_PHI, PAPER_MU_S = 0.82, 0.25


def _rumpf_rows(coh, Z, mu0, label):
    """The Rumpf k both ways (mean over runs; through the origin) with measured and paper φ,
    μ_s, for one Z series (shape (n,)) of the cohesive runs."""
    rows = []
    bog = coh["Bo_g"].to_numpy(float)
    for phi_name, phi, mu_name, mu_s in (("phi_bulk", coh["phi_bulk"].to_numpy(float), "mu0", mu0),
                                         ("0.82", PAPER_PHI, "0.25", PAPER_MU_S)):
        k_run = model.rumpf_richefeu(mu_s, phi, Z)
        mean = fits.rumpf_k(Z, phi, mu_s)
        origin = fits.fit_through_origin(bog, k_run * bog)
        for how, est in (("mean over runs", mean), ("tau_c* = k Bo_g through the origin", origin)):
            rows.append(dict(quantity=f"k_rumpf_{label}", definition=f"{how}; phi = {phi_name}, "
                             f"mu_s = {mu_name}", value=est.value, err=est.err, n=est.n,
                             paper=fits.PAPER_REFERENCE_VALUES[f"k_rumpf_{label}"]))
    return rows


def main(argv=None):
    p = parser(__doc__)
    p.add_argument("--preset", default="quick")
    p.add_argument("--results", default="results")
    p.add_argument("--out", default=None)
    a = p.parse_args(argv)
    root = os.path.join(a.results, a.preset)
    cfg = yaml.safe_load(open("config.yaml"))["presets"][a.preset]
    cutoffs = cfg["analysis"].get("cutoffs", [0.01, 0.007, 0.005])
    t0_star = float(cfg["steady_window_start_star"])
    runs = pd.read_csv(os.path.join(root, "tables", "runs.csv"))
    runs = runs[runs["study"] == "campaign"]
    rows = []

    # φ in eqs. (10)-(11), (17): each run's φ_bulk, or the paper's 0.82
    for phi_name, phi in (("phi_bulk (per run)", None), ("0.82 (the paper's)", PAPER_PHI)):
        res = fits.global_fits(runs, cutoffs=cutoffs, phi=phi)
        for key in ["k_umax"] + [f"k_Hc_{c:g}" for c in cutoffs]:
            e = res.estimates[key]
            rows.append(dict(quantity=key, definition=f"phi = {phi_name}", value=e.value,
                             err=e.err, n=e.n, paper=fits.PAPER_REFERENCE_VALUES[key]))
    mu0 = fits.global_fits(runs, cutoffs=cutoffs).estimates["mu0"].value

    # H_c: a layer difference ΔV/V placed at the boundary (l+1)d of layers l and l+1 (default)
    # or at the centre of layer l, (l+½)d, which moves Y_c down by d/2 where there is a plug;
    # and H_c = H − Y_c with H the flow height of the φ profile (default) or the packing's
    alt = {"placed at the centre of layer l (H_c + d/2)":
           lambda r, c: np.where(r[f"Hc_star_{c:g}"] > 0, r[f"Hc_star_{c:g}"] + 0.5, 0.0),
           "H = the packing's height (H_c + H_packing − H)":
           lambda r, c: np.where(r[f"Hc_star_{c:g}"] > 0,
                                 r[f"Hc_star_{c:g}"] + r["H_packing_star"] - r["H_star"], 0.0)}
    for name, shift in alt.items():
        moved = runs.copy()
        for c in cutoffs:
            moved[f"Hc_star_{c:g}"] = shift(runs, c)
        res = fits.global_fits(moved, cutoffs=cutoffs)
        for c in cutoffs:
            e = res.estimates[f"k_Hc_{c:g}"]
            rows.append(dict(quantity=f"k_Hc_{c:g}", definition=f"ΔV/V {name}" if "placed" in name
                             else name, value=e.value, err=e.err, n=e.n,
                             paper=fits.PAPER_REFERENCE_VALUES[f"k_Hc_{c:g}"]))

    # Z conventions, from the run files over the analysed window
    used = fits.used_runs(runs)
    coh = used[used["Bo_g"] > 0].reset_index(drop=True)
    conv = {}
    for glued in ("per_grain", "full", "exclude"):
        for adhesive in ("tensile", "bonded"):
            Zs, Zcs = [], []
            for rid in coh["run_id"]:
                path = os.path.join(root, "runs", rid, "run.h5")
                with h5py.File(path, "r") as f:
                    t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))
                c = Coordination(glued=glued, adhesive=adhesive).compute(
                    Frames.from_h5(path, t_min=t0_star * t_unit))
                Zs.append(c.Z)
                Zcs.append(c.Zc)
            conv[glued, adhesive] = (np.array(Zs), np.array(Zcs))
    for (glued, adhesive), (Z, Zc) in conv.items():
        rows.append(dict(quantity="Z (mean over the cohesive runs)",
                         definition=f"bottom contacts: {glued}", value=float(Z.mean()),
                         err=float(Z.std(ddof=1) / math.sqrt(Z.size)), n=Z.size, paper=np.nan))
        rows.append(dict(quantity="Z_c (mean over the cohesive runs)",
                         definition=f"bottom contacts: {glued}; adhesive = {adhesive}",
                         value=float(Zc.mean()), err=float(Zc.std(ddof=1) / math.sqrt(Zc.size)),
                         n=Zc.size, paper=np.nan))
    # the Rumpf k both ways, with the default Z convention and with bottom contacts counted twice
    for glued in ("per_grain", "full"):
        Z, Zc = conv[glued, "tensile"]
        for r in _rumpf_rows(coh, Z, mu0, "Z") + _rumpf_rows(coh, Zc, mu0, "Zc"):
            r["definition"] += f"; bottom contacts: {glued}"
            rows.append(r)
    table = pd.DataFrame(rows).drop_duplicates(["quantity", "definition"])
    out = a.out or os.path.join("results", "benchmarks", f"definitions_{a.preset}.csv")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    table.to_csv(out, index=False)
    print(table.to_markdown(index=False, floatfmt=".4g"))


if __name__ == "__main__":
    main()
