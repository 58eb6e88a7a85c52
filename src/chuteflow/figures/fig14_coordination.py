"""Fig. 14: Z and Z_c vs θ for Bo_g = 5, 15, 25, 35, 45 (the paper's) — or, when the preset lacks
any of those, every cohesive Bo_g it has; error bars = time standard deviation."""
import pandas as pd

from . import data, style


def plot(inputs, bogs=(5, 15, 25, 35, 45), **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    if not set(bogs) <= set(runs["Bo_g"]):
        bogs = tuple(sorted(b for b in set(runs["Bo_g"]) if b > 0)) or bogs
    shown = 0
    markers = "sov^D"  # the paper's □ ○ △ ▽ ◇
    for k, bog in enumerate(bogs):
        s = runs[runs["Bo_g"] == bog].sort_values("theta_deg")
        if s.empty:
            continue
        shown += 1
        c = style.bog_color(bog)
        fmt = "-" + markers[k % len(markers)]
        a.errorbar(s["theta_deg"], s["Z"], yerr=s["Z_std"], fmt=fmt, color=c, capsize=1.5, mfc="none",
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$")
        b.errorbar(s["theta_deg"], s["Zc"], yerr=s["Zc_std"], fmt=fmt, color=c, capsize=1.5, mfc="none",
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
