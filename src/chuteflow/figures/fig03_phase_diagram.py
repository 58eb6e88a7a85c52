"""Fig. 3: (a) phase diagram θ × Bo_g of the campaign; (b) V(y) for Bo_g = 20 and 0 at θ = 20°,
inset φ(y).

(b) When the preset lacks the paper's cohesive run, the nearest analysed cohesive run is shown and
the cohesionless run is taken at *its* θ (nearest), so that the two profiles differ by Bo_g only."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, theta_b=20.0, bogs_b=(20.0, 0.0), **_):
    fig, (a, b) = style.figure("double", 2.8, ncols=2)
    ph = data.campaign(pd.read_csv(inputs["phase"]))
    for reg, st in style.REGIME_STYLE.items():
        s = ph[ph["regime"] == reg]
        if len(s):
            a.plot(s["theta_deg"], s["Bo_g"], ls="none", **st)
    a.set(xlabel=r"$\theta$ (°)", ylabel=r"$\mathrm{Bo}_g$")
    a.legend(loc="lower left", bbox_to_anchor=(0.1, 1.0), ncol=3, fontsize=6, frameon=False,
             borderaxespad=0.2, handletextpad=0.2, columnspacing=0.8)
    a.set_title(f"{len(ph)} runs", loc="right")
    style.panel_label(a, "a")

    runs = data.campaign(pd.read_csv(inputs["runs"]))
    prof = data.by_run_id(inputs["profiles"])
    ins = b.inset_axes([0.62, 0.12, 0.34, 0.4])
    missing = []
    analysed = runs[runs["run_id"].isin([r for r in prof if not data.read(prof[r]).empty])]
    theta_pick = theta_b
    # the cohesive run first (the paper's, or the nearest analysed one), then the others at its θ
    for k, bog in sorted(enumerate(bogs_b), key=lambda kb: -kb[1]):
        same_side = analysed[(analysed["Bo_g"] > 0) == (bog > 0)]
        row = data.nearest_run(same_side, theta_pick, bog)
        if row is None:
            missing.append(f"Bo_g = {bog:g}, θ = {theta_b:g}°")
            continue
        p = data.read(prof[row["run_id"]])
        rb, rt = float(row["Bo_g"]), float(row["theta_deg"])
        if bog > 0:
            theta_pick = rt
        note = "" if (rb, rt) == (bog, theta_b) else f" (paper: {bog:g}, {theta_b:g}°)"
        c = style.bog_color(rb)
        b.plot(p["V_star"], p["y_star"], "-o" if bog else "--o", color=c, ms=2.5,
               label=rf"$\mathrm{{Bo}}_g={rb:g}$, $\theta={rt:g}°${note}")
        ins.plot(p["phi"], p["y_star"], "-" if bog else "--", color=c)
    if missing:
        style.no_data(b, "no steady analysed run:\n" + "\n".join(missing), y=0.75)
    if len(missing) == len(bogs_b):
        ins.set_visible(False)
    b.set(xlabel=r"$V/\sqrt{gd}$", ylabel=r"$y/d$")
    ins.set_xlabel(r"$\phi$", fontsize=6, labelpad=1)
    ins.tick_params(labelsize=5)
    ins.set_xlim(0.5, 0.9)
    if len(b.get_legend_handles_labels()[0]):
        b.legend(loc="upper left")
    style.panel_label(b, "b")
    return fig
