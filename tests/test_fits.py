"""Tests of the global fits (chuteflow.fits) on synthetic inputs with known answers."""
import inspect

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from chuteflow import fits, model

# chosen truths, deliberately different from the paper's values
MU0, S = 0.24, 0.9
K_UMAX, K_HC, LAMBDA = 0.07, {0.01: 0.13, 0.007: 0.115, 0.005: 0.095}, 1.8


def synthetic_runs():
    """Per-run table built with model.py from known μ(I), k's and λ_slip."""
    rows = []
    for i, th in enumerate([16.0, 18.0, 20.0, 22.0, 23.0]):
        mu = np.tan(np.radians(th))
        rows.append(dict(theta_deg=th, Bo_g=0.0, regime="steady", I_mid=(mu - MU0) / S, H_star=62.0,
                         phi_bulk=0.82, gdot_b_star=0.3 + 0.2 * i, Z=3.0, Zc=0.0))
    for j, bog in enumerate([5.0, 15.0, 30.0, 45.0]):
        for i, th in enumerate([20.0, 22.0, 24.0, 26.0]):
            H, phi, us = 55.0 + 2 * i + j, 0.80 + 0.01 * i, 0.2 + 0.15 * i
            t = np.radians(th)
            K1, K2 = model.K1_K2(t, MU0, S, phi, H, K_UMAX * bog)
            row = dict(theta_deg=th, Bo_g=bog, regime="steady", H_star=H, phi_bulk=phi, u_slip_star=us,
                       u_max_star=float(model.u_max(K1, K2, us / np.sqrt(H))) * np.sqrt(H),
                       Z=3.1 + 0.05 * j - 0.02 * i, Zc=0.9 + 0.1 * i, gdot_b_star=us / LAMBDA)
            for c, k in K_HC.items():
                row[f"Hc_star_{c:g}"] = float(model.plug_thickness(t, MU0, phi, k * bog))
            rows.append(row)
    runs = pd.DataFrame(rows)
    runs.loc[runs.Bo_g == 0, "u_slip_star"] = runs.loc[runs.Bo_g == 0, "gdot_b_star"] * LAMBDA
    # above the bound: not Navier-Robin
    runs = pd.concat([runs, pd.DataFrame([dict(theta_deg=25.0, Bo_g=0.0, regime="steady", I_mid=np.nan,
                                               gdot_b_star=2.5, u_slip_star=9.0)])], ignore_index=True)
    runs["run_id"] = [f"run{k}" for k in range(len(runs))]
    return runs


def test_fits_recover_tau_c_and_k_exactly():
    runs = synthetic_runs()
    res = fits.global_fits(runs).estimates
    assert res["mu0"].value == pytest.approx(MU0, rel=1e-10)
    assert res["dmu_over_I0"].value == pytest.approx(S, rel=1e-10)
    coh = runs[runs.Bo_g > 0]
    tau = fits.tau_c_star_per_run(coh, MU0, S, "u_max")
    np.testing.assert_allclose(tau, K_UMAX * coh.Bo_g, rtol=1e-8)
    assert res["k_umax"].value == pytest.approx(K_UMAX, rel=1e-8) and res["k_umax"].err < 1e-8
    assert res["k_umax"].n == 16
    for c, k in K_HC.items():
        np.testing.assert_allclose(fits.tau_c_star_per_run(coh, MU0, S, c), k * coh.Bo_g, rtol=1e-12)
        assert res[f"k_Hc_{c:g}"].value == pytest.approx(k, rel=1e-10) and res[f"k_Hc_{c:g}"].n == 16
    assert res["lambda_slip"].value == pytest.approx(LAMBDA, rel=1e-10) and res["lambda_slip"].n == 21
    for z in ["Z", "Zc"]:  # μ_s = calibrated μ0, measured φ
        assert res[f"k_rumpf_{z}"].value == pytest.approx(np.mean(MU0 * coh.phi_bulk * coh[z] / np.pi), rel=1e-10)
    assert set(res) == set(fits.PAPER_REFERENCE_VALUES)


