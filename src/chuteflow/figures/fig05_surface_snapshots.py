"""Fig. 5: snapshots of the upper layers of the flow (last recorded frame), surface grains in black,
for the steady runs of the preset nearest to the paper's (Bo_g, θ) = (0, 16°), (15, 20°), (30, 24°),
(50, 26°), with Bo_g scaled to the preset's range (data.nearest_runs_scaled). Each panel's title
names the run shown and the paper's pair(s) it stands for.

Reads the per-run snapshot tables (``run_snapshot.csv``: x_star, y_star, r_star, glued, surface, with
L_star in the JSON sidecar); nothing is measured here."""
import numpy as np
import pandas as pd
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle

from . import data, style

PAPER_TARGETS = ((0, 16.0), (15, 20.0), (30, 24.0), (50, 26.0))
FREE, SURFACE, GLUED = "0.78", "k", "0.35"


def _draw(ax, snap, L, depth):
    top = float((snap["y_star"] + snap["r_star"]).max())
    lo = max(top - depth, float((snap["y_star"] - snap["r_star"]).min()))
    vis = snap[snap["y_star"] + snap["r_star"] >= lo]
    patches, colors = [], []
    for shift in (-L, 0.0, L):  # periodic images, so that the panel edges are filled
        for r in vis.itertuples():
            x = r.x_star + shift
            if x + r.r_star < 0 or x - r.r_star > L:
                continue
            patches.append(Circle((x, r.y_star), r.r_star))
            colors.append(GLUED if r.glued else SURFACE if r.surface else FREE)
    ax.add_collection(PatchCollection(patches, facecolors=colors, edgecolors="none"))
    ax.set_xlim(0, L)
    ax.set_ylim(lo, top + 0.3)
    ax.set_aspect("equal")
    return sum(c == SURFACE for c in colors)


def plot(inputs, targets=PAPER_TARGETS, depth=16.0, **_):
    runs = data.campaign(pd.read_csv(inputs["runs"]))
    snaps = data.nonempty(data.by_run_id(inputs["snapshots"]))
    runs = runs[runs["run_id"].isin(list(snaps))]
    flowing = data.steady(runs)  # the paper's four runs are steady flows; others only if none is
    picked = data.nearest_runs_scaled(flowing if len(flowing) else runs, targets)
    L = {rid: float(data.sidecar(p).get("L_star", np.nan))
         for rid, p in data.by_run_id(inputs["snapshots"]).items()}
    # wide periodic cells: one panel per row; narrow (small presets): 2 x 2
    Lmax = max([L.get(r["run_id"], np.nan) for r, _ in picked] + [80.0 if not picked else 0.0])
    wide = not np.isfinite(Lmax) or Lmax / depth >= 2.5
    n = max(len(picked), 1)
    if wide:
        fig, axes = style.figure("double", 1.0 + 1.45 * n, nrows=n)
    else:
        fig, axes = style.figure("double", 3.6 * ((n + 1) // 2), nrows=(n + 1) // 2,
                                 ncols=min(n, 2))
    for k, (r, stands_for) in enumerate(picked):
        ax = axes[k]
        snap = snaps[r["run_id"]]
        snap = snap.assign(glued=snap["glued"].astype(str).str.lower().isin(["true", "1"]),
                           surface=snap["surface"].astype(str).str.lower().isin(["true", "1"]))
        Lr = L.get(r["run_id"], np.nan)
        if not np.isfinite(Lr):
            Lr = float(snap["x_star"].max() + snap["r_star"].max())
        _draw(ax, snap, Lr, depth)
        paper = data.tuples_label(stands_for)
        ax.set_title(rf"({chr(97 + k)}) run $\mathrm{{Bo}}_g={r['Bo_g']:g}$, "
                     rf"$\theta={r['theta_deg']:g}°$ ({r['regime']})" + "\n"
                     rf"stands for the paper's {paper}",
                     loc="left", fontsize=7)
        ax.set(xlabel="$x/d$", ylabel="$y/d$")
    for ax in axes[len(picked):]:
        ax.set_visible(False)
    if not picked:
        axes[0].set_visible(True)
        style.no_data(axes[0], "no snapshot table (runs/<run id>/run_snapshot.csv) of a campaign run")
        axes[0].set(xlabel="$x/d$", ylabel="$y/d$")
    if picked:
        handles = [Circle((0, 0), 1, color=c) for c in (SURFACE, FREE, GLUED)]
        fig.legend(handles, ["surface grains", "other free grains (incl. grains in flight)",
                             "glued bottom grains"], loc="outside lower center", ncols=3,
                   fontsize=6)
    return fig
