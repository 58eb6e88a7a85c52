"""The phase diagram as boundaries: θ_start(Bo_g) and θ_acc(Bo_g) (workflow/rules/boundaries.smk).

Axes as the paper's Fig. 3(a): θ (degrees) across, Bo_g up. Every run of the searches is drawn
in its regime's marker (small, faint), each boundary as the mean over realisations with the
spread (std over packing seeds) as error bars and the range of the realisations as a bar, and
the continuum model's onset for the paper's k of each τ_c route as lines (the mu_s and φH/d of
the table). The paper's points are drawn as a labelled reference (PAPER_STEADY_POINTS); they are
at the paper's depth, H ≈ 64 d, which a preset's layer need not have.
"""
import numpy as np
import pandas as pd

from . import style

#: The (Bo_g, θ in degrees) the paper names as steady flows, from rest on its 80 d box at
#: H ≈ 64 d. Ma et al. (2026) do not list the grid of Fig. 3(a) (its caption gives the range only); these are the
#: points its text and captions name: the two circled points of Fig. 3(b), (0, 20°) and
#: (20, 20°); the four flows of Figs. 5-6, (0, 16°), (15, 20°), (30, 24°), (50, 26°); and the
#: end of the noncohesive range of Fig. 9(a), "θ varying between 16° and 22°", (0, 22°).
PAPER_STEADY_POINTS = ((0.0, 16.0), (0.0, 20.0), (0.0, 22.0), (20.0, 20.0), (15.0, 20.0),
                       (30.0, 24.0), (50.0, 26.0))
#: Fig. 3's caption: steady uniform flow exists for θ ∈ [16°, 26°], Bo_g ∈ [0, 50].
PAPER_STEADY_RANGE = (16.0, 26.0)

BOUNDARY_STYLE = {
    "theta_start": dict(color="tab:blue", marker="o", label=r"$\theta_\mathrm{start}$"),
    "theta_acc": dict(color="tab:red", marker="^", label=r"$\theta_\mathrm{acc}$"),
}
ROUTE_LABEL = {"umax": r"$u_\max$", "Hc_0.01": r"$H_c$ (0.01)", "Hc_0.007": r"$H_c$ (0.007)",
               "Hc_0.005": r"$H_c$ (0.005)", "rumpf_Z": "Rumpf, $Z$",
               "rumpf_Zc": r"Rumpf, $Z_c$"}


def plot(table, runs, paper_k=None, routes=("umax", "Hc_0.01", "rumpf_Zc"), **_):
    """table: boundaries.csv; runs: boundary_runs.csv (DataFrames); paper_k: {k_<route>: k}."""
    from chuteflow.boundaries import onset_angle

    fig, (ax,) = style.figure("double", 3.2)
    # a run made for theta_start alone (where theta_acc has its own, longer runs) tells only
    # whether the pile flows: steady or accelerating at its length is not theta_acc's class
    start_only = (runs["searches"].astype(str) == "theta_start") if "searches" in runs else (
        pd.Series(False, index=runs.index))
    flows = start_only & runs["regime"].isin(["steady", "accelerating"])
    for reg, st in style.REGIME_STYLE.items():
        s = runs[(runs["regime"] == reg) & ~flows]
        if len(s):
            ax.plot(s["theta_deg"], s["Bo_g"], ls="none", alpha=0.35, ms=2.5,
                    **dict(st, label=f"run: {st['label']}"))
    if flows.any():
        ax.plot(runs.loc[flows, "theta_deg"], runs.loc[flows, "Bo_g"], ls="none", alpha=0.35,
                ms=2.5, marker="o", mfc="none", color="tab:blue",
                label=r"run: flows ($\theta_\mathrm{start}$'s run)")
    for k, st in BOUNDARY_STYLE.items():
        if k not in table:
            continue
        bound = table.get(f"{k}_bound", pd.Series("", index=table.index)).fillna("").astype(str)
        for side, mark in ((">", 5), ("<", 4)):  # one-sided: the range's end
            sel = bound.str.startswith(side)
            if sel.any():
                ax.plot([float(v[1:]) for v in bound[sel]], table.loc[sel, "Bo_g"], ls="none",
                        marker=mark, ms=6, mfc="none", mec=st["color"],
                        label=f"{st['label']} {side} the searched range")
        ok = np.isfinite(table[k].to_numpy(float))
        t = table[ok]
        if not len(t):
            continue
        err = t[f"{k}_std"].fillna(0.0).to_numpy(float)
        ax.errorbar(t[k], t["Bo_g"], xerr=err, ls="-", capsize=2, ms=4, lw=1.0, **st)
        for j, d in enumerate(t.to_dict("records")):  # the realisations' range
            ax.plot([d[f"{k}_min"], d[f"{k}_max"]], [d["Bo_g"], d["Bo_g"]], color=st["color"], lw=3,
                    alpha=0.3, solid_capstyle="butt",
                    label=f"{st['label']}: range of the seeds" if j == 0 else None)
    mu_s = float(np.nanmean(table["mu_s"])) if "mu_s" in table else np.nan
    phiH = float(np.nanmean(table["phiH_d"])) if "phiH_d" in table else np.nan
    if paper_k and np.isfinite(mu_s) and mu_s > 0 and np.isfinite(phiH):
        b = np.linspace(0.0, max(float(table["Bo_g"].max()), 1.0), 60)
        for j, r in enumerate(routes):
            k = paper_k.get(f"k_{r}")
            if k is None:
                continue
            th = [onset_angle(k, x, mu_s, phiH) for x in b]
            ax.plot(th, b, color="0.35", lw=0.8, ls=("--", ":", "-.")[j % 3],
                    label=f"model onset, paper's k {ROUTE_LABEL.get(r, r)} = {k:g}")
    pb, pt = np.array(PAPER_STEADY_POINTS).T
    ax.plot(pt, pb, ls="none", marker="*", ms=6, mfc="none", mec="k", mew=0.7,
            label="paper: steady flows it names (H ≈ 64 d)")
    for x in PAPER_STEADY_RANGE:
        ax.axvline(x, color="k", lw=0.5, ls=":")
    ax.plot([], [], color="k", lw=0.5, ls=":", label="paper: steady range 16°-26° (Fig. 3a)")
    ax.set(xlabel=r"$\theta$ (°)", ylabel=r"$\mathrm{Bo}_g$")
    ymax = max(float(table["Bo_g"].max()) * 1.15 + 1.0, 5.0)
    if ymax < 45:  # the paper's points above the preset's Bo_g stay off the axes, noted
        ax.set_ylim(-0.05 * ymax, ymax)
        ax.text(0.98, 0.02, "paper's points above the axes' Bo_g not shown", ha="right",
                va="bottom", transform=ax.transAxes, fontsize=5, color="0.3")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6, ncol=1)
    return fig


def plot_files(table_csv, runs_csv, paper_k=None):
    return plot(pd.read_csv(table_csv), pd.read_csv(runs_csv), paper_k)
