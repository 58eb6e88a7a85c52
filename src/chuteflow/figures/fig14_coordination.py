"""Fig. 14: Z and Z_c vs θ for Bo_g = 5, 15, 25, 35, 45; error bars = time standard deviation."""
import pandas as pd

from . import data, style


def plot(inputs, bogs=(5, 15, 25, 35, 45), **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    shown = 0
    for bog in bogs:
        s = runs[runs["Bo_g"] == bog].sort_values("theta_deg")
        if s.empty:
            continue
        shown += 1
        c = style.bog_color(bog)
        a.errorbar(s["theta_deg"], s["Z"], yerr=s["Z_std"], fmt="-o", color=c, capsize=1.5,
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$")
        b.errorbar(s["theta_deg"], s["Zc"], yerr=s["Zc_std"], fmt="-o", color=c, capsize=1.5,
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$")
    if not shown:
        for ax in (a, b):
            style.no_data(ax, "no steady analysed run at Bo_g = " + ", ".join(f"{x:g}" for x in bogs))
    else:
        a.legend()
        b.legend()
    a.set(xlabel=r"$\theta$ (°)", ylabel="$Z$")
    b.set(xlabel=r"$\theta$ (°)", ylabel="$Z_c$")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
