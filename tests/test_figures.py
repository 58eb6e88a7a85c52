"""Figure functions on small synthetic tables: every figure draws (returns a Figure, saves PDF + PNG),
says NO DATA when its tables are missing or empty, and with data draws the expected artists.

The synthetic tables have the columns the workflow writes (tables/runs.csv, the per-run CSVs of
chuteflow.analysis.tables, the fits of workflow/scripts/fits.py); their values are made up.
"""
import importlib
import json
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

from chuteflow.figures import style  # noqa: E402

BOGS = (0.0, 15.0, 30.0)
THETAS = (20.0, 22.0, 24.0)
CUTOFFS = (0.01, 0.007, 0.005)
I_TARGETS = (0.05, 0.1, 0.15)
PAPER = {"mu0": 0.253, "dmu_over_I0": 1.027, "k_umax": 0.08, "k_Hc_0.01": 0.12, "k_Hc_0.007": 0.11,
         "k_Hc_0.005": 0.10, "k_rumpf_Z": 0.21, "k_rumpf_Zc": 0.067, "lambda_slip": 2.0}


def rid(theta, bog, e=0.0, geometry="main"):
    r = f"theta{theta:.1f}_bog{bog:g}_e{e:.2f}"
    return r if geometry == "main" else f"{r}_{geometry}"


def _run_row(theta, bog, rng):
    H = 20.0
    row = dict(theta_deg=theta, Bo_g=bog, run_id=rid(theta, bog), geometry="main", study="campaign",
               e=0.0,
               regime="steady", analysed=True, analysis_note="", H_star=H, phi_bulk=0.8,
               u_max_star=2.0 + theta / 10 - bog / 20, u_slip_star=0.3, gdot_b_star=0.5,
               I_mid=0.05 + (theta - 20) / 40, sigma_eta_star=0.5 + bog / 40, l_x_star=2.0 + theta / 20,
               Z=3.0 + bog / 50, Zc=0.5 + bog / 40, Z_std=0.1, Zc_std=0.1)
    for k in list(row):
        if isinstance(row[k], float) and k not in ("theta_deg", "Bo_g", "e"):
            row[k + "_err"] = 0.05 * abs(row[k])
    for c in CUTOFFS:
        hc = 0.0 if bog == 0 else 0.12 * bog * np.pi / 4 / ((np.tan(np.radians(theta)) - 0.25)
                                                          * 0.8 * np.cos(np.radians(theta)))
        row[f"Hc_star_{c:g}"] = min(hc, H) * (1 + rng.normal(0, 0.05))
        row[f"Hc_star_{c:g}_err"] = 0.3
        row[f"Hc_over_H_{c:g}"] = row[f"Hc_star_{c:g}"] / H
        row[f"Hc_over_H_{c:g}_err"] = 0.3 / H
    return row


def _profile(theta, bog, H=20.0):
    y = np.arange(H) + 0.5
    z = 1 - y / H
    V = 0.3 + 2 * (1 - z ** 1.5)
    I = 0.02 + 0.2 * (y / H) * (1 + (theta - 20) / 10)
    P = 0.8 * (H - y) * np.cos(np.radians(theta)) * 4 / np.pi
    tau = 0.8 * (H - y) * np.sin(np.radians(theta)) * 4 / np.pi
    return pd.DataFrame({"y_star": y, "y_over_H": y / H, "n_samples": 100, "V_star": V,
                         "V_star_err": 0.02, "phi": 0.8, "phi_err": 0.01, "gdot_star": 0.1, "I": I,
                         "dV_over_V": 0.1 * z, "P_over_star": P, "tau_over_star": tau})


