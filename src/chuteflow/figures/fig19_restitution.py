"""Fig. 19 (appendix): restitution study, Bo_g = 30, θ = 24.5°, e = 0 … 0.8 on the thinner layer.
(a) V/√(gH) vs t/√(H/g); (b) V(y) over the analysed window (the paper: t/√(H/g) ∈ [100, 120], the
block's ``window_star``; the window is in the panel title) of every run that flows, steady or
not (as the paper shows e = 0.5 and 0.8; a run not steady is marked so), with the plug top Y_c = H − H_c predicted
by eq. (17) with the k fitted on H_c (cutoff 0.01), falling back to k from u_max when no plug was
measured; the paper's H_c/d = 18.4 (for its own H ≈ 54 d) is quoted as a labelled reference."""
import numpy as np
import pandas as pd

from . import data, style


def plot(inputs, cutoff=0.01, **_):
    from chuteflow import model
    from chuteflow.fits import PAPER_APPENDIX_HC_STAR

    fig, (a, b) = style.figure("double", 2.6, ncols=2)
    runs = pd.read_csv(inputs["runs"])
    rest = data.restitution(runs).sort_values("e")
    ts = data.by_run_id(inputs["timeseries"])
    prof = data.by_run_id(inputs["profiles"])
    cm = style.plt.get_cmap("cividis")
    shown = 0
    for r in rest.itertuples():
        c = cm(min(r.e / 0.8, 1.0) * 0.9)
        t = data.read(ts[r.run_id])
        a.plot(t["t_star"], t["V_over_sqrt_gH"], color=c,
               label=f"e = {r.e:g} ({r.regime.replace('_', ' ')})")
        p = data.read(prof[r.run_id])
        if len(p):
            shown += 1
            note = "" if r.regime == "steady" else f" ({r.regime})"
            b.plot(p["V_star"], p["y_star"], "-o", ms=2, color=c, label=f"e = {r.e:g}{note}")
    if rest.empty:
        style.no_data(a, "no restitution run in this preset")
    else:
        a.legend()
    if not shown:
        style.no_data(b, "no analysed (flowing) restitution run in this preset")
    else:
        done = rest[rest["analysed"].astype(bool)] if "analysed" in rest else rest
        if "window_start_star" in done and len(done):
            b.set_title(rf"$t/\sqrt{{H/g}}\in[{done['window_start_star'].min():.0f},"
                        rf"{done['window_end_star'].max():.0f}]$", fontsize=7)
        fits = data.fits_table(inputs["fits"]) if inputs.get("fits") else {}
        k, how = np.nan, ""
        for key, name in ((f"k_Hc_{cutoff:g}", "H_c"), ("k_umax", "u_max")):
            if key in fits and np.isfinite(float(fits[key].value)):
                k, how = float(fits[key].value), name
                break
        mu0 = float(fits["mu0"].value) if "mu0" in fits else np.nan
        if np.isfinite(k) and np.isfinite(mu0) and len(done):
            r0 = done.iloc[0]
            hc = float(model.plug_thickness_eq17(k, r0["Bo_g"], np.radians(r0["theta_deg"]), mu0,
                                                 float(np.nanmean(done["phi_bulk"]))))
            H = float(np.nanmean(done["H_star"]))
            if np.isfinite(hc) and hc > 0:
                b.axhline(H - min(hc, H), color="k", ls="--", lw=0.8,
                          label=rf"$Y_c$, eq. (17), $k={k:.2g}$ (from {how})")
        b.plot([], [], " ", label=rf"paper: $H_c/d={PAPER_APPENDIX_HC_STAR:g}$ at $H\approx54d$")
        b.legend()
    a.set(xlabel=r"$t/\sqrt{H/g}$", ylabel=r"$V/\sqrt{gH}$")
    b.set(xlabel=r"$V/\sqrt{gd}$", ylabel="$y/d$")
    style.panel_label(a, "a")
    style.panel_label(b, "b")
    return fig
