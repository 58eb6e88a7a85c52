r"""Moreau–Jean time stepping with Gauss–Seidel contact solvers (NLGS, NNCG), for rigid disks.

Units: SI per unit depth (m, s, kg/m, N/m, impulses N·s/m).

Time stepping (θ-method of Moreau and Jean)
-------------------------------------------
Over a step Δt with contact impulses P (N·s/m) and gravity g (m/s²):

    v⁺ = v⁻ + Δt g + M⁻¹ Σ_c H_c P_c,         q⁺ = q⁻ + Δt [(1 − θ) v⁻ + θ v⁺].

Contacts are detected at the predicted configuration q_m = q⁻ + (1 − θ) Δt v⁻, so that the gap at
the end of the step is g⁺ ≈ g_m + θ Δt u_n⁺ (u_n: relative normal velocity, > 0 separating).

Contact frame: n is the unit vector from j to i (minimum image), t = (−n_y, n_x). The relative
velocity of i with respect to j at the contact point is

    u_n = (v_i − v_j)·n,        u_t = (v_i − v_j)·t − (r_i ω_i + r_j ω_j).

An impulse P = P_n n + P_t t acts on i at its contact point and −P on j; for disks the Delassus
operator is diagonal in (n, t): W_nn = 1/m_i + 1/m_j, W_tt = W_nn + r_i²/I_i + r_j²/I_j.

Contact law (per contact, with A = F_c Δt the adhesive impulse, 0 unless the bond is active)
--------------------------------------------------------------------------------------------
Signorini, velocity form with gap anticipation, and Newton restitution:

    b_n = −g_m / (θ Δt)              if g_m > 0  (an open contact may close exactly at step end)
    b_n = e_n · max(−u_n⁻, 0)        if g_m ≤ 0  (closed: u_n⁺ ≥ −e_n u_n⁻)
    P_n + A ≥ 0,   u_n⁺ − b_n ≥ 0,   (P_n + A)(u_n⁺ − b_n) = 0,

i.e. the Signorini graph shifted by the adhesion F_c = Bo_g m_ij g (eq. 1). Coulomb friction with
tangential restitution: |P_t| ≤ s, and P_t = clip((b_t − u_t^free)/W_tt, −s, s) with
b_t = −e_t u_t⁻; s = μ (P_n + A) (``friction_threshold = shifted``, the default) or
s = μ max(P_n, 0) (``normal``). Here u⁻ is the relative velocity at the start of the step (so resting contacts do
not chatter) and u_t^free the relative velocity without the contact's own impulse.

Adhesive bond (hysteresis of Fig. 1a): a bond forms only at actual contact — the gap at the start
of the step is ≤ 0, or the contact carried a compressive impulse at the previous step — and then
survives while the gap stays ≤ ℓ_r. Two grains approaching each other do not attract until they
touch. With ``adhesion_onset = wet_thickness`` (LMGC90's IQS_WET_DS_CLB) a pair is adhesive
whenever its gap at the predicted configuration is ≤ ℓ_r, touched or not, without memory; with
``open_contact_bound = next_prediction`` (LMGC90's) an open contact's bound is −g_m/Δt instead
of −g_m/(θ Δt). docs/contact-law.md states both laws rule by rule.

Gauss–Seidel and its convergence norms
--------------------------------------
Warm start: every persisting contact starts from its impulse of the previous step (bonded or not,
clamped to its admissible set). Contacts are swept in the order ``sweep_order`` (by height of the
contact point from the top down — the default —, from the bottom up, or in pair-key order;
equal heights in reversed, resp. increasing, detection order),
alternating the direction at each sweep (symmetric GS).
After each sweep, with ΔU_c = W ΔP_c the change of the local velocity of contact c in that sweep:

* Quad norm (LMGC90):  quad = √(Σ_c |ΔU_c|² / n_c) / √(Σ_c |W P_c|² / n_c)
* max norm:            residual = max_c |ΔU_c| / √(Σ_c |W P_c|² / n_c)
* overlap guard:       max_violation = θ Δt · max_c (b_n − u_n) (m), taken when contact c is
  visited, i.e. how far the constraint was left violated by the rest of the sweep.

The step has converged when quad < tol AND max_violation < overlap_tol (m), after at least
``min_iterations`` sweeps; otherwise it stops at ``max_iterations`` (and the diagnostics say so).

Three solvers share these sweeps and this test (``solver.method``):

* ``nlgs``: plain sweeps, the direction alternating — the reference;
* ``nncg``: the nonsmooth nonlinear conjugate gradient (Silcowitz, Niebe & Erleben 2010) with a
  forward + backward sweep pair as its map; it adds to each pair's result β times the previous
  search direction (Fletcher–Reeves β, restart when β > 1), see :func:`_solve`. The momentum
  step is taken only after a pair that has not converged, so the impulses a step ends with are
  those of a sweep, admissible, and a converged step is a fixed point of the same sweep: the
  two methods solve the same discrete problem (tested to 1e-8 √(gd) on a flowing pile);
* ``nesterov``: the same forward + backward sweep pair as its map G, with Nesterov's momentum
  and an adaptive restart in place of NNCG's conjugate direction (accelerated projected
  gradient, Mazhar et al. 2015, with the Gauss–Seidel pair for the gradient step; restart of
  O'Donoghue & Candès 2015): with P_k the last pair's result and Y the pair's start,
  P_(k+1) = G(Y), Y ← P_(k+1) + β_k (P_(k+1) − P_k), β_k = θ_k (1 − θ_k) / (θ_k² + θ_(k+1)),
  θ_(k+1) = (√(θ_k⁴ + 4 θ_k²) − θ_k²)/2, θ_0 = 1; when the pair's change G(Y) − Y points back
  along the last step, (G(Y) − Y)·(P_(k+1) − P_k) < 0 in the metric diag(W), or when the
  pair's change ‖W δ‖² grew from the last pair's, the momentum restarts (β = 0, θ = 1); without
  the second rule the iteration can cycle (a 60-grain cohesive pile on two strips stalls at
  Quad 2.4e-5, tests/test_engine_flow.py), with it a run of restarts is plain symmetric
  Gauss–Seidel, which converges. The velocities move with the impulses (v is affine in P), and the
  test is NNCG's, before the momentum, so a converged step is again a sweep's fixed point.
  Against NNCG (measured, docs/results.md): half the sweeps where a step is hard (a developing
  deep flow: 211 against 427 at 5280 grains), about the same where it is easy (developed flow:
  0.89–0.99×), and the cohesive plug's error of a developed step halved in 1.15–1.7× fewer
  sweeps.
Strips (``solver.strips``, two threads and more)
------------------------------------------------
With strips = k > 1 the box is cut into k vertical strips of width L/k; a contact whose two
grains lie in one strip (at the start of the step) belongs to it, any other (across a strip
boundary, the periodic one included) to a last group. A forward sweep visits the strips, each in
the sweep order, then the crossing contacts; a backward sweep the reverse. Strips share no
grain, so they may be swept at the same time: with ``threads`` > 1 they are, one thread a strip,
and the result is bit for bit that of one thread (tested). Only the order of the sweep changes
with k, so k = 2 converges to the same solution within the tolerance as k = 1, in a few per cent
more sweeps (benchmarks/engine_benchmark.py). ``threads`` beyond ``strips`` stay idle.

The overlap guard is the max-norm check that catches the known failure of mean norms (a newly
formed contact left unresolved while the average has converged).
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from .partition import (build_neighbor_list, largest_relative_speed, list_margin, profile_at,
                        streaming_profile)
from .space import minimum_image, wrap

# columns of the per-step diagnostics array
DIAGNOSTICS = (
    "iterations", "residual", "quad", "max_violation", "largest_overlap", "kinetic_energy",
    "mean_vx", "n_contacts", "n_bonded", "wall_fx", "wall_fy", "n_solver_contacts",
    "contact_visits",
)
DIAGNOSTIC_UNITS = {
    "iterations": "1", "residual": "1", "quad": "1", "max_violation": "m",
    "largest_overlap": "m", "kinetic_energy": "J/m", "mean_vx": "m/s", "n_contacts": "1",
    "n_bonded": "1", "wall_fx": "N/m", "wall_fy": "N/m", "n_solver_contacts": "1",
    "contact_visits": "1",
}
N_DIAG = len(DIAGNOSTICS)

# ---- the structures :func:`advance` takes and returns (numba named tuples of arrays and
# scalars; SI units) ----
#: the grains' state, (N,) arrays modified in place: x, y (m), angle (rad), vx, vy (m/s), omega
#: (rad/s)
State = namedtuple("State", "x y angle vx vy omega")
#: the grains: radius (m), mass (kg/m), inv_mass (m/kg; 0 for a glued grain), inv_inertia
#: (1/(kg·m); 0 glued), each (N,); n_free (grains 0 … n_free−1 move); box_length, the period L (m)
Grains = namedtuple("Grains", "radius mass inv_mass inv_inertia n_free box_length")
#: the contact law: mu; e_n, e_t (restitution); bog (Bo_g) and g_abs (m/s²), F_c = Bo_g m_ij g;
#: rupture_factor (ℓ_r = rupture_factor · (r_i + r_j)); shifted_friction (s = μ (P_n + A), else
#: μ max(P_n, 0)); wet_onset (contact.adhesion_onset = wet_thickness); next_prediction_bound
#: (solver.open_contact_bound = next_prediction: an open contact's bound −g_m/Δt)
ContactLaw = namedtuple("ContactLaw", "mu e_n e_t bog g_abs rupture_factor shifted_friction "
                                      "wet_onset next_prediction_bound")
#: the time stepping: gravity gx, gy (m/s²), dt (s), theta (Moreau–Jean θ), alert (m, the
#: contact detection distance), skin (m, the neighbour list's skin)
Stepping = namedtuple("Stepping", "gx gy dt theta alert skin")
#: the contact solver: tol (Quad), max_iterations, min_iterations (sweeps), overlap_tol (m),
#: relaxation, sweep_order (0 top-down, 1 bottom-up, 2 key order), method (index into
#: config.SOLVER_METHODS), n_strips, parallel_from (strips in parallel from this many contacts)
Solver = namedtuple("Solver", "tol max_iterations min_iterations overlap_tol relaxation "
                              "sweep_order method n_strips parallel_from")
#: the persistent contacts of the last step, sorted by key i·N + j: key (int64), pn, pt
#: (impulses, N·s/m), bond (uint8), nx, ny (unit normal from j to i), gap (m, at its start)
Contacts = namedtuple("Contacts", "key pn pt bond nx ny gap")
#: the Verlet neighbour list: the pairs nb_i, nb_j, the positions ref_x, ref_y (m) it was built
#: at, its reach extra (m), and its streaming profile: ref_u (N,) each grain's streaming velocity
#: at the build (m/s), prof_u the profile's nodes (m/s), prof_par [y_base (m), bin width (m),
#: Λ (1/s), steps since the build] (partition module docstring). An empty nb_i forces a build.
NeighbourList = namedtuple("NeighbourList", "nb_i nb_j ref_x ref_y extra ref_u prof_u prof_par")

# the contact solvers (config.SOLVER_METHODS)
NLGS, NNCG, NESTEROV = 0, 1, 2


@njit(cache=True)
def _match_previous(new_keys, old_keys):
    """Index into old_keys of each new key (−1 if new); both sorted ascending."""
    out = -np.ones(new_keys.shape[0], dtype=np.int64)
    k = 0
    n_old = old_keys.shape[0]
    for a in range(new_keys.shape[0]):
        key = new_keys[a]
        while k < n_old and old_keys[k] < key:
            k += 1
        if k < n_old and old_keys[k] == key:
            out[a] = k
    return out



# columns of the packed per-contact data s_f, in sweep order
F_NX, F_NY, F_BN, F_BT, F_INV_WNN, F_INV_WTT, F_A, F_RI, F_RJ = 0, 1, 2, 3, 4, 5, 6, 7, 8
F_MI, F_MJ, F_KI, F_KJ, F_WNN, F_WTT = 9, 10, 11, 12, 13, 14
N_F = 16  # 128 bytes a contact (two cache lines); column 15 is padding


@njit(cache=True, inline="always")
def _push(vel, i, j, s_f, c, dpn, dpt):
    """Apply the impulse increment (dpn, dpt) (N·s/m) of contact c, in its frame (row c of
    s_f), to the velocities of i (+) and j (−): vel += M⁻¹ H ΔP."""
    nxc = s_f[c, F_NX]
    nyc = s_f[c, F_NY]
    px = dpn * nxc - dpt * nyc
    py = dpn * nyc + dpt * nxc
    vel[i, 0] += s_f[c, F_MI] * px
    vel[i, 1] += s_f[c, F_MI] * py
    vel[i, 2] -= s_f[c, F_KI] * dpt
    vel[j, 0] -= s_f[c, F_MJ] * px
    vel[j, 1] -= s_f[c, F_MJ] * py
    vel[j, 2] -= s_f[c, F_KJ] * dpt


@njit(cache=True, inline="always")
def _visit(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, accumulate, norms,
           c, sum_dv2, sum_wr2, max_dv, max_viol):
    """The local solve of contact c (module docstring: the Signorini and Coulomb projections),
    in place on s_p[c] and on the velocities of its grains; its impulse change (N·s/m) stored in
    (or, ``accumulate``, added to) dp[c]. Returns the sweep's running (Σ|W ΔP|², Σ|W P|²,
    max |W ΔP|², max violation b_n − u_n) (m²/s², m/s) with this contact's terms added
    (``norms``; without, the sums as they came).

    Every array is indexed directly (no row view), each per-contact datum read once; the
    arithmetic is that of the earlier row-view form operation for operation (the same result
    to the bit), the loop body shorter."""
    i = s_i[c]
    j = s_j[c]
    nxc = s_f[c, F_NX]
    nyc = s_f[c, F_NY]
    dvx = vel[i, 0] - vel[j, 0]
    dvy = vel[i, 1] - vel[j, 1]
    un = dvx * nxc + dvy * nyc
    ut = -dvx * nyc + dvy * nxc - (s_f[c, F_RI] * vel[i, 2] + s_f[c, F_RJ] * vel[j, 2])
    viol = s_f[c, F_BN] - un
    a_imp = s_f[c, F_A]
    pn_old = s_p[c, 0]
    pt_old = s_p[c, 1]
    pn_new = pn_old + viol * s_f[c, F_INV_WNN]
    if pn_new < -a_imp:
        pn_new = -a_imp
    if relaxation != 1.0:
        pn_new = relaxation * pn_new + (1.0 - relaxation) * pn_old
        if pn_new < -a_imp:
            pn_new = -a_imp
    if shifted_friction:
        s = mu * (pn_new + a_imp)
    else:
        s = mu * max(pn_new, 0.0)
    pt_new = pt_old + (s_f[c, F_BT] - ut) * s_f[c, F_INV_WTT]
    if relaxation != 1.0:
        pt_new = relaxation * pt_new + (1.0 - relaxation) * pt_old
    pt_new = min(max(pt_new, -s), s)
    dpn = pn_new - pn_old
    dpt = pt_new - pt_old
    # vel += M⁻¹ H ΔP (no branch on a zero change: updating anyway is cheaper than a
    # mispredicted branch)
    _push(vel, i, j, s_f, c, dpn, dpt)
    s_p[c, 0] = pn_new
    s_p[c, 1] = pt_new
    if accumulate:
        dp[c, 0] += dpn
        dp[c, 1] += dpt
    else:
        dp[c, 0] = dpn
        dp[c, 1] = dpt
    if not norms:
        return sum_dv2, sum_wr2, max_dv, max_viol
    wnn = s_f[c, F_WNN]
    wtt = s_f[c, F_WTT]
    dvn = wnn * dpn
    dvt = wtt * dpt
    wrn = wnn * pn_new
    wrt = wtt * pt_new
    dv2 = dvn * dvn + dvt * dvt
    return (sum_dv2 + dv2, sum_wr2 + (wrn * wrn + wrt * wrt), max(max_dv, dv2),
            max(max_viol, viol))


@njit(cache=True, inline="always")
def _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, forward,
                 accumulate, norms, start, stop):
    """The loops of :func:`_sweep`, one per direction (a stride set before one loop costs more
    than the second loop), over the contacts start..stop−1."""
    sum_dv2 = 0.0
    sum_wr2 = 0.0
    max_dv = 0.0
    max_viol = 0.0
    if forward:
        for c in range(start, stop):
            sum_dv2, sum_wr2, max_dv, max_viol = _visit(
                vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, accumulate,
                norms, c, sum_dv2, sum_wr2, max_dv, max_viol)
    else:
        for c in range(stop - 1, start - 1, -1):
            sum_dv2, sum_wr2, max_dv, max_viol = _visit(
                vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, accumulate,
                norms, c, sum_dv2, sum_wr2, max_dv, max_viol)
    return sum_dv2, sum_wr2, max_dv, max_viol


@njit(cache=True)
def _sweep(vel, packed, dp, rule, forward, accumulate, norms, start, stop):
    """One Gauss–Seidel sweep over the contacts start..stop−1, packed in sweep order (module
    docstring), forward or backward.

    vel: (N, 3) velocities (vx, vy, ω), updated in place; packed = (s_i, s_j, s_f, s_p): (nc,)
    grain indices (rows of vel; uint32 in the engine, any integer type works), (nc, N_F)
    per-contact data (columns F_*) and (nc, 2) impulses (P_n, P_t) (N·s/m), updated in place;
    dp: (nc, 2) receives each contact's impulse change in this sweep (added to it when
    ``accumulate``); rule = (mu, shifted_friction, relaxation).
    Returns (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation (m/s)), velocities in m/s; all four
    zero unless ``norms`` (a sweep whose norms nobody reads need not sum them: NNCG's forward
    sweep).

    The defaults (shifted friction threshold, no relaxation) get loops of their own for the
    three sweeps the solvers make, with every flag a constant, so that the compiler drops their
    branches from the loop body (the same arithmetic, ~10 % fewer instructions a contact,
    measured with benchmarks/instruction_count.py, at commit 0351b56); any other setting runs
    the general loop.
    """
    s_i, s_j, s_f, s_p = packed
    mu, shifted_friction, relaxation = rule
    if shifted_friction and relaxation == 1.0:
        if accumulate and norms:        # NNCG's backward sweep
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, True,
                                True, start, stop)
        if not accumulate and norms:    # NLGS
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, False,
                                True, start, stop)
        if not accumulate:              # NNCG's forward sweep
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, False,
                                False, start, stop)
    return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                        forward, accumulate, norms, start, stop)


@njit(cache=True)
def _sweep_into(part, d, vel, packed, dp, rule, forward, accumulate, norms, start, stop):
    """:func:`_sweep` of the contacts start..stop−1, its four sums stored in part[d]."""
    r = _sweep(vel, packed, dp, rule, forward, accumulate, norms, start, stop)
    for k in range(4):
        part[d, k] = r[k]


@njit(cache=True, parallel=True)
def _sweep_strips_parallel(vel, packed, dp, rule, forward, accumulate, norms, bounds, part):
    """The strips' sweeps (contacts bounds[d]..bounds[d+1]−1 for strip d), one thread each;
    strips share no grain, so the result is that of the serial loop. part[d] receives strip d's
    (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation)."""
    for d in prange(bounds.shape[0] - 2):
        _sweep_into(part, d, vel, packed, dp, rule, forward, accumulate, norms, bounds[d],
                    bounds[d + 1])


@njit(cache=True)
def _sweep_all(vel, packed, dp, rule, forward, accumulate, norms, bounds, part, parallel):
    """One sweep over every contact, strip-split (module docstring): forward, the strips and
    then the contacts that cross strips (bounds[-2]..bounds[-1]−1); backward, the reverse. The
    strips run in parallel when ``parallel``, with the same result. Returns the sweep's
    (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation), combined in a fixed order (zeros unless
    ``norms``)."""
    n_strips = bounds.shape[0] - 2
    nc = packed[0].shape[0]
    if not forward:  # the crossing contacts first
        _sweep_into(part, n_strips, vel, packed, dp, rule, forward, accumulate, norms,
                    bounds[n_strips], nc)
    if parallel:
        _sweep_strips_parallel(vel, packed, dp, rule, forward, accumulate, norms, bounds, part)
    else:
        for d in range(n_strips):
            _sweep_into(part, d, vel, packed, dp, rule, forward, accumulate, norms, bounds[d],
                        bounds[d + 1])
    if forward:  # the crossing contacts last
        _sweep_into(part, n_strips, vel, packed, dp, rule, forward, accumulate, norms,
                    bounds[n_strips], nc)
    sum_dv2 = 0.0
    sum_wr2 = 0.0
    max_dv = 0.0
    max_viol = 0.0
    for d in range(n_strips + 1):
        sum_dv2 += part[d, 0]
        sum_wr2 += part[d, 1]
        max_dv = max(max_dv, part[d, 2])
        max_viol = max(max_viol, part[d, 3])
    return sum_dv2, sum_wr2, max_dv, max_viol


@njit(cache=True)
def _momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta):
    """The NNCG momentum step, without a pass over the grains of each contact.

    With ΔP = dp the pair's change (already in s_p) and ΔV = vel − vel_start the velocity change
    it made (M⁻¹ H ΔP, already in vel): P += β p, vel += β u, and the direction becomes
    p ← β p + ΔP, u ← β u + ΔV, where u = M⁻¹ H p is the direction's velocity change, kept per
    grain so that the step costs two streaming passes instead of a scatter per contact.
    vel_start becomes the new vel (the start of the next pair), in the same pass.
    Impulses N·s/m, velocities m/s.
    """
    for c in range(s_p.shape[0]):
        dpn = beta * dir_p[c, 0]
        dpt = beta * dir_p[c, 1]
        s_p[c, 0] += dpn
        s_p[c, 1] += dpt
        dir_p[c, 0] = dpn + dp[c, 0]
        dir_p[c, 1] = dpt + dp[c, 1]
    for a in range(vel.shape[0]):
        for k in range(3):
            du = beta * dir_v[a, k]
            dir_v[a, k] = du + (vel[a, k] - vel_start[a, k])
            vel[a, k] += du
            vel_start[a, k] = vel[a, k]


@njit(cache=True)
def _nesterov_momentum(vel, s_p, s_f, dp, p_last, v_last, theta, grew):
    """The ``nesterov`` momentum step (module docstring), in place.

    On entry s_p = G(Y) (N·s/m) and vel = v(G(Y)) (m/s) are the pair's result, dp = G(Y) − Y
    its change, p_last and v_last the last pair's result P_k and its velocities. The restart
    test (G(Y) − Y)·(G(Y) − P_k) < 0 (metric diag(W_nn, W_tt)), or ``grew`` (the pair's change
    grew from the last pair's), sets β = 0 and θ = 1; otherwise
    β and the new θ follow Nesterov's sequence. Then s_p ← G(Y) + β (G(Y) − P_k), vel likewise,
    and p_last, v_last ← G(Y), v(G(Y)). Returns the new θ."""
    nc = s_p.shape[0]
    dot = 0.0
    for c in range(nc):
        dot += (dp[c, 0] * (s_p[c, 0] - p_last[c, 0]) * s_f[c, F_WNN]
                + dp[c, 1] * (s_p[c, 1] - p_last[c, 1]) * s_f[c, F_WTT])
    theta_new = 0.5 * (math.sqrt(theta ** 4 + 4.0 * theta * theta) - theta * theta)
    beta = theta * (1.0 - theta) / (theta * theta + theta_new)
    if dot < 0.0 or grew:
        beta = 0.0
        theta_new = 1.0
    for c in range(nc):
        for k in range(2):
            new = s_p[c, k]
            s_p[c, k] = new + beta * (new - p_last[c, k])
            p_last[c, k] = new
    for a in range(vel.shape[0]):
        for k in range(3):
            new = vel[a, k]
            vel[a, k] = new + beta * (new - v_last[a, k])
            v_last[a, k] = new
    return theta_new


@njit(cache=True, inline="always")
def _iterate(vel, packed, dp, rule, bounds, part, parallel, pair, it, max_iterations):
    """One iteration of the solver from sweep ``it`` on: one sweep, the direction alternating
    (``nlgs``), or, ``pair``, a forward sweep and a backward one that adds its change to dp, so
    that dp becomes the pair's change (``nncg``, ``nesterov``; the forward sweep alone if the
    cap leaves room for one sweep only). Returns (sweeps done, (Σ|W ΔP|², Σ|W P|², max |W ΔP|²,
    max violation) of the last sweep); the stopping test and β use the last sweep's own
    change."""
    # The flags are run-time booleans, never the literals True and False: numba compiles a
    # specialisation of _sweep_all, and of everything it calls (the parallel strip sweep
    # among them), for each combination of literal flags it is called with. With literals the
    # engine compiled 2 of _sweep_all and 4 of _sweep_into, and a fresh compilation took 50.7 s
    # of one core instead of 40.3 s (docs/quick.md), the steps bit for bit the same.
    yes = it >= 0
    no = it < 0
    # (a pair's forward sweep needs no norms unless the cap leaves it the step's last)
    sums = _sweep_all(vel, packed, dp, rule, pair or it % 2 == 0, no,
                      not pair or it + 1 >= max_iterations, bounds, part, parallel)
    it += 1
    if pair and it < max_iterations:
        sums = _sweep_all(vel, packed, dp, rule, no, yes, yes, bounds, part, parallel)
        it += 1
    return it, sums


@njit(cache=True, inline="always")
def _quad_and_residual(sum_dv2, sum_wr2, max_dv, nc):
    """The convergence norms of a sweep (module docstring) from its sums: (Quad, max norm)."""
    if sum_wr2 > 0.0:
        return math.sqrt(sum_dv2 / sum_wr2), math.sqrt(max_dv) / math.sqrt(sum_wr2 / nc)
    if sum_dv2 == 0.0:
        return 0.0, 0.0
    return np.inf, np.inf


@njit(cache=True)
def _solve(vel, packed, rule, stop, method, bounds, parallel):
    """Solve one step's contact problem by Gauss–Seidel sweeps (see the module docstring).

    vel, packed = (s_i, s_j, s_f, s_p), rule = (mu, shifted_friction, relaxation): as for
    :func:`_sweep`, vel and s_p updated in place; stop = (tol, max_iterations, min_iterations,
    viol_tol), the stopping test (viol_tol: the overlap guard as a velocity, m/s); bounds: the
    strips' bounds (:func:`_split_strips`); parallel: sweep the strips in parallel.

    method NLGS: one sweep per iteration, the direction alternating (symmetric GS).
    method NNCG: the nonsmooth nonlinear conjugate gradient of Silcowitz, Niebe & Erleben
    (2010), with a forward and a backward sweep as its map G (symmetric, as a preconditioner
    for conjugate gradients should be). With Δ_k = G(P_k) − P_k, the impulses move on to
    P_(k+1) = G(P_k) + β_k p_(k−1) and the direction is p_k = β_k p_(k−1) + Δ_k, where
    β_k = ‖W δ_k‖² / ‖W δ_(k−1)‖² (Fletcher–Reeves, measured on δ_k, the change made by the
    backward sweep, i.e. the last half of G), and β_k > 1 restarts (p = 0). The convergence test
    is NLGS's, on the last sweep's own change, checked before the momentum step: a converged
    step is a fixed point of the same sweep, and its impulses are the sweep's (admissible) ones.
    method NESTEROV: the same pair and test, with Nesterov's momentum and the adaptive restart
    of the module docstring (:func:`_nesterov_momentum`) in place of NNCG's direction.

    Returns (sweeps, quad, residual, max violation (m/s), contact visits); an nncg or nesterov
    iteration counts as two sweeps, and the contact visits are sweeps × nc.
    """
    tol, max_iterations, min_iterations, viol_tol = stop
    s_p = packed[3]
    nc = s_p.shape[0]
    quad = 0.0
    residual = 0.0
    max_viol = 0.0
    it = 0
    dp = np.zeros((nc, 2))
    part = np.zeros((bounds.shape[0] - 1, 4))
    nncg = method == NNCG
    nesterov = method == NESTEROV
    pair = nncg or nesterov  # an iteration is a forward + backward sweep and a momentum step
    # nncg: the conjugate direction (dir_p, dir_v) and the pair's start; nesterov: the last
    # pair's result P_k (dir_p) and its velocities (dir_v)
    dir_p = np.zeros((nc, 2)) if pair else np.zeros((0, 2))
    dir_v = np.zeros(vel.shape) if pair else np.zeros((0, 3))
    vel_start = vel.copy() if nncg else np.zeros((0, 3))
    if nesterov:  # (copies, not slice assignments: those compile numba's shape checks)
        dir_p = s_p.copy()
        dir_v = vel.copy()
    theta_n = 1.0
    prev_dv2 = 0.0
    while it < max_iterations and nc > 0:
        it, sums = _iterate(vel, packed, dp, rule, bounds, part, parallel, pair, it,
                            max_iterations)
        sum_dv2, sum_wr2, max_dv, max_viol = sums
        quad, residual = _quad_and_residual(sum_dv2, sum_wr2, max_dv, nc)
        if it >= min_iterations and quad < tol and max_viol < viol_tol:
            break
        if it >= max_iterations:  # (at the cap the step ends on a sweep's impulses)
            break
        if nesterov:
            grew = prev_dv2 > 0.0 and sum_dv2 > prev_dv2
            prev_dv2 = sum_dv2
            theta_n = _nesterov_momentum(vel, s_p, packed[2], dp, dir_p, dir_v, theta_n, grew)
        elif nncg:
            beta = sum_dv2 / prev_dv2 if prev_dv2 > 0.0 else 0.0
            prev_dv2 = sum_dv2
            if beta > 1.0:
                beta = 0.0
            _momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta)  # (and vel_start = vel)
    return it, quad, residual, max_viol, it * nc


@njit(cache=True)
def _order_by_height(height, descending):
    """Indices that sort ``height`` (m) ascending, or descending; ties keep index order
    (ascending) or reversed index order (descending). A bucket sort (one bucket per contact on
    average, then an insertion sort within each): O(n) for heights spread over the layer, where
    np.argsort costs O(n log n) every step."""
    n = height.shape[0]
    order = np.empty(n, dtype=np.int64)
    if n == 0:
        return order
    hmin = height.min()
    span = height.max() - hmin
    start = np.zeros(n + 1, dtype=np.int64)
    bucket = np.zeros(n, dtype=np.int64)
    if span > 0.0:
        scale = (n - 1) / span
        for c in range(n):
            bucket[c] = min(int((height[c] - hmin) * scale), n - 1)
    for c in range(n):
        start[bucket[c] + 1] += 1
    for b in range(n):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    for c in range(n):  # stable: index order within a bucket
        order[fill[bucket[c]]] = c
        fill[bucket[c]] += 1
    for b in range(n):  # stable insertion sort of each bucket by height
        for k in range(start[b] + 1, start[b + 1]):
            c = order[k]
            h = height[c]
            q = k - 1
            while q >= start[b] and height[order[q]] > h:
                order[q + 1] = order[q]
                q -= 1
            order[q + 1] = c
    if descending:
        order = order[::-1].copy()
    return order


@njit(cache=True)
def _split_strips(order, ci, cj, x, n_strips, box_length):
    """Regroup the contacts of ``order`` (sweep order) by strip: x ∈ [0, L) is cut into
    ``n_strips`` equal strips; a contact whose grains lie in the same strip belongs to it, any
    other (across a strip boundary, the periodic one included) to the last group. Each group
    keeps the sweep order. Returns (order, bounds): group d is order[bounds[d]:bounds[d + 1]],
    the crossing contacts are the last group (d = n_strips)."""
    nc = order.shape[0]
    bounds = np.zeros(n_strips + 2, dtype=np.int64)
    if n_strips == 1:
        bounds[1] = nc
        bounds[2] = nc
        return order, bounds
    group = np.empty(nc, dtype=np.int64)
    for kk in range(nc):
        c = order[kk]
        si = min(max(int(x[ci[c]] / box_length * n_strips), 0), n_strips - 1)
        sj = min(max(int(x[cj[c]] / box_length * n_strips), 0), n_strips - 1)
        g = si if si == sj else n_strips
        group[kk] = g
        bounds[g + 1] += 1
    for g in range(n_strips + 1):
        bounds[g + 1] += bounds[g]
    fill = bounds[:-1].copy()
    out = np.empty(nc, dtype=np.int64)
    for kk in range(nc):
        g = group[kk]
        out[fill[g]] = order[kk]
        fill[g] += 1
    return out, bounds


@njit(cache=True)
def _grain_slots(x, n_strips, box_length):
    """Row of each grain in the solver's velocity array: the grains of strip 0 first, then
    those of strip 1, … (in index order within a strip; the identity for one strip), so that
    threads sweeping different strips never write to the same cache line."""
    n = x.shape[0]
    slot = np.empty(n, dtype=np.int64)
    if n_strips == 1:
        for a in range(n):
            slot[a] = a
        return slot
    count = np.zeros(n_strips + 1, dtype=np.int64)
    strip = np.empty(n, dtype=np.int64)
    for a in range(n):
        strip[a] = min(max(int(x[a] / box_length * n_strips), 0), n_strips - 1)
        count[strip[a] + 1] += 1
    for k in range(n_strips):
        count[k + 1] += count[k]
    for a in range(n):
        slot[a] = count[strip[a]]
        count[strip[a]] += 1
    return slot


@njit(cache=True, inline="always")
def _needs_new_list(state, grains, stepping, nlist, r_max):
    """Whether the neighbour list must be rebuilt before the step: it is empty, or a pair it
    does not hold could come within the step's contact reach (partition.list_margin, with the
    displacements and velocities measured from the list's streaming profile)."""
    x, y, vx, vy = state.x, state.y, state.vx, state.vy
    n = x.shape[0]
    if n <= 1:
        return False
    if nlist.nb_i.shape[0] == 0:
        return True
    # (the arrays out of the structure before the loop: an array taken from a named tuple
    # inside a loop costs a reference count update at every use)
    ref_x, ref_y, ref_u, prof_par = nlist.ref_x, nlist.ref_y, nlist.ref_u, nlist.prof_par
    box_length = grains.box_length
    tau = prof_par[3] * stepping.dt
    dev_d = 0.0
    for a in range(grains.n_free):
        ddx = minimum_image(x[a] - ref_x[a] - ref_u[a] * tau, box_length)
        ddy = y[a] - ref_y[a]
        dev_d = max(dev_d, math.sqrt(ddx * ddx + ddy * ddy))
    dev_v = largest_relative_speed(vx, vy, y, grains.n_free, nlist.prof_u, prof_par[0],
                                   prof_par[1])
    return list_margin(nlist.extra, r_max, prof_par[2], tau, dev_d, dev_v, stepping.alert,
                       stepping.theta, stepping.dt) <= 0.0