def _snapshot(L=12.0, H=10.0, rng=None):
    xs, ys, rs, surf = [], [], [], []
    for j in range(int(H)):
        for i in range(int(L)):
            xs.append(i + 0.5 + 0.2 * rng.random())
            ys.append(j + 1.5)
            rs.append(0.45)
            surf.append(j == int(H) - 1)
    snap = pd.DataFrame({"x_star": xs, "y_star": ys, "r_star": rs, "glued": False, "surface": surf,
                         "vx_star": 1.0})
    glued = pd.DataFrame({"x_star": np.arange(L) + 0.5, "y_star": 0.5, "r_star": 0.5, "glued": True,
                          "surface": False, "vx_star": 0.0})
    return pd.concat([snap, glued], ignore_index=True)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """A small synthetic results tree; returns the figure inputs as the workflow passes them."""
    root = tmp_path_factory.mktemp("tables")
    rng = np.random.default_rng(1)
    rows = [_run_row(t, b, rng) for b in BOGS for t in THETAS]
    runs = pd.DataFrame(rows)
    (root / "tables").mkdir()
    runs.to_csv(root / "tables" / "runs.csv", index=False)
    files = {n: [] for n in ("profiles", "correlation", "eta_pdf", "snapshot")}
    for r in rows:
        d = root / "runs" / r["run_id"]
        d.mkdir(parents=True)
        _profile(r["theta_deg"], r["Bo_g"]).to_csv(d / "run_profiles.csv", index=False)
        rr = np.arange(0, 8.0)
        pd.DataFrame({"r_star": rr, "K_over_d2": np.exp(-rr / 2), "K_over_K1d": np.exp(-(rr - 1) / 2),
                      "n_pairs": 100}).to_csv(d / "run_correlation.csv", index=False)
        eta = np.linspace(-3, 3, 31)
        s = r["sigma_eta_star"]
        g = np.exp(-eta ** 2 / (2 * s * s)) / (s * np.sqrt(2 * np.pi))
        pd.DataFrame({"eta_star": eta, "pdf": g * (1 + rng.normal(0, 0.1, eta.size)),
                      "gaussian_fit": g}).to_csv(d / "run_eta_pdf.csv", index=False)
        _snapshot(rng=rng).to_csv(d / "run_snapshot.csv", index=False)
        (d / "run_snapshot.csv.json").write_text(json.dumps({"L_star": 12.0, "H_star": 10.0}))
        for n in files:
            files[n].append(str(d / f"run_{n}.csv"))
    fits_dir = root / "fits"
    fits_dir.mkdir()
    fit_rows = [dict(quantity=q, value=v * 1.1, err=0.01, n=6, method="synthetic", note="",
                     paper_reported=v) for q, v in PAPER.items()]
    pd.DataFrame(fit_rows).to_csv(fits_dir / "global_fits.csv", index=False)
    coh = runs[runs["Bo_g"] > 0]
    tau = pd.DataFrame({"run_id": coh["run_id"], "theta_deg": coh["theta_deg"], "Bo_g": coh["Bo_g"],
                        "tau_c_star_umax": 0.08 * coh["Bo_g"]})
    for c in CUTOFFS:
        tau[f"tau_c_star_Hc_{c:g}"] = 0.12 * coh["Bo_g"]
    tau["k_rumpf_Z"] = 0.2
    tau["k_rumpf_Zc"] = 0.07
    tau.to_csv(fits_dir / "tau_c_per_run.csv", index=False)
    local = pd.DataFrame([dict(Bo_g=b, I=i, mu=0.25 + i, mu_err=0.01, tau_c_star=0.1 * b,
                               tau_c_star_err=0.1, n=4, note="") for b in BOGS for i in I_TARGETS])
    local.to_csv(fits_dir / "local_coulomb.csv", index=False)
    pts = pd.DataFrame([dict(Bo_g=b, run_id=rid(t, b), I=i, P_star=P, tau_star=(0.25 + i) * P + 0.1 * b)
                        for b in BOGS for t in THETAS for i in I_TARGETS for P in (2.0 + t / 10,)])
    pts.to_csv(fits_dir / "local_coulomb_points.csv", index=False)
    T, F = str(root / "tables" / "runs.csv"), str(fits_dir)
    return {
        "root": root, "runs": T, **files,
        "fits": f"{F}/global_fits.csv", "tau_c": f"{F}/tau_c_per_run.csv",
        "local": f"{F}/local_coulomb.csv", "local_points": f"{F}/local_coulomb_points.csv",
    }


INPUTS = {  # figure -> (module, input names) as in workflow/rules/figures.smk
    "05": ("fig05_surface_snapshots", ("runs", "snapshot:snapshots")),
    "06": ("fig06_surface_pdf", ("runs", "eta_pdf")),
    "07": ("fig07_correlation_bog0", ("runs", "correlation")),
    "08": ("fig08_correlation_cohesive", ("runs", "correlation")),
    "11": ("fig11_cohesive_profiles", ("runs", "profiles", "fits", "tau_c")),
    "12": ("fig12_tau_c", ("tau_c", "local", "fits")),
    "13": ("fig13_plug_prediction", ("runs", "fits")),
    "17": ("fig17_local_coulomb", ("runs", "profiles", "local", "local_points")),
    "18": ("fig18_local_rheology", ("local", "fits")),
}


def _inputs(tables, num):
    out = {}
    for spec in INPUTS[num][1]:
        src, _, dst = spec.partition(":")
        out[dst or src] = tables[src]
    return out


def _plot(num, inputs, **opt):
    return importlib.import_module(f"chuteflow.figures.{INPUTS[num][0]}").plot(inputs, **opt)


def _no_data(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts if t.get_text().startswith("NO DATA")]


