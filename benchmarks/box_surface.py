"""The free surface on the paper's 80 d box, from a steady deep_steady flow.

deep_steady's flows are on a 20 d box; the paper's on 80 d. At (26°, 30) a paper-size run from
rest gave σ 1.65× and l_x 3.35× those of the 20 d box, with the plug unchanged
(docs/results.md, "The paper's box against deep_steady's"). A paper-size run from rest costs
~2.3 h of one core, so this benchmark asks the surface question at other (θ, Bo_g) for less:

* the state: the last frame of a finished deep_steady run (steady, ~300 √(H/g) from rest);
* ``--tile`` copies of it side by side (developed_flow.developed_state: period tile × L), each
  free grain's velocity perturbed by a seeded Gaussian of ``--kick`` √(g d) so that the copies
  part (contact dynamics is chaotic; the kick is ~1e-3 of the flow's speed);
* run ``--steps`` steps of the run's Δt with the default solver, a frame every
  ``--record-every`` steps; the first ``--skip-star`` √(H/g) are left out (the copies part and
  the long surface waves the wide box allows grow), the rest analysed with
  chuteflow.analysis.RunAnalysis (its block bootstrap, blocks of 2 τ_int, no contacts);
* the same from the same state without tiling (``tile`` 1, the same kick, steps and window), so
  that the two boxes differ in L only.

The copies have parted when K(r) at r = L_copy (the distance between two copies, 20 d) is small
against K(1 d): the CSV gives K(L_copy)/K(1 d) for every row (1 for copies still identical).

Not the paper's protocol (a run from rest): one paper-size run per angle costs ~2.3 h of one
core each; say so wherever the numbers are used.

    python -m benchmarks.box_surface --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5

Writes (appends to) results/benchmarks/box_surface.csv: one row per (run, tile), σ/d and l_x/d
with their bootstrap errors, u_max, H, K(L_copy)/K(1d), the window and the wall time.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pandas as pd

from chuteflow.analysis import Frames, RunAnalysis
from chuteflow.config import SolverConfig

from .common import parser
from .developed_flow import add_state_arguments, developed_state, engine_factory, packing_of


def surface_on_box(run_path, packing_path, tile, steps, record_every, skip_star, kick, seed):
    """One row (dict) of the CSV for ``tile`` copies of the run's last frame (module docstring).
    kick in √(g d); skip_star in √(H/g) of the packing's height."""
    scene, theta, contact, g, d, height, dt = developed_state(run_path, packing_path, tile)
    rng = np.random.default_rng(seed)
    v_unit = math.sqrt(g * d)
    nf = scene.n_free
    scene.vx[:nf] += kick * v_unit * rng.standard_normal(nf)
    scene.vy[:nf] += kick * v_unit * rng.standard_normal(nf)
    eng = engine_factory(scene, theta, contact, g, d, dt)(SolverConfig())
    t_unit = math.sqrt(height / g)
    frames = {k: [] for k in ("x", "y", "vx", "vy")}
    times = []
    wall0 = time.time()
    for k in range(steps // record_every):
        eng.step(record_every)
        t = (k + 1) * record_every * dt
        if t >= skip_star * t_unit:
            for name in frames:
                frames[name].append(getattr(scene, name)[:nf].copy())
            times.append(t)
    wall = time.time() - wall0
    fr = Frames(x=np.array(frames["x"]), y=np.array(frames["y"]), vx=np.array(frames["vx"]),
                vy=np.array(frames["vy"]), radius=scene.radius[:nf], x_fixed=scene.x[nf:],
                y_fixed=scene.y[nf:], r_fixed=scene.radius[nf:], L=scene.box_length,
                time=np.array(times), g=g, d_mean=d, theta=th, rho=scene.rho)
    ra = RunAnalysis(contacts=False, block_factor=2.0, n_boot=200, seed=12345).compute(fr)
    s = ra.scalars
    surf = ra.surface
    copy = int(round(scene.box_length / tile / d))  # the distance between two copies, in d
    k_copy = (float(surf.K_norm[copy]) if tile > 1 and copy < surf.K_norm.size else float("nan"))
    return dict(run=os.path.basename(os.path.dirname(os.path.abspath(run_path))), tile=tile,
                L_star=scene.box_length / d, n_free=nf, theta_deg=theta, Bo_g=contact.bog,
                steps=steps, window_start_star=times[0] / t_unit, window_end_star=times[-1] / t_unit,
                n_frames=len(times), kick_star=kick, seed=seed,
                sigma_eta_star=s["sigma_eta_star"], sigma_eta_star_err=s["sigma_eta_star_err"],
                l_x_star=s["l_x_star"], l_x_star_err=s["l_x_star_err"],
                u_max_star=s["u_max_star"], u_max_star_err=s["u_max_star_err"],
                H_star=s["H_star"], K_at_copy_over_K1d=k_copy, wall_s=wall)


def main(argv=None):
    p = parser(__doc__, out="box_surface.csv")
    add_state_arguments(p, tile=4, what="a finished deep_steady run file (run.h5)")
    p.add_argument("--steps", type=int, default=45000)
    p.add_argument("--record-every", type=int, default=450)
    p.add_argument("--skip-star", type=float, default=15.0)
    p.add_argument("--kick", type=float, default=0.01, help="velocity kick, in sqrt(g d)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-control", action="store_true", help="skip the untiled run")
    a = p.parse_args(argv)
    if a.tile < 2 or a.steps < a.record_every or a.record_every < 1 or a.skip_star < 0:
        p.error("--tile >= 2, --steps >= --record-every >= 1, --skip-star >= 0")
    packing = packing_of(a.run, a.packing)
    rows = []
    for tile in ([1] if not a.no_control else []) + [a.tile]:
        rows.append(surface_on_box(a.run, packing, tile, a.steps, a.record_every, a.skip_star,
                                   a.kick, a.seed))
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in rows[-1].items()},
              flush=True)
    new = pd.DataFrame(rows)
    new["date"] = time.strftime("%Y-%m-%d %H:%M")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    if os.path.exists(a.out):
        new = pd.concat([pd.read_csv(a.out), new], ignore_index=True)
    new.to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
