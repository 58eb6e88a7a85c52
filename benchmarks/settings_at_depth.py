"""Solver settings compared on the paper's quantities at the paper's depth, from developed flows.

The quick layer's flow test (runtime_vs_error.py) runs 330 grains on 16 d. A setting meant for
the paper's depth is compared here on it: for each finished run given (``--runs``, e.g. the
``deep_steady`` runs: 1320 grains, L = 20 d, H ≈ 64 d, developed after ~300 √(H/g)), every
setting (``--settings``, named as benchmarks.common.setting_keys reads them: ``nncg``, ``nlgs``,
``nesterov``, ``<method>[_tol<x>][_cap<n>][_relax<r>]``) runs ``--steps`` steps from the
run's last frame (``start_from``) with the run's own configuration otherwise (no early stop, no
precision stop), and is analysed by chuteflow.analysis.RunAnalysis from ``--skip-star`` √(H/g) after its start on. The first
setting is the reference of the comparison: for each quantity, the difference of every other
setting from it in units of σ = √(err² + err_ref²) (the runs' block-bootstrap errors), and
relative to it. Both runs start from one state, so they are one realisation each; the σ are
those of their time averages (docs/results.md, "Run time against error", on what they miss).
``--frames`` gives more realisations: every setting starts again from each of these frames of
the source run (e.g. ``-1 -41 -81``: the last frame and frames 40 and 80 recordings before it,
~20 and ~40 √(H/g) earlier in a ``deep_steady`` run), and ``<out>_summary.csv`` gives, per run,
setting and quantity, the mean relative difference from the reference over the realisations
with its standard error from their scatter: the pairs share a start, so this scatter is that of
the trajectories themselves, which no run's bootstrap error sees.

    python -m benchmarks.settings_at_depth --runs results/deep_steady/runs/theta22.0_bog0_e0.00 \\
        --settings nncg nesterov --steps 54000

Runs are cached under ``--runs-dir`` (default results/benchmarks/settings_at_depth/runs; each
checkpoints every ``--checkpoint-every`` steps and logs a progress line there to stderr; a killed
run resumes from its checkpoint); writes results/benchmarks/settings_at_depth.csv (one row per
run, setting, start frame and quantity; rows of other runs and settings kept) and prints it. The wall time of
each run (one core) is kept beside it.
"""
from __future__ import annotations

import copy
import json
import math
import os
import sys

import h5py
import numpy as np
import pandas as pd

from chuteflow.config import drop_removed_solver_keys

from .common import SETTING, SETTING_FORM, parser, setting_keys
from .flow_states import analysed_scalars, sweeps_and_visits

QUANTITIES = ["u_max_star", "u_slip_star", "gdot_b_star", "phi_bulk", "I_mid", "Z", "Zc",
              "Hc_star_0.01", "Hc_star_0.007", "Hc_star_0.005", "sigma_eta_star"]


def setting_run_config(run_cfg: dict, setting: str, steps: int, checkpoint_every: int) -> dict:
    """The run configuration (a dict of config.yaml's ``run`` form) of ``setting`` restarted
    from a source run whose own is ``run_cfg``: ``steps`` steps, the setting's solver keys, no
    early stop, no precision stop, and a checkpoint at most every ``checkpoint_every`` steps
    (rounded down to a multiple of the recording interval, at least one recording), so that a
    killed comparison run resumes instead of starting again; the checkpoint interval does not
    change the steps (it is not in the trajectory's hash, engine/run.py). ``run_cfg`` is left
    as it was."""
    cfg = copy.deepcopy(run_cfg)
    # (a run written while the removed solver options existed holds their keys, off)
    drop_removed_solver_keys(cfg.setdefault("solver", {}))
    cfg["n_steps"] = steps
    cfg["solver"].update(setting_keys(setting))
    cfg["regime"].update(early_stop=False, target_rel_error=0.0, average_from_star=0.0)
    cfg["regime"].pop("end_star", None)
    record = int(cfg.get("record_every", 1))
    every = min(int(cfg.get("checkpoint_every", checkpoint_every)), checkpoint_every)
    cfg["checkpoint_every"] = max(record, every // record * record)
    return cfg


def run_setting(run_dir: str, setting: str, steps: int, runs_dir: str, packing: str | None,
                frame: int = -1, checkpoint_every: int = 5000):
    """The run of ``setting`` from frame ``frame`` (negative: from the end) of ``run_dir``'s
    run.h5 (cached; it checkpoints every ``checkpoint_every`` steps, resumes from its checkpoint
    if killed, and logs a progress line at each to stderr). Returns (path, wall seconds, mean
    sweeps per step, mean contact visits per step)."""
    from chuteflow.config import geometry_from_dict, run_from_dict
    from chuteflow.engine.run import Simulation

    source = os.path.join(run_dir, "run.h5")
    with h5py.File(source, "r") as f:
        full = json.loads(f.attrs["config_json"])
    geom = geometry_from_dict(full["geometry"])
    packing = packing or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(run_dir))),
                                      "packings", "main.h5")
    cfg = setting_run_config(full["run"], setting, steps, checkpoint_every)
    tag = "" if frame == -1 else f"_f{frame}"
    out = os.path.join(runs_dir, f"{os.path.basename(os.path.abspath(run_dir))}_{setting}"
                                 f"_n{steps}{tag}.h5")
    wall_file = out + ".wall.json"
    if not (os.path.exists(out) and os.path.exists(wall_file)):
        os.makedirs(runs_dir, exist_ok=True)
        summary = Simulation(packing, run_from_dict(cfg), out, expect_geometry=geom,
                             start_from=source, start_frame=frame).run(resume=True,
                                                                       log=sys.stderr)
        with open(wall_file, "w") as f:
            json.dump({"wall_seconds": summary.wall_seconds}, f)
    with open(wall_file) as f:
        wall = float(json.load(f)["wall_seconds"])
    sweeps, visits = sweeps_and_visits(out)
    return out, wall, float(sweeps.mean()), float(visits.mean())


