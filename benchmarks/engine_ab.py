"""Two checkouts' engines, timed in turn from one state: is a change to the engine the same
steps, bit for bit, and as fast?

The state is a run's checkpoint (``<run>.h5.parts/checkpoint.h5``: the free grains' positions,
angles and velocities and the last step's contacts with their impulses, so the first step is
warm-started as the run's next step would be). Each engine runs in a subprocess of its own with
``PYTHONPATH`` set to its ``src`` folder (``--src``: a checkout made with ``git worktree add``,
or this tree's ``src``): it reads the packing and the state, builds the run's engine
(chuteflow.engine.run.Simulation) with the preset's run section at the given θ and Bo_g, makes
``--warmup`` steps (the compilation, the neighbour list), then times ``--steps`` steps. The
engines alternate, ``--repeats`` times: the virtual machine's speed drifts by 10–20 % within
minutes, so only interleaved rounds compare, and each engine's fastest and median rounds are
reported. Each subprocess prints the state digest after its steps
(chuteflow.provenance.state_digest: SHA-256 of x, y, angle, vx, vy, ω): equal digests mean the
same trajectory.

The run section is the preset's in this tree's config.yaml, passed to each engine as JSON; a
solver key an older engine does not know is dropped, and named in the output (the options
removed since, all of them off in every preset).

    python -m benchmarks.engine_ab --src /tmp/before/src src \\
        --checkpoint results/paper/runs/theta22.0_bog0_e0.00/run.h5.parts/checkpoint.h5 \\
        --packing results/paper/packings/main.h5 --preset paper --theta 22 --bog 0

Writes ``--out`` (CSV: one row per round and engine) and prints a summary per engine: fastest
and median ms per step, sweeps per step, digest.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from .common import machine_label, parser, preset_config

HERE = os.path.dirname(os.path.abspath(__file__))


def worker(packing: str, checkpoint: str, run: dict, warmup: int, steps: int) -> dict:
    """Time ``steps`` steps of the engine importable here (SI inside; ms per step out)."""
    import dataclasses
    import hashlib

    import h5py
    import numpy as np

    import chuteflow
    from chuteflow.config import SolverConfig, run_from_dict
    from chuteflow.engine.run import Simulation

    known = {f.name for f in dataclasses.fields(SolverConfig)}
    dropped = sorted(k for k in run.get("solver", {}) if k not in known)
    run = dict(run, solver={k: v for k, v in run.get("solver", {}).items() if k in known})
    sim = Simulation(packing, run_from_dict(run), os.path.join(os.devnull, "unused.h5"))
    eng = sim.engine
    with h5py.File(checkpoint, "r") as f:
        state = {k: f[k][()] for k in ("x", "y", "angle", "vx", "vy", "omega", "c_key",
                                        "c_pn", "c_pt", "c_bonded")}
    eng.set_state(state)
    eng.step(warmup)
    t0 = time.perf_counter()
    diag = eng.step(steps)
    wall = time.perf_counter() - t0
    s = eng.scene
    nf = s.n_free
    h = hashlib.sha256()  # chuteflow.provenance.state_digest, which older engines lack
    for a in (s.x, s.y, s.angle, s.vx, s.vy, s.omega):
        h.update(np.ascontiguousarray(a[:nf], dtype=np.float64).tobytes())
    return {"chuteflow": os.path.dirname(os.path.dirname(chuteflow.__file__)),
            "ms_per_step": 1e3 * wall / steps, "mean_sweeps": float(diag[:, 0].mean()),
            "state_digest": h.hexdigest(), "dropped_keys": " ".join(dropped)}


def main(argv=None):
    p = parser(__doc__, out="engine_ab.csv")
    p.add_argument("--src", nargs=2, required=True, metavar=("BEFORE", "AFTER"),
                   help="the two engines' src folders")
    p.add_argument("--checkpoint", help="a run's checkpoint.h5 (the state)")
    p.add_argument("--packing", help="the run's packing file")
    p.add_argument("--preset", default="paper")
    p.add_argument("--config", default="config.yaml")
    p.add_argument("--theta", type=float, help="θ (deg)")
    p.add_argument("--bog", type=float, help="Bo_g")
    p.add_argument("--e-n", type=float, default=None, help="e_n (default: the preset's)")
    p.add_argument("--warmup", type=int, default=5)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--repeats", type=int, default=8)
    p.add_argument("--worker", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker:
        job = json.loads(a.worker)
        print(json.dumps(worker(**job)), flush=True)
        return
    for name in ("checkpoint", "packing", "theta", "bog"):
        if getattr(a, name) is None:
            p.error(f"--{name} is required")
    for path in (*a.src, a.checkpoint, a.packing):
        if not os.path.exists(path):
            p.error(f"no such file or folder: {path}")
    run = dict(preset_config(a.preset, a.config)["run"])
    run["theta_deg"] = a.theta
    run["contact"] = dict(run.get("contact", {}), bog=a.bog)
    if a.e_n is not None:
        run["contact"]["e_n"] = a.e_n
    run["solver"] = dict(run.get("solver", {}), threads=1)
    job = json.dumps({"packing": os.path.abspath(a.packing),
                      "checkpoint": os.path.abspath(a.checkpoint), "run": run,
                      "warmup": a.warmup, "steps": a.steps})
    import pandas as pd

    rows = []
    for r in range(a.repeats):
        for label, src in zip(("before", "after"), a.src):
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.abspath(src),
                                                              os.path.dirname(HERE)]),
                       NUMBA_NUM_THREADS="1")
            out = subprocess.run([sys.executable, "-m", "benchmarks.engine_ab", "--src", *a.src,
                                  "--worker", job], env=env, capture_output=True, text=True,
                                 cwd=os.path.dirname(HERE))
            if out.returncode != 0:
                raise SystemExit(f"the {label} engine ({src}) failed:\n{out.stderr[-3000:]}")
            row = {"round": r, "engine": label, "src": src,
                   **json.loads(out.stdout.strip().splitlines()[-1]),
                   "theta_deg": a.theta, "bog": a.bog, "steps": a.steps,
                   "checkpoint": a.checkpoint, "machine": machine_label()}
            rows.append(row)
            print(f"round {r} {label}: {row['ms_per_step']:.3f} ms/step, "
                  f"{row['mean_sweeps']:.3f} sweeps, {row['state_digest'][:16]}", flush=True)
    df = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    df.to_csv(a.out, index=False)
    for label, g in df.groupby("engine", sort=False):
        print(f"{label}: fastest {g.ms_per_step.min():.3f} ms/step, median "
              f"{g.ms_per_step.median():.3f}, sweeps {g.mean_sweeps.iloc[0]:.3f}, digests "
              f"{' '.join(sorted(set(d[:16] for d in g.state_digest)))}"
              + (f", dropped {g.dropped_keys.iloc[0]}" if g.dropped_keys.iloc[0] else ""))


if __name__ == "__main__":
    main()
