"""Snakemake adapter: the global fits (chuteflow.fits) over the campaign runs, the comparison
table with fits.PAPER_REFERENCE_VALUES (labelled as the paper's), and the trends table (the sign
of each trend of fits.PAPER_TRENDS, measured over the steady campaign runs).

Each fit is attempted on its own: one that lacks runs (e.g. no steady Bo_g = 0 run for μ(I)) is
reported with NaN and the reason instead of stopping the others.
"""
import math
import sys
from pathlib import Path

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow import fits  # noqa: E402

sm = snakemake  # noqa: F821
cfg = dict(sm.params.fits)
cutoffs = [float(c) for c in sm.params.cutoffs]
phi_const, mu_s, gdot_max = cfg.get("phi"), cfg.get("mu_s"), float(cfg.get("gdot_max", 1.6))

allruns = pd.read_csv(sm.input.runs)
runs = allruns[allruns["study"] == "campaign"].rename(columns={"Bo_g": "bog", "phi_bulk": "phi"})
used = runs[(runs["regime"] == "steady") & runs["analysed"].astype(bool)]
print(f"{len(runs)} campaign runs, {len(used)} steady and analysed")

results, notes = {}, {}


def attempt(key, fn):
    try:
        results[key] = fn()
        notes[key] = ""
    except (ValueError, RuntimeError, TypeError, KeyError, ZeroDivisionError) as exc:
        results[key] = fits.Estimate(float("nan"), float("nan"), 0, "not fitted")
        notes[key] = f"not fitted: {exc}"
    print(f"{key}: {results[key]} {notes[key]}")


# ---- μ(I) from the Bo_g = 0 runs
cal = {}
try:
    c = fits.calibrate_mu_of_I(used)
    cal = {"mu0": c.mu0, "dmu_over_I0": c.dmu_over_I0}
    note = ""
except (ValueError, RuntimeError, TypeError) as exc:
    nan = fits.Estimate(float("nan"), float("nan"), 0, "not fitted")
    cal = {"mu0": nan, "dmu_over_I0": nan}
    note = f"not fitted: {exc}"
for k, v in cal.items():
    results[k], notes[k] = v, note
mu0, dmu = cal["mu0"].value, cal["dmu_over_I0"].value

# ---- τ_c per run, and k in τ_c = k F_c/d through the origin
coh = used[used["bog"] > 0]
bog = coh["bog"].to_numpy(float)
per_run = pd.DataFrame({"run_id": coh["run_id"], "theta_deg": coh["theta_deg"], "Bo_g": coh["bog"]})
if math.isfinite(mu0) and len(coh):
    per_run["tau_c_star_umax"] = fits.tau_c_star_per_run(coh, mu0, dmu, "u_max", phi_const)
    for c in cutoffs:
        per_run[f"tau_c_star_Hc_{c:g}"] = fits.tau_c_star_per_run(coh, mu0, dmu, c, phi_const)
else:
    per_run["tau_c_star_umax"] = np.nan
    for c in cutoffs:
        per_run[f"tau_c_star_Hc_{c:g}"] = np.nan
ms = mu0 if mu_s is None else float(mu_s)
ph = coh["phi"].to_numpy(float) if phi_const is None else float(phi_const)
per_run["k_rumpf_Z"] = fits.model.rumpf_richefeu(ms, ph, coh["Z"].to_numpy(float)) if len(coh) else []
per_run["k_rumpf_Zc"] = fits.model.rumpf_richefeu(ms, ph, coh["Zc"].to_numpy(float)) if len(coh) else []
per_run.to_csv(sm.output.tau_c, index=False)

attempt("k_umax", lambda: fits.fit_through_origin(bog, per_run["tau_c_star_umax"].to_numpy(float)))
for c in cutoffs:
    attempt(f"k_Hc_{c:g}",
            lambda c=c: fits.fit_through_origin(bog, per_run[f"tau_c_star_Hc_{c:g}"].to_numpy(float)))
attempt("k_rumpf_Z", lambda: fits.rumpf_k(coh["Z"].to_numpy(float), ph, ms))
attempt("k_rumpf_Zc", lambda: fits.rumpf_k(coh["Zc"].to_numpy(float), ph, ms))
attempt("lambda_slip", lambda: fits.fit_slip_length(used["gdot_b_star"], used["u_slip_star"], gdot_max))

rows = [dict(quantity=k, value=v.value, err=v.err, n=v.n, method=v.method, note=notes[k],
             paper_reported=fits.PAPER_REFERENCE_VALUES.get(k, float("nan")))
        for k, v in results.items()]
