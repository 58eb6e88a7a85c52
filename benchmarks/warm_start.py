"""What the warm start gives, and what a better one could: sweeps per step at the paper's depth.

From a common flowing state (benchmarks/flow_states.py; by default 1320 grains on L = 20 d,
H ≈ 64 d, (20°, 0), 5 √(H/g) from rest), the NNCG solver (default tolerance) advances ``--steps``
steps from the same start with each warm start of the contact impulses P (N·s/m):

* ``previous``       the engine's own: each persisting contact starts from its last impulse;
* ``extrapolated``   P_k + α (P_k − P_(k−1)) (``--alpha``), for contacts of both steps;
* ``smaller``        min(P_k, P_(k−1)) for the normal impulse (an impact lasts one step, a load
                     persists), the tangential one clipped to the cone;
* ``cold``           zero;
* ``active_set``     the solution of the linear problem of the active set that the warm start
                     predicts (closed: u_n = b_n; sticking: u_t = b_t; sliding: P_t = ±μ P_n),
                     factorised by SuperLU (scipy.sparse.linalg.splu) with a 1e-6 diagonal
                     regularisation (hyperstatic packings make it singular), clipped to the
                     admissible set. The contacts and frames of that step are taken from the
                     step itself (an oracle), so this is the best such a predictor could do;
* ``active_set_fixed_slide``  the same, symmetric: the sliding contacts keep the P_t of the
                     warm start (a given impulse) instead of P_t = ±μ P_n.

It also prints, step by step, the sweeps and the sum over contacts of P_n (``--trace``): the
hydrostatic load of this layer is Σ P_n ≈ N (H/2d) m g Δt ≈ 4 N·s/m.

    python benchmarks/warm_start.py
    python benchmarks/warm_start.py --rules previous active_set --steps 120
    python benchmarks/warm_start.py --trace --steps 60
    python benchmarks/warm_start.py --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5 \
        --rules previous active_set --out results/benchmarks/warm_start_developed.csv

``--run``: the state is a developed flow instead, a finished run's last frame run ``--warmup``
steps on with the default solver (benchmarks/developed_flow.py's state).

Sweeps per step do not depend on the machine's load; the times do (they are printed, not kept).
Writes results/benchmarks/warm_start.csv (one row per rule).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from chuteflow.config import SolverConfig

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from developed_flow import developed_state, engine_factory, packing_of  # noqa: E402
from flow_states import flowing_state, make_engine, packing_for  # noqa: E402

RULES = ("previous", "extrapolated", "smaller", "cold", "active_set", "active_set_fixed_slide")


def _matched(prev: dict, cur: dict):
    """Index into prev's contacts of each of cur's, and whether it exists there."""
    idx = np.minimum(np.searchsorted(prev["c_key"], cur["c_key"]), len(prev["c_key"]) - 1)
    return idx, prev["c_key"][idx] == cur["c_key"]


def active_set_prediction(eng, st: dict, key, nx, ny, slide_fixed=False):
    """(P_n, P_t, seconds of the factorisation) for the contacts ``key`` (frames nx, ny) of the
    step that starts at state ``st``: the linear problem of the active set predicted by the
    warm start (module docstring), in SI units."""
    s, solver, mu, dt = eng.scene, eng.solver, eng.contact.mu, eng.dt
    theta = solver.theta_mj
    n, n_free, r = s.n, s.n_free, s.radius
    i, j = key // n, key % n
    x, y, vx, vy, om = st["x"], st["y"], st["vx"], st["vy"], st["omega"]
    h1 = (1.0 - theta) * dt
    dxm = x[i] - x[j] + h1 * (vx[i] - vx[j])
    dxm -= s.box_length * np.round(dxm / s.box_length)
    dym = y[i] - y[j] + h1 * (vy[i] - vy[j])
    gm = np.hypot(dxm, dym) - r[i] - r[j]
    bn = np.where(gm > 0, -gm / (theta * dt), 0.0)          # e_n = e_t = 0
    vf = np.stack([vx, vy, om], 1).copy()
    vf[:n_free, 0] += dt * eng.gx
    vf[:n_free, 1] += dt * eng.gy
    nc = len(key)
    # H (2 nc × 3 N): rows (u_n, u_t) of each contact, as in chuteflow.engine.solver
    rows = np.concatenate([np.repeat(2 * np.arange(nc), 4), np.repeat(2 * np.arange(nc) + 1, 6)])
    cols = np.concatenate([np.stack([3 * i, 3 * i + 1, 3 * j, 3 * j + 1], 1).ravel(),
                           np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2],
                                    1).ravel()])
    vals = np.concatenate([np.stack([nx, ny, -nx, -ny], 1).ravel(),
                           np.stack([-ny, nx, -r[i], ny, -nx, -r[j]], 1).ravel()])
    h = sp.csr_matrix((vals, (rows, cols)), shape=(2 * nc, 3 * n))
    minv = np.stack([s.inv_mass, s.inv_mass, s.inv_inertia], 1).ravel()
    w = (h @ sp.diags(minv) @ h.T).tocsc()
    u_free = h @ vf.ravel()
    idx, both = _matched(st, {"c_key": key})
    pn0 = np.where(both, st["c_pn"][idx], 0.0)
    pt0 = np.where(both, st["c_pt"][idx], 0.0)
    closed = (pn0 > 0) | ((pn0 == 0) & (gm <= 0))
    stick = closed & ((np.abs(pt0) < 0.999 * mu * pn0) | (pn0 == 0))
    slide = closed & ~stick
    sgn = np.sign(pt0)
    ci, ti = np.flatnonzero(closed), np.flatnonzero(stick)
    unknown = np.concatenate([2 * ci, 2 * ti + 1])
    slide_mu = np.where(slide[ci], sgn[ci] * mu, 0.0)
    pn = np.zeros(nc)
    pt = np.zeros(nc)
    given = np.zeros(2 * nc)
    if slide_fixed:  # symmetric: the sliding contacts' P_t given, from the warm start
        given[2 * ci + 1] = slide_mu * np.maximum(pn0[ci], 0.0)
        u_free = u_free + w @ given
        slide_mu = np.zeros_like(slide_mu)
    cols_n = w[:, 2 * ci] + w[:, 2 * ci + 1] @ sp.diags(slide_mu)
    a = sp.hstack([cols_n, w[:, 2 * ti + 1]]).tocsr()[unknown, :]
    rhs = np.concatenate([bn[ci], np.zeros(len(ti))]) - u_free[unknown]
    dg = np.abs(a.diagonal())
    a = (a + sp.diags(1e-8 * dg.mean() + 1e-6 * dg)).tocsc()
    t0 = time.perf_counter()
    sol = spl.splu(a, permc_spec="COLAMD").solve(rhs)
    seconds = time.perf_counter() - t0
    pn[ci] = sol[:len(ci)]
    pt[ci] = slide_mu * sol[:len(ci)] + given[2 * ci + 1]
    pt[ti] = sol[len(ci):]
    if not (np.all(np.isfinite(pn)) and np.all(np.isfinite(pt))):
        print("  (the prediction is not finite: the warm start is kept)")
        pn, pt = np.maximum(pn0, 0.0), pt0
    pn = np.maximum(pn, 0.0)
    return pn, np.clip(pt, -mu * pn, mu * pn), seconds


def run_rule(new_engine, state, rule, steps, alpha, settle, trace):
    """Sweeps per step of ``steps`` steps with warm start ``rule`` from ``state``;
    ``new_engine()``: a ContactDynamics of the scene with the default NNCG solver."""
    eng = new_engine()
    eng.set_state(state)
    eng.step(settle)
    prev = eng.get_state()
    sweeps, factor_s = [], []
    t0 = time.perf_counter()
    for k in range(steps):
        cur = eng.get_state()
        if rule.startswith("active_set"):
            eng.step(1)  # the oracle: this step's contacts and frames
            cs = eng.contacts
            pn, pt, sec = active_set_prediction(eng, cur, cs.key.copy(), cs.nx.copy(),
                                                cs.ny.copy(),
                                                slide_fixed=rule == "active_set_fixed_slide")
            factor_s.append(sec)
            start = dict(cur, c_key=cs.key.copy(), c_pn=pn, c_pt=pt,
                         c_bonded=np.zeros(len(pn), np.uint8))
            eng.set_state(start)
        elif rule != "previous":
            idx, both = _matched(prev, cur)
            pn, pt = cur["c_pn"].copy(), cur["c_pt"].copy()
            if rule == "extrapolated":
                pn[both] += alpha * (cur["c_pn"][both] - prev["c_pn"][idx[both]])
                pt[both] += alpha * (cur["c_pt"][both] - prev["c_pt"][idx[both]])
            elif rule == "smaller":
                q = np.where(both, prev["c_pn"][idx], 0.0)
                pn = np.where(pn > 0, np.minimum(pn, np.maximum(q, 0.0)), pn)
                cap = eng.contact.mu * np.maximum(pn, 0.0)
                pt = np.clip(pt, -cap, cap)
            else:  # cold
                pn[:] = 0.0
                pt[:] = 0.0
            eng.set_state(dict(cur, c_pn=pn, c_pt=pt))
        d = eng.step(1)[0]
        sweeps.append(d[0])
        if trace:
            print(f"  {rule} step {k:3d}: {d[0]:5.0f} sweeps, sum P_n "
                  f"{eng.contacts.pn.sum():.3g} N·s/m, kinetic energy {d[5]:.4g} J/m")
        prev = cur
    sweeps = np.asarray(sweeps)
    return {"rule": rule, "alpha": alpha if rule == "extrapolated" else np.nan, "steps": steps,
            "mean_sweeps": sweeps.mean(), "median_sweeps": float(np.median(sweeps)),
            "fraction_capped": float(np.mean(sweeps >= eng.solver.max_iterations)),
            "factorisation_ms": 1e3 * float(np.mean(factor_s)) if factor_s else np.nan,
            "wall_s": time.perf_counter() - t0}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default="1320,20,20,0,5",
                   help="n_free,L/d,theta(deg),Bo_g,develop(sqrt(H/g)) of the flowing state")
    p.add_argument("--run", default=None,
                   help="instead of --case: a finished run (run.h5) whose last frame, run "
                        "--warmup steps with the default solver, is the state (a developed flow)")
    p.add_argument("--warmup", type=int, default=200,
                   help="with --run: steps from the frame that rebuild the contact impulses")
    p.add_argument("--rules", nargs="+", default=list(RULES), choices=RULES)
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--alpha", type=float, default=0.5, help="extrapolation factor")
    p.add_argument("--settle", type=int, default=30,
                   help="steps with the engine's warm start before the measured ones")
    p.add_argument("--trace", action="store_true", help="print every step")
    p.add_argument("--out", default=os.path.join("results", "benchmarks", "warm_start.csv"))
    a = p.parse_args(argv)
    if a.run:
        scene, theta_deg, contact, g, d, _, dt = developed_state(a.run, packing_of(a.run))
        bog = contact.bog
    else:
        n_free, length_d, theta_deg, bog, develop = (float(v) for v in a.case.split(","))
        n_free = int(n_free)
    if bog > 0 and any(r.startswith("active_set") for r in a.rules):
        p.error("the active-set rules leave adhesion out of their linear problem: "
                f"Bo_g = 0 only (this state: Bo_g = {bog:g})")
    nncg = SolverConfig(method="nncg")
    if a.run:
        new_with = engine_factory(scene, theta_deg, contact, g, d, dt)

        def new_engine():
            return new_with(nncg)

        warm = new_engine()
        warm.step(a.warmup)
        state = warm.get_state()
        case = f"{a.run} (last frame, {a.warmup} steps on)"
    else:
        packing = packing_for(n_free, length_d)
        state = flowing_state(n_free, length_d, theta_deg, bog, develop)
        case = a.case

        def new_engine():
            return make_engine(packing, theta_deg, bog, nncg)

    rows = []
    for rule in a.rules:
        rows.append(run_rule(new_engine, state, rule, a.steps, a.alpha, a.settle, a.trace))
        print(pd.DataFrame(rows[-1:]).to_string(index=False, header=len(rows) == 1),
              flush=True)
    df = pd.DataFrame(rows).assign(case=case)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    df.to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
