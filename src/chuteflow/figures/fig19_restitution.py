"""Fig. 19 (appendix): restitution study, Bo_g = 30, θ = 24.5°, e = 0 … 0.8 on the thinner layer.
(a) V/√(gH) vs t/√(H/g); (b) V(y) over the steady window with the plug predicted by eq. (17) with
the fitted k (cutoff 0.01) — and the paper's H_c/d = 18.4 for its own H ≈ 54 d as a reference."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, **_):
    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = pd.read_csv(inputs["runs"])
    rest = runs[runs["geometry"] != "main"].sort_values("e")
    ts = data.by_run_id(inputs["timeseries"])
    prof = data.by_run_id(inputs["profiles"])
    cm = style.plt.get_cmap("cividis")
    shown = 0
    for r in rest.itertuples():
        c = cm(min(r.e / 0.8, 1.0) * 0.9)
        t = data.read(ts[r.run_id])
        a.plot(t["t_star"], t["V_over_sqrt_gH"], color=c, label=f"e = {r.e:g} ({r.regime})")
        p = data.read(prof[r.run_id])
        if len(p):
            shown += 1
            b.plot(p["V_star"], p["y_star"], "-o", ms=2, color=c, label=f"e = {r.e:g}")
    if rest.empty:
        style.no_data(a, "no restitution run in this preset")
    else:
        a.legend()
    if not shown:
        style.no_data(b, "no steady analysed restitution run in this preset")
    else:
        b.legend()
    a.set(xlabel=r"$t/\sqrt{H/g}$", ylabel=r"$V/\sqrt{gH}$")
    b.set(xlabel=r"$V/\sqrt{gd}$", ylabel="$y/d$")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
