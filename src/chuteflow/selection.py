"""Which runs of a run table (``tables/runs.csv``) the fits and figures use: a run beyond the
numerical health thresholds (column ``fit`` False; docs/guarantees.md) is fitted and drawn
nowhere, and every table and figure names the runs it left out.

A light module (pandas only), so that the figure jobs need not import the fits' scipy.
"""
from __future__ import annotations

import pandas as pd


def fit_mask(runs: pd.DataFrame) -> pd.Series:
    """Boolean Series over the rows of ``runs``: True for the runs within the health thresholds
    (column ``fit``; every run of a table made before the column)."""
    if "fit" not in runs:
        return pd.Series(True, index=runs.index)
    return runs["fit"].map(lambda v: str(v).strip().lower() not in ("false", "0", "0.0"))


def unfit_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The rows of the runs beyond the health thresholds (column ``fit`` False)."""
    return runs[~fit_mask(runs)]


def left_out_note(runs: pd.DataFrame) -> str:
    """One sentence naming every run left out as numerically unfit, with why ('' if none)."""
    bad = unfit_runs(runs)
    if not len(bad):
        return ""
    why = "; ".join(f"{r.run_id} ({getattr(r, 'health_note', '')})" for r in bad.itertuples())
    return (f"Left out as numerically unfit (health thresholds, docs/guarantees.md): {len(bad)} "
            f"run(s): {why}.")