def _lines(ax, marker=None, linestyle=None, min_points=1):
    """Data lines of ax (not legend proxies, not axhline/axvline)."""
    out = []
    for ln in ax.get_lines():
        x = np.asarray(ln.get_xdata(), float)
        if x.size < min_points or ln.get_transform() is not ax.transData:
            continue
        if ln.get_marker() in ("_", "|"):  # error-bar caps
            continue
        if marker is not None and ln.get_marker() != marker:
            continue
        if linestyle is not None and ln.get_linestyle() != linestyle:
            continue
        out.append(ln)
    return out


def _empty_like(tables, tmp_path, names):
    """A copy of the inputs where the named per-run tables are header-only and runs are no_flow."""
    out = dict(tables)
    runs = pd.read_csv(tables["runs"])
    runs["regime"] = "no_flow"
    runs["analysed"] = False
    p = tmp_path / "runs.csv"
    runs.to_csv(p, index=False)
    out["runs"] = str(p)
    for name in names:
        if isinstance(tables[name], list):
            new = []
            for f in tables[name]:
                dest = tmp_path / Path(f).parent.name / Path(f).name
                dest.parent.mkdir(exist_ok=True)
                pd.read_csv(f).iloc[:0].to_csv(dest, index=False)
                new.append(str(dest))
            out[name] = new
        else:
            dest = tmp_path / Path(tables[name]).name
            pd.read_csv(tables[name]).iloc[:0].to_csv(dest, index=False)
            out[name] = str(dest)
    return out


@pytest.mark.parametrize("num", sorted(INPUTS))
def test_every_figure_draws_and_saves(tables, tmp_path, num):
    fig = _plot(num, _inputs(tables, num))
    # figs 8 and 11 have four Bo_g panels; the synthetic tables have two cohesive Bo_g
    assert len(_no_data(fig)) == (2 if num in ("08", "11") else 0), _no_data(fig)
    w, _ = fig.get_size_inches()
    assert w in (style.SINGLE, style.DOUBLE)
    pdf, png = tmp_path / f"fig{num}.pdf", tmp_path / f"fig{num}.png"
    style.save(fig, {"pdf": pdf, "png": png})
    assert pdf.stat().st_size > 1000 and png.stat().st_size > 1000


@pytest.mark.parametrize("num, empty", [
    ("05", ["snapshot"]), ("06", ["eta_pdf"]), ("07", ["correlation"]), ("08", ["correlation"]),
    ("11", ["profiles", "tau_c"]), ("12", ["tau_c", "local"]), ("13", []),
    ("17", ["profiles", "local", "local_points"]), ("18", ["local"]),
])
def test_missing_data_gives_a_no_data_box(tables, tmp_path, num, empty):
    fig = _plot(num, _inputs(_empty_like(tables, tmp_path, empty), num))
    assert _no_data(fig), f"fig{num}: no NO DATA mark without data"
    style.plt.close(fig)


def test_fig05_one_panel_per_distinct_nearest_run_and_black_surface_grains(tables):
    fig = _plot("05", _inputs(tables, "05"))
    shown = [ax for ax in fig.axes if ax.get_visible()]
    # targets (0,16) (15,20) (30,24) (50,26) -> runs (0,20) (15,20) (30,24) (30,24): three panels
    assert len(shown) == 3
    titles = [ax.get_title(loc="left") for ax in shown]
    assert "Bo$_g" not in titles[0] and r"\theta=20°" in titles[0] and "(0, 16°)" in titles[0]
    assert "(30, 24°), (50, 26°)" in titles[2]
    coll = shown[0].collections[0]
    black = sum(np.allclose(fc[:3], 0) for fc in coll.get_facecolors())
    n_surface_per_image = 12  # one surface row of 12 grains, drawn once plus periodic images
    assert black >= n_surface_per_image


def test_fig06_pdf_points_and_fits_and_sigma_series(tables):
    fig = _plot("06", _inputs(tables, "06"))
    a, b = fig.axes[:2]
    fits = _lines(a, linestyle="-", min_points=2)
    assert len(fits) == 3  # three distinct nearest runs, one Gaussian each
    assert len(_lines(b, min_points=3)) == len(BOGS)  # one σ(θ) series per Bo_g
    assert "Bo" in a.get_legend().get_texts()[0].get_text()


def test_fig07_one_curve_per_theta_at_bog0_from_r_1d(tables):
    fig = _plot("07", _inputs(tables, "07"))
    a, b = fig.axes[:2]
    curves = _lines(a, marker="o", min_points=2)
    assert len(curves) == len(THETAS)
    assert min(np.min(c.get_xdata()) for c in curves) >= 1.0
    assert len(_lines(b, min_points=len(THETAS))) == 1


def test_fig08_panels_are_the_nearest_cohesive_bog(tables):
    fig = _plot("08", _inputs(tables, "08"))
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert "15" in titles[0] and "30" in titles[1]
    assert len(_lines(fig.axes[0], marker="o", min_points=2)) == len(THETAS)
    assert _no_data(fig)  # only two cohesive Bo_g: panels (c), (d) say so
    assert len(_no_data(fig)) == 2


