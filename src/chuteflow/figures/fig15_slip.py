"""Fig. 15: (a) u_slip/√(gd) vs θ; (b) γ̇_b/√(g/d) vs θ, all Bo_g."""
import pandas as pd

from . import data, style


def plot(inputs, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    for bog, s in runs.groupby("Bo_g"):
        s = s.sort_values("theta_deg")
        c = style.bog_color(bog)
        lab = rf"$\mathrm{{Bo}}_g={bog:g}$"
        a.errorbar(s["theta_deg"], s["u_slip_star"], yerr=s["u_slip_star_err"], fmt="-o",
                   color=c, capsize=1.5, label=lab)
        b.errorbar(s["theta_deg"], s["gdot_b_star"], yerr=s["gdot_b_star_err"], fmt="-o",
                   color=c, capsize=1.5, label=lab)
    if runs.empty:
        for ax in (a, b):
            style.no_data(ax, "no steady analysed run in this preset")
    else:
        a.legend()
    a.set(xlabel=r"$\theta$ (°)", ylabel=r"$u_\mathrm{slip}/\sqrt{gd}$")
    b.set(xlabel=r"$\theta$ (°)", ylabel=r"$\dot\gamma_b/\sqrt{g/d}$")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