@njit(cache=True)
def _build_list(state, grains, stepping, r_max, y_base, bin_width):
    """A new neighbour list in the frame of the flow's streaming profile (partition module
    docstring), with the reach that keeps every pair of the step's contact reach listed while
    list_margin > 0."""
    x, y, vx, vy = state.x, state.y, state.vx, state.vy
    n = x.shape[0]
    n_free = grains.n_free
    theta = stepping.theta
    dt = stepping.dt
    prof_u, lip = streaming_profile(y, vx, n_free, y_base, bin_width)
    if (2.0 - theta) * dt * lip >= 0.5:  # a profile too steep to help: the lab frame
        prof_u = np.zeros(1)
        lip = 0.0
    dev_v = largest_relative_speed(vx, vy, y, n_free, prof_u, y_base, bin_width)
    c_l = (2.0 - theta) * dt * lip
    extra = ((2.0 * r_max + stepping.alert + stepping.skin + 2.0 * (2.0 - theta) * dt * dev_v)
             / (1.0 - c_l) - 2.0 * r_max)
    nb_i, nb_j = build_neighbor_list(x, y, grains.radius, n_free, grains.box_length, extra)
    ref_u = np.zeros(n)
    for a in range(n_free):
        ref_u[a] = profile_at(prof_u, y_base, bin_width, y[a])
    return NeighbourList(nb_i, nb_j, x.copy(), y.copy(), extra, ref_u, prof_u,
                         np.array([y_base, bin_width, lip, 0.0]))


