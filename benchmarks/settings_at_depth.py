"""Solver settings compared on the paper's quantities at the paper's depth, from developed flows.

The quick layer's flow test (runtime_vs_error.py) runs 330 grains on 16 d. A setting meant for
the paper's depth is compared here on it: for each finished run given (``--runs``, e.g. the
``deep_steady`` runs: 1320 grains, L = 20 d, H ≈ 64 d, developed after ~300 √(H/g)), every
setting (``--settings``, the names of engine_then_and_now.py: ``nncg``, ``nlgs``,
``<method>[_skip<k>][_tol<x>]``) runs ``--steps`` steps from the run's last frame (``start_from``)
with the run's own configuration otherwise (no early stop, no precision stop), and is analysed
by chuteflow.analysis.RunAnalysis from ``--skip-star`` √(H/g) after its start on. The first
setting is the reference of the comparison: for each quantity, the difference of every other
setting from it in units of σ = √(err² + err_ref²) (the runs' block-bootstrap errors), and
relative to it. Both runs start from one state, so they are one realisation each; the σ are
those of their time averages (docs/results.md, "Run time against error", on what they miss).

    python benchmarks/settings_at_depth.py --runs results/deep_steady/runs/theta22.0_bog0_e0.00 \\
        --settings nncg nncg_skip4 --steps 54000

Runs are cached under ``--runs-dir`` (default results/benchmarks/settings_at_depth/runs; a killed
run resumes from its checkpoint); writes results/benchmarks/settings_at_depth.csv (one row per
run, setting and quantity; rows of other runs and settings kept) and prints it. The wall time of
each run (one core) is kept beside it.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys

import h5py
import pandas as pd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from engine_then_and_now import SETTING, setting_keys  # noqa: E402
from flow_states import analysed_scalars  # noqa: E402

QUANTITIES = ["u_max_star", "u_slip_star", "gdot_b_star", "phi_bulk", "I_mid", "Z", "Zc",
              "Hc_star_0.01", "Hc_star_0.007", "Hc_star_0.005", "sigma_eta_star"]


def run_setting(run_dir: str, setting: str, steps: int, runs_dir: str, packing: str | None):
    """The run of ``setting`` from the last frame of ``run_dir``'s run.h5 (cached). Returns
    (path, wall seconds, mean sweeps per step, mean contact visits per step)."""
    from chuteflow.config import geometry_from_dict, run_from_dict
    from chuteflow.engine.run import Simulation

    source = os.path.join(run_dir, "run.h5")
    with h5py.File(source, "r") as f:
        full = json.loads(f.attrs["config_json"])
    geom = geometry_from_dict(full["geometry"])
    packing = packing or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(run_dir))),
                                      "packings", "main.h5")
    cfg = copy.deepcopy(full["run"])
    cfg["n_steps"] = steps
    cfg["solver"].update(setting_keys(setting))
    cfg["regime"].update(early_stop=False, target_rel_error=0.0, average_from_star=0.0)
    cfg["regime"].pop("end_star", None)
    out = os.path.join(runs_dir, f"{os.path.basename(os.path.abspath(run_dir))}_{setting}"
                                 f"_n{steps}.h5")
    wall_file = out + ".wall.json"
    if not (os.path.exists(out) and os.path.exists(wall_file)):
        os.makedirs(runs_dir, exist_ok=True)
        summary = Simulation(packing, run_from_dict(cfg), out, expect_geometry=geom,
                             start_from=source).run(resume=True)
        with open(wall_file, "w") as f:
            json.dump({"wall_seconds": summary.wall_seconds}, f)
    with open(wall_file) as f:
        wall = float(json.load(f)["wall_seconds"])
    with h5py.File(out, "r") as f:
        sweeps = f["diagnostics/iterations"][()]
        visits = (f["diagnostics/contact_visits"][()] if "contact_visits" in f["diagnostics"]
                  else sweeps * f["diagnostics/n_solver_contacts"][()])
    return out, wall, float(sweeps.mean()), float(visits.mean())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", nargs="+", required=True, help="finished run folders (run.h5)")
    p.add_argument("--settings", nargs="+", default=["nncg", "nncg_skip4"],
                   help="the first is the reference")
    p.add_argument("--steps", type=int, default=54000)
    p.add_argument("--skip-star", type=float, default=5.0,
                   help="analyse from this many √(H/g) after the start")
    p.add_argument("--packing", help="the runs' packing file (default: <preset>/packings/main.h5)")
    p.add_argument("--runs-dir", default=os.path.join("results", "benchmarks",
                                                      "settings_at_depth", "runs"))
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "settings_at_depth.csv"))
    a = p.parse_args(argv)
    if len(a.settings) < 2:
        p.error("--settings: a reference and at least one setting to compare")
    for name in a.settings:
        if not SETTING.match(name):
            p.error(f"--settings: unknown setting {name!r} (<method>[_skip<k>][_tol<x>])")
    for run_dir in a.runs:
        if not os.path.isfile(os.path.join(run_dir, "run.h5")):
            p.error(f"--runs: {run_dir} has no run.h5")
    if a.steps < 1 or a.skip_star < 0:
        p.error("--steps must be >= 1 and --skip-star >= 0")
    rows = []
    for run_dir in a.runs:
        res = {}
        for name in a.settings:
            path, wall, sweeps, visits = run_setting(run_dir, name, a.steps, a.runs_dir,
                                                     a.packing)
            with h5py.File(path, "r") as f:
                t0_star = float(f["frames/time"][0]) / math.sqrt(
                    float(f.attrs["height"]) / float(f.attrs["g"]))
            res[name] = (analysed_scalars(path, QUANTITIES, t0_star + a.skip_star), wall,
                         sweeps, visits)
        ref = a.settings[0]
        r_sc = res[ref][0]
        for name in a.settings:
            sc, wall, sweeps, visits = res[name]
            for q in QUANTITIES:
                v, e = sc[q], sc[q + "_err"]
                v0, e0 = r_sc[q], r_sc[q + "_err"]
                sigma = math.hypot(e, e0)
                rows.append(dict(
                    run=os.path.basename(os.path.abspath(run_dir)), setting=name, reference=ref,
                    quantity=q, value=v, err=e, reference_value=v0,
                    error_in_sigma=(v - v0) / sigma if sigma > 0 else float("nan"),
                    relative_error=(v - v0) / v0 if v0 else float("nan"),
                    steps=a.steps, analysed_from_star=a.skip_star, wall_seconds=wall,
                    mean_sweeps=sweeps, mean_contact_visits=visits))
    new = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    if os.path.exists(a.out):
        old = pd.read_csv(a.out)
        keep = ~(old["run"].isin(new["run"]) & old["setting"].isin(new["setting"])
                 & old["steps"].isin(new["steps"]))
        new = pd.concat([old[keep], new], ignore_index=True)
    new.to_csv(a.out, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(new.to_string(index=False))


if __name__ == "__main__":
    main()