def test_fig11_prediction_and_measurement_per_run(tables):
    fig = _plot("11", _inputs(tables, "11"))
    ax = fig.axes[0]
    assert len(_lines(ax, marker="o", min_points=5)) == len(THETAS)
    preds = _lines(ax, marker="None", linestyle="-", min_points=10)
    assert len(preds) == len(THETAS)
    # the prediction reaches the plug: constant u above H - H_c
    u = np.asarray(preds[0].get_ydata())
    assert np.all(np.diff(np.asarray(preds[0].get_xdata())) >= -1e-12) and u[-1] == pytest.approx(1.0)


def test_fig12_every_route_has_points_and_a_fitted_line_with_k_in_the_legend(tables):
    fig = _plot("12", _inputs(tables, "12"))
    ax = fig.axes[0]
    n_coh = sum(b > 0 for b in BOGS) * len(THETAS)
    markers = [ln for ln in _lines(ax) if ln.get_linestyle() == "None" and ln.get_marker() != "D"]
    assert len(markers) == 1 + len(CUTOFFS) + 2  # u_max, three H_c, Rumpf Z and Z_c
    assert all(len(ln.get_xdata()) == n_coh for ln in markers)
    local = [ln for ln in _lines(ax) if ln.get_marker() == "D"]  # one diamond per (Bo_g > 0, I)
    assert len(local) == 1 and len(local[0].get_xdata()) == sum(b > 0 for b in BOGS) * len(I_TARGETS)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sum("$k=" in s for s in labels) == 1 + len(CUTOFFS) + 2
    assert any("0.088" in s for s in labels)  # k_umax = 1.1 * 0.08
    grey = [t.get_text() for t in ax.texts if t.get_text().startswith("paper")]
    assert len(grey) == 6 and any("0.067" in s for s in grey)


def test_fig13_measured_and_eq17(tables):
    fig = _plot("13", _inputs(tables, "13"))
    a, b = fig.axes[:2]
    curves = _lines(a, linestyle="-", min_points=10)
    assert len(curves) == sum(b_ > 0 for b_ in BOGS)
    open_pred = [ln for ln in _lines(b) if ln.get_markerfacecolor() == "none"]
    assert len(open_pred) == sum(b_ > 0 for b_ in BOGS) * len(THETAS)


def test_fig17_points_and_affine_fits_at_the_targets(tables):
    fig = _plot("17", _inputs(tables, "17"), bog=25.0, I_targets=I_TARGETS)
    a, b = fig.axes[:2]
    assert len(_lines(a, min_points=5)) == len(THETAS)  # the nearest Bo_g (15 or 30) for every θ
    assert "paper: 25" in a.get_legend().get_title().get_text()
    assert len(_lines(b, marker="None", linestyle="-", min_points=2)) == len(I_TARGETS)


def test_fig18_series_per_bog_and_calibrated_law(tables):
    fig = _plot("18", _inputs(tables, "18"))
    a, b = fig.axes[:2]
    assert len(_lines(b, min_points=len(I_TARGETS))) == len(BOGS)
    labels = [t.get_text() for t in a.get_legend().get_texts()]
    assert any(s.startswith("calibrated") for s in labels) and any(s.startswith("paper") for s in labels)


def test_nearest_run_and_pick_values():
    from chuteflow.figures import data

    runs = pd.DataFrame({"run_id": ["a", "b", "c"], "Bo_g": [0, 15, 30], "theta_deg": [20, 22, 24]})
    picked = data.nearest_runs(runs, [(0, 16), (50, 26), (30, 20)])
    assert [r["run_id"] for r, _ in picked] == ["a", "c"]
    assert picked[1][1] == [(50, 26), (30, 20)]
    assert data.pick_values([0, 5, 15, 20, 25, 40], (5, 15, 30, 45)) == [5, 15, 25, 40]
    assert data.pick_values([15, 5], (5, 15, 30, 45)) == [5, 15]
    assert data.pick_values([0, 5, 15, 20], (25,), 1) == [20]
    assert data.pick_values([], (5,)) == []


