"""Snakemake adapter: the final state of one phase-boundary search, as JSON.

Its inputs are the regimes of the search's runs in the order they were made (the rule's input
function, workflow/rules/boundaries.smk); the state is chuteflow.boundaries.search_state of them,
which must have ended (no next angle).
"""
import json
import math
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow.boundaries import search_state  # noqa: E402

sm = snakemake  # noqa: F821
made = []
for path in sm.input:
    with open(path) as fh:
        made.append(json.load(fh))
runs = {r["theta_deg"]: r["regime"] for r in made}
st = search_state(runs, sm.wildcards.boundary, sm.params.theta_range, sm.params.tolerance)
if st.next_theta is not None:
    raise RuntimeError(f"the search has not ended: it asks for theta = {st.next_theta:g} deg "
                       f"(inputs {list(sm.input)})")
out = dict(boundary=st.boundary, geometry=sm.wildcards.geometry, seed=int(sm.wildcards.seed),
           bog=float(sm.wildcards.bog), status=st.status, note=st.note, lo=st.lo, hi=st.hi,
           estimate=None if math.isnan(st.estimate) else st.estimate,
           tolerance=st.tolerance, theta_range=list(sm.params.theta_range), n_runs=len(made),
           runs=[{k: r[k] for k in ("theta_deg", "regime", "regime_reason", "stop_reason",
                                    "t_end_star", "V_end_star", "H_over_d", "phiH_d", "run")}
                 for r in made])
with open(sm.output[0], "w") as fh:
    json.dump(out, fh, indent=1)
print(f"{st.boundary} Bo_g = {out['bog']:g}, seed {out['seed']}: {st.status} "
      f"[{st.lo}, {st.hi}] after {len(made)} runs {st.note}")
