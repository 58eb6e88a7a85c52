r"""The phase diagram as boundaries: θ_start(Bo_g) and θ_acc(Bo_g) by bisection (Fig. 3a).

The paper's Fig. 3(a) is a grid of runs 2° apart, each no flow, steady or accelerating; its
boundaries are only bracketed. Here each boundary is found by bisection on the incline angle θ
(degrees throughout this module), at one Bo_g, on one packing (one realisation):

* ``theta_start``: the lowest angle at which a pile at rest flows. Below: ``no_flow``; at or
  above: ``steady`` or ``accelerating``.
* ``theta_acc``: the angle above which steady flow gives way to acceleration. Below: ``no_flow``
  or ``steady``; at or above: ``accelerating``.

The regimes are ranked no_flow < steady < accelerating; a boundary of rank r separates the runs
of rank < r (below) from those of rank ≥ r (above).

The search is a pure function of the runs made so far (:func:`search_state`: {θ: regime} in, the
bracket and the next angle out), so a search that is interrupted resumes where it stopped, and
the workflow (workflow/rules/boundaries.smk) asks it for one angle at a time. The first two runs
are the ends of the angle range; then the midpoint of the bracket, until its width is ≤ the
tolerance. Angles are snapped to a grid of ``ANGLE_GRID`` = 0.001° (they name files:
``theta20.125``), which bounds the tolerance from below.

What stops a search without a converged bracket (``SearchState.status``):

* ``below_range`` / ``above_range``: the low end of the range is already above the boundary, or
  the high end still below it (the bracket is one-sided);
* ``undetermined``: a run inside the bracket is ``undetermined`` (the regime rule could not
  decide: a flow still slowing down, or a run shorter than two windows);
* ``non_monotone``: a run below the boundary lies at a higher angle than a run above it.

The continuum model's onset (Sec. III, eqs. 2-3 with τ = μ_s P + τ_c at the bottom of a layer at
rest): the pile yields when (tan θ − μ_s) φ ρ g H cos θ > τ_c. With τ_c = k F_c/d, F_c = Bo_g m g
and the 2D grain mass m = ρ π d²/4 (the paper gives no ρ and normalises stresses by m g/d, Sec. II; chuteflow takes the 2D mass, chuteflow.analysis.frames), that is

    (tan θ − μ_s) cos θ (φ H/d) > (π/4) k Bo_g,

where φ H/d is the grains' area per unit length of the bed, in d (Σ π d_i²/4 / (L d), exact
for a packing, whatever H is taken to be). :func:`onset_angle` solves it for θ,
:func:`k_from_onset` reads a measured onset backwards for k.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import brentq

RANK = {"no_flow": 0, "steady": 1, "accelerating": 2}
#: boundary name -> the rank from which a run is above it
BOUNDARIES = {"theta_start": 1, "theta_acc": 2}
KNOWN_REGIMES = (*RANK, "undetermined")
ANGLE_GRID = 1e-3  # degrees
STATUSES = ("running", "converged", "below_range", "above_range", "undetermined",
            "non_monotone")
#: at most this many runs in one search (the bisection of [0°, 90°] to the 0.01° the
#: workflow's schema allows takes 16): more is a bug, not a slow search
MAX_RUNS = 64


def snap(theta: float) -> float:
    """θ (degrees) on the grid of ANGLE_GRID, as the float its file name reads back as."""
    return float(f"{round(theta / ANGLE_GRID) * ANGLE_GRID:.3f}")


def angle_label(theta: float) -> str:
    """The angle as it appears in file names: 20.125 -> '20.125' (3 decimals, ANGLE_GRID)."""
    return f"{snap(theta):.3f}"


def check_range(theta_range, tolerance) -> tuple[float, float, float]:
    """(θ_min, θ_max, tolerance) in degrees, checked: 0 < θ_min < θ_max < 90, both on the angle
    grid, and ANGLE_GRID·10 ≤ tolerance < θ_max − θ_min. ValueError naming what is wrong."""
    try:
        lo, hi = (float(t) for t in theta_range)
    except (TypeError, ValueError):
        raise ValueError(f"theta_range must be two angles [min, max] in degrees, got "
                         f"{theta_range!r}") from None
    tol = float(tolerance)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi < 90.0):
        raise ValueError(f"theta_range {[lo, hi]}: must satisfy 0 < min < max < 90 degrees")
    if snap(lo) != lo or snap(hi) != hi:
        raise ValueError(f"theta_range {[lo, hi]}: the ends must be multiples of "
                         f"{ANGLE_GRID:g} degree (they name the runs' files)")
    if not (math.isfinite(tol) and 10 * ANGLE_GRID <= tol < hi - lo):
        raise ValueError(f"tolerance {tol:g} degrees: must be >= {10 * ANGLE_GRID:g} and below "
                         f"the width of theta_range ({hi - lo:g})")
    return lo, hi, tol


@dataclass(frozen=True)
class SearchState:
    """Where a bisection stands, from the runs made so far (:func:`search_state`).

    lo: the highest angle classified below the boundary (None if none); hi: the lowest angle
    classified above it (None if none); next_theta: the angle to run next, None once the search
    has stopped; status: one of STATUSES; note: why it stopped (empty while running or
    converged). Degrees."""
    boundary: str
    lo: float | None
    hi: float | None
    next_theta: float | None
    status: str
    tolerance: float
    note: str = ""
    runs: tuple = field(default=())  # ((θ, regime), ...) sorted by θ

    @property
    def width(self) -> float:
        """hi − lo (degrees); NaN for a one-sided bracket."""
        return (self.hi - self.lo) if self.lo is not None and self.hi is not None else math.nan

    @property
    def estimate(self) -> float:
        """The bracket's midpoint (degrees) once converged, else NaN."""
        return 0.5 * (self.lo + self.hi) if self.status == "converged" else math.nan


