"""Fig. 3: (a) phase diagram θ × Bo_g of the campaign; (b) V(y) for Bo_g = 20 and 0 at θ = 20°,
inset φ(y).

(a) When the campaign mixes layers (geometries), the runs of the geometry with most runs are filled
markers; the others are open markers shifted by +0.3° so that both stay visible, and the legend
gives each geometry's H. Runs that start from another run's flowing state (block key start_from)
are drawn as small diamonds in their regime's colour, shifted by −0.3°: they show where a flow
persists, not where it starts from rest.
(b) When the preset lacks the paper's cohesive run, the nearest analysed cohesive run *of a geometry
that also has a cohesionless run* is shown, and the cohesionless run is taken on the same layer at
its θ (nearest), so that the two profiles differ by Bo_g only."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, theta_b=20.0, bogs_b=(20.0, 0.0), **_):
    fig, (a, b) = style.figure("double", 2.8, ncols=2)
    ph = data.campaign(pd.read_csv(inputs["phase"]))
    runs = data.campaign(pd.read_csv(inputs["runs"]))
    geos = list(ph["geometry"].value_counts().index)
    H = runs.groupby("geometry")["H_packing_star"].median() if "H_packing_star" in runs else {}
    labelled = set()
    hot = data.from_flow(ph)
    for j, geo in enumerate(geos):
        for reg, st in style.REGIME_STYLE.items():
            s = ph[(ph["regime"] == reg) & (ph["geometry"] == geo) & ~hot]
            if len(s):
                st = dict(st, label=None if reg in labelled else st["label"])
                labelled.add(reg)
                if j:
                    st.update(mfc="none", ms=5)
                a.plot(s["theta_deg"] + 0.3 * j, s["Bo_g"], ls="none", **st)
    if hot.any():
        for reg, st in style.REGIME_STYLE.items():
            s = ph[(ph["regime"] == reg) & hot]
            if len(s):
                st = dict(st, marker="D", ms=3.5, label=None)
                a.plot(s["theta_deg"] - 0.3, s["Bo_g"], ls="none", **st)
        a.plot([], [], "D", color="0.4", ms=3.5, ls="none", label="from a flowing state")
    if len(geos) > 1:
        for j, geo in enumerate(geos):
            h = float(H.get(geo, np.nan)) if len(H) else np.nan
            a.plot([], [], "o", color="0.4", mfc="none" if j else "0.4",
                   label=f"{geo}" + (f", H ≈ {h:.0f} d" if np.isfinite(h) else ""))
    a.set(xlabel=r"$\theta$ (°)", ylabel=r"$\mathrm{Bo}_g$")
    a.plot([], [], ls="none", label=f"({len(ph)} runs)")  # in the legend, clear of the points
    a.legend(loc="lower left", bbox_to_anchor=(0.1, 1.0), ncol=3, fontsize=6, frameon=False,
             borderaxespad=0.2, handletextpad=0.2, columnspacing=0.8)
    style.panel_label(a, "a")

    prof = data.by_run_id(inputs["profiles"])
    ins = b.inset_axes([0.62, 0.12, 0.34, 0.4])
    missing = []
    analysed = runs[runs["run_id"].isin([r for r in prof if not data.read(prof[r]).empty])]
    # only layers that have both a cohesive and a cohesionless analysed run can be compared
    paired = [g for g, s in analysed.groupby("geometry") if (s["Bo_g"] > 0).any()
              and (s["Bo_g"] == 0).any()]
    if paired:
        analysed = analysed[analysed["geometry"].isin(paired)]
    theta_pick, geo_pick = theta_b, None
    # the cohesive run first (the paper's, or the nearest analysed one), then the others at its θ
    for k, bog in sorted(enumerate(bogs_b), key=lambda kb: -kb[1]):
        same_side = analysed[(analysed["Bo_g"] > 0) == (bog > 0)]
        if geo_pick is not None:
            same_side = same_side[same_side["geometry"] == geo_pick]
        row = data.nearest_run(same_side, theta_pick, bog)
        if row is None:
            missing.append(f"Bo_g = {bog:g}, θ = {theta_b:g}°")
            continue
        p = data.read(prof[row["run_id"]])
        rb, rt = float(row["Bo_g"]), float(row["theta_deg"])
        if bog > 0:
            theta_pick, geo_pick = rt, row["geometry"]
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
