"""Fig. 13: plug thickness H_c predicted by eq. (17) (τ_c = k F_c/d with the k fitted on H_c for the
ΔV/V cutoff, the calibrated μ0) against the measured H_c (same cutoff), (a) vs θ — lines: eq. (17)
per Bo_g, solid symbols: measurements; (b) vs Bo_g — solid: measured, open: eq. (17) at each run's θ.
The paper's k = 0.12 is drawn as a grey reference in (a). When the campaign mixes layer depths, the
runs whose H differs from the typical one by > 25 % are labelled with their H.

Reads tables/runs.csv (Hc_star_<cutoff>, phi_bulk) and fits/global_fits.csv (k_Hc_<cutoff>, mu0);
eq. (17) is the continuum model (chuteflow.model.plug_thickness_eq17)."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, cutoff=0.01, phi=None, **_):
    from chuteflow import model

    fig, (a, b) = style.figure("double", 2.7, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    coh = runs[(runs["Bo_g"] > 0)].sort_values(["Bo_g", "theta_deg"])
    col = f"Hc_star_{cutoff:g}"
    coh = coh[np.isfinite(coh[col].to_numpy(float))]
    fits = data.fits_table(inputs["fits"])
    PAPER = data.paper_values(inputs["fits"])
    key = f"k_Hc_{cutoff:g}"
    k = float(fits[key].value) if key in fits else np.nan
    mu0 = float(fits["mu0"].value)
    kp = float(PAPER.get(key, np.nan))
    can_predict = np.isfinite(k) and np.isfinite(mu0)
    for j, (bog, s) in enumerate(coh.groupby("Bo_g")):
        c = style.bog_color(bog)
        a.errorbar(s["theta_deg"], s[col], yerr=s[col + "_err"],
                   fmt=style.MARKERS[j % len(style.MARKERS)], color=c, capsize=1.5,
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$")
        ph = float(np.nanmean(s["phi_bulk"])) if phi is None else float(phi)
        if np.isfinite(mu0):
            lo = max(np.degrees(np.arctan(mu0)) + 0.5, s["theta_deg"].min() - 2)
            th = np.linspace(lo, s["theta_deg"].max() + 2, 60)
            if can_predict:
                a.plot(th, model.plug_thickness_eq17(k, bog, np.radians(th), mu0, ph), "-", color=c)
            if np.isfinite(kp):
                a.plot(th, model.plug_thickness_eq17(kp, bog, np.radians(th), mu0, ph), ":",
                       color="0.6", lw=0.8)
    if can_predict:
        a.plot([], [], "k-", label=f"eq. (17), fitted $k={k:.3g}$")
    if np.isfinite(kp) and np.isfinite(mu0) and len(coh):
        a.plot([], [], ":", color="0.6", label=f"eq. (17), paper's $k={kp:g}$")
    a.set(xlabel=r"$\theta$ (°)", ylabel=rf"$H_c/d$ ($\Delta V/V={cutoff:g}$)")
    style.panel_label(a, "a")

    if len(coh):
        for _, r in coh.iterrows():
            b.errorbar(r["Bo_g"], r[col], yerr=r[col + "_err"], fmt="o", capsize=1.5,
                       color=style.theta_color(r["theta_deg"]))
        for th, s in coh.groupby("theta_deg"):
            b.plot([], [], "s", color=style.theta_color(th), label=rf"$\theta={th:g}°$")
        if can_predict:
            ph = coh["phi_bulk"].to_numpy(float) if phi is None else float(phi)
            pred = model.plug_thickness_eq17(k, coh["Bo_g"].to_numpy(float),
                                             np.radians(coh["theta_deg"].to_numpy(float)), mu0, ph)
            for x, y, th in zip(coh["Bo_g"], pred, coh["theta_deg"]):
                b.plot(x, y, "o", mfc="none", ms=5, color=style.theta_color(th))
        b.plot([], [], "ko", label="measured")
        b.plot([], [], "ko", mfc="none", ms=5,
               label="eq. (17), fitted k" if can_predict else "eq. (17): k not fitted")
        b.legend(fontsize=5.5)
        a.legend(fontsize=5.5)
    # runs on a layer of another depth (the campaign may mix geometries) are labelled with their H
    H = coh["H_star"].to_numpy(float) if "H_star" in coh else np.full(len(coh), np.nan)
    H_ref = float(np.nanmedian(runs["H_star"])) if "H_star" in runs and len(runs) else np.nan
    for (_, r), h in zip(coh.iterrows(), H):
        if data.other_depth(h, H_ref):
            for ax, x in ((a, r["theta_deg"]), (b, r["Bo_g"])):
                ax.annotate(f"H ≈ {h:.0f} d", (x, r[col]), xytext=(4, -2),
                            textcoords="offset points", fontsize=5.5, color="0.3")
    if not len(coh):
        for ax in (a, b):
            style.no_data(ax, f"no steady analysed cohesive run with H_c (runs.csv {col})")
    elif not can_predict:
        why = fits["mu0"].note if not np.isfinite(mu0) else fits[key].note
        for ax in (a, b):
            style.no_data(ax, f"no eq. (17) prediction:\n{why}", y=0.88, fontsize=5.5)
    b.set(xlabel=r"$\mathrm{Bo}_g$", ylabel=rf"$H_c/d$ ($\Delta V/V={cutoff:g}$)")
    style.panel_label(b, "b")
    return fig