@njit(cache=True, inline="always")
def _detect_contacts(state, grains, stepping, nlist):
    """The step's contacts among the listed pairs: a pair whose gap at the predicted
    configuration q_m is below alert + Δt |v_i − v_j| (so that a fast pair closing within the
    step is never missed), or whose gap now is below alert. Returns (ci, cj, keys, nx, ny, gm,
    gn): the grains, the pair keys i·N + j (sorted, as the list), the unit normal from j to i at
    q_m, the gap (m) at q_m and at the start of the step (gm, gn: the first nc = len(ci)
    entries of arrays as long as the list)."""
    x, y, vx, vy = state.x, state.y, state.vx, state.vy
    radius = grains.radius
    box_length = grains.box_length
    alert = stepping.alert
    dt = stepping.dt
    nb_i, nb_j = nlist.nb_i, nlist.nb_j
    n = x.shape[0]
    npairs = nb_i.shape[0]
    sel = np.empty(npairs, dtype=np.int64)
    gm_all = np.empty(npairs)
    gn_all = np.empty(npairs)
    nx_all = np.empty(npairs)
    ny_all = np.empty(npairs)
    nc = 0
    h1 = (1.0 - stepping.theta) * dt
    for p in range(npairs):
        i = nb_i[p]
        j = nb_j[p]
        dxn = minimum_image(x[i] - x[j], box_length)
        dyn = y[i] - y[j]
        gn = math.sqrt(dxn * dxn + dyn * dyn) - radius[i] - radius[j]
        dxm = minimum_image(dxn + h1 * (vx[i] - vx[j]), box_length)
        dym = dyn + h1 * (vy[i] - vy[j])
        dm = math.sqrt(dxm * dxm + dym * dym)
        gm = dm - radius[i] - radius[j]
        reach = alert + dt * math.sqrt((vx[i] - vx[j]) ** 2 + (vy[i] - vy[j]) ** 2)
        if gm < reach or gn < alert:
            sel[nc] = p
            gm_all[nc] = gm
            gn_all[nc] = gn
            nx_all[nc] = dxm / dm
            ny_all[nc] = dym / dm
            nc += 1
    ci = np.empty(nc, dtype=np.int64)
    cj = np.empty(nc, dtype=np.int64)
    keys = np.empty(nc, dtype=np.int64)
    for c in range(nc):
        ci[c] = nb_i[sel[c]]
        cj[c] = nb_j[sel[c]]
        keys[c] = ci[c] * n + cj[c]
    return ci, cj, keys, nx_all[:nc].copy(), ny_all[:nc].copy(), gm_all, gn_all


