"""Run time against error: what each solver setting costs and what it changes in the paper's numbers.

Scenes (the quick preset's layer: 330 grains, L = 20 d, H ≈ 16 d; one packing per seed, so the
seeds are independent realisations):

* ``noncohesive``: (θ, Bo_g) = (22°, 0);
* ``cohesive``: (28°, 20), a flow with a plug (the quick preset reaches it from a flowing state).

For each scene and seed a *source* run (reference NLGS, Quad < 1.666e-4) is made from rest
(noncohesive: 9000 steps at 22°; cohesive: 9000 steps at (26°, 7.5), then 9000 steps at (28°, 20)
from its last frame). Every setting then runs ``--steps`` steps of Δt = 2e-4 s (a setting with
another Δt: the same simulated time and frame times) from the source's last frame (a
common flowing state, ``start_from``) and is analysed by chuteflow.analysis.RunAnalysis from
``--skip-star`` √(H/g) on, as the workflow analyses a run.

The reference setting is the tightest: NNCG, Quad < 1e-6, overlap guard 1e-6 d, 20000 sweeps.
For each quantity q the error of a setting is the difference of its seed mean from the
reference's seed mean, in units of σ = √(Σ_seeds (err_s² + err_ref²)) / n_seeds (the block-
bootstrap errors of the runs, which are independent trajectories after the first few √(H/g)),
and also relative to the reference. Cost: wall seconds per simulated second (one core; the other
core may be busy, as noted in the CSV's machine column), the fastest of the seeds.

    python -m benchmarks.runtime_vs_error                       # every setting, 3 seeds
    python -m benchmarks.runtime_vs_error --scenes noncohesive --seeds 1
    snakemake --cores 2 bench                                   # the same, a scene per core


Writes results/bench/runtime_vs_error_runs.csv (one row per run), results/bench/
runtime_vs_error.csv (one row per setting, scene and quantity), runtime_vs_error_summary.csv
(one row per setting and scene: the largest |z|, χ², and whether the setting is consistent with
the reference; :func:`summary`) and the figure results/bench/runtime_vs_error.png. Runs are cached under results/bench/runs/.
"""
from __future__ import annotations

import json
import math
import os
import platform

import h5py
import numpy as np
import pandas as pd

from chuteflow.config import run_from_dict
from chuteflow.engine.run import Simulation

from .common import parser
from .flow_states import analysed_scalars, seed_packing

QUANTITIES = ["u_max_star", "u_slip_star", "gdot_b_star", "phi_bulk", "I_mid", "Z", "Zc",
              "Hc_star_0.01", "Hc_star_0.007", "Hc_star_0.005", "sigma_eta_star"]
SCENES = {"noncohesive": [(22.0, 0.0)], "cohesive": [(26.0, 7.5), (28.0, 20.0)]}
RUN = dict(dt=2e-4, record_every=100, checkpoint_every=3000, contact=dict(mu=0.2, k_r=5e-4),
           regime=dict(window_star=8.0, min_time_star=30.0, steady_rel_change=0.1,
                       early_stop=False))
