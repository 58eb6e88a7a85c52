"""Global fits across runs (paper Secs. V–VI): μ(I), τ_c–Bo_g, Rumpf–Richefeu, λ_slip, local Coulomb.

Every fit returns a frozen dataclass holding the value, its 1σ standard error and the
number of points used; ``Estimate.method`` says where the error comes from
("curve_fit covariance", "linregress stderr" or "standard error of the mean").

Per-run table (``runs``: pandas DataFrame, one row per run, the paper's normalisations):

================  =============================================================
column            meaning
================  =============================================================
theta_deg         incline angle θ [degrees]
bog               granular Bond number Bo_g = F_c/(m g)
regime            "steady", "accelerating" or "no_flow"; only "steady" rows are used
                  (optional: all rows are used if absent)
I_mid, I_mid_err  inertial number at y/H = 0.5 and its 1σ error (I_mid_err optional)
H_star            layer thickness H/d
phi               mean volume fraction φ
u_max_star        u_max/√(g d) (second-to-last layer below the surface)
u_slip_star       u_slip/√(g d) (bottom layer)
Hc_star_<c>       plug thickness H_c/d for the ΔV/V cutoff c, e.g. ``Hc_star_0.01``
                  (column name ``f"Hc_star_{c:g}"``)
Z, Zc             coordination number and adhesive coordination number
gdot_b_star       bottom shear rate γ̇_b/√(g/d)
================  =============================================================

τ_c is reported as ``tau_c_star = τ_c d/(m g)`` (2D mass m = ρ π d²/4, see model.py), so the
proportionality τ_c = k F_c/d reads tau_c_star = k Bo_g.
"""
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import curve_fit

from chuteflow import model
from chuteflow.analysis.plug import DEFAULT_CUTOFFS
from chuteflow.selection import fit_mask, left_out_note, unfit_runs  # noqa: F401 (re-exported)

#: The paper's REPORTED values (Ma et al. 2026, Secs. V–VI). For the comparison table and
#: for reference marks on figures ONLY; never used as defaults or inputs of any fit.
PAPER_REFERENCE_VALUES = {
    "mu0": 0.253,            # μ(I) = 1.027 I + 0.253, Fig. 9(b)
    "dmu_over_I0": 1.027,
    "k_umax": 0.08,          # τ_c ≈ k F_c/d from u_max matching, Sec. V B
    "k_Hc_0.01": 0.12,       # from H_c matching, eq. (18), ΔV/V cutoffs
    "k_Hc_0.007": 0.11,
    "k_Hc_0.005": 0.10,
    "k_rumpf_Z": 0.21,       # eq. (19) with Z, Sec. V D
    "k_rumpf_Zc": 0.067,     # eq. (19) with Z_c
    "lambda_slip": 2.0,      # λ_slip/d for γ̇_b/√(g/d) ≲ 1.6, Sec. V E
}
#: The appendix's predicted plug H_c/d = 18.4 (eq. 17, H ≈ 54 d, Bo_g = 30, θ = 24.5°; the
#: appendix's "τ_c = 0.012 (mg/d) Bo_g" is read as 0.12, which gives the 18.4 it quotes). A reference mark of Fig. 19 only; not a fitted quantity, so not in the table above.
PAPER_APPENDIX_HC_STAR = 18.4


@dataclass(frozen=True)
class Estimate:
    """A fitted quantity: value, 1σ standard error ``err``, number of points ``n``."""
    value: float
    err: float
    n: int
    method: str


@dataclass(frozen=True)
class MuOfIFit:
    """Eq. (5) calibration: μ0 and Δμ/I0 with their 2×2 covariance (order μ0, Δμ/I0)."""
    mu0: Estimate
    dmu_over_I0: Estimate
    cov: np.ndarray
    n: int


@dataclass(frozen=True)
class LocalCoulombFit:
    """Local τ = μ P + τ_c at one target I (Sec. VI); NaN estimates and a ``reason`` if not fitted."""
    I: float
    mu: Estimate
    tau_c: Estimate
    n: int
    reason: str = ""


