"""Fig. 12: τ_c/(mg/d) vs Bo_g by every route: matching u_max (eq. 11), matching H_c (eq. 9) for the
three ΔV/V cutoffs, the local Coulomb fits (Sec. VI), and the Rumpf–Richefeu prediction (eq. 19)
with Z and with Z_c. Symbols: one per run (or per (Bo_g, I) for the local fits); coloured lines:
the fitted τ_c = k F_c/d, k in the legend; grey lines: the paper's k (reference only).

Reads fits/tau_c_per_run.csv, fits/local_coulomb.csv and fits/global_fits.csv."""
import numpy as np
import pandas as pd

from ..analysis.plug import DEFAULT_CUTOFFS
from . import data, style

# key of global_fits.csv -> (column of tau_c_per_run.csv, label, colour, marker, line style)
def _routes(cutoffs):
    r = [("k_umax", "tau_c_star_umax", r"$u_\max$", "tab:blue", "x", "-")]
    reds, mks = ("tab:red", "firebrick", "salmon"), ("o", "s", "^")
    for k, c in enumerate(cutoffs):
        r.append((f"k_Hc_{c:g}", f"tau_c_star_Hc_{c:g}", rf"$H_c$, $\Delta V/V={c:g}$",
                  reds[k % 3], mks[k % 3], "-"))
    r.append(("k_rumpf_Z", "k_rumpf_Z", r"Rumpf, $Z$", "k", ".", "--"))
    r.append(("k_rumpf_Zc", "k_rumpf_Zc", r"Rumpf, $Z_c$", "k", ".", "-"))
    return r


def plot(inputs, cutoffs=DEFAULT_CUTOFFS, **_):
    fig, (ax,) = style.figure("double", 3.3)
    per_run = pd.read_csv(inputs["tau_c"])
    local = pd.read_csv(inputs["local"])
    fits = data.fits_table(inputs["fits"])
    PAPER = data.paper_values(inputs["fits"])
    # the Bo_g range of the data (the paper's 50 when there are none)
    bs = [float(b) for b in per_run.get("Bo_g", [])] + [float(b) for b in local.get("Bo_g", [])]
    bs = [b for b in bs if np.isfinite(b) and b > 0]
    bmax = 1.15 * max(bs) if bs else 50.0
    B = np.linspace(0, bmax, 20)
    n_points = 0
    for key, col, label, c, mk, ls in _routes(cutoffs):
        if col in per_run and len(per_run):
            y = per_run[col].to_numpy(float)
            if key.startswith("k_rumpf"):
                y = y * per_run["Bo_g"].to_numpy(float)  # per-run k  ->  tau_c_star = k Bo_g
            ok = np.isfinite(y)
            n_points += int(ok.sum())
            ax.plot(per_run["Bo_g"][ok], y[ok], mk, color=c, mfc="none" if mk in "os^" else c,
                    ms=4 if mk != "." else 6, ls="none")
        est = fits.get(key)
        kv = float(est.value) if est is not None else np.nan
        if np.isfinite(kv):
            ax.plot(B, kv * B, color=c, ls=ls, lw=0.9, marker=mk, markevery=[],
                    mfc="none" if mk in "os^" else c,
                    label=f"{label}: $k={kv:.3g}\\pm{float(est.err):.2g}$")
        else:
            ax.plot([], [], color=c, ls=ls, marker=mk, mfc="none",
                    label=f"{label}: not fitted")
        p = float(PAPER.get(key, np.nan))
        if np.isfinite(p):
            ax.plot(B, p * B, color="0.65", ls=":" if ls == "-" else "--", lw=0.7, zorder=0)
            ax.text(0.98 * B[-1], p * 0.98 * B[-1], f"paper, {label}: $k={p:g}$", fontsize=5,
                    color="0.45", ha="right", va="bottom",
                    bbox=dict(fc="w", ec="none", alpha=0.6, pad=0.2))
    if len(local) and "tau_c_star" in local:
        ok = np.isfinite(local["tau_c_star"].to_numpy(float)) & (local["Bo_g"] > 0)
        n_points += int(ok.sum())
        ax.errorbar(local["Bo_g"][ok], local["tau_c_star"][ok], yerr=local["tau_c_star_err"][ok],
                    fmt="D", color="tab:purple", mfc="none", ms=3.5, capsize=1.5,
                    label="local Coulomb fits (Sec. VI)")
    if not n_points:
        style.no_data(ax, "no τ_c estimate of a steady cohesive run\n"
                          "(fits/tau_c_per_run.csv and fits/local_coulomb.csv are empty or NaN)")
    ax.plot([], [], color="0.65", ls=":", label="paper's k (grey, labelled)")
    ax.set(xlabel=r"$\mathrm{Bo}_g$", ylabel=r"$\tau_c/(mg/d)$", xlim=(0, bmax * 1.0))
    ax.set_ylim(bottom=0)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=6)
    return fig