@njit(cache=True, inline="always")
def _local_problems(state, grains, law, stepping, previous, detected):
    """Each contact's local problem (module docstring: the contact law): its bond and adhesive
    impulse A (N·s/m), the warm start (the previous step's impulses of a persisting contact,
    projected on this step's admissible set), the bounds b_n, b_t (m/s), the Delassus terms
    W_nn, W_tt and the height (m) of its contact point. ``previous``: the last step's Contacts;
    ``detected``: :func:`_detect_contacts`. Returns (pn, pt, bond, a_imp, bn, bt, wnn, wtt,
    height, largest overlap (m))."""
    vx, vy, omega, y = state.vx, state.vy, state.omega, state.y
    radius, mass, inv_mass, inv_inertia = (grains.radius, grains.mass, grains.inv_mass,
                                           grains.inv_inertia)
    mu, e_n, e_t, bog = law.mu, law.e_n, law.e_t, law.bog
    rupture_factor, g_abs = law.rupture_factor, law.g_abs
    wet_onset, shifted_friction = law.wet_onset, law.shifted_friction
    dt = stepping.dt
    open_bound_dt = dt if law.next_prediction_bound else stepping.theta * dt
    c_pn, c_pt, c_bond = previous.pn, previous.pt, previous.bond
    ci, cj, keys, cnx, cny, gm_all, gn_all = detected
    nc = ci.shape[0]
    prev = _match_previous(keys, previous.key)
    pn = np.zeros(nc)
    pt = np.zeros(nc)
    bond = np.zeros(nc, dtype=np.uint8)
    amax = np.zeros(nc)
    bn = np.empty(nc)
    bt = np.empty(nc)
    wnn = np.empty(nc)
    wtt = np.empty(nc)
    height = np.empty(nc)
    largest_overlap = 0.0
    for c in range(nc):
        i = ci[c]
        j = cj[c]
        k = prev[c]
        gn = gn_all[c]
        gm = gm_all[c]
        if -gn > largest_overlap:
            largest_overlap = -gn
        old_pn = 0.0
        old_pt = 0.0
        old_bond = False
        if k >= 0:
            old_pn = c_pn[k]
            old_pt = c_pt[k]
            old_bond = c_bond[k] != 0
        lr = rupture_factor * (radius[i] + radius[j])
        if wet_onset:  # LMGC90's wet thickness: the predicted gap alone decides
            bonded = bog > 0.0 and gm <= lr
        else:
            touching = gn <= 0.0 or old_pn > 0.0
            bonded = bog > 0.0 and gn <= lr and (old_bond or touching)
        a_imp = 0.0
        if bonded:
            mij = 2.0 / (1.0 / mass[i] + 1.0 / mass[j])
            a_imp = bog * mij * g_abs * dt
            bond[c] = 1
        amax[c] = a_imp
        # warm start, projected on the admissible set of this step
        p0 = old_pn
        if p0 < -a_imp:
            p0 = -a_imp
        pn[c] = p0
        if shifted_friction:
            s0 = mu * (p0 + a_imp)
        else:
            s0 = mu * max(p0, 0.0)
        if old_pt > s0:
            old_pt = s0
        elif old_pt < -s0:
            old_pt = -s0
        pt[c] = old_pt
        nxc = cnx[c]
        nyc = cny[c]
        un0 = (vx[i] - vx[j]) * nxc + (vy[i] - vy[j]) * nyc
        ut0 = (-(vx[i] - vx[j]) * nyc + (vy[i] - vy[j]) * nxc
               - (radius[i] * omega[i] + radius[j] * omega[j]))
        if gm > 0.0:
            bn[c] = -gm / open_bound_dt
        else:
            bn[c] = e_n * max(-un0, 0.0)
        bt[c] = -e_t * ut0
        wnn[c] = inv_mass[i] + inv_mass[j]
        wtt[c] = (wnn[c] + radius[i] * radius[i] * inv_inertia[i]
                  + radius[j] * radius[j] * inv_inertia[j])
        height[c] = y[j] + radius[j] * nyc
    return pn, pt, bond, amax, bn, bt, wnn, wtt, height, largest_overlap