def compare_from_frame(run_dir: str, frame: int, a) -> list[dict]:
    """Rows of the comparison of ``a.settings`` started from frame ``frame`` of ``run_dir``."""
    res = {}
    for name in a.settings:
        path, wall, sweeps, visits = run_setting(run_dir, name, a.steps, a.runs_dir, a.packing,
                                                 frame, a.checkpoint_every)
        with h5py.File(path, "r") as f:
            t0_star = float(f["frames/time"][0]) / math.sqrt(
                float(f.attrs["height"]) / float(f.attrs["g"]))
        res[name] = (analysed_scalars(path, QUANTITIES, t0_star + a.skip_star), wall,
                     sweeps, visits)
    ref = a.settings[0]
    r_sc = res[ref][0]
    rows = []
    for name in a.settings:
        sc, wall, sweeps, visits = res[name]
        for q in QUANTITIES:
            v, e = sc[q], sc[q + "_err"]
            v0, e0 = r_sc[q], r_sc[q + "_err"]
            sigma = math.hypot(e, e0)
            rows.append(dict(
                run=os.path.basename(os.path.abspath(run_dir)), setting=name, reference=ref,
                start_frame=frame, quantity=q, value=v, err=e, reference_value=v0,
                error_in_sigma=(v - v0) / sigma if sigma > 0 else float("nan"),
                relative_error=(v - v0) / v0 if v0 else float("nan"),
                steps=a.steps, analysed_from_star=a.skip_star, wall_seconds=wall,
                mean_sweeps=sweeps, mean_contact_visits=visits))
    return rows


def over_realisations(rows: pd.DataFrame) -> pd.DataFrame:
    """Per run, setting and quantity: the mean relative difference from the reference over the
    realisations (start frames), its standard error from their scatter (the realisations are
    paired: each setting and the reference start from one state, so the scatter is that of the
    trajectories, which a run's bootstrap error does not see), and t = mean / standard error
    (undefined with one realisation)."""
    out = []
    for (run, setting, q), g in rows[rows["setting"] != rows["reference"]].groupby(
            ["run", "setting", "quantity"], sort=True):
        r = g["relative_error"].to_numpy(float)
        n = int(np.isfinite(r).sum())
        mean = float(np.nanmean(r)) if n else float("nan")
        se = float(np.nanstd(r, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
        out.append(dict(run=run, setting=setting, reference=g["reference"].iloc[0], quantity=q,
                        realisations=n, mean_relative_error=mean, standard_error=se,
                        t=mean / se if se and se > 0 else float("nan"),
                        mean_error_in_sigma=float(g["error_in_sigma"].mean())))
    return pd.DataFrame(out)


def main(argv=None):
    p = parser(__doc__, out="settings_at_depth.csv")
    p.add_argument("--runs", nargs="+", required=True, help="finished run folders (run.h5)")
    p.add_argument("--settings", nargs="+", default=["nncg", "nesterov"],
                   help="the first is the reference")
    p.add_argument("--steps", type=int, default=54000)
    p.add_argument("--skip-star", type=float, default=5.0,
                   help="analyse from this many √(H/g) after the start")
    p.add_argument("--frames", nargs="+", type=int, default=[-1],
                   help="start frames of the source run (index; negative from the end), one "
                        "realisation each, e.g. -1 -61 -121")
    p.add_argument("--checkpoint-every", type=int, default=5000,
                   help="steps between a comparison run's checkpoints (rounded down to its "
                        "recording interval); a killed run resumes from the last")
    p.add_argument("--packing", help="the runs' packing file (default: <preset>/packings/main.h5)")
    p.add_argument("--runs-dir", default=os.path.join("results", "benchmarks",
                                                      "settings_at_depth", "runs"))
    a = p.parse_args(argv)
    if len(a.settings) < 2:
        p.error("--settings: a reference and at least one setting to compare")
    for name in a.settings:
        if not SETTING.match(name):
            p.error(f"--settings: unknown setting {name!r} ({SETTING_FORM})")
    for run_dir in a.runs:
        if not os.path.isfile(os.path.join(run_dir, "run.h5")):
            p.error(f"--runs: {run_dir} has no run.h5")
    if a.steps < 1 or a.skip_star < 0 or a.checkpoint_every < 1:
        p.error("--steps and --checkpoint-every must be >= 1 and --skip-star >= 0")
    rows = []
    for run_dir in a.runs:
        for frame in a.frames:
            rows += compare_from_frame(run_dir, frame, a)
    new = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    if os.path.exists(a.out):
        old = pd.read_csv(a.out)
        if "start_frame" not in old:  # rows written before starts could be chosen: the last frame
            old["start_frame"] = -1
        keep = ~(old["run"].isin(new["run"]) & old["setting"].isin(new["setting"])
                 & old["steps"].isin(new["steps"]) & old["start_frame"].isin(new["start_frame"]))
        new = pd.concat([old[keep], new], ignore_index=True)
    new.to_csv(a.out, index=False)
    summary = over_realisations(new)
    summary.to_csv(a.out.replace(".csv", "_summary.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(new.to_string(index=False))
        print(summary.to_string(index=False))


if __name__ == "__main__":
    main()