def _checked_runs(runs: Mapping, lo_end: float, hi_end: float) -> list[tuple[float, str]]:
    out = []
    for theta, regime in runs.items():
        t = float(theta)
        if not math.isfinite(t):
            raise ValueError(f"run angle {theta!r} is not a finite number of degrees")
        if regime not in KNOWN_REGIMES:
            raise ValueError(f"run at theta = {t:g} deg: regime {regime!r} is not one of "
                             f"{', '.join(KNOWN_REGIMES)}")
        if not lo_end - 1e-9 <= t <= hi_end + 1e-9:
            raise ValueError(f"run at theta = {t:g} deg lies outside theta_range "
                             f"[{lo_end:g}, {hi_end:g}]")
        out.append((t, regime))
    return sorted(out)


def search_state(runs: Mapping[float, str], boundary: str, theta_range,
                 tolerance: float) -> SearchState:
    """The state of the bisection for ``boundary`` ("theta_start" or "theta_acc") given the
    runs made so far, {θ (degrees): regime}, within ``theta_range`` = [θ_min, θ_max] (degrees),
    to ``tolerance`` (degrees: the search has converged once hi − lo ≤ tolerance).

    Order of the runs it asks for: θ_min, θ_max, then the midpoint of the bracket (snapped to
    ANGLE_GRID). ValueError for an unknown boundary or regime, a bad range or tolerance, or a
    run outside the range."""
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary {boundary!r}: must be one of {', '.join(BOUNDARIES)}")
    t_min, t_max, tol = check_range(theta_range, tolerance)
    pts = _checked_runs(runs, t_min, t_max)
    rank = BOUNDARIES[boundary]
    state = dict(boundary=boundary, tolerance=tol, runs=tuple(pts))
    known = {t for t, _ in pts}
    for end in (t_min, t_max):
        if not any(abs(t - end) < 1e-9 for t in known):
            below = [t for t, r in pts if r in RANK and RANK[r] < rank]
            above = [t for t, r in pts if r in RANK and RANK[r] >= rank]
            return SearchState(lo=max(below, default=None), hi=min(above, default=None),
                               next_theta=end, status="running", **state)
    below = [t for t, r in pts if r in RANK and RANK[r] < rank]
    above = [t for t, r in pts if r in RANK and RANK[r] >= rank]
    lo, hi = max(below, default=None), min(above, default=None)
    state.update(lo=lo, hi=hi)
    if lo is not None and hi is not None and lo > hi:
        bad = sorted(t for t in below if t > hi) + sorted(t for t in above if t < lo)
        return SearchState(next_theta=None, status="non_monotone",
                           note=(f"runs below the boundary at higher angles than runs above "
                                 f"it: below up to {lo:g}, above from {hi:g} (angles "
                                 f"{', '.join(f'{t:g}' for t in bad)})"), **state)
    a = t_min if lo is None else lo
    b = t_max if hi is None else hi
    undecided = [t for t, r in pts if r == "undetermined" and a - 1e-9 <= t <= b + 1e-9]
    if undecided:
        return SearchState(next_theta=None, status="undetermined",
                           note=(f"the regime rule could not decide the run at theta = "
                                 f"{undecided[0]:g} deg inside the bracket"), **state)
    if lo is None:
        return SearchState(next_theta=None, status="below_range",
                           note=f"the run at theta_min = {t_min:g} deg is already above the "
                                f"boundary", **state)
    if hi is None:
        return SearchState(next_theta=None, status="above_range",
                           note=f"the run at theta_max = {t_max:g} deg is still below the "
                                f"boundary", **state)
    if hi - lo <= tol + 1e-9:
        return SearchState(next_theta=None, status="converged", **state)
    mid = snap(0.5 * (lo + hi))
    if not lo < mid < hi:  # cannot happen for tol >= 10 ANGLE_GRID; kept as a guard
        raise ValueError(f"bracket [{lo:g}, {hi:g}] cannot be halved on the {ANGLE_GRID:g} "
                         f"degree grid")
    return SearchState(next_theta=mid, status="running", **state)