def test_runs_without_a_solution_or_not_steady_are_skipped():
    runs = synthetic_runs()
    bad = runs[runs.Bo_g == 30].iloc[[0]].copy()
    bad["u_max_star"] *= 10.0           # faster than the cohesionless flow: no root
    bad["Hc_star_0.01"] = np.nan          # no plug detected
    acc = runs[runs.Bo_g == 45].iloc[[0]].copy()
    acc["regime"], acc["u_max_star"], acc["Hc_star_0.01"] = "accelerating", 1e3, 1e3
    zero = runs[runs.Bo_g == 15].iloc[[0]].copy()
    zero["Hc_star_0.01"] = 0.0            # no plug-like difference: a bound, not tau_c = 0
    runs = pd.concat([runs, bad, acc, zero], ignore_index=True)
    assert np.isnan(fits.tau_c_star_per_run(bad, MU0, S, "u_max")).all()
    assert np.isnan(fits.tau_c_star_per_run(zero, MU0, S, 0.01)).all()
    res = fits.global_fits(runs).estimates
    assert res["k_umax"].value == pytest.approx(K_UMAX, rel=1e-8) and res["k_umax"].n == 17
    assert res["k_Hc_0.01"].value == pytest.approx(K_HC[0.01], rel=1e-10) and res["k_Hc_0.01"].n == 16
    assert res["k_Hc_0.007"].n == 18


def test_a_fit_the_runs_cannot_support_is_not_fitted_and_the_others_go_on():
    runs = synthetic_runs()
    no_bo0 = runs[runs.Bo_g > 0]  # no Bo_g = 0 run: no μ(I), so no τ_c route either
    res = fits.global_fits(no_bo0)
    for key in ("mu0", "dmu_over_I0", "k_umax", "k_Hc_0.01", "k_rumpf_Z"):
        assert np.isnan(res.estimates[key].value) and res.notes[key].startswith("not fitted")
    assert res.estimates["lambda_slip"].value == pytest.approx(LAMBDA, rel=1e-10)
    assert res.notes["lambda_slip"] == ""
    table = res.table()
    assert list(table["quantity"]) == list(res.estimates)
    assert table.set_index("quantity").loc["mu0", "paper_reported"] == \
        fits.PAPER_REFERENCE_VALUES["mu0"]
    # not-analysed runs are left out like unsteady ones
    half = runs.assign(analysed=runs.Bo_g != 45)
    assert fits.global_fits(half).estimates["k_umax"].n == 12


def test_a_coding_error_is_not_reported_as_not_fitted():
    """Only what a fit raises for too few runs (ValueError, RuntimeError) is "not fitted"; a
    missing column is a bug and must stop the fits."""
    with pytest.raises(KeyError):
        fits.global_fits(synthetic_runs().drop(columns=["Z"]))


def test_local_coulomb_tables_recover_a_known_coulomb_line():
    """Three runs at one Bo_g whose layers satisfy τ = 0.4 P + 0.3 (m g/d) exactly, with I(y)
    crossing each target once: the fit gives μ = 0.4 and τ_c = 0.3, one point per run and
    target, and a run without a profile is skipped."""
    runs = pd.DataFrame(dict(run_id=["a", "b", "c", "d"], Bo_g=5.0, regime="steady",
                             analysed=True, theta_deg=[24.0, 26.0, 28.0, 30.0]))
    profiles = {}
    for k, rid in enumerate("abc"):
        P = np.linspace(10.0, 0.5, 20) * (1 + 0.3 * k)
        I = np.linspace(0.01, 0.3, 20) * (1 + 0.1 * k)
        profiles[rid] = pd.DataFrame(dict(I=I, P_over_star=P, tau_over_star=0.4 * P + 0.3))
    profiles["d"] = pd.DataFrame(dict(I=[], P_over_star=[], tau_over_star=[]))
    local, points = fits.local_coulomb_tables(runs, profiles, [0.1, 0.2])
    assert list(local["I"]) == [0.1, 0.2]
    np.testing.assert_allclose(local["mu"], 0.4, rtol=1e-10)
    np.testing.assert_allclose(local["tau_c_star"], 0.3, rtol=1e-10)
    assert len(points) == 6 and set(points["run_id"]) == {"a", "b", "c"}


