"""Fig. 7: (a) surface pair correlation K(r)/K(1d) (eq. 16) of the non-cohesive flows (Bo_g = 0) for
every θ of the preset, r ≥ 1 d (K(0) = ⟨η²⟩ is left out); (b) the correlation length l_x, K(l_x)/K(1d) = 0.1, vs θ.

Reads run_correlation.csv (r_star, K_over_K1d) and tables/runs.csv (l_x_star, l_x_star_err)."""
import numpy as np
import pandas as pd

from . import data, style

LX_LEVEL = 0.1


def correlation_panel(ax, runs, corr, title=None):
    """K/K(1d) vs r/d of the given runs, one line per θ; returns the number of curves drawn."""
    n = 0
    for r in runs.sort_values("theta_deg").itertuples():
        k = corr.get(r.run_id)
        if k is None:
            continue
        n += 1
        k = k[k["r_star"] >= 1.0 - 1e-9]  # K(0) = <eta^2>, not a pair correlation: off scale
        ax.plot(k["r_star"], k["K_over_K1d"], "-o", ms=2, color=style.theta_color(r.theta_deg),
                label=rf"$\theta={r.theta_deg:g}°$")
    ax.axhline(LX_LEVEL, color="0.5", lw=0.6, ls=":")
    ax.axhline(0.0, color="0.8", lw=0.5)
    ax.set(xlabel="$r/d$", ylabel=r"$K(r)/K(1d)$")
    if n:
        ax.legend(title=title, fontsize=5.5, title_fontsize=6)
        ax.set_xlim(left=0.8)
    return n


def plot(inputs, bog=0.0, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    r0 = runs[runs["Bo_g"] == bog]
    corr = data.nonempty(data.by_run_id(inputs["correlation"]))
    if not correlation_panel(a, r0, corr, title=rf"$\mathrm{{Bo}}_g={bog:g}$"):
        style.no_data(a, f"no steady analysed Bo_g = {bog:g} run with K(r) (run_correlation.csv)")
    a.text(0.98, LX_LEVEL, f"{LX_LEVEL:g}", transform=a.get_yaxis_transform(), ha="right",
           va="bottom", fontsize=6, color="0.4")
    style.panel_label(a, "a")

    s = r0.sort_values("theta_deg")
    ok = np.isfinite(s["l_x_star"].to_numpy(float))
    if ok.any():
        b.errorbar(s["theta_deg"][ok], s["l_x_star"][ok], yerr=s["l_x_star_err"][ok], fmt="-o",
                   capsize=1.5, color=style.bog_color(bog), label=rf"$\mathrm{{Bo}}_g={bog:g}$")
        b.legend()
    else:
        style.no_data(b, f"no steady analysed Bo_g = {bog:g} run with l_x (runs.csv l_x_star)")
    b.set(xlabel=r"$\theta$ (°)", ylabel=r"$l_x/d$")
    style.panel_label(b, "b")
    return fig
