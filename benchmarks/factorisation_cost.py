"""What one sparse factorisation of a step's contact problem costs, against the step itself.

A Newton-type contact solver (semismooth Newton, an active-set method, an interior point) solves
a linear system in the contact impulses at every iteration: with the statuses of an iterate fixed,
the closed, sticking contacts obey u = b, a system whose matrix is the Delassus operator
W = H M⁻¹ Hᵀ of those contacts (H: the (2 n_c × 3 N) map from grain velocities (vx, vy, ω) to
the contacts' relative velocities (u_n, u_t), engine/solver.py; M the grains' masses and
moments of inertia). Sliding contacts replace a tangential row by the friction law's, which
makes the matrix non-symmetric but keeps its pattern, and open contacts drop out; so the
factorisation of W restricted to the contacts that carry an impulse is a lower bound on what
every iteration of such a solver costs. This benchmark measures it, on the states the engine's
own benchmarks use, beside the cost of the step with the default solver:

* the state: the last frame of a finished run (``--run``), tiled ``--tiles`` times along x and
  run 200 steps with the default solver (engine_then_and_now.py's state: the same scenes);
* one more step with the default solver (timed: ms per step, sweeps), whose contacts carrying an
  impulse (P ≠ 0) make W (every free grain's three velocities; glued grains do not move), with
  a relative shift of 1e-10 of its mean diagonal on the diagonal, since W is singular wherever
  the contacts of a grain outnumber its freedoms;
* scipy's SuperLU (``scipy.sparse.linalg.splu``, COLAMD and MMD on AᵀA + A orderings):
  factorisation (ordering included) and one solve, the fastest of ``--repeats`` (the first
  call of each factoriser is one of them: keep ``--repeats`` ≥ 2); with
  ``--pardiso``, also Intel MKL PARDISO through pypardiso (not in the lock file; pip install
  pypardiso, one MKL thread: MKL_NUM_THREADS=1), symmetric positive definite and general.

    python benchmarks/factorisation_cost.py \\
        --run results/deep_steady/runs/theta26.0_bog30_e0.00/run.h5 --tiles 1 4

Writes results/benchmarks/factorisation_cost.csv (one row per state and factoriser; rows of
other runs kept) and prints it. One core; the machine's load as it is.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spla

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from engine_then_and_now import engine_of_state, make_state  # noqa: E402
from timing import timed_steps  # noqa: E402


def delassus(x, y, radius, inv_mass, inv_inertia, n_free, box_length, key, active):
    """W = H M⁻¹ Hᵀ (m/s per N·s/m, CSC) of the contacts ``key[active]`` (pair keys i·N + j,
    N = len(x); contact frame of engine/solver.py: n from j to i, t = (−n_y, n_x), u_t with the
    −(r_i ω_i + r_j ω_j) term), over the free grains' velocities. Rows 2c, 2c + 1: contact c's
    normal and tangential relative velocity. Returns (W, H)."""
    n = len(x)
    ci = key[active] // n
    cj = key[active] % n
    dx = x[ci] - x[cj]
    dx -= box_length * np.round(dx / box_length)
    dy = y[ci] - y[cj]
    dist = np.hypot(dx, dy)
    nx, ny = dx / dist, dy / dist
    tx, ty = -ny, nx
    c = np.arange(len(ci))
    rows, cols, vals = [], [], []
    for r, a, v in ((2 * c, 3 * ci, nx), (2 * c, 3 * ci + 1, ny),
                    (2 * c, 3 * cj, -nx), (2 * c, 3 * cj + 1, -ny),
                    (2 * c + 1, 3 * ci, tx), (2 * c + 1, 3 * ci + 1, ty),
                    (2 * c + 1, 3 * ci + 2, -radius[ci]),
                    (2 * c + 1, 3 * cj, -tx), (2 * c + 1, 3 * cj + 1, -ty),
                    (2 * c + 1, 3 * cj + 2, -radius[cj])):
        free = a < 3 * n_free
        rows.append(r[free])
        cols.append(a[free])
        vals.append(v[free])
    H = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(2 * len(ci), 3 * n_free))
    m_inv = np.empty(3 * n_free)
    m_inv[0::3] = inv_mass[:n_free]
    m_inv[1::3] = inv_mass[:n_free]
    m_inv[2::3] = inv_inertia[:n_free]
    W = (H @ sp.diags(m_inv) @ H.T).tocsc()
    return W, H


def _fastest(fn, repeats):
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def factorisers(pardiso: bool):
    """(name, factorise(W) -> solve(b)) for each factoriser measured."""
    out = [(f"superlu_{order.lower()}",
            lambda W, order=order: spla.splu(W, permc_spec=order).solve)
           for order in ("COLAMD", "MMD_AT_PLUS_A")]
    if pardiso:
        import pypardiso

        def with_pardiso(mtype):
            solver = pypardiso.PyPardisoSolver(mtype=mtype)  # one per kind: MKL starts once

            def factorise(W):
                A = (sp.triu(W, format="csr") if mtype == 2 else W.tocsr())
                A.sort_indices()
                solver.factorize(A)
                return lambda b: solver.solve(A, b)
            return factorise
        out += [("pardiso_spd", with_pardiso(2)), ("pardiso_general", with_pardiso(11))]
    return out


def measure(state_path: str, repeats: int, pardiso: bool) -> list[dict]:
    from chuteflow.config import SolverConfig
    from chuteflow.engine.solver import DIAGNOSTICS

    eng, st, z = engine_of_state(state_path, SolverConfig())
    scene = eng.scene
    diag, step_s = timed_steps(eng, st, 1)
    diag = diag[0]
    cs = eng.contacts
    active = (cs.pn != 0.0) | (cs.pt != 0.0)
    W, _ = delassus(scene.x, scene.y, scene.radius, scene.inv_mass, scene.inv_inertia,
                    scene.n_free, scene.box_length, cs.key, active)
    W = (W + 1e-10 * W.diagonal().mean() * sp.identity(W.shape[0], format="csc")).tocsc()
    b = np.random.default_rng(0).standard_normal(W.shape[0])
    base = dict(n_free=int(z["n_free"]), theta_deg=float(z["theta_deg"]), bog=float(z["bog"]),
                step_ms=1e3 * step_s,
                step_sweeps=float(diag[DIAGNOSTICS.index("iterations")]),
                solver_contacts=int(diag[DIAGNOSTICS.index("n_solver_contacts")]),
                contacts_with_impulse=int(active.sum()), unknowns=W.shape[0], nnz=W.nnz)
    rows = []
    for name, factorise in factorisers(pardiso):
        t_fact, solve = _fastest(lambda: factorise(W), repeats)
        t_solve, xsol = _fastest(lambda: solve(b), repeats)
        rows.append(dict(base, factoriser=name, factorise_ms=1e3 * t_fact,
                         solve_ms=1e3 * t_solve,
                         relative_residual=float(np.linalg.norm(W @ xsol - b) / np.linalg.norm(b)),
                         factorisations_per_step=step_s / t_fact))
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, help="a finished run file (run.h5)")
    p.add_argument("--tiles", type=int, nargs="+", default=[1])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--pardiso", action="store_true", help="also MKL PARDISO (pypardiso)")
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "factorisation_cost.csv"))
    a = p.parse_args(argv)
    if min(a.tiles) < 1 or a.repeats < 1:
        p.error("--tiles and --repeats must be >= 1")
    run = os.path.basename(os.path.dirname(os.path.abspath(a.run)))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for tile in a.tiles:
            state = os.path.join(tmp, f"state_{tile}.npz")
            make_state(state, run=a.run, tile=tile)
            rows += [dict(run=run, tile=tile, **r, date=time.strftime("%Y-%m-%d %H:%M"))
                     for r in measure(state, a.repeats, a.pardiso)]
    new = pd.DataFrame(rows)
    if os.path.exists(a.out):
        old = pd.read_csv(a.out)
        keep = ~(old["run"].isin(new["run"]) & old["tile"].isin(new["tile"])
                 & old["factoriser"].isin(new["factoriser"]))
        new = pd.concat([old[keep], new], ignore_index=True)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    new.to_csv(a.out, index=False)
    with pd.option_context("display.width", 220, "display.max_columns", 30):
        print(new.to_string(index=False))


if __name__ == "__main__":
    main()
