"""Snakemake adapter: the k of τ_c = k F_c/d read backwards from the measured onset, beside the k
of the campaign's fitted routes (fits/global_fits.csv) and the paper's, with the onset θ_start
(degrees) each k predicts at every Bo_g of the search and the measured one.

k_onset: τ_c* = k Bo_g through the origin (chuteflow.fits.fit_through_origin) over the
realisations' (Bo_g > 0, converged) τ_c* = (4/π)(tan θ_start − μ_s) cos θ_start (φH/d)
(chuteflow.boundaries.k_from_onset). It is chuteflow's own: the paper reads no k from the onset.
"""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow import boundaries as B  # noqa: E402
from chuteflow.fits import fit_through_origin  # noqa: E402

sm = snakemake  # noqa: F821
table = pd.read_csv(sm.input.table)
st = pd.read_csv(sm.input.searches)
fits = pd.read_csv(sm.input.fits)
bogs = table["Bo_g"].to_numpy(float)
mu_s = table.set_index("Bo_g")["mu_s"]
phiH = table.set_index("Bo_g")["phiH_d"]


def predicted(k):
    return {f"theta_start_bog{b:g}": (B.onset_angle(k, b, mu_s[b], phiH[b])
                                      if np.isfinite(k) and np.isfinite(mu_s[b]) and k >= 0
                                      else np.nan) for b in bogs}


rows = [dict(quantity="theta_start measured", description="the bisection's onset (mean over "
             "realisations)", paper_reported=np.nan, measured=np.nan, uncertainty=np.nan, n=np.nan,
             source="chuteflow, phase_boundaries",
             **{f"theta_start_bog{b:g}": t for b, t in zip(bogs, table["theta_start"])})]
coh = st[(st["boundary"] == "theta_start") & (st["Bo_g"] > 0)
         & np.isfinite(st["tau_c_star_onset"])]
try:
    kf = fit_through_origin(coh["Bo_g"], coh["tau_c_star_onset"])
    kv, ke, kn, note = kf.value, kf.err, kf.n, ""
except (ValueError, RuntimeError) as exc:
    kv, ke, kn, note = np.nan, np.nan, 0, f"not fitted: {exc}"
rows.append(dict(quantity="k_onset", description="tau_c/(F_c/d) read backwards from the "
                 "measured onset (chuteflow's own; the paper has none)", paper_reported=np.nan,
                 measured=kv, uncertainty=ke, n=kn, source="chuteflow's own: the onset",
                 note=note, **predicted(kv)))
for r in fits[fits["quantity"].str.startswith("k_")].itertuples():
    rows.append(dict(quantity=r.quantity, description=f"fitted route {r.quantity[2:]}",
                     paper_reported=r.paper_reported, measured=r.value, uncertainty=r.err, n=r.n,
                     source=f"chuteflow fit of preset {sm.params.preset}", note=r.note,
                     **predicted(float(r.value))))
    rows.append(dict(quantity=f"{r.quantity} (paper)", description=f"the paper's k, route "
                     f"{r.quantity[2:]}", paper_reported=r.paper_reported, measured=np.nan,
                     uncertainty=np.nan, n=np.nan, source="paper (reference)", note="",
                     **predicted(float(r.paper_reported))))
out = pd.DataFrame(rows)
out.to_csv(sm.output.csv, index=False)
cols = [c for c in out.columns if c.startswith("theta_start_bog")]


def f(v, p=3):
    return "–" if not np.isfinite(v) else f"{v:.{p}f}"


lines = [f"# The onset and the k of tau_c = k F_c/d, preset {sm.params.preset}", "",
         (sm.params.selection + " ") if sm.params.selection else "",
         "theta_start in degrees; a route's row: the onset the continuum model predicts with "
         "its k (mu_s and phi H/d as in boundaries.md).", "",
         "| quantity | source | paper | chuteflow | ± | " + " | ".join(
             f"theta_start, Bo_g = {c[len('theta_start_bog'):]}" for c in cols) + " |",
         "|---|---|---:|---:|---:|" + "---:|" * len(cols)]
for r in out.to_dict("records"):
    lines.append(f"| {r['quantity']} | {r['source']} | {f(r['paper_reported'])} | "
                 f"{f(r['measured'], 4)} | {f(r['uncertainty'], 4)} | "
                 + " | ".join(f(r[c], 2) for c in cols) + " |")
with open(sm.output.md, "w") as fh:
    fh.write("\n".join(lines) + "\n")
print("\n".join(lines))
