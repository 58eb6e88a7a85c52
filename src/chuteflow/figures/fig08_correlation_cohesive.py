"""Fig. 8: surface pair correlation K(r)/K(1d) of cohesive flows for several θ, one panel per Bo_g:
the paper's Bo_g = 5, 15, 30, 45, or the preset's cohesive Bo_g values nearest to them.

Reads run_correlation.csv and tables/runs.csv."""
import pandas as pd

from . import data, style
from .fig07_correlation_bog0 import correlation_panel

PAPER_BOGS = (5.0, 15.0, 30.0, 45.0)


def plot(inputs, bogs=PAPER_BOGS, **_):
    fig, axes = style.figure("double", 4.6, ncols=2, nrows=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    corr = data.nonempty(data.by_run_id(inputs["correlation"]))
    runs = runs[runs["run_id"].isin(list(corr)) & (runs["Bo_g"] > 0)]
    chosen = data.pick_values(runs["Bo_g"], bogs)
    for k, ax in enumerate(axes):
        if k < len(chosen):
            bog = chosen[k]
            correlation_panel(ax, runs[runs["Bo_g"] == bog], corr)
            ax.set_title(rf"({chr(97 + k)}) $\mathrm{{Bo}}_g={bog:g}$", loc="left")
        else:
            ax.set(xlabel="$r/d$", ylabel=r"$K(r)/K(1d)$")
            ax.set_title(f"({chr(97 + k)})", loc="left")
            style.no_data(ax, "no further cohesive Bo_g with a steady analysed run\n"
                              "(paper: Bo_g = " + ", ".join(f"{b:g}" for b in bogs) + ")")
    return fig