def _coverage(weighted, draws=1000, seed=7):
    rng = np.random.default_rng(seed)
    mu = np.tan(np.radians(np.linspace(16, 24, 25)))
    I_true = (mu - MU0) / S
    I_err = rng.uniform(0.002, 0.008, mu.size)
    est, err = [], []
    for _ in range(draws):
        f = fits.fit_mu_of_I(I_true + rng.normal(0.0, I_err), mu, I_err if weighted else None)
        est.append([f.mu0.value, f.dmu_over_I0.value])
        err.append([f.mu0.err, f.dmu_over_I0.err])
        assert f.n == mu.size
    est, err = np.array(est), np.array(err)
    return np.mean(np.abs(est - [MU0, S]) <= 2 * err, axis=0), est, err


def test_mu_of_I_weighted_errors_have_nominal_size_and_coverage():
    cover, est, err = _coverage(weighted=True)
    assert np.all((cover > 0.93) & (cover < 0.97)), cover
    # the stated error is the scatter of the estimate over draws
    np.testing.assert_allclose(est.std(axis=0), err.mean(axis=0), rtol=0.1)
    np.testing.assert_allclose(est.mean(axis=0), [MU0, S], atol=0.2 * err.mean(axis=0).max())


def test_mu_of_I_unweighted_coverage_follows_student_t():
    cover, _, _ = _coverage(weighted=False)
    expected = 2 * stats.t.cdf(2.0, 25 - 2) - 1  # residual-scaled errors
    np.testing.assert_allclose(cover, expected, atol=0.025)


def test_mu_of_I_weights_suppress_an_uncertain_outlier():
    mu = np.tan(np.radians(np.arange(16.0, 24.0)))
    I = (mu - MU0) / S
    I[3] += 0.05
    err = np.full(I.size, 1e-3)
    err[3] = 1.0
    f = fits.fit_mu_of_I(I, mu, err)
    assert f.mu0.value == pytest.approx(MU0, rel=1e-5) and f.dmu_over_I0.value == pytest.approx(S, rel=1e-5)
    g = fits.fit_mu_of_I(I, mu)  # unweighted: the outlier biases the fit
    assert abs(g.mu0.value - MU0) > 1e-3


def test_mu_of_I_needs_three_runs():
    with pytest.raises(ValueError, match=">= 3"):
        fits.fit_mu_of_I([0.05, 0.1], [0.3, 0.35])


def test_slip_length_bound_excludes_outliers():
    g = np.linspace(0.3, 2.4, 15)
    u = LAMBDA * g
    u[g >= 1.6] = 0.5 * g[g >= 1.6] + 3.0  # beyond the Navier-Robin regime
    f = fits.fit_slip_length(g, u)
    assert f.value == pytest.approx(LAMBDA, rel=1e-12) and f.n == int(np.sum(g < 1.6))
    assert abs(fits.fit_slip_length(g, u, gdot_max=3.0).value - LAMBDA) > 0.1


def test_through_origin_error_matches_scatter():
    rng = np.random.default_rng(3)
    x = np.linspace(1, 50, 12)
    ks = [fits.fit_through_origin(x, 0.1 * x + rng.normal(0, 0.2, x.size), np.full(x.size, 0.2)) for _ in range(500)]
    v, e = np.array([k.value for k in ks]), np.array([k.err for k in ks])
    np.testing.assert_allclose(e, 0.2 / np.sqrt(np.sum(x**2)), rtol=1e-6)  # analytic σ_k
    assert 0.93 < np.mean(np.abs(v - 0.1) <= 2 * e) < 0.97
    with pytest.raises(ValueError):
        fits.fit_through_origin([1.0, np.nan], [0.1, 0.2])


