"""Reading the workflow's tables for the figures (no measurement is computed here)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def runs_table(path):
    """tables/runs.csv; only campaign runs (geometry main) unless geometry=None."""
    return pd.read_csv(path)


def campaign(runs):
    return runs[runs["geometry"] == "main"]


def steady(runs):
    ok = (runs["regime"] == "steady") & runs["analysed"].astype(bool)
    return runs[ok]


def by_run_id(paths):
    """{run_id: path} for per-run tables runs/<run_id>/run_<name>.csv."""
    return {Path(p).parent.name: str(p) for p in paths}


def read(path):
    """A per-run table; empty DataFrame for a header-only table."""
    return pd.read_csv(path)


def find_run(runs, theta, bog, tol=1e-6):
    """Run id of the campaign run at (θ, Bo_g), or None."""
    sel = runs[(np.abs(runs["theta_deg"] - theta) < tol) & (np.abs(runs["Bo_g"] - bog) < tol)]
    return None if sel.empty else sel["run_id"].iloc[0]


def fits_table(path):
    f = pd.read_csv(path)
    return {r.quantity: r for r in f.itertuples()}


def paper_values(path):
    """{quantity: the paper's reported value}, from the paper_reported column of
    fits/global_fits.csv (chuteflow.fits.PAPER_REFERENCE_VALUES, written by the fits rule)."""
    f = pd.read_csv(path)
    return dict(zip(f["quantity"], f["paper_reported"]))
