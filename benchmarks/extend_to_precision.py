"""Runs that reached a session cap, continued until their precision stop or the preset's end.

Nine ``deep_steady`` flows (1320 grains, L = 20 d, H ≈ 64 d) reached the session cap of
306 000 steps (336 √(H/g)) without meeting the precision stop (``run.regime.target_rel_error``,
src/chuteflow/engine/regime.py, "Precision stop"), so when a paper run like them would stop is
not measured; benchmarks/campaign_projection.py brackets it (low: when V's average would hold 20
τ_int at the τ_int measured at the cap; high: the preset's 5·10⁵ steps). This script measures it.

For each run given, the continuation starts from the run's last recorded frame with the contacts
that frame records (pairs, impulses fn·Δt and ft·Δt, bonds: the warm start the run itself had,
up to the rounding of fn = pn / Δt; the open pairs, which carry nothing, are rebuilt by the
detection), steps ``record_every`` at a time with the run's own configuration, and after each
recording asks the run's stop rules (chuteflow.engine.regime.stop_reached, as Simulation does)
over the whole history: the run's recorded frames followed by the
continuation's. It ends at the first stop or at the configuration's n_steps (5·10⁵ in
``deep_steady``: 555 √(H/g)). The continuation is not the run's trajectory bit for bit (the
trajectory is chaotic and the restart rounds the impulses), but a realisation of the same flow
from the same state, which is what the stop's timing needs.

    python benchmarks/extend_to_precision.py --runs results/deep_steady/runs/theta16.0_bog0_e0.00 \\
        --out results/benchmarks/extend_to_precision.csv

A killed continuation resumes from its checkpoint (``--work-dir``, an HDF5 file per run written
atomically every ``checkpoint_every`` steps); rows of other runs in ``--out`` are kept. Columns:
run, theta_deg, bog, source_steps, steps (where it ended), t_end_star (√(H/g)), stopped (a stop
rule fired), regime, reason, v_end_star (the last frame's mean velocity, √(g d)),
sweeps_per_step and contact_sweeps_per_step (over the continuation), wall_seconds (of the
continuation, one core), resumed_from (the step this call started at), processor.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import h5py
import numpy as np
import pandas as pd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "src"))
sys.path.insert(0, HERE)
from engine_benchmark import _cpu_model  # noqa: E402


def not_continuable(attrs, n_steps: int | None = None) -> str | None:
    """Why a run file (its root attributes) cannot be continued, or None: it stopped by its own
    rules, or (``n_steps`` given) it already made that many steps."""
    if bool(attrs["stopped_early"]):
        return (f"the run stopped by its own rules ({attrs['stop_reason']}); only a run that "
                "reached its n_steps can be continued")
    if n_steps is not None and int(attrs["n_steps_done"]) >= n_steps:
        return f"the run already made {int(attrs['n_steps_done'])} steps, --n-steps is {n_steps}"
    return None


def last_frame_state(source: str, engine, n_free: int, frame: int = -1) -> dict:
    """The engine state of frame ``frame`` of the run file ``source``: the free grains' positions
    and velocities, and the contacts it records (key i·N + j, impulses fn·Δt and ft·Δt (N s/m),
    bonds). ``engine``: the ContactDynamics of the run's scene (its state gives the walls)."""
    st = engine.get_state()
    n = engine.scene.n
    with h5py.File(source, "r") as f:
        for k in ("x", "y", "angle", "vx", "vy", "omega"):
            st[k][:n_free] = f[f"frames/{k}"][frame]
        offset = f["contacts/offset"][()]  # frame k's contacts: offset[k]:offset[k + 1]
        k = frame % (len(offset) - 1)
        lo, hi = int(offset[k]), int(offset[k + 1])
        c = {name: f[f"contacts/{name}"][lo:hi] for name in ("i", "j", "fn", "ft", "bonded")}
    key = c["i"].astype(np.int64) * n + c["j"].astype(np.int64)
    order = np.argsort(key, kind="stable")
    st["c_key"] = key[order]
    st["c_pn"] = np.asarray(c["fn"], float)[order] * engine.dt
    st["c_pt"] = np.asarray(c["ft"], float)[order] * engine.dt
    st["c_bonded"] = np.asarray(c["bonded"], np.uint8)[order]
    return st


