"""The engine against an earlier commit of itself, on one machine, from one developed state.

Issue 9's targets are factors over the engine "today" (the day it was filed: 364 ms per step at
5280 grains on the Xeon it was measured on). Machines differ by 2-3x per contact-sweep (the
Xeon against the AMD EPYC of later sessions), so a factor across tables mixes the machine in.
This benchmark times both engines here, from the same state:

* the state: the last frame of a finished run (``--run``), tiled ``--tile`` times along x, run
  ``--warmup`` steps with today's default solver (developed_flow.py, whose state it shares), and
  written with its contact impulses to an .npz file (no pickle);
* each engine runs in a subprocess of its own with PYTHONPATH set to its ``src`` folder
  (``--then``: the src folder of a checkout of the earlier commit, e.g. ``git worktree add
  /tmp/then d6b7418``; the current checkout for "now"): it reads the state, compiles, and times
  ``--steps`` steps; the engines alternate, ``--repeats`` times, and the fastest of each is kept
  (the VM's speed drifts);
* the earlier engine runs its default solver (solver "default" in the table: NLGS at d6b7418,
  the only one it has); today's runs each of ``--settings`` (``nlgs``, ``nncg``, the default;
  ``<method>[_skip<k>][_tol<x>][_cap<n>][_slabs<s>[_every<m>]]``: that method with
  ``solver.skip_open_every: k``, ``solver.tol: x``, ``solver.max_iterations: n`` and
  ``solver.coarse_slab_d: s``, ``coarse_every: m``).
  Every other solver and contact setting is the default of both, which are the same keys and
  values (θ_MJ = 1, tolerance 1.666e-4, 1000 sweeps);
* each subprocess also prints a SHA-256 digest of the final state (positions, angles,
  velocities): two engines that make the same trajectory bit for bit give the same digest
  (``--then`` a checkout of HEAD checks that a change to the engine left its steps alone).

    python benchmarks/engine_then_and_now.py --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5 \\
        --tile 4 --then /tmp/then/src --then-label d6b7418
    python benchmarks/engine_then_and_now.py --state results/benchmarks/states/state_n5280_th20_bog0_<hash>.h5 \\
        --steps 50 --then /tmp/then/src --then-label d6b7418

Writes results/benchmarks/engine_then_and_now.csv (rows of other runs, tiles and labels kept):
ms per step, sweeps per step, ns per contact-sweep, and which chuteflow each subprocess imported.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from timing import timed_steps  # noqa: E402  (no chuteflow import: any commit's engine)

HERE = os.path.dirname(os.path.abspath(__file__))
NOW_SRC = os.path.join(os.path.dirname(HERE), "src")
STATE_KEYS = ("x", "y", "angle", "vx", "vy", "omega", "c_key", "c_pn", "c_pt", "c_bonded")


def write_state(path, run, tile, warmup):
    """Develop the state with today's engine and write it (SI units) to ``path`` (.npz)."""
    sys.path.insert(0, HERE)
    from developed_flow import developed_state, engine_factory, packing_of  # noqa: E402
    # (today's chuteflow)
    from chuteflow.config import SolverConfig

    packing = packing_of(run)
    scene, theta, contact, g, d, height, dt = developed_state(run, packing, tile)
    eng = engine_factory(scene, theta, contact, g, d, dt)(SolverConfig())
    eng.step(warmup)
    st = eng.get_state()
    np.savez(path, radius=scene.radius, n_free=scene.n_free, box_length=scene.box_length,
             rho=scene.rho, theta_deg=theta, g=g, d=d, height=height, dt=dt, mu=contact.mu,
             bog=contact.bog, k_r=contact.k_r, e_n=contact.e_n, e_t=contact.e_t,
             **{k: st[k] for k in STATE_KEYS})


def write_benchmark_state(path, state_file):
    """The same .npz from a state of benchmarks/flow_states.py (the engine benchmark's developing
    flows, a few √(H/g) after the tilt; no warm-up: the state is used as it is)."""
    import h5py

    from chuteflow.engine.packing import read_packing

    with h5py.File(state_file, "r") as f:
        st = {k: f[k][()] for k in STATE_KEYS}
        key = json.loads(f.attrs["key_json"])
    folder = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(state_file))),
                          "packings")
    found = [os.path.join(folder, p) for p in sorted(os.listdir(folder))
             if p.endswith(f"_{key['geometry'][:10]}.h5")]
    if len(found) != 1:
        raise ValueError(f"{state_file}: no single packing of geometry {key['geometry'][:10]} "
                         f"in {folder}")
    packing = read_packing(found[0])
    if packing.geometry.hash() != key["geometry"]:
        raise ValueError(f"{found[0]} is not the packing of {state_file}")
    geom = packing.geometry
    np.savez(path, radius=packing.radius, n_free=packing.n_free, box_length=packing.box_length,
             rho=geom.rho, theta_deg=key["theta_deg"], g=geom.g, d=geom.d_mean,
             height=packing.height, dt=key["dt"], mu=0.2, bog=key["bog"], k_r=5.0e-4, e_n=0.0,
             e_t=0.0, **st)


