"""Fig. 4: (a) ΔV/V(y) of the steady runs; (b) H_c/H vs θ for every Bo_g (cutoff 0.01).

(a) At most ``max_curves`` profiles, spread over Bo_g (colour) and θ (marker): for each Bo_g the
runs at the extreme and middle angles. Open markers: the surface layers that the Y_c rule does not
use (the sparse top layer and the difference into it, chuteflow.analysis.plug). When the campaign
mixes layer heights, the legends give each run's (or Bo_g series') H, and (b) draws one series per
Bo_g and layer (open markers: a layer of another depth than the campaign's median).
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


def _h_note(H, H_ref):
    """' (H ≈ 34 d)' for a run on a layer of another depth (data.other_depth), else ''."""
    return f" ($H\\approx{H:.0f}d$)" if data.other_depth(H, H_ref) else ""


def plot(inputs, cutoff=0.01, max_curves=10, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"]))).sort_values(["Bo_g", "theta_deg"])
    prof = data.by_run_id(inputs["profiles"])
    bogs = sorted(runs["Bo_g"].unique())
    thetas = sorted(runs["theta_deg"].unique())
    per_bog = max(1, max_curves // max(len(bogs), 1))
    H_ref = float(np.nanmedian(runs["H_star"])) if len(runs) else np.nan
    for bog in bogs:
        s = runs[runs["Bo_g"] == bog].sort_values(["theta_deg", "H_star"])
        # spread over the runs (not the angles): two layers may have a run at the same θ
        for k in _spread(list(range(len(s))), per_bog):
            r = s.iloc[k]
            th = float(r["theta_deg"])
            p = data.read(prof[r["run_id"]])
            mk = style.MARKERS[thetas.index(th) % len(style.MARKERS)]
            c = style.bog_color(bog)
            H = float(r["H_star"])
            x, y = p["dV_over_V"].abs().to_numpy(float), p["y_over_H"].to_numpy(float)
            used = (p["y_star"].to_numpy(float) < math.ceil(H - 1e-9) - 2.0 if np.isfinite(H)
                    else np.ones(len(p), bool))
            a.semilogx(x, y, "-", color=c)
            a.semilogx(x[used], y[used], mk, ms=2.5, color=c, ls="none",
                       label=rf"$\mathrm{{Bo}}_g={bog:g}$, $\theta={th:g}°$" + _h_note(H, H_ref))
            a.semilogx(x[~used], y[~used], mk, ms=2.5, color=c, mfc="w", ls="none")
    if len(runs):
        a.plot([], [], "o", color="0.5", mfc="w", ms=2.5, label="not used by the $Y_c$ rule")
    a.axvline(cutoff, color="k", lw=0.6, ls=":", label=f"cutoff {cutoff:g}")
    a.set(xlabel=r"$|\Delta V/V|$", ylabel="$y/H$", ylim=(0, 1.05))
    col = f"Hc_over_H_{cutoff:g}"
    # one series per Bo_g and layer (geometry): a line never joins runs of two layer depths;
    # series on a layer of another depth have open markers and their H in the legend
    series = runs.groupby(["Bo_g", "geometry"]) if "geometry" in runs else runs.groupby("Bo_g")
    for key, s in series:
        bog = key[0] if isinstance(key, tuple) else key
        note = _h_note(float(np.nanmedian(s["H_star"])), H_ref)
        b.errorbar(s["theta_deg"], s[col], yerr=s[col + "_err"], fmt="-o", capsize=1.5,
                   color=style.bog_color(bog), mfc="w" if note else None,
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$" + note)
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