def continue_run(run_dir: str, work_dir: str, n_steps: int, packing: str | None = None,
                 max_steps: int | None = None, log=sys.stdout) -> dict:
    """Continue ``run_dir``'s run.h5 (see the module docstring) up to step ``n_steps`` of the
    whole run at most (the preset's n_steps: the run file records the session cap it ran to);
    returns the result row. ``max_steps``: stop after this many steps of the continuation (a
    test's short run), without a stop."""
    from chuteflow.config import geometry_from_dict, run_from_dict
    from chuteflow.engine.regime import stop_reached
    from chuteflow.engine.run import Simulation
    from chuteflow.engine.scene import set_threads
    from chuteflow.engine.solver import DIAGNOSTICS

    name = os.path.basename(os.path.abspath(run_dir))
    os.makedirs(work_dir, exist_ok=True)
    source = os.path.join(run_dir, "run.h5")
    with h5py.File(source, "r") as f:
        a = f.attrs
        full = json.loads(a["config_json"])
        src_steps = int(a["n_steps_done"])
        why = not_continuable(a)
        if why:
            raise ValueError(f"{source}: {why}")
        t_rec = list(f["frames/time"][()])
        mean_v = list(f["frames/vx"][()].mean(axis=1))
        n_contacts = list(np.diff(f["contacts/offset"][()]))
        frame_steps = f["frames/step"][()]
    if frame_steps[-1] != src_steps:
        raise ValueError(f"{source}: the last frame is at step {frame_steps[-1]}, not at the "
                         f"run's end {src_steps}")
    geom = geometry_from_dict(full["geometry"])
    packing = packing or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(run_dir))),
                                      "packings", "main.h5")
    cfg = run_from_dict(dict(full["run"], n_steps=int(n_steps)))
    if src_steps >= cfg.n_steps:
        raise ValueError(f"{source}: the run already made {src_steps} steps, n_steps is "
                         f"{cfg.n_steps}")
    sim = Simulation(packing, cfg, os.path.join(work_dir, f"{name}.unused.h5"),
                     expect_geometry=geom)
    eng, nf = sim.engine, sim.scene.n_free
    set_threads(cfg.solver.threads)
    it_col, pairs_col = DIAGNOSTICS.index("iterations"), DIAGNOSTICS.index("n_solver_contacts")
    ckpt = os.path.join(work_dir, f"{name}.checkpoint.h5")
    step, sweeps, work, wall = src_steps, 0.0, 0.0, 0.0
    new_t, new_v, new_nc = [], [], []  # the continuation's recordings
    if os.path.exists(ckpt):
        with h5py.File(ckpt, "r") as f:
            if f.attrs["source_hash"] != sim.trajectory_hash:
                raise ValueError(f"{ckpt} is the continuation of another run; delete it")
            eng.set_state({k: f[f"state/{k}"][()] for k in f["state"].keys()})
            step = int(f.attrs["step"])
            sweeps, work, wall = (float(f.attrs[k]) for k in ("sweeps", "work", "wall"))
            new_t, new_v, new_nc = (list(f[k][()]) for k in ("t", "v", "n_c"))
        t_rec, mean_v, n_contacts = t_rec + new_t, mean_v + new_v, n_contacts + new_nc
        print(f"{name}: resumed at step {step}", file=log, flush=True)
    else:
        eng.set_state(last_frame_state(source, eng, nf))
    early, start_step = None, step
    limit = cfg.n_steps if max_steps is None else min(cfg.n_steps, src_steps + max_steps)
    while step < limit and early is None:
        t0 = time.time()
        n = min(cfg.record_every - step % cfg.record_every, limit - step)  # as Simulation
        diag = eng.step(n)
        wall += time.time() - t0
        step += n
        sweeps += float(diag[:, it_col].sum())
        work += float((diag[:, it_col] * diag[:, pairs_col]).sum())
        vals = (step * cfg.dt, float(np.mean(sim.scene.vx[:nf])),
                len(eng.contact_table(active_only=True)["i"]))
        for lst, new, x in ((t_rec, new_t, vals[0]), (mean_v, new_v, vals[1]),
                            (n_contacts, new_nc, vals[2])):
            lst.append(x)
            new.append(x)
        t_star = np.asarray(t_rec) / sim.t_unit
        v_star = np.asarray(mean_v) / sim.v_unit
        early = stop_reached(t_star, v_star, n_contacts, cfg.regime)
        if step % cfg.checkpoint_every == 0 and early is None:
            tmp = ckpt + ".tmp"
            with h5py.File(tmp, "w") as f:
                f.attrs.update(source_hash=sim.trajectory_hash, step=step, sweeps=sweeps,
                               work=work, wall=wall)
                for k, v in eng.get_state().items():
                    f[f"state/{k}"] = v
                f["t"], f["v"], f["n_c"] = np.asarray(new_t), np.asarray(new_v), np.asarray(new_nc)
            os.replace(tmp, ckpt)
            print(f"{time.strftime('%H:%M:%S')} {name}: step {step}, t* = "
                  f"{step * cfg.dt / sim.t_unit:.1f}, V = {v_star[-1]:.3g}", file=log, flush=True)
    done = max(step - src_steps, 1)
    regime, reason = early if early is not None else ("", "reached n_steps without a stop")
    return dict(run=name, theta_deg=cfg.theta_deg, bog=float(full["run"]["contact"]["bog"]),
                source_steps=src_steps, steps=step, t_end_star=step * cfg.dt / sim.t_unit,
                stopped=early is not None, regime=regime, reason=reason,
                v_end_star=float(mean_v[-1]) / sim.v_unit,
                sweeps_per_step=sweeps / done, contact_sweeps_per_step=work / done,
                wall_seconds=wall, resumed_from=start_step, processor=_cpu_model())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", nargs="+", required=True, help="run folders holding run.h5")
    p.add_argument("--n-steps", type=int, default=500000,
                   help="the whole run's steps at most (deep_steady's n_steps: 5e5)")
    p.add_argument("--packing", help="the runs' packing file (default: <preset>/packings/)")
    p.add_argument("--work-dir", default=os.path.join("results", "benchmarks",
                                                      "extend_to_precision"))
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "extend_to_precision.csv"))
    a = p.parse_args(argv)
    if a.n_steps < 1:
        p.error("--n-steps must be >= 1")
    for r in a.runs:  # every run checked before the first one starts
        path = os.path.join(r, "run.h5")
        if not os.path.exists(path):
            p.error(f"--runs: no run.h5 in {r}")
        with h5py.File(path, "r") as f:
            why = not_continuable(f.attrs, a.n_steps)
        if why:
            p.error(f"--runs: {path}: {why}")
    os.makedirs(a.work_dir, exist_ok=True)
    for r in a.runs:
        row = continue_run(r, a.work_dir, a.n_steps, a.packing)
        old = pd.read_csv(a.out) if os.path.exists(a.out) else pd.DataFrame()
        if len(old):
            old = old[old["run"] != row["run"]]
        table = pd.concat([old, pd.DataFrame([row])], ignore_index=True)
        tmp = a.out + ".tmp"
        table.to_csv(tmp, index=False)
        os.replace(tmp, a.out)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