def test_rumpf_k_mean_and_standard_error():
    Z = np.array([3.0, 3.2, 3.5, 2.9, 3.3])
    phi = np.array([0.81, 0.82, 0.83, 0.80, 0.82])
    k = 0.25 * phi * Z / np.pi
    f = fits.rumpf_k(Z, phi, 0.25)
    assert f.value == pytest.approx(k.mean(), rel=1e-14)
    assert f.err == pytest.approx(k.std(ddof=1) / np.sqrt(k.size), rel=1e-12) and f.n == 5
    const = fits.rumpf_k(np.full(4, 3.2), 0.82, 0.25)
    assert round(const.value, 2) == 0.21 and const.err == pytest.approx(0.0, abs=1e-16)


def eq23_profile(theta_deg, tau_c_rgd, depths):
    """I(y), P(y), τ(y) of a run from eqs. (2), (3), (5): μ(I) = tan θ − τ_c/P, I ≥ 0 (plug)."""
    t = np.radians(theta_deg)
    P, tau = model.overburden(0.82, t, depths)
    I = np.clip(model.I_of_mu(np.tan(t) - tau_c_rgd / P, MU0, S), 0.0, None)
    return I, P, tau


def test_local_coulomb_recovers_mu_and_tau_c_from_eq2_eq3_profiles():
    tau_c_star = 3.0
    tau_c = np.pi / 4 * tau_c_star  # in ρ g d
    targets = np.array([0.03, 0.07, 0.1])
    profiles, n_expected = [], np.zeros(targets.size, int)
    for th in [19.0, 21.0, 23.0, 25.0, 27.0]:
        t = np.radians(th)
        # layers every d, plus the depths where I hits each target (eq. 3 solved for P)
        excess = np.tan(t) - model.mu_of_I(targets, MU0, S)
        hit = np.where(excess > 0, tau_c / excess / (0.82 * np.cos(t)), np.inf)
        n_expected += hit < 60
        depths = np.sort(np.concatenate([np.arange(0.5, 60.0), hit[hit < 60]]))[::-1]  # bottom first
        profiles.append(eq23_profile(th, tau_c, depths))
    res = fits.local_coulomb(profiles, targets)
    for r, It in zip(res, targets):
        assert r.reason == "" and r.n >= 3 and r.I == It
        assert r.mu.value == pytest.approx(MU0 + S * It, rel=1e-10)
        assert r.tau_c.value == pytest.approx(tau_c, rel=1e-10)  # units of ρ g d, i.e. (π/4) tau_c_star
    assert [r.n for r in res] == n_expected.tolist() == [5, 4, 4]


def test_local_coulomb_interpolates_between_layers():
    mu, tau_c = 0.4, 2.0
    y = np.arange(11.0)
    profiles = []
    for P_t, f, b, c in [(5.0, 0.2, 1.0, 0.7), (12.0, 0.5, 1.3, 0.2), (20.0, 0.7, 0.8, 0.9), (31.0, 0.9, 2.0, 1.1)]:
        yc = 4.0 + f
        profiles.append((0.2 + 0.01 * (yc - y), P_t + b * (yc - y), mu * P_t + tau_c + c * (yc - y)))
    (r,) = fits.local_coulomb(profiles, 0.2)
    assert r.n == 4 and r.mu.value == pytest.approx(mu, rel=1e-12) and r.tau_c.value == pytest.approx(tau_c, rel=1e-12)
    assert r.mu.err == pytest.approx(0.0, abs=1e-12)