def _curve_fit(f, x, y, p0, sigma):
    p, cov = curve_fit(f, x, y, p0=p0, sigma=sigma, absolute_sigma=sigma is not None)
    return p, cov


def fit_mu_of_I(I, mu, I_err=None):
    """Affine μ(I) = μ0 + (Δμ/I0) I (eq. 5) from points (I_k, μ_k = tan θ_k), shape (n,), n ≥ 3.

    μ = tan θ is exact and the error is on I, so the fitted model is I = (μ − μ0)/(Δμ/I0)
    (scipy.optimize.curve_fit, weights 1/I_err², ``absolute_sigma=True`` if I_err is given;
    otherwise unweighted with the covariance scaled by the residual variance).
    Errors: square roots of the covariance diagonal.
    """
    I, mu = np.asarray(I, float), np.asarray(mu, float)
    if I.size < 3:
        raise ValueError(f"mu(I) calibration needs >= 3 runs, got {I.size}")
    sigma = None if I_err is None else np.asarray(I_err, float)
    lr = stats.linregress(mu, I)  # starting point: I = a + b μ
    p, cov = _curve_fit(lambda m, mu0, s: (m - mu0) / s, mu, I,
                        [-lr.intercept / lr.slope, 1 / lr.slope], sigma)
    e = np.sqrt(np.diag(cov))
    how = "curve_fit covariance"
    return MuOfIFit(Estimate(float(p[0]), float(e[0]), I.size, how),
                    Estimate(float(p[1]), float(e[1]), I.size, how), cov, I.size)


