"""Fig. 4: (a) ΔV/V(y) of the steady runs; (b) H_c/H vs θ for every Bo_g (cutoff 0.01).

(a) At most ``max_curves`` profiles, spread over Bo_g (colour) and θ (marker): for each Bo_g the
runs at the extreme and middle angles. The grey band marks the surface layers that the Y_c rule
does not use (the sparse top layer and the difference into it, chuteflow.analysis.plug).
(b) H_c/H with its bootstrap error; a run without any plug-like difference below the surface has
H_c = 0, and the panel says so when that holds for every run."""
import math

import numpy as np
import pandas as pd

from . import data, style


def _spread(values, n):
    """n values of the sorted list ``values`` spread from its ends inwards (all if n ≥ len)."""
    values = sorted(values)
    if n >= len(values):
        return values
    idx = np.unique(np.round(np.linspace(0, len(values) - 1, max(n, 1))).astype(int))
    return [values[i] for i in idx]


def plot(inputs, cutoff=0.01, max_curves=8, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"]))).sort_values(["Bo_g", "theta_deg"])
    prof = data.by_run_id(inputs["profiles"])
    bogs = sorted(runs["Bo_g"].unique())
    thetas = sorted(runs["theta_deg"].unique())
    per_bog = max(1, max_curves // max(len(bogs), 1))
    band = np.nan
    for bog in bogs:
        s = runs[runs["Bo_g"] == bog]
        for th in _spread(s["theta_deg"].tolist(), per_bog):
            r = s[s["theta_deg"] == th].iloc[0]
            p = data.read(prof[r["run_id"]])
            mk = style.MARKERS[thetas.index(th) % len(style.MARKERS)]
            a.semilogx(p["dV_over_V"].abs(), p["y_over_H"], "-" + mk, ms=2.5,
                       color=style.bog_color(bog),
                       label=rf"$\mathrm{{Bo}}_g={bog:g}$, $\theta={th:g}°$")
            H = float(r["H_star"])
            if np.isfinite(H) and H > 2:
                band = np.nanmin([band, (math.ceil(H - 1e-9) - 2.0) / H])
    if np.isfinite(band):
        a.axhspan(band, 1.05, color="0.9", zorder=0, label="not used by the $Y_c$ rule")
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
        hc = runs[col].to_numpy(float)
        if np.isfinite(hc).any() and np.nanmax(hc) == 0:
            b.text(0.5, 0.3, f"no plug detected: |ΔV/V| ≥ {cutoff:g} up to the surface\n"
                   f"in all {int(np.isfinite(hc).sum())} steady runs (H_c = 0)",
                   transform=b.transAxes, ha="center", va="center", fontsize=6.5)
    b.set(xlabel=r"$\theta$ (°)", ylabel=rf"$H_c/H$ (cutoff {cutoff:g})")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
