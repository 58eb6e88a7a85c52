"""Fig. 2: snapshot of the packing: free grains, their periodic images, the glued bottom."""
import json

import matplotlib.collections as mc
import matplotlib.patches as mp
import pandas as pd

from . import style


def plot(inputs, **_):
    g = pd.read_csv(inputs["packing"])
    meta = json.load(open(inputs["packing"] + ".json"))
    L = meta["L_star"]
    H = g["y_star"].max() + 1
    w = style.DOUBLE
    fig, (ax,) = style.figure("double", max(1.2, min(6.0, w * H / (1.4 * L) + 0.5)))
    for shift, alpha in ((-L, 0.35), (0.0, 1.0), (L, 0.35)):
        for glued, color in ((False, "tab:blue"), (True, "0.2")):
            s = g[g["glued"] == glued]
            circles = [mp.Circle((x + shift, y), r) for x, y, r in zip(s.x_star, s.y_star, s.r_star)]
            ax.add_collection(mc.PatchCollection(circles, fc=color, ec="none", alpha=alpha))
    ax.axvline(0, color="k", lw=0.5, ls="--")
    ax.axvline(L, color="k", lw=0.5, ls="--")
    ax.set(xlim=(-0.2 * L, 1.2 * L), ylim=(-0.5, H), aspect="equal", xlabel="$x/d$", ylabel="$y/d$")
    ax.set_title(f"packing: {meta['n_free']} free grains (blue), {meta['n_fixed']} glued (black), "
                 f"L = {L:.1f} d, H = {meta['H_star']:.1f} d; periodic images faded")
    return fig