@njit(cache=True, inline="always")
def _sweep_order(height, ci, cj, x, solver, box_length):
    """The order the sweeps visit the contacts in (solver.sweep_order: by the height (m) of the
    contact point from the top down, from the bottom up, or in key order), regrouped by strip
    (:func:`_split_strips`), and the row of each grain in the solver's velocity array
    (:func:`_grain_slots`). Returns (order, bounds, slot)."""
    if solver.sweep_order <= 1:  # (a run-time flag: one compilation of the sort)
        order = _order_by_height(height, solver.sweep_order == 0)
    else:
        order = np.arange(height.shape[0])
    order, bounds = _split_strips(order, ci, cj, x, solver.n_strips, box_length)
    return order, bounds, _grain_slots(x, solver.n_strips, box_length)


@njit(cache=True, inline="always")
def _free_velocities(state, grains, stepping, slot, vel, vx0, vy0, om0):
    """Into vx0, vy0, om0 (N,): the velocities (m/s, rad/s) at the start of the step; into vel
    (N, 3), the solver's velocity array (rows ``slot``): the free velocities v⁻ + Δt g."""
    vx, vy, omega = state.vx, state.vy, state.omega
    n = vx.shape[0]
    dt, gx, gy = stepping.dt, stepping.gx, stepping.gy
    for a in range(n):
        vx0[a] = vx[a]
        vy0[a] = vy[a]
        om0[a] = omega[a]
        vel[slot[a], 0] = vx[a]
        vel[slot[a], 1] = vy[a]
        vel[slot[a], 2] = omega[a]
    for a in range(grains.n_free):
        vel[slot[a], 0] += dt * gx
        vel[slot[a], 1] += dt * gy


