"""Snakemake adapter: every run's scalar row in tables/runs.csv; tables/phase_diagram.csv."""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import pandas as pd  # noqa: E402

sm = snakemake  # noqa: F821
runs = pd.concat([pd.read_csv(p) for p in sm.input], ignore_index=True)
runs = runs.sort_values(["study", "geometry", "Bo_g", "theta_deg", "e"]).reset_index(drop=True)
runs.to_csv(sm.output.runs, index=False)
cols = ["run_id", "study", "geometry", "start", "theta_deg", "Bo_g", "e", "regime", "regime_reason",
        "stopped_early", "n_steps_done", "analysed", "analysis_note"]
runs[cols].to_csv(sm.output.phase, index=False)
print(runs[cols[:6]].to_string())