def test_fig19_window_in_title_and_predicted_plug_top_from_eq17(tables, tmp_path):
    """Two restitution runs analysed over [100, 120] sqrt(H/g): panel (b) names the window and
    draws Y_c = H - H_c(eq. 17) with the fitted k_Hc_0.01 and mu0 of global_fits.csv."""
    from chuteflow import model

    H, bog, theta, phi = 20.0, 5.0, 24.5, 0.8
    rows, ts, prof = [], [], []
    for e in (0.0, 0.5):
        r = rid(theta, bog, e, "restitution")
        rows.append(dict(theta_deg=theta, Bo_g=bog, run_id=r, geometry="restitution",
                         study="restitution", e=e,
                         regime="steady", analysed=True, H_star=H, phi_bulk=phi,
                         window_start_star=100.0, window_end_star=120.0))
        d = tmp_path / r
        d.mkdir()
        t = np.linspace(0, 120, 50)
        pd.DataFrame({"t_star": t, "V_over_sqrt_gH": 1 - np.exp(-t / 20)}).to_csv(
            d / "run_timeseries.csv", index=False)
        _profile(theta, bog, H).to_csv(d / "run_profiles.csv", index=False)
        ts.append(str(d / "run_timeseries.csv"))
        prof.append(str(d / "run_profiles.csv"))
    runs = tmp_path / "runs.csv"
    pd.DataFrame(rows).to_csv(runs, index=False)
    mod = importlib.import_module("chuteflow.figures.fig19_restitution")
    fig = mod.plot({"runs": str(runs), "timeseries": ts, "profiles": prof, "fits": tables["fits"]})
    b = fig.axes[1]
    assert "100" in b.get_title() and "120" in b.get_title()
    k, mu0 = PAPER["k_Hc_0.01"] * 1.1, PAPER["mu0"] * 1.1  # the synthetic fits: paper x 1.1
    hc = float(model.plug_thickness_eq17(k, bog, np.radians(theta), mu0, phi))
    assert 0 < hc < H
    hlines = [ln for ln in b.get_lines() if ln.get_linestyle() == "--"]
    assert len(hlines) == 1
    assert np.asarray(hlines[0].get_ydata(), float)[0] == pytest.approx(H - hc, rel=1e-9)
    assert len(_lines(b, marker="o")) == 2
    style.plt.close(fig)


def test_targets_scale_with_the_presets_bog_range():
    """With a campaign of Bo_g <= 7.5 the paper's (0, 15, 30, 50) targets pick four distinct runs,
    not the largest Bo_g three times; at the paper's range the targets are unchanged."""
    from chuteflow.figures import data

    runs = pd.DataFrame([dict(run_id=rid(t, b), Bo_g=b, theta_deg=t)
                         for b in (0.0, 2.5, 5.0, 7.5) for t in (20.0, 22.0, 24.0, 26.0)])
    targets = ((0, 16.0), (15, 20.0), (30, 24.0), (50, 26.0))
    old = style.BOG_MAX
    try:
        style.set_bog_max(7.5)
        got = [(r["Bo_g"], r["theta_deg"], st) for r, st in data.nearest_runs_scaled(runs, targets)]
        assert got == [(0.0, 20.0, [(0, 16.0)]), (2.5, 20.0, [(15, 20.0)]),
                       (5.0, 24.0, [(30, 24.0)]), (7.5, 26.0, [(50, 26.0)])]
        style.set_bog_max(50.0)
        got = [(r["Bo_g"], r["theta_deg"]) for r, _ in data.nearest_runs_scaled(runs, targets)]
        assert got == [(0.0, 20.0), (7.5, 20.0), (7.5, 24.0), (7.5, 26.0)]
    finally:
        style.set_bog_max(old)


def test_fig03_mixed_layers_open_markers_and_profiles_on_one_layer(tables, tmp_path):
    """A cohesive run on a second, thicker layer: (a) draws it with open markers; (b) compares a
    cohesive and a cohesionless run of the *same* layer, not the thick run with a thin one."""
    runs = pd.read_csv(tables["runs"])
    runs["H_packing_star"] = 20.0
    thick = runs[(runs["Bo_g"] == 30.0) & (runs["theta_deg"] == 20.0)].copy()
    thick["geometry"], thick["Bo_g"], thick["H_packing_star"] = "thick", 20.0, 30.0
    thick["run_id"] = rid(20.0, 20.0, geometry="thick")
    both = pd.concat([runs, thick], ignore_index=True)
    p_runs = tmp_path / "runs.csv"
    both.to_csv(p_runs, index=False)
    phase = both[["run_id", "study", "geometry", "theta_deg", "Bo_g", "regime"]]
    p_phase = tmp_path / "phase.csv"
    phase.to_csv(p_phase, index=False)
    d = tmp_path / thick["run_id"].iloc[0]
    d.mkdir()
    _profile(20.0, 20.0, H=30.0).to_csv(d / "run_profiles.csv", index=False)
    profiles = tables["profiles"] + [str(d / "run_profiles.csv")]
    mod = importlib.import_module("chuteflow.figures.fig03_phase_diagram")
    fig = mod.plot({"phase": str(p_phase), "runs": str(p_runs), "profiles": profiles})
    a, b = fig.axes[:2]
    open_pts = [ln for ln in a.get_lines() if len(ln.get_xdata()) and ln.get_markerfacecolor() == "none"
                and ln.get_marker() == "o"]
    assert len(open_pts) == 1 and np.allclose(open_pts[0].get_xdata(), [20.3])
    labels = [t.get_text() for t in b.get_legend().get_texts()]
    # the paper's (Bo_g = 20, 20°) exists only on the thick layer, which has no Bo_g = 0 run:
    # the pair is taken on the main layer (Bo_g = 15 is nearest there)
    assert any(r"\mathrm{Bo}_g=15" in t for t in labels), labels
    assert all(r"\mathrm{Bo}_g=20" not in t for t in labels), labels
    style.plt.close(fig)