def bisect(classify: Callable[[float], str], boundary: str, theta_range, tolerance: float,
           runs: Mapping[float, str] | None = None) -> SearchState:
    """Run a search to its end with ``classify`` (θ in degrees -> regime), starting from the
    ``runs`` already made; the final state. The workflow does not use it (Snakemake asks
    :func:`search_state` one angle at a time); tests and scripts do."""
    made = dict(runs or {})
    for _ in range(MAX_RUNS + 1):
        st = search_state(made, boundary, theta_range, tolerance)
        if st.next_theta is None:
            return st
        made[st.next_theta] = classify(st.next_theta)
    raise RuntimeError(f"search for {boundary} did not end within {MAX_RUNS} runs")


# --- the continuum model's onset ----------------------------------------------------------------

def column_area_d(radius, n_free: int, box_length: float, d_mean: float) -> float:
    """φ H/d: the free grains' area per unit length of the bed in units of d,
    Σ π r_i² / (L d) over the first ``n_free`` grains (radius, box_length, d_mean in m)."""
    r = np.asarray(radius, float)[: int(n_free)]
    if r.size == 0 or not box_length > 0 or not d_mean > 0:
        raise ValueError("column_area_d needs free grains, a positive box length and d")
    return float(np.sum(np.pi * r ** 2) / (box_length * d_mean))


def onset_excess(theta_deg, mu_s: float, phiH_d: float):
    """(4/π)(tan θ − μ_s) cos θ (φH/d): the k Bo_g (tau_c_star, τ_c in m g/d) that a layer at
    rest of area φH/d per unit length (in d) can carry at its bottom at θ (degrees)."""
    th = np.radians(np.asarray(theta_deg, float))
    return (np.tan(th) - mu_s) * np.cos(th) * phiH_d * 4.0 / np.pi


def onset_angle(k: float, bog: float, mu_s: float, phiH_d: float) -> float:
    """θ_start (degrees) of the continuum model: the angle at which
    (tan θ − μ_s) cos θ (φH/d) = (π/4) k Bo_g, for τ_c = k F_c/d. k, Bo_g ≥ 0, μ_s > 0,
    φH/d > 0. (tan θ − μ_s) cos θ = sin θ − μ_s cos θ rises on [atan μ_s, 90°) (its derivative
    cos θ + μ_s sin θ is positive), so the root is unique; NaN if even 89.9° does not reach it
    (the whole layer is a plug at every angle)."""
    if not (k >= 0 and bog >= 0 and mu_s > 0 and phiH_d > 0):
        raise ValueError(f"onset_angle needs k >= 0, Bo_g >= 0, mu_s > 0, phiH/d > 0 "
                         f"(got {k}, {bog}, {mu_s}, {phiH_d})")
    target = k * bog
    lo = math.degrees(math.atan(mu_s))
    if target == 0:
        return lo
    hi = 89.9
    f = lambda t: float(onset_excess(t, mu_s, phiH_d)) - target  # noqa: E731
    if f(hi) < 0:
        return math.nan
    return brentq(f, lo, hi, xtol=1e-10)