@njit(cache=True, inline="always")
def _pack(vel, grains, order, slot, ci, cj, local, cnx, cny):
    """The contacts packed in sweep order for the sweeps: (s_i, s_j, s_f, s_p), the grains'
    rows in vel (uint32), the per-contact data (columns F_*) and the impulses; the warm start's
    impulses are added to vel (M⁻¹ H P)."""
    radius, inv_mass, inv_inertia = grains.radius, grains.inv_mass, grains.inv_inertia
    pn, pt, bond, amax, bn, bt, wnn, wtt, height, largest_overlap = local
    nc = order.shape[0]
    # unsigned grain indices: an index the compiler knows to be non-negative needs no
    # wrap-around test (Python's a[-1]) in the sweep's loop, ~5 % of the solve's time
    s_i = np.empty(nc, dtype=np.uint32)
    s_j = np.empty(nc, dtype=np.uint32)
    s_f = np.zeros((nc, N_F))
    s_p = np.empty((nc, 2))   # pn pt
    for kk in range(nc):
        c = order[kk]
        i = ci[c]
        j = cj[c]
        s_i[kk] = slot[i]
        s_j[kk] = slot[j]
        f = s_f[kk]
        f[F_NX] = cnx[c]
        f[F_NY] = cny[c]
        f[F_BN] = bn[c]
        f[F_BT] = bt[c]
        f[F_INV_WNN] = 1.0 / wnn[c]
        f[F_INV_WTT] = 1.0 / wtt[c]
        f[F_WNN] = wnn[c]
        f[F_WTT] = wtt[c]
        f[F_A] = amax[c]
        f[F_RI] = radius[i]
        f[F_RJ] = radius[j]
        f[F_MI] = inv_mass[i]
        f[F_MJ] = inv_mass[j]
        f[F_KI] = radius[i] * inv_inertia[i]
        f[F_KJ] = radius[j] * inv_inertia[j]
        s_p[kk, 0] = pn[c]
        s_p[kk, 1] = pt[c]
        _push(vel, slot[i], slot[j], s_f, kk, pn[c], pt[c])  # the warm start
    return s_i, s_j, s_f, s_p


