"""Snakemake adapter: the global fits over the campaign runs (chuteflow.fits.global_fits), the
local Coulomb fits (chuteflow.fits.local_coulomb_tables), the comparison table (the paper's values
as labelled references) and the trends table (chuteflow.fits.trend_table).

A fit that the runs cannot support is reported with NaN and the reason; any other error stops
the rule (it is a bug, not a missing fit).
"""
import sys
from pathlib import Path

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow import fits  # noqa: E402

sm = snakemake  # noqa: F821
cfg = dict(sm.params.fits)
allruns = pd.read_csv(sm.input.runs)
runs = allruns[allruns["study"] == "campaign"]
print(f"{len(runs)} campaign runs")
# a run beyond the health thresholds is never fitted (chuteflow.fits._steady), and named
LEFT_OUT = fits.left_out_note(runs)
if LEFT_OUT:
    print(LEFT_OUT)

result = fits.global_fits(runs, cutoffs=[float(c) for c in sm.params.cutoffs],
                          phi=cfg.get("phi"), mu_s=cfg.get("mu_s"),
                          gdot_max=float(cfg.get("gdot_max", 1.6)),
                          rumpf_fit=cfg.get("rumpf_fit", "mean"))
table = result.table()
print(table.to_string(index=False))
table.to_csv(sm.output.fits, index=False)
result.per_run.to_csv(sm.output.tau_c, index=False)

profiles = {Path(p).parent.name: pd.read_csv(p) for p in sm.input.profiles}
local, points = fits.local_coulomb_tables(runs, profiles, cfg.get("I_targets", [0.05, 0.1, 0.15]))
local.to_csv(sm.output.local, index=False)
points.to_csv(sm.output.local_points, index=False)


def write_markdown(path, title, intro, df):
    """df as a Markdown table under a title and an introductory paragraph; also printed."""
    shown = df.copy()
    for col in shown.columns:  # booleans as yes/no (a missing one, nothing to compare: a dash)
        values = shown[col].dropna()
        if len(values) and all(isinstance(v, (bool, np.bool_)) for v in values):
            shown[col] = shown[col].map({True: "yes", False: "no"})
    shown = shown.astype(object).where(shown.notna(), None)  # missing values as a dash
    selection = f" {sm.params.selection}" if sm.params.selection else ""
    if LEFT_OUT:
        selection += f" {LEFT_OUT}"
    text = (f"# {title} (preset `{sm.params.preset}`)\n\n{intro}{selection}\n\n"
            + shown.to_markdown(index=False, floatfmt=".4g", missingval="–") + "\n")
    Path(path).write_text(text)
    print(text)


comparison = result.comparison()
intro = ("`paper_reported`: the values Ma et al. (2026) report "
         "(chuteflow.fits.PAPER_REFERENCE_VALUES), reference only. `measured` ± "
         "`uncertainty` (1σ): this workflow's fits of its own runs. `agree`: |measured − "
         "paper| ≤ 2σ.")
comparison, more = fits.annotate_comparison(comparison, cfg.get("paper_scale_from"),
                                            cfg.get("expected"))
intro += more
comparison.to_csv(sm.output.comparison_csv, index=False)
write_markdown(sm.output.comparison_md, "Comparison with the paper", intro, comparison)

trends = fits.trend_table(runs)
trends.to_csv(sm.output.trends_csv, index=False)
write_markdown(sm.output.trends_md, "Trends",
               "Each trend the paper reports (Secs. IV-V), measured over the steady, analysed "
               "campaign runs of one layer (column `geometry`: the one with most such runs; the "
               "paper's trends are at one depth). `slope`: the partial slope of an ordinary "
               "least-squares fit of the quantity on Bo_g and θ (degrees), or on θ alone over the "
               "Bo_g = 0 runs, ± its 1σ standard error (`slope_err`), over `n` runs. "
               "`paper_sign`: the sign the paper reports (reference only). `verdict`: agrees = "
               "the paper's sign and |slope| > 2σ.", trends)
