"""Engine speed in a developed flow: every solver setting from the last frame of a long run.

The benchmark states of benchmarks/engine_benchmark.py are flows a few √(H/g) after the tilt,
the costliest phase of a run (the column compacts in collisional waves). A run at the paper's
depth spends almost all its steps in the developed flow. This benchmark takes the last frame of
a finished run (``--run``: a run file of the workflow, with the packing it ran on), optionally
tiled ``--tile`` times along x (the 1320-grain, 20 d box of ``deep_steady`` tiled 4× is the
paper's 5280-grain, 80 d box in developed flow, which would take ~200 √(H/g) to reach from
rest), lets it run ``--warmup`` steps with the default solver (the run file keeps no contact
impulses, and the tiles decorrelate), and then times every setting for ``--steps`` steps from
that one state, in turn, ``--repeats`` times (the fastest kept; the VM's speed drifts).

    python -m benchmarks.developed_flow --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5
    python -m benchmarks.developed_flow --run ... --tile 4 --settings nlgs nncg nesterov

Writes results/benchmarks/developed_flow.csv (one row per run, tile and setting; rows of other
runs and tiles kept) and prints it. Units as in engine.csv.
"""
from __future__ import annotations

import json
import math
import os
import time

import h5py
import numpy as np
import pandas as pd

from chuteflow.config import SolverConfig, drop_removed_solver_keys, run_from_dict
from chuteflow.engine import ContactDynamics, Scene
from chuteflow.engine.packing import read_packing
from chuteflow.engine.solver import DIAGNOSTICS

from .common import machine_label, parser
from .timing import timed_steps

COL = {name: k for k, name in enumerate(DIAGNOSTICS)}
SETTINGS = {
    "nlgs": dict(method="nlgs"),
    "nncg": dict(method="nncg"),
    "nesterov": dict(method="nesterov"),
    "nncg_strips2x1": dict(method="nncg", strips=2, threads=1),
    "nncg_strips2x2": dict(method="nncg", strips=2, threads=2),
    # the step's work outside the sweeps: two sweeps a step (the state drifts from the flow's
    # within the timed steps, so time few of them)
    "nncg_sweeps2": dict(method="nncg", max_iterations=2, min_iterations=1),
    # tighter tolerances: what a setting closer to the converged step costs in developed flow
    "nncg_tol5e-05": dict(method="nncg", tol=5e-5),
    "nncg_tol1e-06": dict(method="nncg", tol=1e-6, max_iterations=20000),
}


def developed_state(run_path: str, packing_path: str, tile: int = 1):
    """(Scene, θ in degrees, contact law, g, d_mean, H) of the run's last frame, the free and the
    glued grains repeated ``tile`` times along x (period tile · L)."""
    packing = read_packing(packing_path)
    with h5py.File(run_path, "r") as f:
        cfg = json.loads(f.attrs["config_json"])
        if cfg.get("packing_hash") != packing.geometry.hash():
            raise ValueError(f"{run_path} was not run on {packing_path}")
        last = f["frames/time"].shape[0] - 1
        frame = {k: f[f"frames/{k}"][last] for k in ("x", "y", "angle", "vx", "vy", "omega")}
    nf, L = packing.n_free, packing.box_length
    free = slice(0, nf)
    glued = slice(nf, len(packing.x))

    def tiled(a_free, a_glued, shift=0.0):
        return np.concatenate([a_free + k * shift for k in range(tile)]
                              + [a_glued + k * shift for k in range(tile)])

    zeros = np.zeros(len(packing.x) - nf)
    scene = Scene(tiled(frame["x"][:nf], packing.x[glued], L), tiled(frame["y"][:nf], packing.y[glued]),
                  tiled(packing.radius[free], packing.radius[glued]), tile * nf, tile * L,
                  rho=packing.geometry.rho,
                  angle=tiled(frame["angle"][:nf], zeros), vx=tiled(frame["vx"][:nf], zeros),
                  vy=tiled(frame["vy"][:nf], zeros), omega=tiled(frame["omega"][:nf], zeros))
    # (a run written while the removed solver options existed holds their keys, off)
    drop_removed_solver_keys(cfg["run"].get("solver", {}))
    run = run_from_dict(cfg["run"])
    return (scene, run.theta_deg, run.contact, packing.geometry.g, packing.geometry.d_mean,
            packing.height, run.dt)


