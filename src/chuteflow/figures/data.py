"""Reading the workflow's tables for the figures (no measurement is computed here)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..selection import fit_mask


def campaign(runs):
    """The runs of the θ × Bo_g campaign (column ``study``), not the restitution appendix;
    without the numerically unfit ones (:func:`fit`), which no figure draws."""
    return runs[(runs["study"] == "campaign") & fit(runs)]


def restitution(runs):
    """The runs of the restitution appendix (Fig. 19), without the numerically unfit ones."""
    return runs[(runs["study"] == "restitution") & fit(runs)]


def from_flow(runs):
    """Boolean Series: the run started from another run's last frame (column ``start`` holds the
    source run id; "rest", or no column in older tables, means from the packing at rest)."""
    if "start" not in runs:
        return pd.Series(False, index=runs.index)
    return runs["start"].fillna("rest").astype(str) != "rest"


#: Boolean Series over a run table: the run is within the health thresholds. An unfit run is
#: drawn in no figure (campaign, restitution and steady leave it out);
#: workflow/scripts/figure.py names it on the figure.
fit = fit_mask


def steady(runs):
    ok = (runs["regime"] == "steady") & runs["analysed"].astype(bool) & fit(runs)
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


def sidecar(path):
    """The JSON sidecar ``<csv>.json`` of a per-run table, {} if absent or unreadable."""
    import json

    try:
        return json.loads(Path(str(path) + ".json").read_text())
    except (OSError, ValueError):
        return {}


def nonempty(paths):
    """{run_id: DataFrame} of the per-run tables (from ``by_run_id`` paths) that have rows."""
    out = {}
    for rid, p in paths.items():
        try:
            t = read(p)
        except (OSError, pd.errors.EmptyDataError):
            continue
        if len(t):
            out[rid] = t
    return out


def nearest_run(runs, theta, bog):
    """The row of ``runs`` nearest to (θ, Bo_g): nearest Bo_g first, then nearest θ; None if empty."""
    if runs.empty:
        return None
    key = pd.DataFrame({"b": (runs["Bo_g"] - bog).abs(), "t": (runs["theta_deg"] - theta).abs()},
                       index=runs.index)
    return runs.loc[key.sort_values(["b", "t"], kind="stable").index[0]]


def nearest_runs(runs, targets):
    """[(row, [targets it stands for])] for the targets (Bo_g, θ), without repeating a run, in the
    order of the targets; [] if ``runs`` is empty."""
    picked = {}
    for bog, theta in targets:
        r = nearest_run(runs, theta, bog)
        if r is None:
            return []
        picked.setdefault(r["run_id"], (r, []))[1].append((bog, theta))
    return list(picked.values())


def nearest_runs_scaled(runs, targets, bog_max_paper=50.0):
    """nearest_runs for the paper's targets (Bo_g, θ) with Bo_g scaled by BOG_MAX / 50, the
    ratio of the preset's largest Bo_g (chuteflow.figures.style.BOG_MAX) to the paper's: a preset
    whose cohesion range is smaller than the paper's (quick: up to 30, the paper's 50) picks runs
    spread over its own range for the paper's (0, 15, 30, 50), rather than its largest Bo_g three
    times. Returns [(row, [paper targets])]."""
    from . import style

    s = min(style.BOG_MAX / bog_max_paper, 1.0)
    scaled = [(b * s, t) for b, t in targets]
    back = dict(zip(scaled, targets))
    return [(r, [back[x] for x in st]) for r, st in nearest_runs(runs, scaled)]


def other_depth(H, H_ref, rel=0.25):
    """True when a run's flow height H differs from the campaign's typical H_ref by more than
    ``rel`` (the campaign may mix layers): figures then name that run's H."""
    return bool(np.isfinite(H) and np.isfinite(H_ref) and abs(H / H_ref - 1) > rel)


def pick_values(available, wanted, n=None):
    """Up to ``n`` (default len(wanted)) distinct values of ``available``, sorted: all of them if
    there are no more than ``n``, else for each of ``wanted`` in turn the nearest unused one."""
    avail = sorted({float(a) for a in available})
    n = len(wanted) if n is None else n
    if len(avail) <= n:
        return avail
    out = []
    for w in wanted:
        rest = [a for a in avail if a not in out]
        if not rest or len(out) >= n:
            break
        out.append(min(rest, key=lambda a: (abs(a - w), a)))
    return sorted(out)


def tuples_label(targets):
    return ", ".join(f"({b:g}, {t:g}°)" for b, t in targets)