def test_local_coulomb_too_few_points_reports_nan_and_reason():
    profiles = [eq23_profile(th, 1.0, np.arange(59.5, 0, -1.0)) for th in [20.0, 22.0]]
    (two, none) = fits.local_coulomb(profiles, [0.05, 5.0])
    assert two.n == 2 and np.isnan(two.mu.value) and np.isnan(two.tau_c.err) and "need >= 3" in two.reason
    assert none.n == 0 and np.isnan(none.tau_c.value) and none.reason


def test_comparison_table_uses_the_callers_paper_values():
    assert inspect.signature(fits.comparison_table).parameters["paper"].default is inspect.Parameter.empty
    measured = {"k_umax": fits.Estimate(0.083, 0.002, 12, "x"), "mu0": (0.30, 0.01), "other": (1.0, 0.1)}
    t = fits.comparison_table(measured, {"k_umax": 0.08, "mu0": 0.253})
    assert list(t.columns) == ["quantity", "paper", "measured", "uncertainty", "n", "agree"]
    assert t.agree.tolist() == [True, False, None]  # "other": no paper value, nothing to compare
    assert t.paper.iloc[0] == 0.08 and np.isnan(t.paper.iloc[2]) and t.n.iloc[0] == 12
    t2 = fits.comparison_table(measured, {"k_umax": 0.09, "mu0": 0.29})
    assert t2.agree.tolist() == [False, True, None]
    # a quantity that could not be fitted neither agrees nor disagrees
    t3 = fits.comparison_table({"mu0": fits.Estimate(float("nan"), float("nan"), 0, "x")},
                               {"mu0": 0.253})
    assert t3.agree.tolist() == [None]


def test_every_fitted_quantity_has_a_paper_reference_and_a_description():
    """The comparison table can label every fit: each key global_fits returns has the paper's
    value (a labelled reference) and a description citing the paper."""
    res = fits.global_fits(synthetic_runs())
    desc = fits.quantity_descriptions(res.cutoffs)
    for key in res.estimates:
        assert key in fits.PAPER_REFERENCE_VALUES, key
        assert "(" in desc[key] and ")" in desc[key], key  # e.g. "(Fig. 9b)", "eq. (19)"
    comp = res.comparison()
    assert comp["paper_reported"].tolist() == [fits.PAPER_REFERENCE_VALUES[k]
                                               for k in comp["quantity"]]


# ---------------------------------------------------------------- trends (Secs. IV–V)
def test_linear_slopes_recover_partial_slopes_and_their_errors():
    rng = np.random.default_rng(3)
    bog = np.repeat([0.0, 5.0, 10.0, 20.0], 6)
    theta = np.tile([18.0, 20.0, 22.0, 24.0, 26.0, 28.0], 4) + 0.3 * bog  # correlated, as in a
    noise = 0.05                                                          # phase diagram
    y = 0.5 + 0.02 * bog - 0.01 * theta + rng.normal(0, noise, bog.size)
    b, e, n = fits.linear_slopes(y, np.c_[bog, theta])
    assert n == 24
    # on average the OLS standard errors are the spread of the estimates over noise draws
    fits_ = [fits.linear_slopes(0.5 + 0.02 * bog - 0.01 * theta
                                + rng.normal(0, noise, bog.size), np.c_[bog, theta])
             for _ in range(400)]
    est = np.array([f[0] for f in fits_])
    errs = np.array([f[1] for f in fits_])
    np.testing.assert_allclose(est.mean(0), [0.5, 0.02, -0.01], atol=3 * est.std(0).max() / 20)
    np.testing.assert_allclose(errs.mean(0), est.std(0), rtol=0.1)
    assert np.all(e > 0)
    # exact data: exact slopes
    b, e, _ = fits.linear_slopes(1.0 + 2.0 * bog + 3.0 * theta, np.c_[bog, theta])
    np.testing.assert_allclose(b, [1.0, 2.0, 3.0], rtol=1e-9)