def make_state(path, run=None, state_file=None, tile=1, warmup=200):
    """The benchmark state at ``path`` (.npz): from a finished run (:func:`write_state`) or a
    state of benchmarks/flow_states.py (:func:`write_benchmark_state`, used as it is)."""
    if bool(run) == bool(state_file):
        raise ValueError("give one of a run file and a state file")
    if state_file:
        if tile != 1:
            raise ValueError("--tile applies to --run only")
        write_benchmark_state(path, state_file)
    else:
        write_state(path, run, tile, warmup)


#: the form of a setting's name (:func:`setting_keys`)
SETTING_FORM = ("<method>[_skip<k>][_tol<x>][_cap<n>][_slabs<s>[_every<m>]]"
                "[_polish<h>_<x>[_max<m>]][_relax<r>]")
SETTING = re.compile(r"^(nlgs|nncg|nesterov)(?:_skip([1-9][0-9]*))?"
                     r"(?:_tol([0-9]+(?:\.[0-9]+)?e-[0-9]+))?(?:_cap([1-9][0-9]*))?"
                     r"(?:_slabs([0-9]+(?:\.[0-9]+)?)(?:_every([1-9][0-9]*))?)?"
                     r"(?:_polish([0-9]+(?:\.[0-9]+)?)_([0-9]+(?:\.[0-9]+)?e-[0-9]+)"
                     r"(?:_max([1-9][0-9]*))?)?"
                     r"(?:_relax([0-9]+(?:\.[0-9]+)?))?$")


def setting_keys(name):
    """The solver keys of a ``--settings`` name: :data:`SETTING_FORM`, the method ``nncg``,
    ``nlgs`` or ``nesterov``, optionally with solver.skip_open_every: k, solver.tol: x (written
    as 1e-04, 1.666e-04), solver.max_iterations: n (the sweep cap), the slab correction
    (solver.coarse_slab_d: s, in d; solver.coarse_every: m) and the top zone's polish
    (solver.polish_top_d: h, in d; solver.polish_tol: x; solver.polish_max_iterations: m) and
    the sweep's relaxation (solver.relaxation: r)."""
    m = SETTING.match(name)
    if not m:
        raise ValueError(f"unknown setting {name!r}: {SETTING_FORM}, method nlgs, nncg or "
                         "nesterov")
    keys = {"method": m.group(1)}
    if m.group(2):
        keys["skip_open_every"] = int(m.group(2))
    if m.group(3):
        keys["tol"] = float(m.group(3))
    if m.group(4):
        keys["max_iterations"] = int(m.group(4))
    if m.group(5):
        keys["coarse_slab_d"] = float(m.group(5))
    if m.group(6):
        keys["coarse_every"] = int(m.group(6))
    if m.group(7):
        keys["polish_top_d"] = float(m.group(7))
        keys["polish_tol"] = float(m.group(8))
    if m.group(9):
        keys["polish_max_iterations"] = int(m.group(9))
    if m.group(10):
        keys["relaxation"] = float(m.group(10))
    return keys


def engine_of_state(state_path, solver):
    """A ContactDynamics on the scene of a benchmark state (.npz of :func:`make_state`) with
    ``solver`` (a SolverConfig of the chuteflow on sys.path). Returns (engine, the state's
    engine arrays, the .npz)."""
    from chuteflow.config import ContactLawConfig
    from chuteflow.engine import ContactDynamics, Scene

    z = np.load(state_path, allow_pickle=False)
    st = {k: z[k] for k in STATE_KEYS}
    scene = Scene(st["x"].copy(), st["y"].copy(), z["radius"], int(z["n_free"]),
                  float(z["box_length"]), rho=float(z["rho"]))
    contact = ContactLawConfig(mu=float(z["mu"]), bog=float(z["bog"]), k_r=float(z["k_r"]),
                               e_n=float(z["e_n"]), e_t=float(z["e_t"]))
    th = math.radians(float(z["theta_deg"]))
    g = float(z["g"])
    eng = ContactDynamics(scene, (g * math.sin(th), -g * math.cos(th)), float(z["dt"]), contact,
                          solver, d_ref=float(z["d"]), g_abs=g)
    return eng, st, z


