"""An accelerated projected gradient (APGD) on a developed step's contact problem, against NNCG.

The issue lists, among the methods to read before choosing a solver, the accelerated projected
gradient of Mazhar et al. (2015, ACM TOG 34(3) 32; Project Chrono's APGD): Nesterov's momentum
on a projected (Jacobi-type) gradient step, with O'Donoghue & Candès' adaptive restart. This
benchmark measures what it would give here, on the step the engine solves, before any engine
work is spent on it.

The problem (engine/solver.py, module docstring): with v(P) = v_free + M⁻¹ Hᵀ P the grains'
velocities (m/s) for contact impulses P = (P_n, P_t) (N·s/m) and u = H v the contacts' relative
velocities, find P with P_n + A ≥ 0 ⟂ u_n − b_n ≥ 0 and Coulomb's |P_t| ≤ μ (P_n + A) (shifted
threshold, the default) with sticking u_t = b_t inside. The engine's Gauss–Seidel visits one
contact at a time; APGD updates every contact at once from the same velocities:

    P_(k+1) = Π( Y_k − τ D⁻¹ (H v(Y_k) − b) ),   D = diag(W_nn, W_tt),   τ = 1 / λ_max(D⁻¹ W),
    Y_(k+1) = P_(k+1) + β_k (P_(k+1) − P_k),      β_k from Nesterov's sequence (θ_0 = 1),

with Π the contact law's projection, normal first (P_n ← max(P_n, −A)) and then tangential
(P_t ← clip(P_t, ±μ (P_n + A))), whose fixed points are exactly the solutions of the engine's
problem (Coulomb's law, not the cone-complementarity relaxation of Anitescu that Chrono's APGD
solves: at a fixed point, P_n > −A ⇒ u_n = b_n, |P_t| < μ (P_n + A) ⇒ u_t = b_t, and a sliding
P_t opposes u_t − b_t). Restart (``apgd``): when the gradient map (Y_k − P_(k+1)) D / τ points
along P_(k+1) − P_k, θ ← 1 and Y ← P_(k+1); ``apgd_norestart`` never restarts; ``jacobi`` is
β = 0 (the projected Jacobi iteration APGD accelerates). λ_max is found by 30 power iterations on
D^(−1/2) W D^(−1/2) (not counted in the iterations; an engine would carry it from step to step).
An iteration costs one pass over the contacts that scatters P into v and one that gathers u, the
memory traffic of one Gauss–Seidel sweep (the kernel's ns per contact-iteration is measured).

The states: a finished run's last frame (``--run``; benchmarks/developed_flow.py's state, 1320
grains at 64 d in the workflow's ``deep_steady`` runs) run ``--warmup`` steps with the default
solver, then ``--states`` states ``--stride`` steps apart. For each state, one step:

* the reference: NNCG to Quad < 1e-10 (benchmarks/step_accuracy.py's converged setting);
* NNCG and NLGS stopped after exactly k sweeps (tolerance 0), k = 2, 4, …, and the default
  (NNCG, Quad < 1.666e-4) as it stops;
* APGD, its variants, from the engine's own warm start (the state's impulses of the contacts
  that persist, projected on this step's admissible set), after k iterations;
* ``nncg_then_apgd``: the default step's impulses continued by k APGD iterations (counted as
  the default's sweeps + k), a way to a tight cohesive step;
* ``nesterov_sgs``: the engine's own forward + backward sweep as the map, with Nesterov's β
  sequence and the same restart in place of NNCG's Fletcher–Reeves β (restart when β > 1);
  ``nncg_harness``, NNCG in the same harness, checks it (the engine's NNCG curve to the digit);
  and the engine's ``solver.method: nesterov`` (the same method, in the engine) where the
  default tolerance stops it (``nesterov_at_tol_*``).

The contacts (pairs, frames at the predicted configuration, adhesive bonds) are the step's own,
read from the reference step. Error: rms over the free grains of |v − v_ref| with
v = (v_x, v_y, ω r), in √(g d) (step_accuracy.py's measure), over every free grain and over
the top zone (the free grains within ``--top-d`` d of the highest: the plug of a cohesive
flow). Summary: the sweeps (iterations) each method needs to reach the default step's error,
and to halve the default's error in the top zone, interpolated on the log–log curve.

    python benchmarks/accelerated_gradient.py \
        --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5
    python benchmarks/accelerated_gradient.py --tile 4 --states 2 \
        --run results/deep_steady/runs/theta26.0_bog30_e0.00/run.h5

Writes results/benchmarks/accelerated_gradient.csv (curves: run, tile, state, method,
iterations, rms error; rows of other runs and tiles kept) and accelerated_gradient_summary.csv
(one row per state), and prints the summary. Iterations and errors do not depend on the
machine; the ns do (one core, as loaded).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
import pandas as pd
from numba import njit

from chuteflow.config import SolverConfig
from chuteflow.engine import solver as engine_solver

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from developed_flow import (add_state_arguments, developed_state, engine_factory,  # noqa: E402
                            packing_of)
from engine_benchmark import _cpu_model  # noqa: E402

CONVERGED = dict(method="nncg", tol=1e-10, overlap_tol_d=1e-10, max_iterations=200000)
METHODS = ("apgd", "apgd_norestart", "jacobi")


@njit(cache=True)
def _scatter(v_free, ci, cj, nx, ny, ri, rj, inv_m, inv_i, pn, pt, vel):
    """vel = v_free + M⁻¹ Hᵀ P (m/s; rows of grains, columns vx, vy, ω) for impulses
    (pn, pt) (N·s/m) in the contacts' frames (engine/solver.py: n from j to i, t = (−n_y, n_x))."""
    vel[:, :] = v_free
    for c in range(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        px = pn[c] * nx[c] - pt[c] * ny[c]
        py = pn[c] * ny[c] + pt[c] * nx[c]
        vel[i, 0] += inv_m[i] * px
        vel[i, 1] += inv_m[i] * py
        vel[i, 2] -= inv_i[i] * ri[c] * pt[c]
        vel[j, 0] -= inv_m[j] * px
        vel[j, 1] -= inv_m[j] * py
        vel[j, 2] -= inv_i[j] * rj[c] * pt[c]


@njit(cache=True)
def _relative(vel, ci, cj, nx, ny, ri, rj, un, ut):
    """The contacts' relative velocities (u_n, u_t) (m/s) from grain velocities vel."""
    for c in range(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        dvx = vel[i, 0] - vel[j, 0]
        dvy = vel[i, 1] - vel[j, 1]
        un[c] = dvx * nx[c] + dvy * ny[c]
        ut[c] = -dvx * ny[c] + dvy * nx[c] - (ri[c] * vel[i, 2] + rj[c] * vel[j, 2])


@njit(cache=True)
def _velocity_errors(vel, v_ref, n_free, v_unit, zone, errors, q):
    """errors[q] = (rms over the free grains, rms over those with ``zone`` set) of the velocity
    error of vel against v_ref (n_free, 4: vx, vy, ω r and r), in √(g d) (v_unit = √(g d))."""
    s2 = 0.0
    z2 = 0.0
    nz = 0
    for a in range(n_free):
        ex = vel[a, 0] - v_ref[a, 0]
        ey = vel[a, 1] - v_ref[a, 1]
        ew = vel[a, 2] * v_ref[a, 3] - v_ref[a, 2]
        e2 = ex * ex + ey * ey + ew * ew
        s2 += e2
        if zone[a]:
            z2 += e2
            nz += 1
    errors[q, 0] = math.sqrt(s2 / n_free) / v_unit
    errors[q, 1] = math.sqrt(z2 / max(nz, 1)) / v_unit


@njit(cache=True)
def _apgd(v_free, ci, cj, nx, ny, ri, rj, inv_m, inv_i, wnn, wtt, bn, bt, a_imp, mu, tau,
          pn, pt, n_iter, mode, checkpoints, v_ref, n_free, v_unit, zone):
    """``n_iter`` iterations of the module docstring's method from (pn, pt) (in place):
    mode 0 APGD with restart, 1 without, 2 projected Jacobi. At each iteration count in
    ``checkpoints`` (increasing) the rms error (√(g d)) of v(P) against v_ref (n_free, 4:
    vx, vy, ω r and r) is recorded, over every free grain and over those with ``zone`` set (an
    extra scatter, outside the method). Returns (errors (n_checkpoints, 2), restarts)."""
    nc = ci.shape[0]
    yn = pn.copy()
    yt = pt.copy()
    un = np.empty(nc)
    ut = np.empty(nc)
    vel = np.empty(v_free.shape)
    errors = np.full((checkpoints.shape[0], 2), np.nan)
    theta = 1.0
    restarts = 0
    q = 0
    for k in range(1, n_iter + 1):
        _scatter(v_free, ci, cj, nx, ny, ri, rj, inv_m, inv_i, yn, yt, vel)
        _relative(vel, ci, cj, nx, ny, ri, rj, un, ut)
        dot = 0.0
        for c in range(nc):
            n_new = yn[c] - tau * (un[c] - bn[c]) / wnn[c]
            if n_new < -a_imp[c]:
                n_new = -a_imp[c]
            s = mu * (n_new + a_imp[c])
            t_new = min(max(yt[c] - tau * (ut[c] - bt[c]) / wtt[c], -s), s)
            # the gradient map (Y − P_new) D / τ against the step P_new − P_old
            dot += (wnn[c] * (yn[c] - n_new) * (n_new - pn[c])
                    + wtt[c] * (yt[c] - t_new) * (t_new - pt[c]))
            yn[c] = n_new  # (P_new, for now)
            yt[c] = t_new
        if mode == 2:
            beta = 0.0
        else:
            theta_new = 0.5 * (-theta * theta + theta * math.sqrt(theta * theta + 4.0))
            beta = theta * (1.0 - theta) / (theta * theta + theta_new)
            theta = theta_new
            if mode == 0 and dot > 0.0:
                beta = 0.0
                theta = 1.0
                restarts += 1
        for c in range(nc):
            n_new = yn[c]
            t_new = yt[c]
            yn[c] = n_new + beta * (n_new - pn[c])
            yt[c] = t_new + beta * (t_new - pt[c])
            pn[c] = n_new
            pt[c] = t_new
        while q < checkpoints.shape[0] and checkpoints[q] == k:
            _scatter(v_free, ci, cj, nx, ny, ri, rj, inv_m, inv_i, pn, pt, vel)
            _velocity_errors(vel, v_ref, n_free, v_unit, zone, errors, q)
            q += 1
    return errors, restarts


@njit(cache=True)
def _momentum_sgs(vel, s_i, s_j, s_f, s_p, mu, n_pairs, nesterov, checkpoints, v_ref, n_free,
                  v_unit, zone):
    """``n_pairs`` iterations of a forward + backward sweep of the engine (its own kernel,
    engine/solver.py ``_sweep``, default law) on contacts packed in its order, each followed by a
    momentum step: ``nesterov`` False, the engine's NNCG (Fletcher–Reeves β on the backward
    sweep's change, restart when β > 1; the engine's ``_momentum``), a check of this harness;
    True, the engine's ``nesterov`` momentum (``_nesterov_momentum``: Nesterov's β sequence,
    restarted when the pair's change points back along the last step or grew). At the sweep
    counts in ``checkpoints`` (2 per pair) the error of the pair's output is recorded (as
    ``_apgd``).
    Returns (errors (n_checkpoints, 2), restarts)."""
    nc = s_i.shape[0]
    dp = np.zeros((nc, 2))
    idx = np.zeros(0, dtype=np.uint32)
    errors = np.full((checkpoints.shape[0], 2), np.nan)
    p_old = s_p.copy()
    v_old = vel.copy()
    dir_p = np.zeros((nc, 2))
    dir_v = np.zeros(vel.shape)
    vel_start = vel.copy()
    prev = 0.0
    theta = 1.0
    q = 0
    restarts = 0
    for k in range(1, n_pairs + 1):
        engine_solver._sweep(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, True, False, False, 0,
                             nc, idx, False)
        d2, w2, mx, viol = engine_solver._sweep(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0,
                                                False, True, True, 0, nc, idx, False)
        while q < checkpoints.shape[0] and checkpoints[q] == 2 * k:
            _velocity_errors(vel, v_ref, n_free, v_unit, zone, errors, q)
            q += 1
        if not nesterov:
            beta = d2 / prev if prev > 0.0 else 0.0
            prev = d2
            if beta > 1.0:
                beta = 0.0
                restarts += 1
            engine_solver._momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta)
            continue
        # the engine's own momentum step (s_p = G(Y), vel = v(G(Y)); p_old, v_old: P_k)
        grew = prev > 0.0 and d2 > prev
        prev = d2
        theta = engine_solver._nesterov_momentum(vel, s_p, s_f, dp, p_old, v_old, theta, grew)
        if theta == 1.0:  # (θ is 1 only after a restart)
            restarts += 1
    return errors, restarts


def packed_for_sweeps(pb, state):
    """The step's problem packed as the engine's sweep reads it (engine/solver.py: columns
    F_*, contacts in the top-down order of their contact points' heights, one strip), with the
    warm start pushed into the velocities: (s_i, s_j (uint32), s_f, s_p, vel)."""
    nc = len(pb["ci"])
    height = state["y"][pb["cj"]] + pb["rj"] * pb["ny"]
    order = np.argsort(-height, kind="stable")
    ci, cj = pb["ci"][order], pb["cj"][order]
    f = np.zeros((nc, engine_solver.N_F))
    es = engine_solver
    for col, values in ((es.F_NX, pb["nx"]), (es.F_NY, pb["ny"]), (es.F_BN, pb["bn"]),
                        (es.F_BT, pb["bt"]), (es.F_WNN, pb["wnn"]), (es.F_WTT, pb["wtt"]),
                        (es.F_INV_WNN, 1.0 / pb["wnn"]), (es.F_INV_WTT, 1.0 / pb["wtt"]),
                        (es.F_A, pb["a_imp"]), (es.F_RI, pb["ri"]), (es.F_RJ, pb["rj"])):
        f[:, col] = values[order]
    f[:, es.F_MI] = pb["inv_m"][ci]
    f[:, es.F_MJ] = pb["inv_m"][cj]
    f[:, es.F_KI] = f[:, es.F_RI] * pb["inv_i"][ci]
    f[:, es.F_KJ] = f[:, es.F_RJ] * pb["inv_i"][cj]
    s_p = np.c_[pb["pn0"][order], pb["pt0"][order]]
    vel = np.empty_like(pb["v_free"])
    _scatter(pb["v_free"], ci, cj, f[:, es.F_NX].copy(), f[:, es.F_NY].copy(),
             f[:, es.F_RI].copy(), f[:, es.F_RJ].copy(), pb["inv_m"], pb["inv_i"],
             s_p[:, 0].copy(), s_p[:, 1].copy(), vel)
    return ci.astype(np.uint32), cj.astype(np.uint32), f, s_p, vel


def step_problem(eng, state, contacts):
    """The arrays of the step from ``state`` whose contacts (ContactState) are ``contacts``:
    a dict of grain indices ci, cj, frames nx, ny, radii ri, rj, W's diagonal wnn, wtt
    (m/s per N·s/m), bounds bn, bt (m/s), adhesive impulses a_imp (N·s/m), the free velocities
    v_free (N, 3) and the warm start pn0, pt0 (N·s/m), as engine/solver.advance builds them."""
    s, c, v, dt = eng.scene, eng.contact, eng.solver, eng.dt
    n, n_free, r = s.n, s.n_free, s.radius
    key = contacts.key
    i, j = key // n, key % n
    nx, ny = contacts.nx, contacts.ny
    x, y, vx, vy, om = (state[k] for k in ("x", "y", "vx", "vy", "omega"))
    h1 = (1.0 - v.theta_mj) * dt
    dxm = x[i] - x[j] + h1 * (vx[i] - vx[j])
    dxm -= s.box_length * np.round(dxm / s.box_length)
    dym = y[i] - y[j] + h1 * (vy[i] - vy[j])
    gm = np.hypot(dxm, dym) - r[i] - r[j]
    un0 = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny
    ut0 = -(vx[i] - vx[j]) * ny + (vy[i] - vy[j]) * nx - (r[i] * om[i] + r[j] * om[j])
    lag = dt if v.open_contact_bound == "next_prediction" else v.theta_mj * dt
    bn = np.where(gm > 0.0, -gm / lag, c.e_n * np.maximum(-un0, 0.0))
    bt = -c.e_t * ut0
    inv_m, inv_i = s.inv_mass, s.inv_inertia
    m_ij = 2.0 / (1.0 / s.mass[i] + 1.0 / s.mass[j])
    a_imp = np.where(contacts.bonded != 0, c.bog * m_ij * eng.g_abs * dt, 0.0)
    prev = np.searchsorted(state["c_key"], key)
    prev = np.minimum(prev, max(len(state["c_key"]) - 1, 0))
    persists = (state["c_key"][prev] == key) if len(state["c_key"]) else np.zeros(len(key), bool)
    pn0 = np.maximum(np.where(persists, state["c_pn"][prev], 0.0), -a_imp)
    cap = c.mu * (pn0 + a_imp)
    pt0 = np.clip(np.where(persists, state["c_pt"][prev], 0.0), -cap, cap)
    v_free = np.stack([vx, vy, om], 1).copy()
    v_free[:n_free, 0] += dt * eng.gx
    v_free[:n_free, 1] += dt * eng.gy
    return dict(ci=i.astype(np.int64), cj=j.astype(np.int64), nx=nx.copy(), ny=ny.copy(),
                ri=r[i].copy(), rj=r[j].copy(), inv_m=inv_m, inv_i=inv_i,
                wnn=inv_m[i] + inv_m[j],
                wtt=inv_m[i] + inv_m[j] + r[i] ** 2 * inv_i[i] + r[j] ** 2 * inv_i[j],
                bn=bn, bt=bt, a_imp=a_imp, v_free=v_free, pn0=pn0, pt0=pt0, mu=c.mu)


def largest_eigenvalue(pb, iterations=30, seed=0):
    """λ_max of D^(−1/2) W D^(−1/2) (dimensionless; W = H M⁻¹ Hᵀ, D its diagonal) by power
    iteration from a seeded random start."""
    nc = len(pb["ci"])
    rng = np.random.default_rng(seed)
    zn, zt = rng.standard_normal(nc), rng.standard_normal(nc)
    vel = np.empty_like(pb["v_free"])
    un, ut = np.empty(nc), np.empty(nc)
    zero = np.zeros_like(pb["v_free"])
    sn, st = np.sqrt(pb["wnn"]), np.sqrt(pb["wtt"])
    lam = 0.0
    for _ in range(iterations):
        norm = math.sqrt(float(zn @ zn + zt @ zt))
        zn, zt = zn / norm, zt / norm
        _scatter(zero, pb["ci"], pb["cj"], pb["nx"], pb["ny"], pb["ri"], pb["rj"], pb["inv_m"],
                 pb["inv_i"], zn / sn, zt / st, vel)
        _relative(vel, pb["ci"], pb["cj"], pb["nx"], pb["ny"], pb["ri"], pb["rj"], un, ut)
        zn, zt = un / sn, ut / st
        lam = math.sqrt(float(zn @ zn + zt @ zt))
    return lam


def grain_velocities(eng):
    """(n_free, 3): v_x, v_y (m/s) and ω r (m/s) of the free grains after the last step."""
    s = eng.scene
    nf = s.n_free
    return np.c_[s.vx[:nf], s.vy[:nf], s.omega[:nf] * s.radius[:nf]]


def rms_error(v, v_ref, v_unit):
    """rms over grains of |v − v_ref| (√(g d))."""
    return float(np.sqrt(np.mean(np.sum((v - v_ref) ** 2, axis=1)))) / v_unit


def sweeps_to_reach(iterations, errors, target):
    """The iteration count at which the log–log interpolated curve first falls to ``target``
    (nan if it never does)."""
    it = np.asarray(iterations, float)
    er = np.asarray(errors, float)
    below = np.flatnonzero(er <= target)
    if len(below) == 0:
        return np.nan
    k = below[0]
    if k == 0:
        return float(it[0])
    x0, x1 = math.log(it[k - 1]), math.log(it[k])
    y0, y1 = math.log(er[k - 1]), math.log(er[k])
    return float(math.exp(x0 + (math.log(target) - y0) * (x1 - x0) / (y1 - y0)))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_state_arguments(p)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--states", type=int, default=4)
    p.add_argument("--stride", type=int, default=50)
    p.add_argument("--max-power", type=int, default=12,
                   help="iterations (sweeps) up to 2**max_power")
    p.add_argument("--top-d", type=float, default=20.0,
                   help="the top zone: free grains within this many d of the highest (d)")
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "accelerated_gradient.csv"))
    a = p.parse_args(argv)
    if (a.states < 1 or a.stride < 1 or a.warmup < 0 or not 1 <= a.max_power <= 20
            or a.top_d <= 0):
        p.error("--states and --stride must be >= 1, --warmup >= 0, 1 <= --max-power <= 20, "
                "--top-d > 0")
    scene, theta, contact, g, d, height, dt = developed_state(a.run, packing_of(a.run, a.packing),
                                                              a.tile)
    new = engine_factory(scene, theta, contact, g, d, dt)
    v_unit = math.sqrt(g * d)
    run_name = os.path.basename(os.path.dirname(os.path.abspath(a.run)))
    counts = np.array([2 ** k for k in range(1, a.max_power + 1)], dtype=np.int64)

    traj = new(SolverConfig())
    traj.step(a.warmup)
    states = []
    for _ in range(a.states):
        states.append(traj.get_state())
        traj.step(a.stride)

    curves, summary = [], []

    def add_curve(s_idx, method, iterations, errors):
        """Rows of the curves for errors (n, 2): every grain, the top zone."""
        curves.extend(dict(run=run_name, tile=a.tile, state=s_idx, method=method,
                           iterations=int(k), rms_error_star=e[0], top_rms_error_star=e[1])
                      for k, e in zip(iterations, errors))

    for s_idx, st in enumerate(states):
        ref = new(SolverConfig(**CONVERGED))
        ref.set_state(st)
        ref_diag = ref.step(1)[0]
        v_ref = grain_velocities(ref)
        pb = step_problem(ref, st, ref.contacts)
        y_free = st["y"][:scene.n_free]
        zone = y_free >= y_free.max() - a.top_d * d

        def errors_of(eng):
            v = grain_velocities(eng)
            return (rms_error(v, v_ref, v_unit), rms_error(v[zone], v_ref[zone], v_unit))

        default = new(SolverConfig())
        default.set_state(st)
        dd = default.step(1)[0]
        target, top_target = errors_of(default)
        row = dict(run=run_name, tile=a.tile, state=s_idx, n_free=scene.n_free,
                   n_contacts=len(pb["ci"]), top_zone_grains=int(zone.sum()),
                   reference_sweeps=ref_diag[0], reference_quad=ref_diag[2],
                   default_sweeps=dd[0], default_rms_error_star=target,
                   default_top_rms_error_star=top_target)
        # the engine's nesterov method at the default tolerance: where its test stops it
        nest = new(SolverConfig(method="nesterov"))
        nest.set_state(st)
        row["nesterov_at_tol_sweeps"] = nest.step(1)[0][0]
        row["nesterov_at_tol_rms_error_star"], row["nesterov_at_tol_top_rms_error_star"] = (
            errors_of(nest))

        def summarise(method, iterations, errs):
            errs = np.asarray(errs)
            row[f"{method}_sweeps_to_default_error"] = sweeps_to_reach(iterations, errs[:, 0],
                                                                       target)
            row[f"{method}_sweeps_to_half_default_top_error"] = sweeps_to_reach(
                iterations, errs[:, 1], 0.5 * top_target)

        for method in ("nncg", "nlgs"):
            errs = []
            for k in counts:
                eng = new(SolverConfig(method=method, tol=1e-300, max_iterations=int(k),
                                       min_iterations=1))
                eng.set_state(st)
                eng.step(1)
                errs.append(errors_of(eng))
            add_curve(s_idx, method, counts, errs)
            summarise(method, counts, errs)
        lam = largest_eigenvalue(pb)
        row["lambda_max"] = lam
        v_ref4 = np.c_[v_ref, scene.radius[:scene.n_free]]  # (column 3: r, for ω r)
        args = (pb["v_free"], pb["ci"], pb["cj"], pb["nx"], pb["ny"], pb["ri"], pb["rj"],
                pb["inv_m"], pb["inv_i"], pb["wnn"], pb["wtt"], pb["bn"], pb["bt"], pb["a_imp"],
                pb["mu"], 1.0 / lam)
        for mode, method in enumerate(METHODS):
            pn, pt = pb["pn0"].copy(), pb["pt0"].copy()
            errs, restarts = _apgd(*args, pn, pt, int(counts[-1]), mode, counts, v_ref4,
                                   scene.n_free, v_unit, zone)
            add_curve(s_idx, method, counts, errs)
            summarise(method, counts, errs)
            row[f"{method}_error_at_{counts[-1]}"] = float(errs[-1, 0])
            row[f"{method}_restarts"] = restarts
        # the default step's impulses continued by APGD (iterations: the default's sweeps + k)
        dc = default.contacts
        if not np.array_equal(dc.key, ref.contacts.key):
            raise RuntimeError("the default and the reference step detected different contacts")
        pn, pt = dc.pn.copy(), dc.pt.copy()
        errs, restarts = _apgd(*args, pn, pt, int(counts[-1]), 0, counts, v_ref4,
                               scene.n_free, v_unit, zone)
        errs = np.vstack([[target, top_target], errs])
        its = np.r_[dd[0], dd[0] + counts]
        add_curve(s_idx, "nncg_then_apgd", its, errs)
        summarise("nncg_then_apgd", its, errs)
        # the engine's sweep pair with either momentum (nncg_harness: NNCG itself, a check)
        for nesterov, method in ((False, "nncg_harness"), (True, "nesterov_sgs")):
            s_i, s_j, s_f, s_p, vel = packed_for_sweeps(pb, st)
            errs, restarts = _momentum_sgs(vel, s_i, s_j, s_f, s_p, pb["mu"],
                                           int(counts[-1]) // 2, nesterov, counts, v_ref4,
                                           scene.n_free, v_unit, zone)
            add_curve(s_idx, method, counts, errs)
            summarise(method, counts, errs)
            row[f"{method}_restarts"] = restarts
        # the kernel's cost: 200 iterations without checkpoints, the fastest of two
        best = np.inf
        for _ in range(2):
            pn, pt = pb["pn0"].copy(), pb["pt0"].copy()
            t0 = time.perf_counter()
            _apgd(*args, pn, pt, 200, 0, np.zeros(0, np.int64), v_ref4, scene.n_free, v_unit,
                  zone)
            best = min(best, time.perf_counter() - t0)
        row["apgd_ns_per_contact_iteration"] = 1e9 * best / (200 * len(pb["ci"]))
        eng = new(SolverConfig(method="nlgs", tol=1e-300, max_iterations=200, min_iterations=1))
        eng.set_state(st)
        eng.step(1)
        eng.set_state(st)
        t0 = time.perf_counter()
        eng.step(1)
        row["nlgs_ns_per_contact_sweep_200"] = (1e9 * (time.perf_counter() - t0)
                                                / (200 * len(pb["ci"])))
        row["machine"] = f"{_cpu_model()}, {os.cpu_count()} cores"
        row["date"] = time.strftime("%Y-%m-%d %H:%M")
        summary.append(row)
        print({k: (round(v, 5) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)

    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    for path, new_rows in ((a.out, pd.DataFrame(curves)),
                           (a.out.replace(".csv", "_summary.csv"), pd.DataFrame(summary))):
        if os.path.exists(path):  # keep the rows of other runs and tiles
            old = pd.read_csv(path)
            if "tile" not in old:
                old["tile"] = 1
            mine = (old.run == run_name) & (old.tile == a.tile)
            new_rows = pd.concat([old[~mine], new_rows], ignore_index=True)
        new_rows.to_csv(path, index=False)
    cur = pd.DataFrame(curves)
    for value in ("rms_error_star", "top_rms_error_star"):
        print(value)
        print(cur[cur.method != "nncg_then_apgd"].pivot_table(
            index="iterations", columns="method", values=value,
            aggfunc="mean").to_string(float_format=lambda v: f"{v:.3g}"))
    cols = [c for c in pd.DataFrame(summary).columns if "to_default" in c]
    print(pd.DataFrame(summary)[["state", "default_sweeps", "default_rms_error_star"] + cols]
          .to_string(index=False))


if __name__ == "__main__":
    main()
