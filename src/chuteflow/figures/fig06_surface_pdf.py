"""Fig. 6: (a) PDF of the surface fluctuation η = h − h̄ (eq. 15) with its Gaussian fit, for the
steady runs nearest to the paper's (Bo_g, θ) = (0, 16°), (15, 20°), (30, 24°), (50, 26°);
(b) σ (the Gaussian's standard deviation, per run) vs θ for every Bo_g.

Reads run_eta_pdf.csv (eta_star, pdf, gaussian_fit) and tables/runs.csv (sigma_eta_star)."""
import numpy as np
import pandas as pd

from . import data, style
from .fig05_surface_snapshots import PAPER_TARGETS


def plot(inputs, targets=PAPER_TARGETS, **_):
    fig, (a, b) = style.figure("double", 2.7, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    pdfs = data.nonempty(data.by_run_id(inputs["eta_pdf"]))
    picked = data.nearest_runs_scaled(runs[runs["run_id"].isin(list(pdfs))], targets)
    for k, (r, stands_for) in enumerate(picked):
        p = pdfs[r["run_id"]]
        c = style.bog_color(r["Bo_g"])
        a.plot(p["eta_star"], p["pdf"], style.MARKERS[k % len(style.MARKERS)], ms=2.5, mfc="none", color=c,
               label=rf"$\mathrm{{Bo}}_g={r['Bo_g']:g}$, $\theta={r['theta_deg']:g}°$, "
                     rf"$\sigma={r['sigma_eta_star']:.2f}\,d$")
        a.plot(p["eta_star"], p["gaussian_fit"], "-", color=c)
    if picked:
        a.plot([], [], "k-", label="Gaussian fit")
        a.legend(title="nearest runs to the paper's\n" + data.tuples_label(targets), fontsize=5.5,
                 title_fontsize=5.5, loc="upper left")
    else:
        style.no_data(a, "no steady analysed run with an η PDF (run_eta_pdf.csv)")
    a.set(xlabel=r"$\eta/d$", ylabel=r"PDF $\times\,d$")
    style.panel_label(a, "a")

    shown = 0
    for j, (bog, s) in enumerate(runs.sort_values("theta_deg").groupby("Bo_g")):
        ok = np.isfinite(s["sigma_eta_star"].to_numpy(float))
        if not ok.any():
            continue
        shown += 1
        b.errorbar(s["theta_deg"][ok], s["sigma_eta_star"][ok], yerr=s["sigma_eta_star_err"][ok],
                   fmt="-" + style.MARKERS[j % len(style.MARKERS)], capsize=1.5,
                   color=style.bog_color(bog),
                   label=rf"$\mathrm{{Bo}}_g={bog:g}$")
    if shown:
        b.legend()
    else:
        style.no_data(b, "no steady analysed run with σ (runs.csv sigma_eta_star)")
    b.set(xlabel=r"$\theta$ (°)", ylabel=r"$\sigma/d$")
    style.panel_label(b, "b")
    return fig
