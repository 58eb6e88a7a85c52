"""Fig. 16: u_slip vs γ̇_b coloured by Bo_g, with the fitted λ_slip and the paper's λ_slip = 2 d."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, gdot_max=1.6, **_):
    fig, (ax,) = style.figure("single", 2.6)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    fits = data.fits_table(inputs["fits"])
    PAPER = data.paper_values(inputs["fits"])
    for bog, s in runs.groupby("Bo_g"):
        ax.errorbar(s["gdot_b_star"], s["u_slip_star"], xerr=s["gdot_b_star_err"],
                    yerr=s["u_slip_star_err"], fmt="o", color=style.bog_color(bog),
                    label=rf"$\mathrm{{Bo}}_g={bog:g}$")
    gmax = max(gdot_max, float(np.nanmax(runs["gdot_b_star"])) if len(runs) else gdot_max)
    g = np.linspace(0, gmax, 20)
    lam = fits["lambda_slip"].value
    if np.isfinite(lam):
        ax.plot(g, lam * g, "tab:blue", label=rf"fit $\lambda_\mathrm{{slip}}={lam:.2f}\,d$ ($\dot\gamma_b<{gdot_max:g}$)")
    ax.plot(g, PAPER["lambda_slip"] * g, **style.PAPER_MARK,
            label=rf"paper: $\lambda_\mathrm{{slip}}={PAPER['lambda_slip']:g}\,d$")
    if runs.empty:
        style.no_data(ax, "no steady analysed run in this preset")
    elif not np.isfinite(lam):
        style.no_data(ax, "λ_slip: " + str(fits["lambda_slip"].note), y=0.85)
    ax.set(xlabel=r"$\dot\gamma_b/\sqrt{g/d}$", ylabel=r"$u_\mathrm{slip}/\sqrt{gd}$")
    ax.legend(loc="upper left")
    return fig
