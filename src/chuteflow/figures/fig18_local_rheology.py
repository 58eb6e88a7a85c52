"""Fig. 18: the local Coulomb fits (Sec. VI) for every Bo_g: (a) local μ vs I with the μ(I) law
calibrated on the Bo_g = 0 runs (grey dotted) and the paper's law (reference); (b) local τ_c/(mg/d)
vs I.

Reads fits/local_coulomb.csv and fits/global_fits.csv."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, **_):
    fig, (a, b) = style.figure("double", 2.7, ncols=2)
    local = pd.read_csv(inputs["local"])
    fits = data.fits_table(inputs["fits"])
    PAPER = data.paper_values(inputs["fits"])
    ok = (np.isfinite(local["mu"].to_numpy(float)) & np.isfinite(local["tau_c_star"].to_numpy(float))
          if len(local) else np.zeros(0, bool))
    good = local[ok]
    for j, (bog, s) in enumerate(good.sort_values("I").groupby("Bo_g")):
        c = style.bog_color(bog)
        mk = "-" + style.MARKERS[j % len(style.MARKERS)]
        lab = rf"$\mathrm{{Bo}}_g={bog:g}$"
        a.errorbar(s["I"], s["mu"], yerr=s["mu_err"], fmt=mk, color=c, capsize=1.5, label=lab)
        b.errorbar(s["I"], s["tau_c_star"], yerr=s["tau_c_star_err"], fmt=mk, color=c,
                   capsize=1.5, label=lab)
    Imax = max(0.25, float(local["I"].max()) * 1.1 if len(local) else 0.25)
    I = np.linspace(0, Imax, 30)
    mu0, dmu = fits["mu0"].value, fits["dmu_over_I0"].value
    if np.isfinite(mu0):
        a.plot(I, mu0 + dmu * I, ls=":", color="0.45", lw=1.0,
               label=rf"calibrated (Bo$_g$ = 0): $\mu={dmu:.3f}\,I+{mu0:.3f}$")
    a.plot(I, PAPER["mu0"] + PAPER["dmu_over_I0"] * I, **style.PAPER_MARK,
           label=rf"paper: $\mu={PAPER['dmu_over_I0']:g}\,I+{PAPER['mu0']:g}$")
    if good.empty:
        msg = "no local Coulomb fit (fits/local_coulomb.csv has no finite μ, τ_c)"
        style.no_data(a, msg, y=0.35)
        style.no_data(b, msg)
    elif not np.isfinite(mu0):
        style.no_data(a, "calibrated μ(I): " + str(fits["mu0"].note), y=0.9, fontsize=5.5)
    b.axhline(0, color="0.8", lw=0.5)
    a.legend(fontsize=5.5, loc="lower right")
    if not good.empty:
        b.legend(fontsize=5.5)
    a.set(xlabel="$I$", ylabel=r"local $\mu$", xlim=(0, Imax))
    b.set(xlabel="$I$", ylabel=r"local $\tau_c/(mg/d)$", xlim=(0, Imax))
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