def test_fig03_runs_from_a_flowing_state_are_diamonds_apart_from_the_grid(tables, tmp_path):
    """A run that starts from another run's last frame (column start = its source run id) is a
    diamond at θ − 0.3°, in its regime's colour, and not one of the grid's round markers."""
    runs = pd.read_csv(tables["runs"])
    runs["start"] = "rest"
    hot = runs[(runs["Bo_g"] == 30.0) & (runs["theta_deg"] == 24.0)].index[0]
    runs.loc[hot, "start"] = runs.loc[runs.index[0], "run_id"]
    p_runs = tmp_path / "runs.csv"
    runs.to_csv(p_runs, index=False)
    p_phase = tmp_path / "phase.csv"
    runs[["run_id", "study", "geometry", "start", "theta_deg", "Bo_g", "regime"]].to_csv(
        p_phase, index=False)
    mod = importlib.import_module("chuteflow.figures.fig03_phase_diagram")
    fig = mod.plot({"phase": str(p_phase), "runs": str(p_runs), "profiles": tables["profiles"]})
    a = fig.axes[0]
    diamonds = [ln for ln in a.get_lines() if ln.get_marker() == "D" and len(ln.get_xdata())]
    assert len(diamonds) == 1
    np.testing.assert_allclose(diamonds[0].get_xdata(), [24.0 - 0.3])
    np.testing.assert_allclose(diamonds[0].get_ydata(), [30.0])
    reg = runs.loc[hot, "regime"]
    assert diamonds[0].get_color() == style.REGIME_STYLE[reg]["color"]
    grid = np.concatenate([np.c_[ln.get_xdata(), ln.get_ydata()] for ln in a.get_lines()
                           if ln.get_marker() != "D" and len(ln.get_xdata())])
    assert not any(np.allclose(p, [24.0, 30.0]) for p in grid)
    assert "from a flowing state" in [t.get_text() for t in a.get_legend().get_texts()]
    style.plt.close(fig)


def test_fig04_two_layers_at_one_theta_are_two_curves_and_two_series(tables, tmp_path):
    """Runs of the same (θ, Bo_g) on two layers: (a) draws both profiles, (b) one series per layer
    (a line never joins two depths), the other layer's with open markers and its H."""
    runs = pd.read_csv(tables["runs"])
    runs["H_star"] = 20.0
    thick = runs[(runs["Bo_g"] == 30.0) & (runs["theta_deg"] == 24.0)].copy()
    thick["geometry"], thick["H_star"] = "thick", 30.0
    thick["run_id"] = rid(24.0, 30.0, geometry="thick")
    thick["Hc_over_H_0.01"] = 0.3
    both = pd.concat([runs, thick], ignore_index=True)
    p_runs = tmp_path / "runs.csv"
    both.to_csv(p_runs, index=False)
    d = tmp_path / thick["run_id"].iloc[0]
    d.mkdir()
    _profile(24.0, 30.0, H=30.0).to_csv(d / "run_profiles.csv", index=False)
    mod = importlib.import_module("chuteflow.figures.fig04_plug")
    fig = mod.plot({"runs": str(p_runs), "profiles": tables["profiles"] + [str(d / "run_profiles.csv")]})
    a, b = fig.axes[:2]
    labels_a = [t.get_text() for t in a.get_legend().get_texts()]
    at_24_30 = [t for t in labels_a if r"\mathrm{Bo}_g=30" in t and r"\theta=24" in t]
    assert len(at_24_30) == 2 and sum("H\\approx30d" in t for t in at_24_30) == 1, labels_a
    labels_b = [t.get_text() for t in b.get_legend().get_texts()]
    assert sum(r"\mathrm{Bo}_g=30" in t for t in labels_b) == 2, labels_b
    style.plt.close(fig)


