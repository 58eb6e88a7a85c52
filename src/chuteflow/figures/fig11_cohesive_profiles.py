"""Fig. 11: predicted u(y)/√(gd) (eq. 10, lines) against the measured V(y)/√(gd) (symbols) of the
cohesive steady runs, one panel per Bo_g (the paper's 5, 15, 30, 45 or the preset's nearest).

The prediction of each run uses the calibrated μ(I) (fits/global_fits.csv), the run's τ_c fitted on
u_max (fits/tau_c_per_run.csv, tau_c_star_umax), and its measured H, φ and u_slip (tables/runs.csv);
u(y) itself is the continuum model (chuteflow.model), not a measurement."""
import numpy as np
import pandas as pd

from . import data, style
from .fig08_correlation_cohesive import PAPER_BOGS


def _prediction(r, tau_c_star, mu0, dmu, phi):
    from chuteflow import model  # scipy: imported only when a curve is drawn

    th = np.radians(r.theta_deg)
    ph = r.phi_bulk if phi is None else float(phi)
    k1, k2 = model.K1_K2(th, mu0, dmu, ph, r.H_star, tau_c_star)
    y = np.linspace(0, 1, 80)
    u = model.velocity_profile(y, k1, k2, r.u_slip_star / np.sqrt(r.H_star))
    return u * np.sqrt(r.H_star), y


def plot(inputs, bogs=PAPER_BOGS, phi=None, **_):
    fig, axes = style.figure("double", 4.8, ncols=2, nrows=2)
    runs = data.steady(data.campaign(pd.read_csv(inputs["runs"])))
    prof = data.nonempty(data.by_run_id(inputs["profiles"]))
    runs = runs[runs["run_id"].isin(list(prof)) & (runs["Bo_g"] > 0)]
    fits = data.fits_table(inputs["fits"])
    mu0, dmu = fits["mu0"].value, fits["dmu_over_I0"].value
    tau = pd.read_csv(inputs["tau_c"])
    tau = dict(zip(tau["run_id"], tau["tau_c_star_umax"])) if len(tau) else {}
    chosen = data.pick_values(runs["Bo_g"], bogs)
    for k, ax in enumerate(axes):
        ax.set(xlabel=r"$V/\sqrt{gd}$, $u/\sqrt{gd}$", ylabel="$y/H$", ylim=(0, 1.1))
        if k >= len(chosen):
            ax.set_title(f"({chr(97 + k)})", loc="left")
            style.no_data(ax, "no further cohesive Bo_g with a steady analysed run\n"
                              "(paper: Bo_g = " + ", ".join(f"{b:g}" for b in bogs) + ")")
            continue
        bog = chosen[k]
        ax.set_title(rf"({chr(97 + k)}) $\mathrm{{Bo}}_g={bog:g}$", loc="left")
        missing = []
        for r in runs[runs["Bo_g"] == bog].sort_values("theta_deg").itertuples():
            c = style.theta_color(r.theta_deg)
            p = prof[r.run_id]
            ax.plot(p["V_star"], p["y_over_H"], "o", ms=2.5, color=c,
                    label=rf"$\theta={r.theta_deg:g}°$")
            t = float(tau.get(r.run_id, np.nan))
            if np.isfinite(t) and np.isfinite(mu0) and np.tan(np.radians(r.theta_deg)) > mu0:
                u, y = _prediction(r, t, mu0, dmu, phi)
                ax.plot(u, y, "-", color=c, lw=0.9)
            else:
                missing.append(f"{r.theta_deg:g}°")
        ax.plot([], [], "k-", lw=0.9, label=r"eq. (10), $\tau_c$ from $u_\max$")
        ax.legend(loc="upper left", fontsize=5.5)
        if missing:
            why = ("μ(I) not calibrated: " + str(fits["mu0"].note) if not np.isfinite(mu0)
                   else "no τ_c fitted on u_max (fits/tau_c_per_run.csv)")
            style.no_data(ax, f"no prediction at θ = {', '.join(missing)}:\n{why}", y=0.2,
                          x=0.6, fontsize=5.5)
    return fig