def test_linear_slopes_refuse_too_few_or_collinear_runs():
    with pytest.raises(ValueError, match="needs >= 4 runs, got 3"):
        fits.linear_slopes([1.0, 2.0, 3.0], np.c_[[0, 1, 2.0], [3, 1, 2.0]])
    with pytest.raises(ValueError, match="independently"):
        fits.linear_slopes([1.0, 2.0, 3.0, 4.0], np.c_[[0, 1, 2, 3.0], [0, 2, 4, 6.0]])
    # no run at all (a campaign with nothing steady yet): the same message, not a shape error
    with pytest.raises(ValueError, match="needs >= 4 runs, got 0"):
        fits.linear_slopes(np.empty(0), np.empty((0, 2)))
    with pytest.raises(ValueError, match="needs >= 3 runs, got 0"):
        fits.linear_slopes(np.empty(0), np.empty(0))


def test_trend_table_verdicts_on_synthetic_runs():
    bog = np.repeat([0.0, 5.0, 10.0], 4)
    theta = np.tile([20.0, 22.0, 24.0, 26.0], 3)
    wiggle = np.tile([0.01, -0.01, -0.01, 0.01], 3)
    runs = pd.DataFrame(dict(
        Bo_g=bog, theta_deg=theta, regime="steady",
        sigma_eta_star=0.5 + 0.03 * bog + wiggle,          # grows with Bo_g: agrees
        l_x_star=3.0 + 0.1 * (theta - 20) * (bog == 0) + 0.2 * bog + wiggle,  # l_x(Bo) wrong
        Z=3.0 + 0.0 * bog + wiggle,                        # no Bo_g trend at all
        Zc=1.0 + 0.01 * theta, u_slip_star=np.nan, gdot_b_star=0.1 * theta + wiggle))
    runs.loc[0, "regime"] = "no_flow"   # not steady: left out
    runs["geometry"] = "main"
    deep = runs.iloc[:3].assign(geometry="deep", sigma_eta_star=-50.0)  # another layer: left out
    t = fits.trend_table(pd.concat([runs, deep], ignore_index=True)).set_index("trend")
    assert set(t["geometry"]) == {"main"}
    assert t.loc["sigma_vs_Bo", "verdict"] == "agrees"
    assert t.loc["sigma_vs_Bo", "slope"] == pytest.approx(0.03, abs=1e-3)
    assert t.loc["sigma_vs_Bo", "n"] == 11
    assert t.loc["l_x_vs_theta_Bo0", "verdict"] == "agrees" and t.loc["l_x_vs_theta_Bo0", "n"] == 3
    assert t.loc["l_x_vs_Bo", "verdict"] == "opposite"
    assert t.loc["Z_vs_Bo", "verdict"] in ("same sign, not resolved", "opposite sign, not resolved")
    assert t.loc["Z_vs_Bo", "n"] == 8  # cohesive runs only
    assert t.loc["Zc_vs_theta", "verdict"] == "agrees"
    assert t.loc["gdot_b_vs_theta", "verdict"] == "agrees"
    assert t.loc["u_slip_vs_theta", "verdict"].startswith("not fitted: a fit on 2 regressor(s)")
    assert set(t["paper_sign"]) == {1, -1}


def test_rumpf_k_without_mu_s_says_so():
    with pytest.raises(ValueError, match="needs mu_s"):
        fits.rumpf_k([3.0, 3.2], 0.8, float("nan"))