pd.DataFrame(rows).to_csv(sm.output.fits, index=False)

# ---- local Coulomb fits at equal Bo_g (Sec. VI)
profiles = {Path(p).parent.name: p for p in sm.input.profiles}
targets = [float(t) for t in cfg.get("I_targets", [0.05, 0.1, 0.15])]
local_rows, point_rows = [], []
for b, grp in used.groupby("bog"):
    prof = []
    for rid in grp["run_id"]:
        pr = pd.read_csv(profiles[rid])
        if len(pr) and {"I", "P_over_star", "tau_over_star"} <= set(pr.columns):
            prof.append((pr["I"].to_numpy(float), pr["P_over_star"].to_numpy(float),
                         pr["tau_over_star"].to_numpy(float)))
            for t in targets:
                P, tau = fits._crossings(*prof[-1], t)
                point_rows += [dict(Bo_g=b, run_id=rid, I=t, P_star=p_, tau_star=q_)
                               for p_, q_ in zip(P, tau)]
    for fit in fits.local_coulomb(prof, targets):
        local_rows.append(dict(Bo_g=b, I=fit.I, mu=fit.mu.value, mu_err=fit.mu.err,
                               tau_c_star=fit.tau_c.value, tau_c_star_err=fit.tau_c.err, n=fit.n,
                               note=fit.reason))
pd.DataFrame(local_rows, columns=["Bo_g", "I", "mu", "mu_err", "tau_c_star", "tau_c_star_err", "n",
                                  "note"]).to_csv(sm.output.local, index=False)
pd.DataFrame(point_rows, columns=["Bo_g", "run_id", "I", "P_star", "tau_star"]).to_csv(
    sm.output.local_points, index=False)

# ---- comparison with the paper (reference values labelled as such)
LABELS = {
    "mu0": "mu0 of mu(I) = mu0 + (dmu/I0) I (Fig. 9b)",
    "dmu_over_I0": "dmu/I0 of mu(I) (Fig. 9b)",
    "k_umax": "tau_c/(F_c/d) from u_max matching (Sec. V B)",
    "k_rumpf_Z": "Rumpf-Richefeu with Z, eq. (19)",
    "k_rumpf_Zc": "Rumpf-Richefeu with Z_c, eq. (19)",
    "lambda_slip": "slip length lambda_slip/d (Sec. V E)",
}
for c in cutoffs:
    LABELS[f"k_Hc_{c:g}"] = f"tau_c/(F_c/d) from H_c matching, cutoff {c:g} (eq. 18)"
comp = fits.comparison_table(results, fits.PAPER_REFERENCE_VALUES)
comp.insert(1, "description", comp["quantity"].map(LABELS))
comp = comp.rename(columns={"paper": "paper_reported"})
comp["note"] = comp["quantity"].map(notes)
comp.to_csv(sm.output.comparison_csv, index=False)


def fmt(v):
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return "–" if not np.isfinite(v) else f"{v:.4g}"
    return str(v)


def write_markdown(path, title, intro, df):
    """df as a Markdown table under a title and an introductory paragraph; also printed."""
    lines = [f"# {title} (preset `{sm.params.preset}`)", "", intro, "",
             "| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(fmt(v) for v in r.values) + " |" for _, r in df.iterrows()]
    Path(path).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


write_markdown(sm.output.comparison_md, "Comparison with the paper",
               "`paper_reported`: the values Ma et al. (2026) report "
               "(chuteflow.fits.PAPER_REFERENCE_VALUES), reference only. `measured` ± "
               "`uncertainty` (1σ): this workflow's fits of its own runs. `agree`: |measured − "
               "paper| ≤ 2σ.", comp)

# ---- the trends the paper reports: measured signs (fits.trend_table)
trends = fits.trend_table(used)
trends.to_csv(sm.output.trends_csv, index=False)
write_markdown(sm.output.trends_md, "Trends",
               "Each trend the paper reports (Secs. IV-V), measured over the steady, analysed "
               "campaign runs of one layer (column `geometry`: the one with most such runs; the "
               "paper's trends are at one depth). `slope`: the partial slope of an ordinary "
               "least-squares fit of the quantity on Bo_g and θ (degrees), or on θ alone over the "
               "Bo_g = 0 runs, ± its 1σ standard error (`slope_err`), over `n` runs. "
               "`paper_sign`: the sign the paper reports (reference only). `verdict`: agrees = "
               "the paper's sign and |slope| > 2σ.", trends)
