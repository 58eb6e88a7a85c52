"""Fig. 10: (a) φ(y) at Bo_g = 0; (b) V(y) at Bo_g = 0 with the analytic solution, eq. (10) with
τ_c = 0, from the calibrated μ(I), the measured φ, H and u_slip of each run."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    r0 = runs[runs["Bo_g"] == 0].sort_values("theta_deg")
    prof = data.by_run_id(inputs["profiles"])
    fits = data.fits_table(inputs["fits"])
    mu0, dmu = fits["mu0"].value, fits["dmu_over_I0"].value
    for r in r0.itertuples():
        p = data.read(prof[r.run_id])
        c = style.theta_color(r.theta_deg)
        a.plot(p["phi"], p["y_over_H"], "-", color=c, label=rf"$\theta={r.theta_deg:g}°$")
        b.plot(p["V_star"], p["y_over_H"], "o", ms=2, color=c, label=rf"$\theta={r.theta_deg:g}°$")
        if np.isfinite(mu0) and np.tan(np.radians(r.theta_deg)) > mu0:
            from chuteflow import model  # scipy: imported only when a curve is drawn

            th = np.radians(r.theta_deg)
            k1, k2 = model.K1_K2(th, mu0, dmu, r.phi_bulk, r.H_star, 0.0)
            y = np.linspace(0, 1, 60)
            u = model.velocity_profile(y, k1, k2, r.u_slip_star / np.sqrt(r.H_star))
            b.plot(u * np.sqrt(r.H_star), y, "-", color=c, lw=0.8)
    if r0.empty:
        for ax in (a, b):
            style.no_data(ax, "no steady analysed Bo_g = 0 run in this preset")
    else:
        a.legend(title=r"$\mathrm{Bo}_g=0$")
        b.plot([], [], "k-", lw=0.8, label="eq. (10), fitted μ(I)" if np.isfinite(mu0)
               else "eq. (10): μ(I) not fitted")
        b.legend(loc="upper left")
    a.set(xlabel=r"$\phi$", ylabel="$y/H$", xlim=(0.4, 0.95), ylim=(0, 1.1))
    b.set(xlabel=r"$V/\sqrt{gd}$", ylabel="$y/H$", ylim=(0, 1.1))
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