def engine_factory(scene, theta_deg, contact, g, d, dt):
    """``new(solver)``: a ContactDynamics on ``scene`` tilted to θ (deg) with ``contact``,
    g (m/s²), d (m) and Δt (s), the values :func:`developed_state` returns."""
    th = math.radians(theta_deg)
    gravity = (g * math.sin(th), -g * math.cos(th))

    def new(solver):
        return ContactDynamics(scene, gravity, dt, contact, solver, d_ref=d, g_abs=g)

    return new


def add_state_arguments(p, tile=1, what="a finished run file (run.h5)"):
    """--run, --packing, --tile: the arguments of a state made by :func:`developed_state`."""
    p.add_argument("--run", required=True, help=what)
    p.add_argument("--packing", default=None,
                   help="its packing (default: <preset>/packings/main.h5 beside the run)")
    p.add_argument("--tile", type=int, default=tile)


def packing_of(run_path, packing=None):
    """``packing``, or the preset's packings/main.h5 beside the run (results/<preset>/runs/<id>/)."""
    return packing or os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(run_path)))), "packings", "main.h5")


def main(argv=None):
    p = parser(__doc__, out="developed_flow.csv")
    add_state_arguments(p)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--settings", nargs="+", choices=list(SETTINGS),
                   default=[k for k in SETTINGS if "_tol" not in k])
    a = p.parse_args(argv)
    if a.tile < 1 or a.steps < 1 or a.warmup < 0:
        p.error("--tile and --steps must be >= 1, --warmup >= 0")
    packing_path = packing_of(a.run, a.packing)
    scene, theta, contact, g, d, height, dt = developed_state(a.run, packing_path, a.tile)
    engine = engine_factory(scene, theta, contact, g, d, dt)

    warm = engine(SolverConfig())
    warm.step(a.warmup)
    state = warm.get_state()
    best = {}
    for _ in range(a.repeats):
        for name in a.settings:
            eng = engine(SolverConfig(**SETTINGS[name]))
            diag, wall = timed_steps(eng, state, a.steps)
            it = diag[:, COL["iterations"]]
            ncs = diag[:, COL["n_solver_contacts"]]
            row = {
                "run": os.path.basename(os.path.dirname(os.path.abspath(a.run))), "tile": a.tile,
                "n_free": scene.n_free, "L_over_d": scene.box_length / d, "H_over_d": height / d,
                "theta_deg": theta, "bog": contact.bog, "setting": name,
                "mean_velocity_star": float(np.mean(state["vx"][:scene.n_free]) / math.sqrt(g * d)),
                "warmup_steps": a.warmup, "steps_timed": a.steps,
                "ms_per_step": 1e3 * wall / a.steps, "wall_s_per_simulated_s": wall / (a.steps * dt),
                "ns_per_contact_sweep": 1e9 * wall / max(float(np.sum(it * ncs)), 1.0),
                "mean_sweeps": float(it.mean()), "max_sweeps": int(it.max()),
                # contact visits over the solver's contacts (every sweep visits every one)
                "mean_full_sweep_equivalents": float(np.mean(
                    diag[:, COL["contact_visits"]] / np.maximum(ncs, 1.0))),
                "ns_per_contact_visit": 1e9 * wall / max(float(np.sum(
                    diag[:, COL["contact_visits"]])), 1.0),
                "fraction_capped": float(np.mean(it >= eng.solver.max_iterations)),
                "median_quad": float(np.median(diag[:, COL["quad"]])),
                "max_violation_over_d": float(diag[:, COL["max_violation"]].max() / d),
                "machine": machine_label(),
                "date": time.strftime("%Y-%m-%d %H:%M"), "repeats": a.repeats,
            }
            if name not in best or row["ms_per_step"] < best[name]["ms_per_step"]:
                best[name] = row
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
                  flush=True)
    new = pd.DataFrame(list(best.values()))
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    if os.path.exists(a.out):  # keep the rows of other runs, tiles and settings
        old = pd.read_csv(a.out)
        key = ["run", "tile", "setting"]
        old = old[~old.set_index(key).index.isin(new.set_index(key).index)]
        new = pd.concat([old, new], ignore_index=True)
    new.to_csv(a.out, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(new.to_string(index=False))


if __name__ == "__main__":
    main()