SOURCE_STEPS = 9000
REFERENCE = "nncg_tol1e-06"
DEFAULT = "nncg_tol1.666e-04"  # every preset's setting
SETTINGS = {
    REFERENCE: dict(method="nncg", tol=1e-6, overlap_tol_d=1e-6, max_iterations=20000),
    "nlgs_tol1.666e-04": dict(method="nlgs", tol=1.666e-4),
    "nlgs_tol1e-03": dict(method="nlgs", tol=1e-3),
    "nncg_tol1.666e-04": dict(method="nncg", tol=1.666e-4),
    "nncg_tol5e-04": dict(method="nncg", tol=5e-4),
    "nncg_tol1e-03": dict(method="nncg", tol=1e-3),
    "nncg_tol1e-05": dict(method="nncg", tol=1e-5, max_iterations=20000),
    # the overlap guard (max-norm on every contact's constraint violation, in d), one knob at a
    # time against the reference, which tightens both the tolerance and the guard: the guard's
    # default, 1e-4 d, is a fifth of the rupture length ℓ_r = 5e-4 d of an adhesive contact
    "nncg_tol1.666e-04_ov1e-05": dict(method="nncg", tol=1.666e-4, overlap_tol_d=1e-5,
                                      max_iterations=20000),
    "nncg_tol1.666e-04_ov1e-06": dict(method="nncg", tol=1.666e-4, overlap_tol_d=1e-6,
                                      max_iterations=20000),
    "nncg_tol1e-06_ov1e-04": dict(method="nncg", tol=1e-6, max_iterations=20000),
    # the time step (the same simulated time and frame times: steps and record_every scaled)
    "nncg_dt1e-04": dict(method="nncg", dt=1e-4),
    "nncg_dt4e-04": dict(method="nncg", dt=4e-4),
    "nncg_tol1e-04": dict(method="nncg", tol=1e-4),
    # the other knobs of the step, one at a time around the default (nncg, 1.666e-4)
    "nncg_dt8e-04": dict(method="nncg", dt=8e-4),
    "nncg_thmj0.5": dict(method="nncg", theta_mj=0.5),   # the Moreau–Jean θ (default 1)
    "nncg_cap100": dict(method="nncg", max_iterations=100),   # the sweep cap (default 1000)
    "nncg_cap200": dict(method="nncg", max_iterations=200),
    "nncg_order_bottom_up": dict(method="nncg", sweep_order="bottom_up"),  # default top_down
    "nncg_order_key": dict(method="nncg", sweep_order="key"),
}


def _split(setting: dict) -> tuple[dict, float]:
    """(solver keys, Δt in s) of a setting."""
    solver = dict(setting)
    return solver, float(solver.pop("dt", RUN["dt"]))


def _run(pack, geom, theta, bog, setting, n_steps, out, start_from=None):
    """Run once (cached), ``n_steps`` steps of the preset's Δt (scaled to the setting's Δt);
    the wall time (s) is kept beside the run in ``<out>.wall.json``."""
    if not os.path.exists(out) or not os.path.exists(out + ".wall.json"):
        solver, dt = _split(setting)
        scale = RUN["dt"] / dt
        if abs(scale * n_steps - round(scale * n_steps)) > 1e-9 or \
                abs(scale * RUN["record_every"] - round(scale * RUN["record_every"])) > 1e-9:
            raise ValueError(f"Δt = {dt} does not divide the run into whole steps and frames")
        cfg = dict(RUN, theta_deg=theta, n_steps=int(round(scale * n_steps)), solver=solver,
                   dt=dt, record_every=int(round(scale * RUN["record_every"])),
                   checkpoint_every=int(round(scale * RUN["checkpoint_every"])))
        cfg["contact"] = dict(RUN["contact"], bog=bog)
        summary = Simulation(pack, run_from_dict(cfg), out, expect_geometry=geom,
                             start_from=start_from).run(resume=False)
        with open(out + ".wall.json", "w") as f:
            json.dump({"wall_seconds": summary.wall_seconds,
                       "machine": f"{platform.processor() or platform.machine()}"}, f)
    return out


def source_run(scene, seed, root):
    """The common flowing state of a scene and seed (reference NLGS), as a run file."""
    pack, geom = seed_packing(seed, root)
    prev = None
    for k, (theta, bog) in enumerate(SCENES[scene]):
        out = os.path.join(root, f"source_{scene}_seed{seed}_stage{k}.h5")
        prev = _run(pack, geom, theta, bog, {"method": "nlgs"}, SOURCE_STEPS, out,
                    start_from=prev)
    return prev


def one_run(scene, seed, setting, steps, skip_star, root):
    pack, geom = seed_packing(seed, root)
    theta, bog = SCENES[scene][-1]
    out = os.path.join(root, f"{scene}_seed{seed}_{setting}_n{steps}.h5")
    _run(pack, geom, theta, bog, SETTINGS[setting], steps, out,
         start_from=source_run(scene, seed, root))
    with open(out + ".wall.json") as f:
        wall = float(json.load(f)["wall_seconds"])
    with h5py.File(out, "r") as f:
        sweeps = f["diagnostics/iterations"][()]
        capped = int(f.attrs["unconverged_steps"])
    solver, dt = _split(SETTINGS[setting])
    row = dict(scene=scene, seed=seed, setting=setting, theta_deg=theta, Bo_g=bog,
               steps=sweeps.size, dt=dt, wall_s_per_simulated_s=wall / (steps * RUN["dt"]),
               mean_sweeps=sweeps.mean(), capped_steps=capped, **solver)
    row.update(analysed_scalars(out, QUANTITIES, skip_star))
    return row


