"""Snakemake adapter: the tables of the phase boundaries from the searches' final states.

boundaries.csv, one row per Bo_g (angles in degrees): theta_start and theta_acc as the mean over
realisations (packing seeds) of the converged brackets' midpoints, their spread (std, ddof = 1;
min, max), the bisection's resolution (half_width), how many realisations converged, the runs
behind them (seed:theta, see boundary_runs.csv); mu_s and φH/d of the continuum model's onset,
theta_start predicted by it with the paper's k of every τ_c route (theta_start_model_<route>),
and the k read backwards from the measured onset (k_onset, mean and std over realisations).
boundary_searches.csv: one row per search (with k_onset_lo, k_onset_hi: the k of the bracket's
ends, the bisection's resolution on k); boundary_runs.csv: one row per run.
"""
import json
import math
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow import boundaries as B  # noqa: E402
from chuteflow.fits import fit_through_origin  # noqa: E402

sm = snakemake  # noqa: F821
pb = sm.params.pb
searches = []
for path in sm.input.searches:
    with open(path) as fh:
        searches.append(json.load(fh))

# one row per run (a run that both searches made appears once; a boundary with its own run keys
# makes its own runs, which may share an angle with the other's)
runs = {}
for s in searches:
    for r in s["runs"]:
        key = (s["bog"], s["seed"], r["theta_deg"], r["run"])
        row = runs.setdefault(key, dict(Bo_g=s["bog"], seed=s["seed"], theta_deg=r["theta_deg"],
                                        regime=r["regime"], searches=[],
                                        t_end_star=r["t_end_star"], V_end_star=r["V_end_star"],
                                        stop_reason=r["stop_reason"],
                                        regime_reason=r["regime_reason"], run=r["run"]))
        row["searches"].append(s["boundary"])
run_table = pd.DataFrame(list(runs.values())).sort_values(["Bo_g", "seed", "theta_deg"])
run_table["searches"] = run_table["searches"].map(lambda v: " ".join(sorted(set(v))))

# one row per search, with the onset's mu_s, phiH/d and k per realisation
rows = []
for s in searches:
    first = s["runs"][0] if s["runs"] else {}
    rows.append(dict(Bo_g=s["bog"], seed=s["seed"], boundary=s["boundary"], status=s["status"],
                     lo=s["lo"], hi=s["hi"], estimate=s["estimate"], n_runs=s["n_runs"],
                     note=s["note"], phiH_d=first.get("phiH_d", np.nan),
                     H_over_d=first.get("H_over_d", np.nan)))
st = pd.DataFrame(rows).sort_values(["boundary", "Bo_g", "seed"])
for c in ("lo", "hi", "estimate"):
    st[c] = pd.to_numeric(st[c], errors="coerce")
start = st[st["boundary"] == "theta_start"]
if pb["mu_s"] == "onset":
    # tan theta_start at Bo_g = 0 on the same packing seed (the static friction of that pile)
    s0 = start[start["Bo_g"] == 0.0].set_index("seed")["estimate"]
    st["mu_s"] = st["seed"].map(lambda seed: math.tan(math.radians(s0[seed]))
                                if seed in s0 and np.isfinite(s0[seed]) else np.nan)
    mu_note = "mu_s = tan theta_start(Bo_g = 0) of the same packing seed"
else:
    st["mu_s"] = float(pb["mu_s"])
    mu_note = f"mu_s = {float(pb['mu_s']):g} (config)"
is_start = (st["boundary"] == "theta_start") & (st["Bo_g"] > 0)
st["k_onset"] = np.where(is_start, B.k_from_onset(st["estimate"], st["Bo_g"], st["mu_s"],
                                                  st["phiH_d"]), np.nan)
st["tau_c_star_onset"] = st["k_onset"] * st["Bo_g"]
# the k of the bracket's ends (the bisection's resolution on k; mu_s from the midpoint at Bo_g 0)
for end in ("lo", "hi"):
    st[f"k_onset_{end}"] = np.where(is_start, B.k_from_onset(st[end], st["Bo_g"], st["mu_s"],
                                                             st["phiH_d"]), np.nan)