def fit_through_origin(x, y, sigma=None):
    """y = k x (scipy.optimize.curve_fit); non-finite pairs are ignored; needs ≥ 2 points.

    x, y, sigma: shape (n,). k_err from the covariance (absolute if sigma is given, else
    scaled by the residual variance).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if sigma is not None:
        sigma = np.asarray(sigma, float)[ok]
    x, y = x[ok], y[ok]
    if x.size < 2:
        raise ValueError(f"fit through the origin needs >= 2 finite points, got {x.size}")
    p, cov = _curve_fit(lambda x_, k: k * x_, x, y, [np.dot(x, y) / np.dot(x, x)], sigma)
    return Estimate(float(p[0]), float(np.sqrt(cov[0, 0])), x.size, "curve_fit covariance")


def fit_slip_length(gdot_b_star, u_slip_star, gdot_max=1.6):
    """λ_slip/d from u_slip = λ_slip γ̇_b (eq. 12) over runs with γ̇_b/√(g/d) < gdot_max.

    gdot_b_star = γ̇_b/√(g/d), u_slip_star = u_slip/√(g d), shape (n,); fit through the origin.
    """
    g = np.asarray(gdot_b_star, float)
    keep = g < gdot_max
    return fit_through_origin(g[keep], np.asarray(u_slip_star, float)[keep])


def rumpf_k(Z, phi, mu_s):
    """Rumpf–Richefeu k = mean over runs of μ_s φ Z/π (eq. 19, 2D), error = SEM (scipy.stats.sem).

    Z (or Z_c) and phi: shape (n,) or scalar phi; n ≥ 2. mu_s must be finite (by default the
    calibrated μ0, which is NaN when μ(I) could not be calibrated).
    """
    if not np.isfinite(mu_s):
        raise ValueError(f"Rumpf-Richefeu needs mu_s, got {mu_s} (mu(I) not calibrated; set "
                         f"fits.mu_s)")
    k = np.atleast_1d(model.rumpf_richefeu(mu_s, phi, Z))
    if k.size < 2:
        raise ValueError("Rumpf-Richefeu mean needs >= 2 runs")
    return Estimate(float(np.mean(k)), float(stats.sem(k)), k.size, "standard error of the mean")


def crossings(I, P, tau, target):
    """(P, τ) where the profile I(y) crosses ``target``, linearly interpolated between layers."""
    d = np.asarray(I, float) - target
    P, tau = np.asarray(P, float), np.asarray(tau, float)
    exact = np.flatnonzero(d == 0)
    j = np.flatnonzero(d[:-1] * d[1:] < 0)
    f = d[j] / (d[j] - d[j + 1])
    Pc = np.concatenate([P[exact], P[j] + f * (P[j + 1] - P[j])])
    tc = np.concatenate([tau[exact], tau[j] + f * (tau[j + 1] - tau[j])])
    return Pc, tc


def local_coulomb(profiles, I_targets):
    """Local Coulomb fits (Sec. VI, Figs. 17–18) at equal Bo_g.

    profiles: sequence over runs of (I, P, τ), each an array of shape (n_layers,) ordered in y;
    P and τ in one common stress unit (in m g/d the intercept is tau_c_star directly).
    For each target I, every crossing of a run's I profile (linear interpolation between
    layers; NaN layers never cross) gives a pair (P, τ); τ = μ P + τ_c is fitted with
    scipy.stats.linregress (errors: its slope and intercept standard errors).
    Fewer than 3 pairs (or all at one P) gives NaN estimates and a ``reason``.
    Returns a list of LocalCoulombFit, one per target.
    """
    out = []
    for t in np.atleast_1d(I_targets):
        pairs = [crossings(I, P, tau, t) for I, P, tau in profiles]
        P = np.concatenate([p for p, _ in pairs]) if pairs else np.empty(0)
        tau = np.concatenate([q for _, q in pairs]) if pairs else np.empty(0)
        how = "linregress stderr"
        if P.size < 3 or np.ptp(P) == 0:
            nan = Estimate(np.nan, np.nan, P.size, how)
            why = (f"{P.size} (P, tau) pairs at I = {t:g}, need >= 3" if P.size < 3
                   else f"all (P, tau) pairs at I = {t:g} have the same P")
            out.append(LocalCoulombFit(float(t), nan, nan, P.size, why))
            continue
        lr = stats.linregress(P, tau)
        out.append(LocalCoulombFit(float(t), Estimate(float(lr.slope), float(lr.stderr), P.size, how),
                                   Estimate(float(lr.intercept), float(lr.intercept_stderr), P.size, how),
                                   P.size))
    return out


def _steady(runs):
    """The steady runs within the health thresholds: an unfit run (column ``fit`` False,
    chuteflow.analysis.health) is never fitted."""
    runs = runs[fit_mask(runs)]
    return runs[runs["regime"] == "steady"] if "regime" in runs else runs


def calibrate_mu_of_I(runs):
    """fit_mu_of_I over the steady Bo_g = 0 runs with a finite I_mid: μ = tan θ vs I_mid
    (weighted by I_mid_err if the column is present)."""
    r = _steady(runs)
    r = r[(r["Bo_g"] == 0) & np.isfinite(r["I_mid"])]
    err = r["I_mid_err"].to_numpy(float) if "I_mid_err" in r else None
    return fit_mu_of_I(r["I_mid"].to_numpy(float), np.tan(np.radians(r["theta_deg"].to_numpy(float))), err)


def tau_c_star_per_run(runs, mu0, dmu_over_I0, method="u_max", phi=None):
    """tau_c_star for every row of ``runs``, shape (len(runs),); NaN where it cannot be inferred.

    method="u_max": invert eq. (11) (model.tau_c_star_from_u_max) with the measured
    u_slip, H and φ; u/√(gH) = u_star/√(H_star). NaN where there is no root in the
    physical range (ValueError of the model).
    method=<cutoff float>: invert eq. (9) (model.tau_c_star_from_Hc) with column
    ``Hc_star_<cutoff>``. phi: a constant φ to use instead of the ``phi_bulk`` column.
    A run with H_c = 0 (no plug-like ΔV/V below the surface, see analysis.plug) gets NaN, not
    τ_c = 0: an undetected plug only bounds τ_c from above (thinner than about a layer), so it
    is left out of the fit of k rather than pulling k to zero.
    """
    th = np.radians(runs["theta_deg"].to_numpy(float))
    ph = runs["phi_bulk"].to_numpy(float) if phi is None else np.full(th.shape, float(phi))
    out = np.full(th.shape, np.nan)
    if method == "u_max":
        H = runs["H_star"].to_numpy(float)
        um = runs["u_max_star"].to_numpy(float) / np.sqrt(H)
        us = runs["u_slip_star"].to_numpy(float) / np.sqrt(H)
        for i in range(th.size):
            try:
                out[i] = model.tau_c_star_from_u_max(um[i], us[i], th[i], mu0, dmu_over_I0, ph[i], H[i])
            except ValueError:
                pass
        return out
    hc = runs[f"Hc_star_{float(method):g}"].to_numpy(float)
    ok = (np.tan(th) > mu0) & (hc > 0)  # NaN H_c compares False; H_c = 0: no plug detected
    out[ok] = model.tau_c_star_from_Hc(hc[ok], th[ok], mu0, ph[ok])
    return out


#: What a fit raises when the runs cannot support it (too few, no root, no convergence); any
#: other exception is a bug and propagates.
NOT_FITTED = (ValueError, RuntimeError)


@dataclass(frozen=True)
class CampaignFits:
    """The global fits of a campaign (:func:`global_fits`).

    estimates: {key: Estimate} with the keys of PAPER_REFERENCE_VALUES (k_Hc_<c> per cutoff), in
    the order mu0, dmu_over_I0, k_umax, k_Hc_<c>…, k_rumpf_Z, k_rumpf_Zc, lambda_slip; a fit the
    runs cannot support is a NaN Estimate ("not fitted").
    notes: {key: "" or "not fitted: <reason>"}.
    per_run: one row per cohesive run (run_id, theta_deg, Bo_g, tau_c_star_umax,
    tau_c_star_Hc_<c>…, k_rumpf_Z, k_rumpf_Zc), τ_c in m g/d (NaN where not inferred).
    """

    estimates: dict
    notes: dict
    per_run: pd.DataFrame
    cutoffs: tuple = ()

    def comparison(self) -> pd.DataFrame:
        """The comparison with the paper (comparison_table against PAPER_REFERENCE_VALUES, the
        paper's values as labelled references): quantity, description, paper_reported,
        measured, uncertainty, n, agree, note."""
        comp = comparison_table(self.estimates, PAPER_REFERENCE_VALUES)
        comp.insert(1, "description", comp["quantity"].map(quantity_descriptions(self.cutoffs)))
        comp = comp.rename(columns={"paper": "paper_reported"})
        comp["note"] = comp["quantity"].map(self.notes)
        return comp

    def table(self) -> pd.DataFrame:
        """Rows (quantity, value, err, n, method, note, paper_reported), the paper's value as a
        labelled reference (PAPER_REFERENCE_VALUES)."""
        return pd.DataFrame([dict(quantity=k, value=v.value, err=v.err, n=v.n, method=v.method,
                                  note=self.notes[k],
                                  paper_reported=PAPER_REFERENCE_VALUES.get(k, float("nan")))
                             for k, v in self.estimates.items()])


def used_runs(runs):
    """The steady runs that the analysis analysed (all steady runs without that column)."""
    r = _steady(runs)
    return r[r["analysed"].astype(bool)] if "analysed" in r else r


RUMPF_FITS = ("mean", "origin")


def global_fits(runs, cutoffs=DEFAULT_CUTOFFS, phi=None, mu_s=None,
                gdot_max=1.6, rumpf_fit="mean") -> CampaignFits:
    """All global fits from the per-run table (tables/runs.csv columns), each attempted on its
    own: one that the runs cannot support (NOT_FITTED) is NaN with the reason, the others go on.

    Runs used: steady and analysed. mu0, dmu_over_I0: calibrate_mu_of_I. k_umax, k_Hc_<c>:
    tau_c_star = k Bo_g through the origin over the cohesive runs (Bo_g > 0), runs without a
    tau_c_star skipped. k_rumpf_Z, k_rumpf_Zc: rumpf_k over the same runs, μ_s = the calibrated
    μ0 unless ``mu_s``; φ = each run's phi_bulk unless ``phi`` (the paper's constant 0.82, say);
    ``rumpf_fit``: "mean" (the mean over runs of μ_s φ Z/π, the default) or "origin" (τ_c* =
    k Bo_g through the origin, as the other τ_c routes: the paper does not say which).
    lambda_slip: fit_slip_length over all used runs, γ̇_b/√(g/d) < gdot_max.
    """
    if rumpf_fit not in RUMPF_FITS:
        raise ValueError(f"rumpf_fit must be one of {RUMPF_FITS}, got {rumpf_fit!r}")
    used = used_runs(runs)
    est, notes = {}, {}

    def attempt(key, fn):
        try:
            est[key], notes[key] = fn(), ""
        except NOT_FITTED as exc:
            est[key] = Estimate(float("nan"), float("nan"), 0, "not fitted")
            notes[key] = f"not fitted: {exc}"

    try:
        cal = calibrate_mu_of_I(used)
        est["mu0"], est["dmu_over_I0"] = cal.mu0, cal.dmu_over_I0
        notes["mu0"] = notes["dmu_over_I0"] = ""
    except NOT_FITTED as exc:
        for k in ("mu0", "dmu_over_I0"):
            est[k] = Estimate(float("nan"), float("nan"), 0, "not fitted")
            notes[k] = f"not fitted: {exc}"
    mu0, dmu = est["mu0"].value, est["dmu_over_I0"].value
    coh = used[used["Bo_g"] > 0]
    bog = coh["Bo_g"].to_numpy(float)
    per_run = pd.DataFrame({"run_id": coh["run_id"], "theta_deg": coh["theta_deg"],
                            "Bo_g": coh["Bo_g"]})
    methods = [("umax", "u_max")] + [(f"Hc_{c:g}", c) for c in cutoffs]
    for name, method in methods:
        per_run[f"tau_c_star_{name}"] = (tau_c_star_per_run(coh, mu0, dmu, method, phi)
                                         if math.isfinite(mu0) and len(coh) else np.nan)
    ms = mu0 if mu_s is None else float(mu_s)
    ph = coh["phi_bulk"].to_numpy(float) if phi is None else float(phi)
    for z in ("Z", "Zc"):
        per_run[f"k_rumpf_{z}"] = (model.rumpf_richefeu(ms, ph, coh[z].to_numpy(float))
                                   if len(coh) else [])
    for name, _ in methods:
        attempt(f"k_{name}",
                lambda name=name: fit_through_origin(bog, per_run[f"tau_c_star_{name}"]
                                                     .to_numpy(float)))
    for z in ("Z", "Zc"):
        if rumpf_fit == "mean":
            attempt(f"k_rumpf_{z}", lambda z=z: rumpf_k(coh[z].to_numpy(float), ph, ms))
        else:
            attempt(f"k_rumpf_{z}", lambda z=z: fit_through_origin(
                bog, np.asarray(per_run[f"k_rumpf_{z}"], float) * bog))
    attempt("lambda_slip", lambda: fit_slip_length(used["gdot_b_star"], used["u_slip_star"],
                                                   gdot_max))
    return CampaignFits(est, notes, per_run, tuple(float(c) for c in cutoffs))


def quantity_descriptions(cutoffs) -> dict:
    """{key of CampaignFits.estimates: what it is, with the paper's equation or figure}."""
    out = {
        "mu0": "mu0 of mu(I) = mu0 + (dmu/I0) I (Fig. 9b)",
        "dmu_over_I0": "dmu/I0 of mu(I) (Fig. 9b)",
        "k_umax": "tau_c/(F_c/d) from u_max matching (Sec. V B)",
        "k_rumpf_Z": "Rumpf-Richefeu with Z, eq. (19)",
        "k_rumpf_Zc": "Rumpf-Richefeu with Z_c, eq. (19)",
        "lambda_slip": "slip length lambda_slip/d (Sec. V E)",
    }
    for c in cutoffs:
        out[f"k_Hc_{c:g}"] = f"tau_c/(F_c/d) from H_c matching, cutoff {c:g} (eq. 18)"
    return out


def local_coulomb_tables(runs, profiles, I_targets) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The local Coulomb fits (:func:`local_coulomb`) at each Bo_g of the steady, analysed runs.

    runs: the per-run table (run_id, Bo_g, regime, analysed); profiles: {run_id: that run's
    layer profile table (columns I, P_over_star, tau_over_star, in m g/d)}; a run without a
    usable profile is skipped. Returns (fits, points): fits has one row per (Bo_g, I target):
    Bo_g, I, mu, mu_err, tau_c_star, tau_c_star_err, n, note; points one row per crossing of a
    run's I profile with a target: Bo_g, run_id, I, P_star, tau_star.
    """
    fit_rows, point_rows = [], []
    targets = [float(t) for t in I_targets]
    for b, grp in used_runs(runs).groupby("Bo_g"):
        prof = []
        for rid in grp["run_id"]:
            pr = profiles[rid]
            if not len(pr) or not {"I", "P_over_star", "tau_over_star"} <= set(pr.columns):
                continue
            prof.append((pr["I"].to_numpy(float), pr["P_over_star"].to_numpy(float),
                         pr["tau_over_star"].to_numpy(float)))
            for t in targets:
                P, tau = crossings(*prof[-1], t)
                point_rows += [dict(Bo_g=b, run_id=rid, I=t, P_star=p_, tau_star=q_)
                               for p_, q_ in zip(P, tau)]
        for fit in local_coulomb(prof, targets):
            fit_rows.append(dict(Bo_g=b, I=fit.I, mu=fit.mu.value, mu_err=fit.mu.err,
                                 tau_c_star=fit.tau_c.value, tau_c_star_err=fit.tau_c.err,
                                 n=fit.n, note=fit.reason))
    return (pd.DataFrame(fit_rows, columns=["Bo_g", "I", "mu", "mu_err", "tau_c_star",
                                            "tau_c_star_err", "n", "note"]),
            pd.DataFrame(point_rows, columns=["Bo_g", "run_id", "I", "P_star", "tau_star"]))


#: The trends the paper reports (Secs. IV–V, Figs. 6–8, 14–15), as (key, measured column, regressors,
#: coefficient tested, runs used, the paper's sign, description). Runs used: "all" steady runs,
#: "Bo0" (Bo_g = 0 only) or "cohesive" (Bo_g > 0 only: Fig. 14 shows Z and Z_c of cohesive runs;
#: Z_c is 0 by definition without adhesion). The paper's signs are reference values for the
#: trends table only; nothing is fitted towards them.
PAPER_TRENDS = (
    ("sigma_vs_Bo", "sigma_eta_star", ("Bo_g", "theta_deg"), "Bo_g", "all", +1,
     "surface roughness sigma/d grows with Bo_g (Fig. 6b)"),
    ("l_x_vs_theta_Bo0", "l_x_star", ("theta_deg",), "theta_deg", "Bo0", +1,
     "correlation length l_x/d grows with theta at Bo_g = 0 (Fig. 7b)"),
    ("l_x_vs_Bo", "l_x_star", ("Bo_g", "theta_deg"), "Bo_g", "all", -1,
     "l_x/d falls with Bo_g (Fig. 8)"),
    ("Z_vs_Bo", "Z", ("Bo_g", "theta_deg"), "Bo_g", "cohesive", +1,
     "Z grows with Bo_g (Fig. 14)"),
    ("Z_vs_theta", "Z", ("Bo_g", "theta_deg"), "theta_deg", "cohesive", -1,
     "Z falls with theta (Fig. 14)"),
    ("Zc_vs_theta", "Zc", ("Bo_g", "theta_deg"), "theta_deg", "cohesive", +1,
     "Z_c grows with theta (Fig. 14)"),
    ("u_slip_vs_theta", "u_slip_star", ("Bo_g", "theta_deg"), "theta_deg", "all", +1,
     "u_slip/sqrt(gd) grows with theta (Fig. 15a)"),
    ("u_slip_vs_Bo", "u_slip_star", ("Bo_g", "theta_deg"), "Bo_g", "all", -1,
     "u_slip/sqrt(gd) falls with Bo_g (Fig. 15a)"),
    ("gdot_b_vs_theta", "gdot_b_star", ("Bo_g", "theta_deg"), "theta_deg", "all", +1,
     "gdot_b/sqrt(g/d) grows (linearly) with theta (Fig. 15b)"),
)
_SUBSETS = {"all": lambda r: r, "Bo0": lambda r: r[r["Bo_g"] == 0],
            "cohesive": lambda r: r[r["Bo_g"] > 0]}


def linear_slopes(y, X):
    """Ordinary least squares y = b0 + Σ_k b_k X[:, k]; returns (b (p+1,), stderr (p+1,), n).

    y: (n,), X: (n, p); rows with a non-finite value are dropped. Standard errors from
    s² (AᵀA)⁻¹ with s² = RSS/(n − p − 1) (the usual OLS estimate; between-run scatter, not the
    per-run errors, sets them). Needs n ≥ p + 2 and regressors that are not collinear, else a
    ValueError naming what is missing.
    """
    y, X = np.asarray(y, float), np.asarray(X, float)
    X = X.reshape(len(y), 1 if X.ndim == 1 else X.shape[1])  # (n, p), n = 0 included
    ok = np.isfinite(y) & np.all(np.isfinite(X), axis=1)
    y, X = y[ok], X[ok]
    n, p = X.shape
    if n < p + 2:
        raise ValueError(f"a fit on {p} regressor(s) needs >= {p + 2} runs, got {n}")
    A = np.column_stack([np.ones(n), X])
    if np.linalg.matrix_rank(A) < p + 1:
        raise ValueError("the regressors do not vary independently over these runs")
    b, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ b
    s2 = float(resid @ resid) / (n - p - 1)
    cov = s2 * np.linalg.inv(A.T @ A)
    return b, np.sqrt(np.diag(cov)), n


def trend_table(runs, trends=PAPER_TRENDS, n_sigma=2.0, geometry=None) -> pd.DataFrame:
    """The sign of each trend of ``trends`` measured over the steady runs of ``runs``.

    Runs used: steady and analysed (as for global_fits). The paper's trends are at one layer
    depth, so when ``runs`` has a ``geometry`` column only
    one geometry is used: ``geometry``, or by default the one with the most steady runs. For
    each trend: OLS (linear_slopes) of the measured column on the regressors (Bo_g and θ in
    degrees, so a slope is a partial slope at fixed θ, or at fixed Bo_g) over the trend's
    subset of those runs. Columns: trend, description, paper_sign, geometry, slope (units of the
    column per unit of Bo_g, or per degree), slope_err (1σ), n, verdict: "agrees" (paper's
    sign, |slope| > n_sigma·err), "same sign, not resolved", "opposite sign, not resolved",
    "opposite" (the other sign, resolved), or "not fitted: <reason>".
    """
    r = used_runs(runs)
    if "geometry" in r and len(r):
        geometry = geometry if geometry is not None else r["geometry"].value_counts().index[0]
        r = r[r["geometry"] == geometry]
    rows = []
    for key, col, regs, coef, subset, sign, text in trends:
        sel = _SUBSETS[subset](r)
        row = dict(trend=key, description=text, paper_sign=sign, geometry=geometry,
                   slope=np.nan, slope_err=np.nan, n=0, verdict="")
        try:
            if col not in sel:
                raise ValueError(f"no column {col}")
            b, e, n = linear_slopes(sel[col].to_numpy(float),
                                    sel[list(regs)].to_numpy(float))
            k = 1 + list(regs).index(coef)
            row.update(slope=float(b[k]), slope_err=float(e[k]), n=int(n))
            same = np.sign(b[k]) == sign
            resolved = abs(b[k]) > n_sigma * e[k]
            row["verdict"] = ("agrees" if same and resolved else
                              "same sign, not resolved" if same else
                              "opposite" if resolved else "opposite sign, not resolved")
        except ValueError as exc:
            row["verdict"] = f"not fitted: {exc}"
        rows.append(row)
    return pd.DataFrame(rows, columns=["trend", "description", "paper_sign", "geometry", "slope",
                                       "slope_err", "n", "verdict"])


def comparison_table(measured: Mapping, paper: Mapping[str, float]) -> pd.DataFrame:
    """Rows (quantity, paper, measured, uncertainty, n, agree) for every key of ``measured``.

    measured: {quantity: Estimate or (value, err)}; paper: {quantity: paper's value}, passed
    by the caller (e.g. PAPER_REFERENCE_VALUES). agree = |measured − paper| ≤ 2 uncertainty,
    None where there is nothing to compare (the quantity not measured, or no paper value).
    """
    rows = []
    for q, m in measured.items():
        v, e, n = (m.value, m.err, m.n) if isinstance(m, Estimate) else (m[0], m[1], np.nan)
        p = float(paper.get(q, np.nan))
        comparable = bool(np.isfinite(v) and np.isfinite(e) and np.isfinite(p))
        rows.append(dict(quantity=q, paper=p, measured=float(v), uncertainty=float(e), n=n,
                         agree=bool(abs(v - p) <= 2 * e) if comparable else None))
    return pd.DataFrame(rows, columns=["quantity", "paper", "measured", "uncertainty", "n", "agree"])


def _published_counts(folder):
    """(runs done, runs in all) of the campaign.csv in ``folder`` (a pathlib.Path), or None if
    it has none."""
    campaign = folder / "campaign.csv"
    if not campaign.exists():
        return None
    status = pd.read_csv(campaign)["status"]
    return int((status == "done").sum()), len(status)


def paper_scale_column(quantities, published_dir) -> tuple[list, str]:
    """chuteflow's own value of each quantity at the paper's scale, from a published campaign.

    ``published_dir`` (published/paper, written by ``snakemake publish``): its ``campaign.csv``
    (one row per run, ``status``) and, once its fits are published,
    ``tables/paper_comparison.csv`` (columns quantity, measured, uncertainty; the same
    quantities and units as this table: μ0 and Δμ/I0 dimensionless, k = τ_c/(F_c/d), λ_slip in
    d). Returns (one text per quantity: "value ± err", "not measured" where the published table
    has no finite value, each followed by "(k of n runs)" while the campaign.csv beside it has
    runs not done; the note on where they come from). Before the campaign's table exists every
    entry reads "not yet published" with the count of runs published so far.
    """
    from pathlib import Path
    quantities = list(quantities)
    if published_dir is None:
        return [None] * len(quantities), ""
    folder = Path(published_dir)
    table = folder / "tables" / "paper_comparison.csv"
    counts = _published_counts(folder)
    if not table.exists():
        note = (f"not yet published ({counts[0]} of {counts[1]} runs in {folder})" if counts
                else f"not yet published (no campaign in {folder})")
        return [note] * len(quantities), note
    pub = pd.read_csv(table).set_index("quantity")
    # a campaign still being made: its table is a partial one, and says from how many runs
    partial = f" ({counts[0]} of {counts[1]} runs)" if counts and counts[0] < counts[1] else ""
    out = []
    for q in quantities:
        if q in pub.index and np.isfinite(pub.at[q, "measured"]):
            out.append(f"{pub.at[q, 'measured']:.4g} ± {pub.at[q, 'uncertainty']:.2g}{partial}")
        else:
            out.append(f"not measured{partial}")
    return out, f"chuteflow at the paper's scale: {table}{partial}"


def annotate_comparison(comparison: pd.DataFrame, paper_scale_from=None, expected=None):
    """The comparison table with what to expect beside each number (a new frame) and the
    sentence that describes the added columns.

    paper_scale_from: a published campaign at the paper's scale (:func:`paper_scale_column`):
    column ``chuteflow_paper_scale``. expected: {quantity: one clause saying whether this
    preset's layer is expected to give the paper's value, and why}: column ``expected_here``;
    a quantity the table does not have is refused (ValueError, naming it).
    """
    out = comparison.copy()
    intro = ""
    if paper_scale_from is not None:
        out["chuteflow_paper_scale"], where = paper_scale_column(out["quantity"], paper_scale_from)
        intro += (" `chuteflow_paper_scale`: chuteflow's value on the paper's layer and box, "
                  f"from the published campaign ({where}).")
    if expected:
        unknown = sorted(set(expected) - set(out["quantity"]))
        if unknown:
            raise ValueError(f"fits.expected names quantities the comparison table does not "
                             f"have: {unknown} (it has: {list(out['quantity'])})")
        out["expected_here"] = out["quantity"].map(dict(expected))
        intro += (" `expected_here`: whether this preset's layer is expected to give the "
                  "paper's value, and why (the evidence: docs/results.md).")
    return out, intro
