"""Fig. 4: (a) ΔV/V(y) of the steady runs; (b) H_c/H vs θ for every Bo_g (cutoff 0.01)."""
import pandas as pd

from . import data, style


def plot(inputs, cutoff=0.01, max_curves=8, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"]))).sort_values(["Bo_g", "theta_deg"])
    prof = data.by_run_id(inputs["profiles"])
    bogs = sorted(runs["Bo_g"].unique())
    for r in list(runs.itertuples())[:max_curves]:
        p = data.read(prof[r.run_id])
        mk = style.MARKERS[bogs.index(r.Bo_g) % len(style.MARKERS)]
        a.semilogx(p["dV_over_V"].abs(), p["y_over_H"], "-" + mk, ms=2.5,
                   color=style.theta_color(r.theta_deg),
                   label=rf"$\mathrm{{Bo}}_g={r.Bo_g:g}$, $\theta={r.theta_deg:g}°$")
    a.axvline(cutoff, color="k", lw=0.6, ls=":", label=f"cutoff {cutoff:g}")
    a.set(xlabel=r"$|\Delta V/V|$", ylabel="$y/H$", ylim=(0, 1.05))
    col = f"Hc_over_H_{cutoff:g}"
    for bog, s in runs.groupby("Bo_g"):
        b.errorbar(s["theta_deg"], s[col], yerr=s[col + "_err"], fmt="-o", capsize=1.5,
                   color=style.bog_color(bog), label=rf"$\mathrm{{Bo}}_g={bog:g}$")
    if runs.empty:
        for ax in (a, b):
            style.no_data(ax, "no steady analysed run in this preset")
    else:
        a.legend(fontsize=5.5)
        b.legend()
    b.set(xlabel=r"$\theta$ (°)", ylabel=rf"$H_c/H$ (cutoff {cutoff:g})")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