def test_rumpf_k_through_the_origin_is_the_bo_g_squared_weighted_mean():
    """rumpf_fit="origin": τ_c* = k Bo_g by least squares through the origin, i.e. the mean of
    the per-run k_i = μ_s φ Z/π weighted by Bo_g²; "mean" (the default) their plain mean."""
    runs = synthetic_runs()
    coh = runs[runs.Bo_g > 0]
    for z in ("Z", "Zc"):
        k_i = MU0 * coh.phi_bulk * coh[z] / np.pi
        w = coh.Bo_g ** 2
        origin = fits.global_fits(runs, rumpf_fit="origin").estimates[f"k_rumpf_{z}"]
        assert origin.value == pytest.approx(float((k_i * w).sum() / w.sum()), rel=1e-10)
        assert origin.n == len(coh)
        mean = fits.global_fits(runs).estimates[f"k_rumpf_{z}"]
        assert mean.value == pytest.approx(float(k_i.mean()), rel=1e-10)
        if z == "Z":  # Z varies with Bo_g here (Z_c only with θ): the Bo_g weights matter
            assert origin.value != pytest.approx(mean.value, rel=1e-6)
    with pytest.raises(ValueError, match="rumpf_fit"):
        fits.global_fits(runs, rumpf_fit="median")


def test_paper_scale_column_says_not_yet_published_with_the_count(tmp_path):
    from chuteflow.fits import paper_scale_column
    pd.DataFrame({"run_id": ["a", "b", "c"], "status": ["done", "in progress", "not made"]}).to_csv(
        tmp_path / "campaign.csv", index=False)
    col, note = paper_scale_column(["mu0", "k_umax"], tmp_path)
    assert col == [f"not yet published (1 of 3 runs in {tmp_path})"] * 2
    assert note == col[0]
    col, note = paper_scale_column(["mu0"], tmp_path / "absent")
    assert col[0].startswith("not yet published (no campaign in")
    assert paper_scale_column(["mu0"], None) == ([None], "")


def test_paper_scale_column_reads_the_published_comparison(tmp_path):
    from chuteflow.fits import paper_scale_column
    (tmp_path / "tables").mkdir()
    pd.DataFrame({"quantity": ["mu0", "k_umax"], "measured": [0.2541, float("nan")],
                  "uncertainty": [0.0061, float("nan")]}).to_csv(
        tmp_path / "tables" / "paper_comparison.csv", index=False)
    col, note = paper_scale_column(["mu0", "k_umax", "lambda_slip"], tmp_path)
    assert col == ["0.2541 ± 0.0061", "not measured", "not measured"]
    assert str(tmp_path / "tables" / "paper_comparison.csv") in note
    # a campaign still being made says from how many runs its table is
    pd.DataFrame({"run_id": ["a", "b", "c"], "status": ["done", "in progress", "done"]}).to_csv(
        tmp_path / "campaign.csv", index=False)
    col, note = paper_scale_column(["mu0", "k_umax"], tmp_path)
    assert col == ["0.2541 ± 0.0061 (2 of 3 runs)", "not measured (2 of 3 runs)"]
    assert note.endswith("(2 of 3 runs)")


def test_annotate_comparison_adds_what_to_expect_and_refuses_an_unknown_quantity(tmp_path):
    from chuteflow.fits import annotate_comparison
    comp = pd.DataFrame({"quantity": ["mu0", "k_umax"], "measured": [0.24, 0.05]})
    out, intro = annotate_comparison(comp, tmp_path, {"mu0": "not expected to differ"})
    assert list(out.columns) == ["quantity", "measured", "chuteflow_paper_scale", "expected_here"]
    assert out["expected_here"].tolist()[0] == "not expected to differ"
    assert pd.isna(out["expected_here"].tolist()[1])
    assert out["chuteflow_paper_scale"].tolist() == [
        f"not yet published (no campaign in {tmp_path})"] * 2
    assert "expected_here" in intro and "chuteflow_paper_scale" in intro
    assert list(comp.columns) == ["quantity", "measured"]  # the input is left as it was
    unchanged, none = annotate_comparison(comp)
    assert none == "" and list(unchanged.columns) == ["quantity", "measured"]
    with pytest.raises(ValueError, match="k_Hc_0.02"):
        annotate_comparison(comp, None, {"k_Hc_0.02": "a typo"})
