"""Common flowing states for the solver benchmarks (every solver setting starts from the same one),
and the packings and analysis the benchmarks share.

A state is a packing (deposited as the workflow does) tilted to (θ, Bo_g) and integrated with the
reference solver (NLGS, Quad < 1.666e-4) for ``develop_star`` √(H/g). It is cached under
``results/benchmarks/states/`` by a hash of everything that made it, as an HDF5 file holding the
engine state (positions m, velocities m/s, rad/s, contact impulses N·s/m and bonds).

    python -m benchmarks.flow_states --n-free 1320 --length-d 20 --theta 20 --bog 0 --develop-star 5
"""
from __future__ import annotations

import json
import math
import os
import time

import h5py
import numpy as np

from chuteflow.analysis import Frames, RunAnalysis
from chuteflow.config import (ContactLawConfig, GeometryConfig, SolverConfig, config_hash,
                              geometry_from_dict)
from chuteflow.engine import ContactDynamics
from chuteflow.engine.packing import make_packing, read_packing, write_packing

from .common import parser

CACHE = os.path.join("results", "benchmarks")
DT = 2.0e-4


def packing_for(n_free: int, length_d: float, seed: int = 1, cache: str = CACHE,
                geometry: dict | None = None):
    """The deposited packing of ``n_free`` grains on a box of ``length_d`` d (cached);
    ``geometry``: further GeometryConfig keys (e.g. size_ratio)."""
    geom = GeometryConfig(n_free=int(n_free), length_d=float(length_d), seed=int(seed),
                          **(geometry or {}))
    os.makedirs(os.path.join(cache, "packings"), exist_ok=True)
    path = os.path.join(cache, "packings", f"packing_n{n_free}_{geom.hash()[:10]}.h5")
    if not os.path.exists(path):
        t0 = time.time()
        write_packing(make_packing(geom, progress=False), path)
        print(f"deposited {n_free} grains in {time.time() - t0:.0f} s", flush=True)
    return read_packing(path, expect=geom)


def seed_packing(seed: int, root: str, n_free: int = 330, length_d: float = 20.0):
    """(path, GeometryConfig) of the packing of one seed (an independent realisation) on the
    quick preset's layer unless told, deposited into ``root`` once."""
    geom = geometry_from_dict(dict(n_free=n_free, length_d=length_d, seed=seed))
    path = os.path.join(root, f"packing_seed{seed}.h5")
    if not os.path.exists(path):
        write_packing(make_packing(geom), path)
    return path, geom


def analysed_scalars(path: str, quantities, t_min_star: float,
                     t_max_star: float | None = None) -> dict:
    """The run's scalars ``quantities`` and their block-bootstrap errors (``<q>_err``), analysed
    from ``t_min_star`` √(H/g) on (up to ``t_max_star`` if given) with the quick preset's
    bootstrap settings."""
    with h5py.File(path, "r") as f:
        t_unit = math.sqrt(float(f.attrs["height"]) / float(f.attrs["g"]))
    ra = RunAnalysis(block_factor=2.0, n_boot=200, seed=12345).compute(
        Frames.from_h5(path, t_min=t_min_star * t_unit,
                       t_max=None if t_max_star is None else t_max_star * t_unit))
    out = {}
    for q in quantities:
        out[q] = ra.scalars[q]
        out[q + "_err"] = ra.scalars.get(q + "_err", np.nan)
    return out


def sweeps_and_visits(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(sweeps, contact visits) per step of a finished run file; a run written before
    ``contact_visits`` was recorded visits every solver contact at every sweep."""
    with h5py.File(path, "r") as f:
        g = f["diagnostics"]
        sweeps = np.asarray(g["iterations"][()], float)
        visits = (np.asarray(g["contact_visits"][()], float) if "contact_visits" in g
                  else sweeps * g["n_solver_contacts"][()])
    return sweeps, visits


def make_engine(packing, theta_deg: float, bog: float, solver: SolverConfig,
                contact: ContactLawConfig | None = None, dt: float = DT):
    """A ContactDynamics on a fresh scene of ``packing`` tilted to θ (deg), adhesion Bo_g."""
    geom = packing.geometry
    th = math.radians(theta_deg)
    contact = contact if contact is not None else ContactLawConfig(bog=bog)
    return ContactDynamics(packing.scene(), (geom.g * math.sin(th), -geom.g * math.cos(th)), dt,
                           contact, solver, d_ref=geom.d_mean, g_abs=geom.g)


def flowing_state(n_free: int, length_d: float, theta_deg: float, bog: float,
                  develop_star: float, seed: int = 1, cache: str = CACHE,
                  method: str = "nlgs") -> dict:
    """The engine state after ``develop_star`` √(H/g) of flow from rest (cached), integrated
    with the default solver settings and ``method`` (the reference NLGS unless told)."""
    packing = packing_for(n_free, length_d, seed, cache)
    key = {"geometry": packing.geometry.hash(), "theta_deg": float(theta_deg), "bog": float(bog),
           "develop_star": float(develop_star), "dt": DT,
           # the default solver, named by method and tolerance only (so that a new solver
           # option with a default that keeps the physics does not invalidate the cache)
           "solver": {"method": method, "tol": SolverConfig().tol}}
    h = config_hash(key)[:12]
    os.makedirs(os.path.join(cache, "states"), exist_ok=True)
    path = os.path.join(cache, "states", f"state_n{n_free}_th{theta_deg:g}_bog{bog:g}_{h}.h5")
    if os.path.exists(path):
        with h5py.File(path, "r") as f:
            return {k: f[k][()] for k in f.keys()}
    eng = make_engine(packing, theta_deg, bog, SolverConfig(method=method))
    t_unit = math.sqrt(packing.height / packing.geometry.g)
    n = int(round(develop_star * t_unit / DT))
    t0 = time.time()
    done = 0
    while done < n:
        k = min(500, n - done)
        eng.step(k)
        done += k
    state = eng.get_state()
    with h5py.File(path + ".tmp", "w") as f:
        for k, v in state.items():
            f[k] = v
        f.attrs["key_json"] = json.dumps(key, sort_keys=True)
        f.attrs["mean_vx_star"] = float(np.mean(state["vx"][:n_free])
                                        / math.sqrt(packing.geometry.g * packing.geometry.d_mean))
    os.replace(path + ".tmp", path)
    print(f"state {path}: {n} steps in {time.time() - t0:.0f} s", flush=True)
    return state


def main(argv=None):
    p = parser(__doc__)
    p.add_argument("--n-free", type=int, required=True)
    p.add_argument("--length-d", type=float, required=True)
    p.add_argument("--theta", type=float, required=True, help="incline angle (deg)")
    p.add_argument("--bog", type=float, required=True, help="granular Bond number")
    p.add_argument("--develop-star", type=float, required=True, help="flow time, √(H/g)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--method", default="nlgs", help="solver used to develop the flow")
    a = p.parse_args(argv)
    flowing_state(a.n_free, a.length_d, a.theta, a.bog, a.develop_star, a.seed, method=a.method)


if __name__ == "__main__":
    main()