@njit(cache=True, inline="always")
def _unpack(vel, s_p, order, slot, pn, pt, state):
    """The solved impulses back in key order (pn, pt) and the solved velocities back into the
    state (vx, vy, omega)."""
    for kk in range(order.shape[0]):
        c = order[kk]
        pn[c] = s_p[kk, 0]
        pt[c] = s_p[kk, 1]
    vx, vy, omega = state.vx, state.vy, state.omega
    for a in range(vx.shape[0]):
        vx[a] = vel[slot[a], 0]
        vy[a] = vel[slot[a], 1]
        omega[a] = vel[slot[a], 2]


@njit(cache=True, inline="always")
def _move_grains(state, grains, stepping, vx0, vy0, om0):
    """q⁺ = q⁻ + Δt [(1 − θ) v⁻ + θ v⁺] for the free grains (x wrapped into [0, L)). Returns
    (kinetic energy (J/m), Σ vx (m/s)) of the free grains at v⁺."""
    x, y, angle, vx, vy, omega = state
    mass, inv_inertia = grains.mass, grains.inv_inertia
    dt = stepping.dt
    theta = stepping.theta
    ke = 0.0
    sum_vx = 0.0
    for a in range(grains.n_free):
        x[a] = wrap(x[a] + dt * ((1.0 - theta) * vx0[a] + theta * vx[a]), grains.box_length)
        y[a] += dt * ((1.0 - theta) * vy0[a] + theta * vy[a])
        angle[a] += dt * ((1.0 - theta) * om0[a] + theta * omega[a])
        ke += 0.5 * mass[a] * (vx[a] * vx[a] + vy[a] * vy[a])
        if inv_inertia[a] > 0.0:
            ke += 0.5 * omega[a] * omega[a] / inv_inertia[a]
        sum_vx += vx[a]
    return ke, sum_vx


