"""Fig. 17: (a) I(y) of the steady runs at one Bo_g (the paper's 25, or the preset's nearest value
with local Coulomb points) for several θ, the target I values marked; (b) τ vs P at those I values —
one symbol per crossing of a run's I(y) with the target (fits/local_coulomb_points.csv) — with the
affine fits τ = μ P + τ_c (fits/local_coulomb.csv). Stresses in m g/d."""
import numpy as np
import pandas as pd

from . import data, style

I_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")


def plot(inputs, bog=25.0, I_targets=(0.05, 0.1, 0.15), **_):
    fig, (a, b) = style.figure("double", 2.7, ncols=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    prof = data.nonempty(data.by_run_id(inputs["profiles"]))
    pts = pd.read_csv(inputs["local_points"])
    local = pd.read_csv(inputs["local"])
    with_points = sorted(set(pts["Bo_g"])) if len(pts) else []
    with_prof = sorted(set(runs[runs["run_id"].isin(list(prof))]["Bo_g"]))
    pool = with_points or with_prof
    chosen = data.pick_values(pool, [bog], 1)
    shown = chosen[0] if chosen else None
    tag = (rf"$\mathrm{{Bo}}_g={shown:g}$" + ("" if shown == bog else f" (paper: {bog:g})")
           if shown is not None else "")

    n_curves = 0
    if shown is not None:
        for r in runs[runs["Bo_g"] == shown].sort_values("theta_deg").itertuples():
            p = prof.get(r.run_id)
            if p is None:
                continue
            n_curves += 1
            a.plot(p["I"], p["y_over_H"], "-o", ms=2, color=style.theta_color(r.theta_deg),
                   label=rf"$\theta={r.theta_deg:g}°$")
    for k, t in enumerate(I_targets):
        a.axvline(t, color=I_COLORS[k % len(I_COLORS)], ls=":", lw=0.8)
    if n_curves:
        a.legend(title=tag, fontsize=5.5, title_fontsize=6)
    else:
        style.no_data(a, "no steady analysed run with an I(y) profile")
    a.set(xlabel="$I$", ylabel="$y/H$", ylim=(0, 1.05))
    style.panel_label(a, "a")

    n_pts = 0
    for k, t in enumerate(I_targets):
        c = I_COLORS[k % len(I_COLORS)]
        s = pts[(pts["Bo_g"] == shown) & np.isclose(pts["I"], t)] if shown is not None else pts[:0]
        n_pts += len(s)
        f = local[(local["Bo_g"] == shown) & np.isclose(local["I"], t)] if len(local) else local
        mu = float(f["mu"].iloc[0]) if len(f) else np.nan
        tc = float(f["tau_c_star"].iloc[0]) if len(f) else np.nan
        lab = rf"$I={t:g}$"
        if len(s):
            b.plot(s["P_star"], s["tau_star"], "o", color=c, ms=3)
        if np.isfinite(mu) and np.isfinite(tc) and len(s):
            P = np.linspace(0, s["P_star"].max() * 1.1, 20)
            b.plot(P, mu * P + tc, "-", color=c, lw=0.9)
            lab += rf": $\tau={mu:.3f}\,P{tc:+.3f}$"
        elif len(s):
            note = str(f["note"].iloc[0]) if len(f) else "no fit"
            lab += f": not fitted ({note})"
        else:
            lab += ": no (P, τ) pair"
        b.plot([], [], "-o", color=c, ms=3, label=lab)
    if n_pts:
        b.legend(title=tag, fontsize=5.5, title_fontsize=6, loc="upper left")
        b.set_xlim(left=0)
        b.set_ylim(bottom=min(0, b.get_ylim()[0]))
    else:
        style.no_data(b, "no local (P, τ) pair at the target I values\n(fits/local_coulomb_points.csv)")
    b.set(xlabel=r"$P/(mg/d)$", ylabel=r"$\tau/(mg/d)$")
    style.panel_label(b, "b")
    return fig