# ---- source data: the CSV beside each figure holds what its axes show -------------------------
def test_source_data_of_a_scatter_with_error_bars_and_a_fit_line(tables):
    """Fig. 16: the error-bar points are the steady runs' (γ̇_b, u_slip) of runs.csv, their bars
    value ± err, and the fit line is u = λ_slip γ̇_b with λ_slip of global_fits.csv."""
    from chuteflow.figures import source_data
    fig = importlib.import_module("chuteflow.figures.fig16_slip_length").plot(
        {"runs": tables["runs"], "fits": tables["fits"]})
    d = source_data.figure_data(fig)
    style.plt.close(fig)
    runs = pd.read_csv(tables["runs"])
    pts = d[d.kind == "errorbar"].sort_values(["x", "y"])
    want = runs.sort_values(["gdot_b_star", "u_slip_star"])
    assert len(pts) == len(want) == len(BOGS) * len(THETAS)
    np.testing.assert_allclose(pts["x"], want["gdot_b_star"])
    np.testing.assert_allclose(pts["y"], want["u_slip_star"])
    np.testing.assert_allclose(pts["y_high"] - pts["y"], want["u_slip_star_err"])
    np.testing.assert_allclose(pts["x"] - pts["x_low"], want["gdot_b_star_err"])
    assert set(pts["series"]) == {rf"$\mathrm{{Bo}}_g={b:g}$" for b in BOGS}
    lam = pd.read_csv(tables["fits"]).set_index("quantity").loc["lambda_slip", "value"]
    fit = d[(d.kind == "line") & d.series.str.startswith("fit")]
    assert len(fit) == 20
    np.testing.assert_allclose(fit["y"], lam * fit["x"], rtol=1e-12)
    assert set(d["x_label"]) == {r"$\dot\gamma_b/\sqrt{g/d}$"}


def test_source_data_of_a_profile_figure_is_the_run_profiles(tables):
    """Fig. 10 (a): one line per steady Bo_g = 0 run, its points the run's φ(y/H) profile."""
    from chuteflow.figures import source_data
    fig = importlib.import_module("chuteflow.figures.fig10_bog0_profiles").plot(
        {"runs": tables["runs"], "profiles": tables["profiles"], "fits": tables["fits"]})
    d = source_data.figure_data(fig)
    style.plt.close(fig)
    a = d[(d.panel == "(a)") & (d.kind == "line")]
    for theta in THETAS:
        prof = pd.read_csv(Path(tables["root"]) / "runs" / rid(theta, 0.0) / "run_profiles.csv")
        got = a[a.series == rf"$\theta={theta:g}°$"]
        assert len(got) == len(prof)
        np.testing.assert_allclose(got["x"], prof["phi"])
        np.testing.assert_allclose(got["y"], prof["y_over_H"])
    assert set(a["series"]) == {rf"$\theta={t:g}°$" for t in THETAS}


def test_source_data_file_has_its_header_and_reads_back(tables, tmp_path):
    from chuteflow.figures import source_data
    fig = importlib.import_module("chuteflow.figures.fig16_slip_length").plot(
        {"runs": tables["runs"], "fits": tables["fits"]})
    path = tmp_path / "fig16.data.csv"
    data = source_data.write(fig, path, {"figure": "Fig. 16", "runs": ["r1: config abc"]})
    style.plt.close(fig)
    text = path.read_text().splitlines()
    assert text[0] == "# figure: Fig. 16" and text[2] == "#   r1: config abc"
    back = pd.read_csv(path, comment="#")
    assert list(back.columns) == source_data.COLUMNS
    np.testing.assert_allclose(back["x"], data["x"])
    np.testing.assert_allclose(back["y_low"].fillna(-1), data["y_low"].fillna(-1))


def test_configure_applies_a_journal_style_and_widths(tmp_path):
    """A two-column journal at 8 pt: rc, widths and formats from the figures section."""
    style_file = tmp_path / "journal.mplstyle"
    style_file.write_text("font.family: serif\naxes.linewidth: 1.5\n")
    try:
        style.configure(style=str(style_file), rc={"font.size": 8.0, "legend.fontsize": 6.0},
                        single_column_in=3.3, double_column_in=6.9, formats=["pdf", "svg"],
                        dpi=600)
        assert style.plt.rcParams["axes.linewidth"] == 1.5
        assert style.plt.rcParams["font.size"] == 8.0
        assert style.plt.rcParams["font.family"] == ["serif"]
        assert style.plt.rcParams["xtick.direction"] == "in"  # chuteflow's look underneath
        fig, _ = style.figure("double", 2.0)
        assert fig.get_size_inches()[0] == pytest.approx(6.9)
        out = {"pdf": tmp_path / "f.pdf", "svg": tmp_path / "f.svg"}
        style.save(fig, out)
        assert out["svg"].read_text().lstrip().startswith("<?xml")
        assert out["pdf"].read_bytes()[:4] == b"%PDF"
    finally:
        style.configure(**style.DEFAULTS)
    assert style.plt.rcParams["font.size"] == style.RC["font.size"] and style.DOUBLE == 7.0