@njit(cache=True, inline="always")
def _write_diagnostics(row, contacts, cj, n_free, stepping, solved, largest_overlap, ke, sum_vx):
    """One row of the diagnostics (DIAGNOSTICS, DIAGNOSTIC_UNITS) of a step: ``contacts`` its
    new Contacts, cj their second grains, ``solved`` what :func:`_solve` returned, then the
    largest overlap (m), the kinetic energy (J/m) and Σ vx (m/s) of the free grains. The wall
    force is that the glued grains exert on the free ones (N/m)."""
    it, quad, residual, max_viol, visits = solved
    pn, pt, bond, cnx, cny = contacts.pn, contacts.pt, contacts.bond, contacts.nx, contacts.ny
    dt = stepping.dt
    n_act = 0
    n_bond = 0
    wfx = 0.0
    wfy = 0.0
    for c in range(pn.shape[0]):
        if pn[c] != 0.0 or pt[c] != 0.0 or bond[c] != 0:
            n_act += 1
        if bond[c] != 0:
            n_bond += 1
        if cj[c] >= n_free:
            wfx += pn[c] * cnx[c] - pt[c] * cny[c]
            wfy += pn[c] * cny[c] + pt[c] * cnx[c]
    row[0] = it
    row[1] = residual
    row[2] = quad
    row[3] = stepping.theta * dt * max_viol
    row[4] = largest_overlap
    row[5] = ke
    row[6] = sum_vx / max(n_free, 1)
    row[7] = n_act
    row[8] = n_bond
    row[9] = wfx / dt
    row[10] = wfy / dt
    row[11] = pn.shape[0]
    row[12] = visits


@njit(cache=True)
def advance(state, grains, law, stepping, solver, contacts, nlist, n_steps, diag, diag_row):
    """Advance the scene by ``n_steps`` steps of stepping.dt (s). See the module docstring.

    state (State), grains (Grains), law (ContactLaw), stepping (Stepping), solver (Solver),
    contacts (Contacts, the last step's) and nlist (NeighbourList): the named tuples of this
    module. Modifies the state's arrays in place and writes one diagnostics row per step into
    diag[diag_row:diag_row + n_steps] ((rows, N_DIAG) float64). Returns (contacts, nlist,
    n_rebuilds): the contacts of the last step, the neighbour list and how many times it was
    rebuilt.
    """
    x, y = state.x, state.y
    n = x.shape[0]
    n_free = grains.n_free
    n_rebuilds = 0
    r_max = grains.radius.max() if n > 0 else 0.0
    y_base = -np.inf  # the highest glued centre; U = 0 below it (partition module docstring)
    for a in range(n_free, n):
        y_base = max(y_base, y[a])
    if n_free == n and n > 0:
        y_base = y[:n_free].min()
    bin_width = 4.0 * r_max
    vel = np.empty((n, 3))  # the solver's velocities and the start of the step's, reused
    vx0 = np.empty(n)
    vy0 = np.empty(n)
    om0 = np.empty(n)
    viol_tol = solver.overlap_tol / (stepping.theta * stepping.dt)
    stop = (solver.tol, solver.max_iterations, solver.min_iterations, viol_tol)
    rule = (law.mu, law.shifted_friction, solver.relaxation)
    for step in range(n_steps):
        if _needs_new_list(state, grains, stepping, nlist, r_max):
            nlist = _build_list(state, grains, stepping, r_max, y_base, bin_width)
            n_rebuilds += 1
        detected = _detect_contacts(state, grains, stepping, nlist)
        ci, cj, keys, cnx, cny, gm, gn = detected
        local = _local_problems(state, grains, law, stepping, contacts, detected)
        pn, pt, bond = local[0], local[1], local[2]
        order, bounds, slot = _sweep_order(local[8], ci, cj, x, solver, grains.box_length)
        _free_velocities(state, grains, stepping, slot, vel, vx0, vy0, om0)
        packed = _pack(vel, grains, order, slot, ci, cj, local, cnx, cny)
        solved = _solve(vel, packed, rule, stop, solver.method, bounds,
                        solver.n_strips > 1 and ci.shape[0] >= solver.parallel_from)
        _unpack(vel, packed[3], order, slot, pn, pt, state)
        ke, sum_vx = _move_grains(state, grains, stepping, vx0, vy0, om0)
        contacts = Contacts(keys, pn, pt, bond, cnx, cny, gn[:ci.shape[0]].copy())
        row = diag[diag_row + step]
        _write_diagnostics(row, contacts, cj, n_free, stepping, solved, local[9], ke, sum_vx)
        nlist.prof_par[3] += 1.0  # steps since the build
    return contacts, nlist, n_rebuilds
