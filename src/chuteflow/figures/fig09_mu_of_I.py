"""Fig. 9: (a) I(y) at Bo_g = 0, θ = 16°–22°; (b) μ = tan θ vs I(y/H = 0.5) with the affine fit
(and the paper's law as a labelled reference).

In (a) the x axis spans the bulk (y/H ≤ 0.9, 1.5× its largest I): at the free surface the
pressure vanishes and I = d γ̇ / √(P/ρ) diverges, so the top layer alone would set the scale."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, theta_range=(16.0, 22.0), **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    r0 = runs[runs["Bo_g"] == 0].sort_values("theta_deg")
    prof = data.by_run_id(inputs["profiles"])
    sel = r0[(r0["theta_deg"] >= theta_range[0]) & (r0["theta_deg"] <= theta_range[1])]
    title = r"$\mathrm{Bo}_g=0$"
    if len(sel) < min(3, len(r0)):  # a preset whose Bo_g = 0 runs lie mostly outside the range
        sel = r0
        title += f"\n(all runs; paper: {theta_range[0]:g}–{theta_range[1]:g}°)"
    bulk_max = 0.0
    for rid, th in zip(sel["run_id"], sel["theta_deg"]):
        p = data.read(prof[rid])
        a.plot(p["I"], p["y_over_H"], "-o", ms=2, color=style.theta_color(th),
               label=rf"$\theta={th:g}°$")
        bulk = p["I"][(p["y_over_H"] <= 0.9) & np.isfinite(p["I"])]
        if len(bulk):
            bulk_max = max(bulk_max, float(bulk.max()))
    if bulk_max > 0:
        a.set_xlim(0, 1.5 * bulk_max)
    if sel.empty:
        style.no_data(a, f"no steady Bo_g = 0 run with θ in [{theta_range[0]:g}°, {theta_range[1]:g}°]")
    else:
        a.legend(title=title)
    a.set(xlabel="$I$", ylabel="$y/H$", ylim=(0, 1.05))
    style.panel_label(a, "a")

    fits = data.fits_table(inputs["fits"])
    PAPER = data.paper_values(inputs["fits"])
    ok = np.isfinite(r0["I_mid"])
    if ok.sum():
        b.errorbar(r0["I_mid"][ok], np.tan(np.radians(r0["theta_deg"][ok])),
                   xerr=r0["I_mid_err"][ok], fmt="o", color="tab:blue", label="runs, Bo_g = 0")
    I = np.linspace(0, max(0.3, float(r0["I_mid"][ok].max()) * 1.1 if ok.sum() else 0.3), 50)
    mu0, dmu = fits["mu0"].value, fits["dmu_over_I0"].value
    if np.isfinite(mu0):
        b.plot(I, mu0 + dmu * I, "tab:blue",
               label=rf"fit $\mu={dmu:.3f}\,I+{mu0:.3f}$")
    else:
        style.no_data(b, "μ(I): " + str(fits["mu0"].note), y=0.85)
    b.plot(I, PAPER["mu0"] + PAPER["dmu_over_I0"] * I, **style.PAPER_MARK,
           label=rf"paper: $\mu={PAPER['dmu_over_I0']}\,I+{PAPER['mu0']}$")
    b.set(xlabel=r"$I(y/H=0.5)$", ylabel=r"$\mu=\tan\theta$")
    b.legend(loc="lower right")
    style.panel_label(b, "b")
    return fig