summary = B.summarise(st.rename(columns={"Bo_g": "bog"}).to_dict("records"))
out = []
for bog in sorted(st["Bo_g"].unique()):
    row = dict(Bo_g=bog)
    for k in B.BOUNDARIES:
        sel = summary[(summary["Bo_g"] == bog) & (summary["boundary"] == k)]
        if not len(sel):  # a boundary the section does not search (phase_boundaries.boundaries)
            row.update({k: np.nan, f"{k}_std": np.nan, f"{k}_min": np.nan, f"{k}_max": np.nan,
                        f"{k}_half_width": np.nan, f"{k}_n": "0/0",
                        f"{k}_status": "not searched", f"{k}_bound": ""})
            continue
        s = sel.iloc[0]
        row.update({k: s["mean"], f"{k}_std": s["std"], f"{k}_min": s["min"],
                    f"{k}_max": s["max"], f"{k}_half_width": s["half_width"],
                    f"{k}_n": f"{s['n_converged']}/{s['n_real']}", f"{k}_status": s["statuses"],
                    f"{k}_bound": B.one_sided_bound(s["statuses"], s["lo_max"], s["hi_min"])})
    row["steady_width"] = row["theta_acc"] - row["theta_start"]
    here = st[st["Bo_g"] == bog]
    row["mu_s"] = float(here["mu_s"].mean())
    row["phiH_d"] = float(here["phiH_d"].mean())
    row["H_over_d"] = float(here["H_over_d"].mean())
    ks = here.loc[here["boundary"] == "theta_start", "k_onset"].dropna()
    row["k_onset"] = float(ks.mean()) if len(ks) else np.nan
    row["k_onset_std"] = float(ks.std(ddof=1)) if len(ks) > 1 else np.nan
    for name, k in sm.params.paper_k.items():
        row[f"theta_start_model_{name[2:]}"] = (
            B.onset_angle(k, bog, row["mu_s"], row["phiH_d"])
            if np.isfinite(row["mu_s"]) and row["mu_s"] > 0 else np.nan)
    rr = run_table[run_table["Bo_g"] == bog]
    row["n_runs"] = len(rr)
    row["runs"] = " ".join(f"s{r.seed}:{r.theta_deg:g}" for r in rr.itertuples())
    out.append(row)
table = pd.DataFrame(out)

coh = st[is_start & np.isfinite(st["tau_c_star_onset"])]
try:
    kfit = fit_through_origin(coh["Bo_g"], coh["tau_c_star_onset"])
    k_line = (f"k from the onset, tau_c* = k Bo_g through the origin over {kfit.n} "
              f"realisations: **{kfit.value:.4g} ± {kfit.err:.2g}** (chuteflow's own; the paper "
              f"has no k from the onset)")
except (ValueError, RuntimeError) as exc:
    k_line = f"k from the onset: not fitted ({exc})"

table.to_csv(sm.output.table, index=False)
st.to_csv(sm.output.searches, index=False)
run_table.to_csv(sm.output.runs, index=False)

def fmt(v, s=None, bound=""):
    if not np.isfinite(v):
        return bound or "–"
    return f"{v:.3f}" + (f" ± {s:.3f}" if s is not None and np.isfinite(s) else "")


def searched_range(k):
    by = pb["by"][k]
    own = by["stages"]["runs"]
    return (f"{k} in [{by['theta_range'][0]:g}, {by['theta_range'][1]:g}] deg to "
            f"{by['tolerance']:g} deg" + (f" (its own runs, {own}/)" if own != "runs" else ""))


lines = [f"# Phase boundaries, preset {sm.params.preset}", "",
         f"Geometry `{pb['geometry']}` (H ≈ {np.nanmean(st['H_over_d']):.1f} d), "
         + "; ".join(searched_range(k) for k in pb["boundaries"]) + "; "
         f"packing seeds {', '.join(map(str, pb['seeds']))}, "
         f"e = {pb['e']:g}. Angles in degrees: mean ± std over the realisations that converged "
         f"(n = converged/realisations; > or < a bound where every realisation's search ended "
         f"one-sided at the range's end); every run behind them is in boundary_runs.csv.", "",
         "| Bo_g | theta_start | n | theta_acc | n | steady width | k_onset | "
         + " | ".join(f"model theta_start, paper k_{n[2:]} = {k:g}"
                      for n, k in sm.params.paper_k.items()) + " |",
         "|---:|---:|---:|---:|---:|---:|---:|" + "---:|" * len(sm.params.paper_k)]
for d in table.to_dict("records"):
    lines.append(f"| {d['Bo_g']:g} | "
                 f"{fmt(d['theta_start'], d['theta_start_std'], d['theta_start_bound'])} | "
                 f"{d['theta_start_n']} | "
                 f"{fmt(d['theta_acc'], d['theta_acc_std'], d['theta_acc_bound'])} | "
                 f"{d['theta_acc_n']} | {fmt(d['steady_width'])} | "
                 f"{fmt(d['k_onset'], d['k_onset_std'])} | "
                 + " | ".join(fmt(d[f"theta_start_model_{n[2:]}"]) for n in sm.params.paper_k)
                 + " |")
lines += ["", f"The continuum model's onset: (tan theta - mu_s) cos theta (phi H/d) = (pi/4) k Bo_g "
          f"(tau_c = k F_c/d at the bottom of the layer at rest; {mu_note}; phi H/d = "
          f"{np.nanmean(st['phiH_d']):.3f}, the grains' area per unit length in d).", "",
          k_line, ""]
bad = st[st["status"] != "converged"]
if len(bad):
    lines.append("Searches that did not converge:")
    lines += [f"- {r.boundary}, Bo_g = {r.Bo_g:g}, seed {r.seed}: {r.status} ({r.note})"
              for r in bad.itertuples()]
with open(sm.output.md, "w") as fh:
    fh.write("\n".join(lines) + "\n")
print("\n".join(lines))