def worker(state_path, steps, method):
    """Time ``steps`` steps of the chuteflow on sys.path from the state; print one JSON line."""
    import chuteflow
    from chuteflow.config import SolverConfig
    from chuteflow.engine.solver import DIAGNOSTICS

    solver = SolverConfig() if method == "default" else SolverConfig(**setting_keys(method))
    eng, st, z = engine_of_state(state_path, solver)
    scene = eng.scene
    g = float(z["g"])
    diag, wall = timed_steps(eng, st, steps)
    it = diag[:, DIAGNOSTICS.index("iterations")]
    nc = diag[:, DIAGNOSTICS.index("n_solver_contacts")]
    # the contacts the sweeps visited (sweeps × contacts unless open ones are skipped; an
    # engine without the column visits every contact in every sweep)
    visits = (float(np.sum(diag[:, DIAGNOSTICS.index("contact_visits")]))
              if "contact_visits" in DIAGNOSTICS else float(np.sum(it * nc)))
    print(json.dumps({
        "ms_per_step": 1e3 * wall / steps, "mean_sweeps": float(it.mean()),
        "ns_per_contact_sweep": 1e9 * wall / max(float(np.sum(it * nc)), 1.0),
        "contact_sweeps": float(np.sum(it * nc)),  # Σ over the steps of sweeps × contacts
        "contact_visits": visits,
        "ns_per_contact_visit": 1e9 * wall / max(visits, 1.0),
        "fraction_capped": float(np.mean(it >= solver.max_iterations)),
        "mean_vx_star_end": float(np.mean(scene.vx[:scene.n_free]) / math.sqrt(g * float(z["d"]))),
        # the state after the steps, to the bit: two engines that make the same trajectory
        # give the same digest
        "state_sha256": hashlib.sha256(b"".join(
            np.ascontiguousarray(getattr(scene, k), dtype=np.float64).tobytes()
            for k in ("x", "y", "angle", "vx", "vy", "omega"))).hexdigest(),
        "chuteflow": os.path.dirname(os.path.abspath(chuteflow.__file__)),
    }))


def _time_one(state_path, steps, method, src):
    env = dict(os.environ, PYTHONPATH=src, NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", state_path,
                          "--steps", str(steps), "--method", method], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", help="a finished run file (run.h5) whose last frame is the state")
    p.add_argument("--state", help="instead of --run: a state of benchmarks/flow_states.py "
                   "(results/benchmarks/states/*.h5), used as it is")
    p.add_argument("--tile", type=int, default=1)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--then", help="src folder of a checkout of the earlier commit")
    p.add_argument("--then-label", default="then", help="its name in the table (a commit)")
    p.add_argument("--settings", nargs="+", default=["nlgs", "nncg"],
                   help=f"today's solvers to time: nlgs, nncg, {SETTING_FORM}")
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "engine_then_and_now.csv"))
    p.add_argument("--worker", help=argparse.SUPPRESS)
    p.add_argument("--method", default="default", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker:
        worker(a.worker, a.steps, a.method)
        return
    if bool(a.run) == bool(a.state) or not a.then:
        p.error("--then and one of --run, --state are required")
    if not os.path.isfile(os.path.join(a.then, "chuteflow", "engine", "solver.py")):
        p.error(f"--then {a.then!r} is not a chuteflow src folder (no chuteflow/engine/solver.py)")
    for name in a.settings:
        if not SETTING.match(name):
            p.error(f"--settings: unknown setting {name!r} ({SETTING_FORM})")
    if a.tile < 1 or a.steps < 1 or a.warmup < 0 or a.repeats < 1:
        p.error("--tile, --steps and --repeats must be >= 1, --warmup >= 0")
    engines = [(a.then_label, "default", os.path.abspath(a.then))]
    engines += [("now", m, NOW_SRC) for m in a.settings]
    best = {}
    with tempfile.TemporaryDirectory() as tmp:
        state = os.path.join(tmp, "state.npz")
        if a.state and a.tile != 1:
            p.error("--tile applies to --run only")
        make_state(state, a.run, a.state, a.tile, a.warmup)
        z = np.load(state, allow_pickle=False)
        for _ in range(a.repeats):
            for label, method, src in engines:
                r = _time_one(state, a.steps, method, src)
                if not os.path.samefile(r["chuteflow"], os.path.join(src, "chuteflow")):
                    raise RuntimeError(f"{label}: imported {r['chuteflow']}, not {src}")
                row = dict(run=(os.path.basename(a.state) if a.state else
                                os.path.basename(os.path.dirname(os.path.abspath(a.run)))),
                           tile=a.tile, n_free=int(z["n_free"]), theta_deg=float(z["theta_deg"]),
                           bog=float(z["bog"]), engine=label,
                           solver=method,  # "default": the engine's own default solver
                           warmup_steps=0 if a.state else a.warmup, steps_timed=a.steps, **r,
                           date=time.strftime("%Y-%m-%d %H:%M"), repeats=a.repeats)
                print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
                      flush=True)
                key = (label, row["solver"])
                if key not in best or row["ms_per_step"] < best[key]["ms_per_step"]:
                    best[key] = row
    sys.path.insert(0, HERE)
    from engine_benchmark import _cpu_model  # noqa: E402
    new = pd.DataFrame(list(best.values()))
    new["machine"] = f"{_cpu_model()}, {os.cpu_count()} cores"
    ref = new[new["engine"] == a.then_label]["ms_per_step"].min()
    new["speedup_over_then"] = ref / new["ms_per_step"]
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    if os.path.exists(a.out):
        old = pd.read_csv(a.out)
        keep = ~(old["run"].eq(new["run"].iloc[0]) & old["tile"].eq(a.tile)
                 & old["engine"].isin(new["engine"]))
        new = pd.concat([old[keep], new], ignore_index=True)
    new.to_csv(a.out, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(new.to_string(index=False))


if __name__ == "__main__":
    main()