def k_from_onset(theta_start_deg, bog, mu_s, phiH_d):
    """k = τ_c/(F_c/d) read backwards from a measured onset: (4/π)(tan θ_s − μ_s) cos θ_s
    (φH/d) / Bo_g (θ_s in degrees, Bo_g > 0); broadcasts. NaN where Bo_g = 0."""
    bog = np.asarray(bog, float)
    ex = onset_excess(theta_start_deg, mu_s, phiH_d)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(bog > 0, ex / np.where(bog > 0, bog, 1.0), np.nan)


# --- tables ----------------------------------------------------------------------------------

def side(regime: str, boundary: str) -> str:
    """"below" or "above" ``boundary`` for a run of ``regime``, "undetermined" otherwise."""
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary {boundary!r}: must be one of {', '.join(BOUNDARIES)}")
    if regime not in RANK:
        return "undetermined"
    return "above" if RANK[regime] >= BOUNDARIES[boundary] else "below"


def check_ends(status: str, lo: float | None, hi: float | None) -> list[tuple[str, float]]:
    """The runs a search's result rests on, as [(side, θ in degrees)], for the check that reruns
    them longer: both ends of a converged bracket; the range end that is still below the
    boundary when the search is ``above_range`` (the result θ > θ_max rests on it), the one
    already above it when ``below_range``; none for a search that stopped otherwise."""
    if status == "converged":
        return [("below", lo), ("above", hi)]
    if status == "above_range":
        return [("below", lo)]
    if status == "below_range":
        return [("above", hi)]
    return []


def one_sided_bound(statuses: str, lo_max: float, hi_min: float) -> str:
    """A boundary's bound (text, degrees) when every realisation's search ended one-sided the
    same way: "> θ" (all ``above_range``: θ the highest angle still below the boundary), "< θ"
    (all ``below_range``: the lowest already above it); "" otherwise. ``statuses`` is
    :func:`summarise`'s column."""
    if statuses == "above_range" and math.isfinite(lo_max):
        return f"> {lo_max:g}"
    if statuses == "below_range" and math.isfinite(hi_min):
        return f"< {hi_min:g}"
    return ""


def summarise(searches) -> "pd.DataFrame":
    """One row per (Bo_g, boundary) from the searches' final states over realisations.

    searches: iterable of mappings with keys bog, seed, boundary, status, lo, hi, n_runs (one
    per search; lo, hi in degrees, None/NaN where one-sided). Columns: Bo_g, boundary, n_real
    (realisations), n_converged, mean (of the converged brackets' midpoints, degrees), std
    (sample standard deviation over them, ddof = 1; NaN for fewer than two), min, max,
    half_width (the largest half bracket width, the bisection's own resolution), lo_max (the
    highest angle below the boundary in any realisation), hi_min (the lowest above), n_runs
    (summed), statuses ("converged" or e.g. "converged, above_range")."""
    import pandas as pd

    df = pd.DataFrame(list(searches))
    if df.empty:
        raise ValueError("summarise needs at least one search")
    for k in ("bog", "seed", "boundary", "status", "lo", "hi", "n_runs"):
        if k not in df:
            raise ValueError(f"summarise: the searches lack the key {k!r}")
    df["lo"] = pd.to_numeric(df["lo"], errors="coerce")
    df["hi"] = pd.to_numeric(df["hi"], errors="coerce")
    rows = []
    for (bog, boundary), g in df.groupby(["bog", "boundary"], sort=True):
        ok = g[g["status"] == "converged"]
        mids = 0.5 * (ok["lo"] + ok["hi"])
        rows.append(dict(
            Bo_g=float(bog), boundary=boundary, n_real=len(g), n_converged=len(ok),
            mean=float(mids.mean()) if len(ok) else math.nan,
            std=float(mids.std(ddof=1)) if len(ok) > 1 else math.nan,
            min=float(mids.min()) if len(ok) else math.nan,
            max=float(mids.max()) if len(ok) else math.nan,
            half_width=float((0.5 * (ok["hi"] - ok["lo"])).max()) if len(ok) else math.nan,
            lo_max=float(g["lo"].max()), hi_min=float(g["hi"].min()),
            n_runs=int(g["n_runs"].sum()),
            statuses=", ".join(sorted(set(g["status"]))),
        ))
    return pd.DataFrame(rows)
