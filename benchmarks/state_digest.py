"""State digests of a few hundred steps: the check that a change to the engine leaves its steps
the same bit for bit.

From a packing (a preset's, deposited and cached, or a packing file) at rest, or from a run's
last frame, the engine makes ``--steps`` steps with a preset's contact law and solver (or the
solver ``--method``), and this prints, per scene and method, the state digest of the free grains
after those steps (chuteflow.provenance.state_digest: SHA-256 of x, y, angle, vx, vy, ω to the
bit) and the SHA-256 of the per-step diagnostics (every column of engine.solver.DIAGNOSTICS:
sweeps, residual, Quad, …, as float64 bytes). Run it with the engine before and after a change,
on the same inputs: equal digests mean equal trajectories and equal solver paths.

    python -m benchmarks.state_digest --preset smoke --scenes 24,0 22,5
    python -m benchmarks.state_digest --preset quick --methods nncg nlgs nesterov --steps 300
    python -m benchmarks.state_digest --preset paper --packing results/quick/packings/main.h5
    python -m benchmarks.state_digest --preset paper --packing P.h5 --from-run RUN.h5 --steps 200

``--packing``: a packing file (default: the preset's main geometry, deposited once into
results/benchmarks/packings); ``--from-run``: start from that run's last frame (a run on the same
packing) instead of rest; ``--diagnostics-out DIR``: also save each case's diagnostics as .npy.
Writes ``--out`` (CSV, default results/benchmarks/state_digest.csv) and prints it.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os

import numpy as np
import pandas as pd

from chuteflow.config import SolverConfig, geometry_from_dict, merge_config, run_from_dict
from chuteflow.engine import ContactDynamics
from chuteflow.engine.packing import make_packing, read_packing, write_packing
from chuteflow.provenance import state_digest

from .common import parser, preset_config, solver_with

CACHE = os.path.join("results", "benchmarks")


def preset_packing(preset: dict, packing_path: str | None, cache: str = CACHE):
    """The packing of the preset's main geometry (deposited into ``cache`` once), or the
    packing file ``packing_path``."""
    if packing_path is not None:
        return read_packing(packing_path)
    geom = geometry_from_dict(preset["geometries"]["main"])
    path = os.path.join(cache, "packings", f"packing_n{geom.n_free}_{geom.hash()[:10]}.h5")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        write_packing(make_packing(geom, progress=False), path)
    return read_packing(path, expect=geom)


def digest_case(packing, run_cfg, theta_deg: float, bog: float, solver: SolverConfig,
                steps: int, start: dict | None = None):
    """(state digest after ``steps`` steps, SHA-256 of the diagnostics, diagnostics array) of
    the packing tilted to ``theta_deg`` (deg) with adhesion ``bog`` (Bo_g), stepped at the run
    configuration's dt (s) with its contact law and ``solver``; from rest, or from ``start``
    (arrays x, y (m), angle (rad), vx, vy (m/s), omega (rad/s) of the free grains)."""
    geom = packing.geometry
    th = math.radians(theta_deg)
    contact = dataclasses.replace(run_cfg.contact, bog=float(bog))
    eng = ContactDynamics(packing.scene(), (geom.g * math.sin(th), -geom.g * math.cos(th)),
                          run_cfg.dt, contact, solver, d_ref=geom.d_mean, g_abs=geom.g)
    s = eng.scene
    nf = s.n_free
    if start is not None:
        for k in ("x", "y", "angle", "vx", "vy", "omega"):
            getattr(s, k)[:nf] = start[k]
    diag = eng.step(steps)
    digest = state_digest(s.x[:nf], s.y[:nf], s.angle[:nf], s.vx[:nf], s.vy[:nf],
                          s.omega[:nf])
    return digest, hashlib.sha256(np.ascontiguousarray(diag).tobytes()).hexdigest(), diag


def last_frame(run_path: str) -> dict:
    """The free grains' state at the last frame of a run file (SI)."""
    import h5py

    with h5py.File(run_path, "r") as f:
        return {k: np.asarray(f[f"frames/{k}"][-1], dtype=np.float64)
                for k in ("x", "y", "angle", "vx", "vy", "omega")}


def main(argv=None):
    p = parser(__doc__, out="state_digest.csv")
    p.add_argument("--preset", default="smoke", help="preset of config.yaml (its run section)")
    p.add_argument("--config", default="config.yaml")
    p.add_argument("--packing", default=None, help="packing file (default: the preset's)")
    p.add_argument("--from-run", default=None, help="start from this run's last frame")
    p.add_argument("--scenes", nargs="+", default=["24,0", "22,5"], metavar="THETA,BOG")
    p.add_argument("--methods", nargs="+", default=["nncg", "nlgs", "nesterov"])
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--threads", type=int, default=1,
                   help="numba threads (the result does not depend on them)")
    p.add_argument("--diagnostics-out", default=None, metavar="DIR")
    a = p.parse_args(argv)
    preset = preset_config(a.preset, a.config)
    run_cfg = run_from_dict(merge_config(preset["run"], {"solver": {"threads": a.threads}}))
    packing = preset_packing(preset, a.packing)
    start = last_frame(a.from_run) if a.from_run else None
    rows = []
    for scene in a.scenes:
        theta, bog = (float(v) for v in scene.split(","))
        for method in a.methods:
            solver = solver_with(run_cfg.solver, method=method)
            digest, diag_digest, diag = digest_case(packing, run_cfg, theta, bog, solver,
                                                    a.steps, start)
            rows.append({"preset": a.preset, "n_free": packing.n_free, "theta_deg": theta,
                         "bog": bog, "method": method, "strips": solver.strips,
                         "steps": a.steps, "from_run": a.from_run or "",
                         "mean_sweeps": float(diag[:, 0].mean()),
                         "state_digest": digest, "diagnostics_digest": diag_digest})
            print(" ".join(f"{v:.6g}" if isinstance(v, float) else str(v)
                           for v in rows[-1].values()), flush=True)
            if a.diagnostics_out:
                os.makedirs(a.diagnostics_out, exist_ok=True)
                np.save(os.path.join(a.diagnostics_out,
                                     f"{a.preset}_th{theta:g}_bog{bog:g}_{method}.npy"), diag)
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    pd.DataFrame(rows).to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
