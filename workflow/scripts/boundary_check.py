"""Snakemake adapter: does a bracket end keep its class when its run is made longer?

For every search of the check's Bo_g and seeds, the runs its result rests on
(chuteflow.boundaries.check_ends: both ends of a converged bracket, the range end of a one-sided
one) were rerun to length_factor x n_steps without early stops (a pile that stopped early as no
flow must still be at rest at the end, an accelerating flow must still accelerate, a steady one
stay steady). One row per end: the class (below/above the boundary) of the run and of the longer
one, and whether it is the same.
"""
import json
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import pandas as pd  # noqa: E402

from chuteflow.boundaries import angle_label, check_ends, side  # noqa: E402

sm = snakemake  # noqa: F821
reg = {}
for path in sm.input.regimes:
    with open(path) as fh:
        r = json.load(fh)
    reg[(r["stage"], r["seed"], r["bog"], angle_label(r["theta_deg"]))] = r
rows = []
for path in sm.input.searches:
    with open(path) as fh:
        s = json.load(fh)
    ends = check_ends(s["status"], s["lo"], s["hi"])
    if not ends:
        rows.append(dict(Bo_g=s["bog"], seed=s["seed"], boundary=s["boundary"], end="",
                         theta_deg=float("nan"), note=f"not checked: {s['status']}"))
        continue
    stages = sm.params.pb["by"][s["boundary"]]["stages"]
    for end, theta in ends:
        key = (s["seed"], s["bog"], angle_label(theta))
        short, long = reg[(stages["runs"], *key)], reg[(stages["check"], *key)]
        a, b = side(short["regime"], s["boundary"]), side(long["regime"], s["boundary"])
        rows.append(dict(Bo_g=s["bog"], seed=s["seed"], boundary=s["boundary"], end=end,
                         theta_deg=theta, regime=short["regime"],
                         t_end_star=short["t_end_star"], V_end_star=short["V_end_star"],
                         regime_long=long["regime"], t_end_star_long=long["t_end_star"],
                         V_end_star_long=long["V_end_star"], side=a, side_long=b,
                         same=(a == b == end), stop_reason=short["stop_reason"],
                         stop_reason_long=long["stop_reason"],
                         note="" if s["status"] == "converged" else s["status"]))
df = pd.DataFrame(rows)
df.to_csv(sm.output[0], index=False)
print(df.to_string(index=False))