def errors(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (scene, setting, quantity): seed means, difference from the reference in σ."""
    rows = []
    for (scene, setting), s in runs.groupby(["scene", "setting"]):
        ref = runs[(runs.scene == scene) & (runs.setting == REFERENCE)].set_index("seed")
        s = s.set_index("seed")
        seeds = s.index.intersection(ref.index)
        if len(seeds) == 0:
            continue
        for q in QUANTITIES:
            a, b = s.loc[seeds, q].to_numpy(float), ref.loc[seeds, q].to_numpy(float)
            ea, eb = s.loc[seeds, q + "_err"].to_numpy(float), ref.loc[seeds, q + "_err"]
            sigma = math.sqrt(np.nansum(ea**2 + np.asarray(eb, float)**2)) / len(seeds)
            diff = float(np.mean(a) - np.mean(b))
            # the same difference in units of the seed-to-seed scatter of the paired
            # differences (standard error of their mean; needs ≥ 2 seeds), which does not
            # assume that the bootstrap errors of short windows are right
            paired = a - b
            sigma_seeds = (float(np.std(paired, ddof=1)) / math.sqrt(len(seeds))
                           if len(seeds) >= 2 else np.nan)
            rows.append(dict(scene=scene, setting=setting, quantity=q, n_seeds=len(seeds),
                             value=float(np.mean(a)), reference=float(np.mean(b)),
                             difference=diff, sigma=sigma,
                             error_in_sigma=diff / sigma if sigma > 0 else np.nan,
                             sigma_seeds=sigma_seeds,
                             error_in_sigma_seeds=(diff / sigma_seeds if sigma_seeds > 0
                                                   else np.nan),
                             relative_error=diff / float(np.mean(b)) if np.mean(b) else np.nan,
                             # the fastest seed, as every benchmark here keeps the fastest
                             # timing: a run slowed by other work on the machine says nothing
                             # about the setting (the seeds' mean_sweeps do not depend on it)
                             wall_s_per_simulated_s=float(s.loc[seeds,
                                                                "wall_s_per_simulated_s"].min()),
                             mean_sweeps=float(s.loc[seeds, "mean_sweeps"].mean()),
                             capped_steps=int(s.loc[seeds, "capped_steps"].sum())))
    return pd.DataFrame(rows)


def identical_to_reference(err: pd.DataFrame) -> set:
    """(scene, setting) pairs whose every quantity equals the reference's exactly: the same runs
    (a knob that never binds, e.g. the overlap guard at tolerance 1e-6), not a test of it."""
    e = err[err.setting != REFERENCE]
    zero = e.assign(z=(e.difference == 0) | e.difference.isna()).groupby(["scene", "setting"]).z
    return {k for k, v in zero.all().items() if v}


def summary(err: pd.DataFrame, level: float = 0.95) -> pd.DataFrame:
    """Per (scene, setting): is the setting consistent with the reference over all quantities?

    With n quantities whose errors z = difference/σ (bootstrap σ) are N(0, 1) for a setting
    that changes nothing, "|z| < 1 on every quantity" happens with probability ~0.68^n (1.4 %
    for n = 11, if independent): a literal 1σ rule fails a perfect setting almost
    always. So beside it (``within_1sigma_or_1pct``: |z| ≤ 1 or |relative error| ≤ 1 % on every
    quantity) this gives two tests at ``level``: the largest |z| against the Šidák threshold
    z* = Φ⁻¹(1 − (1 − level^(1/n))/2) (2.83 for n = 11 at 95 %), and χ² = Σ z² against the χ²
    distribution with n degrees of freedom (scipy.stats.chi2.sf). Quantities are correlated
    (the three H_c, u_max and u_slip), so both are approximate. A setting identical to the
    reference (:func:`identical_to_reference`) is left out.
    """
    from scipy import stats
    rows = []
    same = identical_to_reference(err)
    for (scene, setting), e in err[err.setting != REFERENCE].groupby(["scene", "setting"]):
        if (scene, setting) in same:
            continue
        z = e.error_in_sigma.to_numpy(float)
        rel = e.relative_error.to_numpy(float)
        ok = np.isfinite(z)
        n = int(ok.sum())
        if n == 0:
            continue
        zmax = float(np.max(np.abs(z[ok])))
        threshold = float(stats.norm.isf((1.0 - level ** (1.0 / n)) / 2.0))
        chi2 = float(np.sum(z[ok] ** 2))
        worst = e.quantity.to_numpy()[ok][int(np.argmax(np.abs(z[ok])))]
        literal = bool(np.all((np.abs(z[ok]) <= 1.0) | (np.abs(rel[ok]) <= 0.01)))
        rows.append(dict(scene=scene, setting=setting, n_quantities=n, max_abs_z=zmax,
                         worst_quantity=worst, sidak_threshold=threshold,
                         consistent_max_z=zmax < threshold, chi2=chi2,
                         p_chi2=float(stats.chi2.sf(chi2, n)),
                         consistent_chi2=bool(stats.chi2.sf(chi2, n) > 1.0 - level),
                         within_1sigma_or_1pct=literal,
                         wall_s_per_simulated_s=float(e.wall_s_per_simulated_s.iloc[0]),
                         mean_sweeps=float(e.mean_sweeps.iloc[0])))
    return pd.DataFrame(rows)


def figure(err: pd.DataFrame, path: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    scenes = sorted(err.scene.unique())
    # the layout named here: a style that sets another layout engine (the project's figures
    # do) must not make this figure switch engines with a warning
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.5 * len(scenes), 4.2), squeeze=False,
                             layout="tight")
    same = identical_to_reference(err)
    for ax, scene in zip(axes[0], scenes):
        e = err[(err.scene == scene) & (err.setting != REFERENCE)]
        e = e[[(scene, st) not in same for st in e.setting]]
        worst = e.assign(abs_z=e.error_in_sigma.abs()).groupby("setting").agg(
            z=("abs_z", "max"), cost=("wall_s_per_simulated_s", "first"))
        n_q = int(e.groupby("setting").error_in_sigma.count().max()) if len(e) else 0
        ref_cost = err[(err.scene == scene) & (err.setting == REFERENCE)][
            "wall_s_per_simulated_s"]
        default_cost = (float(worst.loc[DEFAULT, "cost"]) if DEFAULT in worst.index
                        else None)
        # one series per knob: each solver's tolerance, and the time step (Δt 2e-4 s otherwise)
        for knob, marker, sel in (("nlgs, tolerance", "o", "nlgs_tol"),
                                  ("nncg, tolerance", "s", "nncg_tol"),
                                  ("nncg, Δt (s)", "^", "nncg_dt"),
                                  ("nncg, θ_MJ", "v", "nncg_thmj"),
                                  ("nncg, sweep cap", "D", "nncg_cap"),
                                  ("nncg, sweep order", "P", "nncg_order")):
            w = worst[[name.startswith(sel) for name in worst.index]].sort_values("cost")
            if w.empty:
                continue
            # a knob's settings joined in order of cost: one curve per knob
            ax.plot(w.cost, w.z, marker, ls="-", lw=0.6, label=knob)
            for name, r in w.iterrows():
                # labels where they can be read: the crowded band near the default (|z| < 3,
                # within a factor 1.6 of its cost) is left to the CSV
                crowded = r.z < 3.0 and default_cost and abs(math.log(r.cost / default_cost)) < 0.47
                if not crowded or name == DEFAULT:
                    ax.annotate(name.split("_", 1)[1], (r.cost, r.z), fontsize=7,
                                xytext=(3, 3), textcoords="offset points")
        # Pareto front: no other setting is both cheaper and more accurate
        pts = worst.sort_values("cost")
        front, best = [], np.inf
        for name, r in pts.iterrows():
            if r.z < best:
                front.append((r.cost, r.z))
                best = r.z
        if front:
            ax.plot(*zip(*front), "k--", lw=0.8, marker="o", mfc="none", ms=11,
                    label="Pareto front")
        if default_cost:
            ax.plot([default_cost], [float(worst.loc[DEFAULT, "z"])], "*", color="k", ms=12,
                    mfc="gold", zorder=5, label="the presets' default")
        if len(ref_cost):
            ax.axvline(float(ref_cost.iloc[0]), color="grey", lw=0.8, ls=":",
                       label="reference (tol 1e-6)")
        ax.axhline(1.0, color="r", lw=0.8, label="1σ")
        if n_q:
            from scipy import stats
            ax.axhline(float(stats.norm.isf((1.0 - 0.95 ** (1.0 / n_q)) / 2.0)), color="r",
                       lw=0.8, ls="--", label=f"95 % bound of the largest of {n_q} |z|")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("wall time per simulated second (s, one core)")
        ax.set_ylabel("largest |error| over the quantities\n(σ of the bootstrap errors)")
        ax.set_title(scene)
        ax.legend(fontsize=6, loc="best", framealpha=0.8)
    fig.savefig(path, dpi=150)


def main(argv=None):
    ap = parser(__doc__, out="", what="output folder", root=os.path.join("results", "bench"))
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--steps", type=int, default=9000, help="steps per run (from the source)")
    ap.add_argument("--skip-star", type=float, default=2.0,
                    help="start of the analysed window, √(H/g) after the start")
    ap.add_argument("--runs-dir", default=None,
                    help="where the runs and packings are cached (default: <out>/runs)")
    ap.add_argument("--packings-only", action="store_true",
                    help="only deposit the seeds' packings into --runs-dir")
    ap.add_argument("--combine", nargs="+", metavar="RUNS_CSV",
                    help="no runs: the errors and the figure from these runtime_vs_error_runs.csv "
                         "files (one per scene, say), written to --out")
    args = ap.parse_args(argv)
    root = args.runs_dir or os.path.join(args.out, "runs")
    os.makedirs(args.out, exist_ok=True)
    if args.combine:
        runs = pd.concat([pd.read_csv(p) for p in args.combine], ignore_index=True)
        if runs.duplicated(["scene", "seed", "setting"]).any():
            ap.error("--combine: a (scene, seed, setting) appears in more than one file")
        _write(runs, args.out)
        return
    os.makedirs(root, exist_ok=True)
    if args.packings_only:
        for seed in args.seeds:
            print(seed_packing(seed, root)[0], flush=True)
        return
    rows = []
    for scene in args.scenes:
        for seed in args.seeds:
            for setting in args.settings:
                rows.append(one_run(scene, seed, setting, args.steps, args.skip_star, root))
                runs = pd.DataFrame(rows)
                runs["machine"] = f"{platform.machine()}, {os.cpu_count()} cores"
                runs.to_csv(os.path.join(args.out, "runtime_vs_error_runs.csv"), index=False)
                print(runs.iloc[-1][["scene", "seed", "setting", "wall_s_per_simulated_s",
                                     "mean_sweeps", "u_max_star", "Z", "Zc"]].to_dict(),
                      flush=True)
    _write(pd.DataFrame(rows), args.out)


def _write(runs: pd.DataFrame, out: str):
    """runtime_vs_error_runs.csv, runtime_vs_error.csv and the figure in ``out``."""
    runs.to_csv(os.path.join(out, "runtime_vs_error_runs.csv"), index=False)
    err = errors(runs)
    err.to_csv(os.path.join(out, "runtime_vs_error.csv"), index=False)
    summ = summary(err)
    summ.to_csv(os.path.join(out, "runtime_vs_error_summary.csv"), index=False)
    figure(err, os.path.join(out, "runtime_vs_error.png"))
    with pd.option_context("display.width", 220, "display.max_rows", 500):
        print(err.round(4).to_string(index=False))
        print(summ.round(3).to_string(index=False))


if __name__ == "__main__":
    main()