def _data(num_module, inputs, **opt):
    from chuteflow.figures import source_data
    fig = importlib.import_module(f"chuteflow.figures.{num_module}").plot(inputs, **opt)
    d = source_data.figure_data(fig)
    style.plt.close(fig)
    return d


def test_fig09_shows_tan_theta_against_I_mid_and_the_fitted_law(tables):
    d = _data("fig09_mu_of_I", {"runs": tables["runs"], "profiles": tables["profiles"],
                                "fits": tables["fits"]})
    runs = pd.read_csv(tables["runs"])
    r0 = runs[runs.Bo_g == 0].sort_values("I_mid")
    pts = d[(d.panel == "(b)") & (d.kind == "errorbar")].sort_values("x")
    np.testing.assert_allclose(pts["x"], r0["I_mid"])
    np.testing.assert_allclose(pts["y"], np.tan(np.radians(r0["theta_deg"])))
    np.testing.assert_allclose(pts["x_high"] - pts["x"], r0["I_mid_err"])
    f = pd.read_csv(tables["fits"]).set_index("quantity")["value"]
    fit = d[(d.panel == "(b)") & d.series.str.startswith("fit")]
    np.testing.assert_allclose(fit["y"], f["mu0"] + f["dmu_over_I0"] * fit["x"], rtol=1e-12)


@pytest.mark.parametrize("module, col", [("fig14_coordination", "Z"),
                                         ("fig15_slip", "u_slip_star")])
def test_fig14_fig15_points_and_bars_are_the_runs_table(tables, module, col):
    d = _data(module, {"runs": tables["runs"]})
    runs = pd.read_csv(tables["runs"])
    if module == "fig14_coordination":  # the cohesive Bo_g of the tables (15, 30); bars: std
        runs, err = runs[runs.Bo_g > 0], "Z_std"
    else:
        err = "u_slip_star_err"
    a = d[(d.panel == "(a)") & (d.kind == "errorbar")]
    for bog, s in runs.groupby("Bo_g"):
        got = a[a.series == rf"$\mathrm{{Bo}}_g={bog:g}$"].sort_values("x")
        s = s.sort_values("theta_deg")
        np.testing.assert_allclose(got["x"], s["theta_deg"])
        np.testing.assert_allclose(got["y"], s[col])
        np.testing.assert_allclose(got["y_high"] - got["y"], s[err])
    assert len(a) == len(runs)


def test_fig02_shows_every_grain_of_the_packing_with_its_periodic_images(tmp_path):
    import json
    rng = np.random.default_rng(2)
    n = 12
    pk = pd.DataFrame({"x_star": rng.uniform(0, 10, n), "y_star": rng.uniform(1, 5, n),
                       "r_star": rng.uniform(0.4, 0.6, n), "glued": np.arange(n) < 3})
    path = tmp_path / "packing_main.csv"
    pk.to_csv(path, index=False)
    Path(str(path) + ".json").write_text(json.dumps({"L_star": 10.0, "H_star": 5.5,
                                                     "n_free": 9, "n_fixed": 3}))
    d = _data("fig02_packing", {"packing": str(path)})
    patches = d[d.kind == "patch"]
    assert len(patches) == 3 * n  # the grains and their two periodic images
    main = patches[(patches.x >= -1e-9) & (patches.x < 10.0)]
    got = main.sort_values("x")
    want = pk.sort_values("x_star")
    assert len(got) == n
    np.testing.assert_allclose(got["x"], want["x_star"], atol=1e-9)
    np.testing.assert_allclose(got["y"], want["y_star"], atol=1e-9)
    np.testing.assert_allclose((got["x_high"] - got["x_low"]) / 2, want["r_star"], rtol=1e-6)


def test_fig01_draws_the_laws_of_the_presets_parameters():
    """The Coulomb graph's plateaus are ±μ of the preset (in units of N); the Signorini graph
    holds −F_c (units of F_c) up to ℓ_r and 0 beyond, and the panel titles state μ and k_r."""
    d = _data("fig01_contact_laws", {}, mu=0.3, k_r=2e-4)
    b = d[(d.panel == "(b)") & (d.kind == "line") & (d.x_in == "")]
    plateaus = sorted(set(np.round(b.y[b.x != 0], 12)))
    assert plateaus == [-0.3, 0.3]
    a = d[(d.panel == "(a)") & (d.kind == "line") & (d.x_in == "")]
    assert -1.0 in set(a.y) and 0.0 in set(a.y)
    fig = importlib.import_module("chuteflow.figures.fig01_contact_laws").plot({}, mu=0.3, k_r=2e-4)
    titles = [ax.get_title(loc="right") for ax in fig.axes]
    style.plt.close(fig)
    assert "k_r = 0.0002" in titles[0] and "μ = 0.3" in titles[1]
