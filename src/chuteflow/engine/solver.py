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

Two solvers share these sweeps and this test (``solver.method``):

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
  Against NNCG (docs/results.md, "Nesterov's momentum on the engine's own sweep pair"): half
  the sweeps where a step is hard (a developing deep flow: 211 against 427 at 5280 grains),
  about the same where it is easy (developed flow: 0.89–0.99×), and the cohesive plug's error
  of a developed step halved in 1.15–1.7× fewer sweeps.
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

Slab correction (``solver.coarse_slab_d`` > 0, with ``nncg`` or ``nlgs``)
-------------------------------------------------------------------------
In a deep layer the slow part of the Gauss–Seidel error is vertical: after a collisional step
the warm start carries too much (or too little) impulse through whole horizontal bands of the
column, and sweeps remove it one contact at a time. After every ``coarse_every`` iterations of a
step (so a step that converges sooner is not touched), the contacts are grouped into horizontal slabs of thickness
``coarse_slab_d`` · d (by the height of the contact point) and each slab's impulses are rescaled
at once, (P_n + A, P_t) → (1 + c_s)(P_n + A, P_t), with c the minimiser of the quadratic
½ ΔPᵀ W ΔP + ΔPᵀ (u − b) over that K-dimensional subspace (K slabs; G c = −g with
G_st = D_sᵀ W D_t, a Gram matrix of the slabs' velocity fields M⁻¹ Hᵀ D_s, and g_s = D_sᵀ (u − b),
in which a sliding contact's tangential term is left out: its friction is not a potential). The
step is shortened so that every 1 + c_s ≥ 0, which keeps each impulse admissible (a positive
scaling of (P_n + A, P_t) stays in the shifted Coulomb cone). Velocities move by Σ_s c_s M⁻¹ Hᵀ D_s,
so v = v_free + M⁻¹ Hᵀ P holds throughout (tested). The correction changes the path of the
iteration, not the problem: the step still ends on a sweep that passes the same test, and with
``nncg`` the conjugate direction restarts after each correction. A two-level method in the
spirit of the coarse corrections of multigrid for contact problems; benchmarks/engine_benchmark.py
``--coarse`` measures it (README, "Speed").

Skipping open contacts (``solver.skip_open_every`` = k > 0)
---------------------------------------------------------
In a flowing layer about half of the solver's pairs are open (46 % in a developed flow at the
paper's depth, (22°, 0)): pairs within the detection reach whose gap stays open, which every
sweep visits only to find the impulse still at its bound. With k > 0, after each iteration over
every contact the contacts at their open bound (P_n = −A, P_t = 0) that did not move in that
iteration (ΔP = 0) are left out of the next k iterations; the others are swept in the same
order. The step converges only on an iteration over every contact (an iteration over the kept
ones that passes the test is followed by a full one), and the step's last iteration at the cap
is a full one, so the stopping test and the problem are those without skipping; only the path
changes. A skipped contact keeps ΔP = 0; with ``nncg`` its share of the conjugate direction
still moves its impulse in the momentum step, so v = v_free + M⁻¹ H P holds throughout.
The diagnostics' ``contact_visits`` counts the contacts the sweeps visited.

Polishing the top zone (``solver.polish_top_d`` = h > 0, with ``nncg``)
-------------------------------------------------------------------------
In a cohesive flow at depth the error a converged step leaves sits in the plug at the top of
the layer, as a smooth motion of pieces of it against each other, which the Quad norm, a mean
over every contact, hardly sees (benchmarks/plug_step_error.py). After a step has converged,
the contacts whose contact point lies within h of the highest one (the first ones of the
top-down order) are iterated alone: nncg iterations over them, the conjugate direction
restarted and every other contact's ΔP kept 0, until their own Quad (the same norm over the
zone's contacts) is below ``polish_tol`` and the guard holds, or ``polish_max_iterations``;
then one more iteration over every contact, so that the step ends on a sweep's impulses
(admissible) and v = v_free + M⁻¹ H P holds throughout. The problem is unchanged; the step stops
nearer its solution in the zone, at the cost of the zone's sweeps (``contact_visits`` counts
them).

The overlap guard is the max-norm check that catches the known failure of mean norms (a newly
formed contact left unresolved while the average has converged).
"""
from __future__ import annotations

import math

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
                 accumulate, norms, start, stop, idx, use_idx):
    """The loops of :func:`_sweep`, one per direction (a stride set before one loop costs more
    than the second loop): over the contacts start..stop−1, or, ``use_idx``, over the contacts
    idx[start..stop−1]."""
    sum_dv2 = 0.0
    sum_wr2 = 0.0
    max_dv = 0.0
    max_viol = 0.0
    if use_idx:
        if forward:
            for k in range(start, stop):
                sum_dv2, sum_wr2, max_dv, max_viol = _visit(
                    vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, accumulate,
                    norms, idx[k], sum_dv2, sum_wr2, max_dv, max_viol)
        else:
            for k in range(stop - 1, start - 1, -1):
                sum_dv2, sum_wr2, max_dv, max_viol = _visit(
                    vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, accumulate,
                    norms, idx[k], sum_dv2, sum_wr2, max_dv, max_viol)
    elif forward:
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
def _sweep(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, forward,
           accumulate, norms, start, stop, idx, use_idx):
    """One Gauss–Seidel sweep over the contacts start..stop−1, packed in sweep order (module
    docstring), forward or backward; with ``use_idx``, over the contacts idx[start..stop−1]
    (idx: uint32, increasing; the open contacts left out, "Skipping open contacts").

    vel: (N, 3) velocities (vx, vy, ω), updated in place; s_i, s_j: (nc,) grain indices (rows
    of vel; uint32 in the engine, any integer type works); s_f:
    (nc, N_F) per-contact data (columns F_*); s_p: (nc, 2) impulses (P_n, P_t) (N·s/m), updated
    in place; dp: (nc, 2) receives each contact's impulse change in this sweep (added to it
    when ``accumulate``).
    Returns (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation (m/s)), velocities in m/s; all four
    zero unless ``norms`` (a sweep whose norms nobody reads need not sum them: NNCG's forward
    sweep).

    The defaults (shifted friction threshold, no relaxation) get loops of their own for the
    three sweeps the solvers make, with every flag a constant, so that the compiler drops their
    branches from the loop body (the same arithmetic, ~10 % fewer instructions a contact,
    benchmarks/instruction_count.py); any other setting runs the general loop.
    """
    if shifted_friction and relaxation == 1.0:
        if accumulate and norms:        # NNCG's backward sweep
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, True,
                                True, start, stop, idx, use_idx)
        if not accumulate and norms:    # NLGS
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, False,
                                True, start, stop, idx, use_idx)
        if not accumulate:              # NNCG's forward sweep
            return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, True, 1.0, forward, False,
                                False, start, stop, idx, use_idx)
    return _sweep_range(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                        forward, accumulate, norms, start, stop, idx, use_idx)


@njit(cache=True)
def _sweep_into(part, d, vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, forward,
                accumulate, norms, start, stop, idx, use_idx):
    """:func:`_sweep` of the contacts start..stop−1 (or idx[start..stop−1]), its four sums
    stored in part[d]."""
    r = _sweep(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, forward,
               accumulate, norms, start, stop, idx, use_idx)
    for k in range(4):
        part[d, k] = r[k]


@njit(cache=True, parallel=True)
def _sweep_strips_parallel(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                           forward, accumulate, norms, bounds, part, idx, use_idx):
    """The strips' sweeps (contacts bounds[d]..bounds[d+1]−1 for strip d, or idx[…] of them
    with ``use_idx``), one thread each;
    strips share no grain, so the result is that of the serial loop. part[d] receives strip d's
    (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation)."""
    for d in prange(bounds.shape[0] - 2):
        _sweep_into(part, d, vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                    forward, accumulate, norms, bounds[d], bounds[d + 1], idx, use_idx)


@njit(cache=True)
def _sweep_all(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, forward,
               accumulate, norms, bounds, part, parallel, idx, use_idx):
    """One sweep over every contact, strip-split (module docstring): forward, the strips and
    then the contacts that cross strips (bounds[-2]..bounds[-1]−1); backward, the reverse. The
    strips run in parallel when ``parallel``, with the same result. Returns the sweep's
    (Σ|W ΔP|², Σ|W P|², max |W ΔP|², max violation), combined in a fixed order (zeros unless
    ``norms``). With ``use_idx`` the sweep visits the contacts idx[…] only, bounds then
    indexing idx (:func:`_kept_contacts`)."""
    n_strips = bounds.shape[0] - 2
    nc = idx.shape[0] if use_idx else s_i.shape[0]
    if not forward:  # the crossing contacts first
        _sweep_into(part, n_strips, vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction,
                    relaxation, forward, accumulate, norms, bounds[n_strips], nc, idx, use_idx)
    if parallel:
        _sweep_strips_parallel(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                               forward, accumulate, norms, bounds, part, idx, use_idx)
    else:
        for d in range(n_strips):
            _sweep_into(part, d, vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation,
                        forward, accumulate, norms, bounds[d], bounds[d + 1], idx, use_idx)
    if forward:  # the crossing contacts last
        _sweep_into(part, n_strips, vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction,
                    relaxation, forward, accumulate, norms, bounds[n_strips], nc, idx, use_idx)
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


@njit(cache=True)
def _slab_correction(vel, s_i, s_j, s_f, s_p, mu, slab, n_slabs, lo, inv_m, inv_i, V):
    """The slab correction of the module docstring, in place on s_p and vel.

    slab: (nc,) slab of each packed contact; lo: (N,) the lowest slab among each grain's
    contacts (-1: none); V: (N, n_slots, 3) work array, V[a, s − lo[a]] the velocity field of slab
    s at grain a (m/s per unit c); inv_m, inv_i: (N,) 1/m (m/kg), 1/I, in the rows of vel.
    Returns the step length τ ∈ (0, 1] the admissibility needed (1: the minimiser itself).
    """
    n = vel.shape[0]
    nc = s_i.shape[0]
    V[:, :, :] = 0.0
    g = np.zeros(n_slabs)
    for c in range(nc):
        s = slab[c]
        f = s_f[c]
        dn = s_p[c, 0] + f[F_A]
        dt_ = s_p[c, 1]
        if dn == 0.0 and dt_ == 0.0:
            continue
        i = s_i[c]
        j = s_j[c]
        px = dn * f[F_NX] - dt_ * f[F_NY]
        py = dn * f[F_NY] + dt_ * f[F_NX]
        qi = s - lo[i]
        qj = s - lo[j]
        V[i, qi, 0] += f[F_MI] * px
        V[i, qi, 1] += f[F_MI] * py
        V[i, qi, 2] -= f[F_KI] * dt_
        V[j, qj, 0] -= f[F_MJ] * px
        V[j, qj, 1] -= f[F_MJ] * py
        V[j, qj, 2] -= f[F_KJ] * dt_
        dvx = vel[i, 0] - vel[j, 0]
        dvy = vel[i, 1] - vel[j, 1]
        un = dvx * f[F_NX] + dvy * f[F_NY]
        g[s] += dn * (un - f[F_BN])
        if abs(dt_) < (1.0 - 1e-9) * mu * dn:  # sticking: its tangential part is a potential
            ut = -dvx * f[F_NY] + dvy * f[F_NX] - (f[F_RI] * vel[i, 2] + f[F_RJ] * vel[j, 2])
            g[s] += dt_ * (ut - f[F_BT])
    n_slots = V.shape[1]
    G = np.zeros((n_slabs, n_slabs))
    for a in range(n):
        if lo[a] < 0 or inv_m[a] == 0.0:
            continue
        ma = 1.0 / inv_m[a]
        ia = 1.0 / inv_i[a] if inv_i[a] > 0.0 else 0.0
        # a grain's slots run from its lowest slab up, but never past the top slab (its slots
        # beyond hold zeros; indexing G or c there would read and write outside them)
        m_a = min(n_slots, n_slabs - lo[a])
        for p in range(m_a):
            for q in range(m_a):
                G[lo[a] + p, lo[a] + q] += (ma * (V[a, p, 0] * V[a, q, 0] + V[a, p, 1] * V[a, q, 1])
                                            + ia * V[a, p, 2] * V[a, q, 2])
    # G c = −g (G is a Gram matrix, symmetric positive semi-definite; a slab that carries no
    # impulse has a zero row and gets c = 0)
    rhs = -g
    for s in range(n_slabs):
        if G[s, s] <= 0.0:
            G[s, :] = 0.0
            G[:, s] = 0.0
            G[s, s] = 1.0
            rhs[s] = 0.0
    cvec = np.linalg.solve(G, rhs)
    tau = 1.0
    for s in range(n_slabs):
        if not math.isfinite(cvec[s]):
            return 0.0  # a degenerate system: leave the iterate as it is
        if cvec[s] < -1.0:
            tau = min(tau, -1.0 / cvec[s])
    for c in range(nc):
        cs = tau * cvec[slab[c]]
        s_p[c, 0] += cs * (s_p[c, 0] + s_f[c, F_A])
        s_p[c, 1] += cs * s_p[c, 1]
    for a in range(n):
        if lo[a] < 0:
            continue
        for p in range(min(n_slots, n_slabs - lo[a])):
            cs = tau * cvec[lo[a] + p]
            for k in range(3):
                vel[a, k] += cs * V[a, p, k]
    return tau


@njit(cache=True)
def _slabs(s_i, s_j, order, height, n_grains, slab_thickness):
    """Slab of each packed contact (by the height of its contact point, slabs of
    ``slab_thickness`` (m) from the lowest contact up), the lowest slab among each grain's
    contacts (−1: none) and the number of slots a grain needs. Returns (slab, n_slabs, lo,
    n_slots)."""
    nc = s_i.shape[0]
    slab = np.zeros(nc, dtype=np.int64)
    lo = -np.ones(n_grains, dtype=np.int64)
    hi = -np.ones(n_grains, dtype=np.int64)
    if nc == 0:
        return slab, 1, lo, 1
    hmin = np.inf
    hmax = -np.inf
    for kk in range(nc):
        hmin = min(hmin, height[order[kk]])
        hmax = max(hmax, height[order[kk]])
    n_slabs = max(1, int((hmax - hmin) / slab_thickness) + 1)
    for kk in range(nc):
        s = min(int((height[order[kk]] - hmin) / slab_thickness), n_slabs - 1)
        slab[kk] = s
        for a in (s_i[kk], s_j[kk]):
            if lo[a] < 0 or s < lo[a]:
                lo[a] = s
            hi[a] = max(hi[a], s)
    n_slots = 1
    for a in range(n_grains):
        if lo[a] >= 0:
            n_slots = max(n_slots, hi[a] - lo[a] + 1)
    return slab, n_slabs, lo, n_slots


@njit(cache=True)
def _subset(keep, bounds):
    """The contacts with ``keep`` set (bool, per packed contact), group by group: (idx, uint32,
    increasing: the kept contacts in sweep order; sub_bounds, the groups' bounds into idx in
    the form of ``bounds``)."""
    nc = keep.shape[0]
    idx = np.empty(nc, dtype=np.uint32)
    sub_bounds = np.zeros(bounds.shape[0], dtype=bounds.dtype)
    n = 0
    for d in range(bounds.shape[0] - 1):
        for c in range(bounds[d], bounds[d + 1]):
            if keep[c]:
                idx[n] = c
                n += 1
        sub_bounds[d + 1] = n
    return idx[:n].copy(), sub_bounds


@njit(cache=True)
def _kept_contacts(s_p, s_f, dp, bounds):
    """The contacts a sweep keeps while the open ones are skipped ("Skipping open contacts" in
    the module docstring): every contact except those at their open bound (P_n = −A, P_t = 0)
    that did not move in the last iteration (dp = 0). Returns (idx, sub_bounds): idx (uint32)
    the kept contacts in sweep order, sub_bounds the strips' bounds into idx."""
    nc = s_p.shape[0]
    keep = np.empty(nc, dtype=np.bool_)
    for c in range(nc):
        keep[c] = not (s_p[c, 0] == -s_f[c, F_A] and s_p[c, 1] == 0.0 and dp[c, 0] == 0.0
                       and dp[c, 1] == 0.0)
    return _subset(keep, bounds)


@njit(cache=True)
def _solve(vel, s_i, s_j, s_f, s_p, mu, shifted_friction, relaxation, tol, max_iterations,
           min_iterations, viol_tol, method, bounds, parallel, coarse_every, slab, n_slabs, lo,
           n_slots, inv_m, inv_i, skip_open_every, polish_idx, polish_bounds, polish_tol,
           polish_max):
    """Solve one step's contact problem by Gauss–Seidel sweeps (see the module docstring).

    method 0 (``nlgs``): one sweep per iteration, the direction alternating (symmetric GS).
    method 1 (``nncg``): the nonsmooth nonlinear conjugate gradient of Silcowitz, Niebe & Erleben
    (2010), with a forward and a backward sweep as its map G (symmetric, as a preconditioner
    for conjugate gradients should be). With Δ_k = G(P_k) − P_k, the impulses move on to
    P_(k+1) = G(P_k) + β_k p_(k−1) and the direction is p_k = β_k p_(k−1) + Δ_k, where
    β_k = ‖W δ_k‖² / ‖W δ_(k−1)‖² (Fletcher–Reeves, measured on δ_k, the change made by the
    backward sweep, i.e. the last half of G), and β_k > 1 restarts (p = 0). The convergence test
    is NLGS's, on the last sweep's own change, checked before the momentum step: a converged
    step is a fixed point of the same sweep, and its impulses are the sweep's (admissible) ones.
    method 2 (``nesterov``): the same pair and test, with Nesterov's momentum and the adaptive
    restart of the module docstring (:func:`_nesterov_momentum`) in place of NNCG's direction.

    coarse_every > 0: the slab correction (module docstring) after every ``coarse_every``
    iterations (slab, n_slabs, lo, n_slots from :func:`_slabs`;
    inv_m, inv_i per row of vel); 0: none.
    skip_open_every > 0: after each iteration over every contact, the contacts that stayed at
    their open bound are left out of the next ``skip_open_every`` iterations ("Skipping open
    contacts" in the module docstring); the step converges only on an iteration over every
    contact. 0: none.
    polish_idx (uint32, increasing; empty: off), polish_bounds: the top zone's contacts and
    their strip bounds ("Polishing the top zone" in the module docstring): after a converged
    step, nncg iterations over these contacts alone until their own Quad < polish_tol (at most
    polish_max), then one iteration over every contact.
    viol_tol: the overlap guard as a velocity (m/s). Returns (sweeps, quad, residual,
    max violation (m/s), contact visits); an nncg or nesterov iteration counts as two sweeps,
    and the contact visits are the contacts the sweeps visited, summed over the sweeps
    (sweeps × nc without skipping).
    """
    nc = s_i.shape[0]
    # the sweeps' flags as run-time booleans, never literal True/False (nor use_idx, which
    # numba types as a literal False on one path): numba compiles a specialisation of
    # _sweep_all, and so of the whole inlined sweep, per combination of literal flags. With
    # literals it compiled 7 of them, 247 s of one core on a fresh clone (AMD EPYC); with
    # run-time flags 2 took 99 s, the steps bit for bit the same
    yes = nc >= 0
    no = nc < 0
    quad = 0.0
    residual = 0.0
    max_viol = 0.0
    it = 0
    dp = np.zeros((nc, 2))
    part = np.zeros((bounds.shape[0] - 1, 4))
    nncg = method == 1
    nesterov = method == 2
    pair = nncg or nesterov  # an iteration is a forward + backward sweep and a momentum step
    # nncg: the conjugate direction (dir_p, dir_v) and the pair's start; nesterov: the last
    # pair's result P_k (dir_p) and its velocities (dir_v)
    dir_p = np.zeros((nc, 2)) if pair else np.zeros((0, 2))
    dir_v = np.zeros(vel.shape) if pair else np.zeros((0, 3))
    vel_start = vel.copy() if nncg else np.zeros((0, 3))
    if nesterov:
        dir_p[:, :] = s_p
        dir_v[:, :] = vel
    theta_n = 1.0
    prev_dv2 = 0.0
    V = np.zeros((vel.shape[0] if coarse_every > 0 else 0, n_slots, 3))
    n_iter = 0
    visits = 0
    # skipping open contacts: the kept contacts (idx, sub_bounds) and the iterations since the
    # last iteration over every contact
    use_idx = False
    idx = np.zeros(0, dtype=np.uint32)
    sub_bounds = bounds
    since_full = 0
    converged = False
    while it < max_iterations and nc > 0:
        if coarse_every > 0 and n_iter > 0 and n_iter % coarse_every == 0:
            _slab_correction(vel, s_i, s_j, s_f, s_p, mu, slab, n_slabs, lo, inv_m, inv_i, V)
            use_idx = False  # (the correction moved every contact)
            if nesterov:  # restart the momentum from the corrected iterate
                dir_p[:, :] = s_p
                dir_v[:, :] = vel
                theta_n = 1.0
            elif nncg:  # restart the conjugate direction from the corrected iterate
                dir_p[:, :] = 0.0
                dir_v[:, :] = 0.0
                prev_dv2 = 0.0
                vel_start[:, :] = vel
        if use_idx and it + (2 if pair else 1) >= max_iterations:
            use_idx = False  # the step's last iteration, at the cap, visits every contact
        b = sub_bounds if use_idx else bounds
        n_visit = idx.shape[0] if use_idx else nc
        n_iter += 1
        # (a pair's forward sweep needs no norms unless the cap leaves it the step's last)
        sum_dv2, sum_wr2, max_dv, max_viol = _sweep_all(
            vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, pair or it % 2 == 0,
            no, not pair or it + 1 >= max_iterations, b, part, parallel, idx, use_idx != no)
        it += 1
        visits += n_visit
        if pair and it < max_iterations:
            # dp becomes Δ_k, the change over both sweeps; the stopping test and β use the
            # backward sweep's own change
            sum_dv2, sum_wr2, max_dv, max_viol = _sweep_all(
                vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, no, yes, yes,
                b, part, parallel, idx, use_idx != no)
            it += 1
            visits += n_visit
        if sum_wr2 > 0.0:
            quad = math.sqrt(sum_dv2 / sum_wr2)
            residual = math.sqrt(max_dv) / math.sqrt(sum_wr2 / n_visit)
        elif sum_dv2 == 0.0:
            quad = 0.0
            residual = 0.0
        else:
            quad = np.inf
            residual = np.inf
        passed = it >= min_iterations and quad < tol and max_viol < viol_tol
        if passed and not use_idx:
            converged = True
            break
        if skip_open_every > 0:
            if not use_idx:  # after an iteration over every contact: leave the open ones out
                idx, sub_bounds = _kept_contacts(s_p, s_f, dp, bounds)
                use_idx = idx.shape[0] < nc
                since_full = 0
            else:
                since_full += 1
                if passed or since_full >= skip_open_every:
                    use_idx = False  # the next iteration visits every contact
        if nesterov and it < max_iterations:  # (at the cap the step ends on a sweep's impulses)
            grew = prev_dv2 > 0.0 and sum_dv2 > prev_dv2
            prev_dv2 = sum_dv2
            theta_n = _nesterov_momentum(vel, s_p, s_f, dp, dir_p, dir_v, theta_n, grew)
        elif nncg and it < max_iterations:
            beta = sum_dv2 / prev_dv2 if prev_dv2 > 0.0 else 0.0
            prev_dv2 = sum_dv2
            if beta > 1.0:
                beta = 0.0
            _momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta)  # (and vel_start = vel)
    n_zone = polish_idx.shape[0]
    if converged and nncg and n_zone > 0:
        # polishing the top zone: the conjugate direction restarts, and the contacts outside
        # the zone keep ΔP = 0 (so the momentum step leaves them alone)
        dp[:, :] = 0.0
        dir_p[:, :] = 0.0
        dir_v[:, :] = 0.0
        vel_start[:, :] = vel
        prev_dv2 = 0.0
        for _ in range(polish_max):
            _sweep_all(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, yes,
                       no, no, polish_bounds, part, parallel, polish_idx, yes)
            zd2, zw2, zmax, zviol = _sweep_all(
                vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, no, yes, yes,
                polish_bounds, part, parallel, polish_idx, yes)
            it += 2
            visits += 2 * n_zone
            if zw2 == 0.0 or (math.sqrt(zd2 / zw2) < polish_tol and zviol < viol_tol):
                break
            beta = zd2 / prev_dv2 if prev_dv2 > 0.0 else 0.0
            prev_dv2 = zd2
            if beta > 1.0:
                beta = 0.0
            _momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta)
        # the step ends on an iteration over every contact (its impulses a sweep's)
        _sweep_all(vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, yes, no,
                   no, bounds, part, parallel, idx, no)
        sum_dv2, sum_wr2, max_dv, max_viol = _sweep_all(
            vel, s_i, s_j, s_f, s_p, dp, mu, shifted_friction, relaxation, no, yes, yes,
            bounds, part, parallel, idx, no)
        it += 2
        visits += 2 * nc
        if sum_wr2 > 0.0:
            quad = math.sqrt(sum_dv2 / sum_wr2)
            residual = math.sqrt(max_dv) / math.sqrt(sum_wr2 / nc)
    return it, quad, residual, max_viol, visits



@njit(cache=True)
def _top_zone(order, bounds, height, depth):
    """The contacts (indices into the packed sweep order, increasing, uint32) whose contact
    point lies within ``depth`` (m) of the highest one, and their bounds into that index in the
    form of ``bounds`` (the strips, then the contacts across strip boundaries): the zone
    polished after a converged step ("Polishing the top zone"), swept strip by strip like the
    step itself. Empty when depth is 0. Needs the top-down order
    (config.SolverConfig.validate), so that the zone's contacts come first in each strip."""
    nc = order.shape[0]
    if depth <= 0.0 or nc == 0:
        return np.zeros(0, dtype=np.uint32), bounds
    h_top = -np.inf
    for kk in range(nc):
        h_top = max(h_top, height[order[kk]])
    keep = np.empty(nc, dtype=np.bool_)
    for kk in range(nc):
        keep[kk] = height[order[kk]] >= h_top - depth
    return _subset(keep, bounds)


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


@njit(cache=True)
def advance(
    x, y, angle, vx, vy, omega,          # state (N,) — modified in place
    radius, mass, inv_mass, inv_inertia, n_free, box_length,
    gx, gy, dt, n_steps,
    mu, e_n, e_t, bog, g_abs, rupture_factor, shifted_friction,
    theta, tol, max_iterations, min_iterations, overlap_tol, relaxation, alert, skin,
    sweep_order,                         # 0 top-down, 1 bottom-up, 2 detection (key) order
    method,                              # index into config.SOLVER_METHODS: 0 nlgs, 1 nncg
    wet_onset, next_prediction_bound,    # contact.adhesion_onset, solver.open_contact_bound
    n_strips, parallel_from,             # solver.strips; strips in parallel from this many contacts
    coarse_slab, coarse_every,           # slab correction: thickness (m; 0: off), every k iterations
    skip_open_every,                     # skipping open contacts: k iterations between full ones (0: off)
    polish_depth, polish_tol, polish_max,  # polishing the top zone: its depth (m; 0: off), Quad, cap
    c_key, c_pn, c_pt, c_bond,           # persistent contact state, sorted by key
    nb_i, nb_j, ref_x, ref_y, nb_extra,  # Verlet list, the positions it was built at, its reach
    ref_u, prof_u, prof_par,             # its streaming profile (partition module docstring)
    diag, diag_row,                      # (rows, N_DIAG) float64 output, first row to fill
):
    """Advance the scene by ``n_steps`` steps of ``dt`` (s). See the module docstring.

    Modifies x, y, angle, vx, vy, omega in place and writes one diagnostics row per step.
    Returns the new contact state and neighbour list:
    (c_key, c_pn, c_pt, c_bond, c_nx, c_ny, c_gap, nb_i, nb_j, ref_x, ref_y, nb_extra,
    ref_u, prof_u, prof_par, n_rebuilds); nb_extra (m) is the reach the neighbour list was built
    with; ref_u (N,) the streaming velocity (m/s) of each grain at the build, prof_u the
    profile's nodes (m/s) and prof_par [y_base (m), bin width (m), Λ (1/s), steps since the
    build] (partition module docstring). An empty nb_i forces a build.
    c_pn, c_pt are impulses (N·s/m) of the last step; c_gap the gap (m) at its start.
    ``rupture_factor`` gives ℓ_r = rupture_factor · (r_i + r_j).
    """
    n = x.shape[0]
    vel = np.empty((n, 3))
    vx0 = np.empty(n)
    vy0 = np.empty(n)
    om0 = np.empty(n)
    inv_m_s = np.empty(n)
    inv_i_s = np.empty(n)
    c_nx = np.empty(0)
    c_ny = np.empty(0)
    c_gap = np.empty(0)
    n_rebuilds = 0
    r_max = radius.max() if n > 0 else 0.0
    y_base = -np.inf  # the highest glued centre; U = 0 below it (partition module docstring)
    for a in range(n_free, n):
        y_base = max(y_base, y[a])
    if n_free == n and n > 0:
        y_base = y[:n_free].min()
    bin_width = 4.0 * r_max
    for step in range(n_steps):
        # ---- neighbour list (Verlet, in the frame of the streaming profile) ----
        # A pair is a contact of the step when its predicted gap is below alert + Δt |v_i − v_j|
        # (so that a fast pair closing within the step is never missed). The list, built with
        # the reach nb_extra, holds every such pair while list_margin > 0 (partition module
        # docstring: displacements and velocities measured from the streaming profile); it is
        # rebuilt when that fails.
        need = nb_i.shape[0] == 0 and n > 1
        if not need and n > 1:
            tau = prof_par[3] * dt
            dev_d = 0.0
            for a in range(n_free):
                ddx = minimum_image(x[a] - ref_x[a] - ref_u[a] * tau, box_length)
                ddy = y[a] - ref_y[a]
                dev_d = max(dev_d, math.sqrt(ddx * ddx + ddy * ddy))
            dev_v = largest_relative_speed(vx, vy, y, n_free, prof_u, prof_par[0], prof_par[1])
            need = list_margin(nb_extra, r_max, prof_par[2], tau, dev_d, dev_v, alert, theta,
                               dt) <= 0.0
        if need:
            prof_u, lip = streaming_profile(y, vx, n_free, y_base, bin_width)
            if (2.0 - theta) * dt * lip >= 0.5:  # a profile too steep to help: the lab frame
                prof_u = np.zeros(1)
                lip = 0.0
            dev_v = largest_relative_speed(vx, vy, y, n_free, prof_u, y_base, bin_width)
            c_l = (2.0 - theta) * dt * lip
            nb_extra = ((2.0 * r_max + alert + skin + 2.0 * (2.0 - theta) * dt * dev_v)
                        / (1.0 - c_l) - 2.0 * r_max)
            nb_i, nb_j = build_neighbor_list(x, y, radius, n_free, box_length, nb_extra)
            ref_x = x.copy()
            ref_y = y.copy()
            ref_u = np.zeros(n)
            for a in range(n_free):
                ref_u[a] = profile_at(prof_u, y_base, bin_width, y[a])
            prof_par = np.array([y_base, bin_width, lip, 0.0])
            n_rebuilds += 1
        # ---- contacts at the predicted configuration ----
        npairs = nb_i.shape[0]
        sel = np.empty(npairs, dtype=np.int64)
        gm_all = np.empty(npairs)
        gn_all = np.empty(npairs)
        nx_all = np.empty(npairs)
        ny_all = np.empty(npairs)
        nc = 0
        h1 = (1.0 - theta) * dt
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
        prev = _match_previous(keys, c_key)
        cnx = nx_all[:nc].copy()
        cny = ny_all[:nc].copy()
        cgap = gn_all[:nc].copy()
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
                bn[c] = -gm / (dt if next_prediction_bound else theta * dt)
            else:
                bn[c] = e_n * max(-un0, 0.0)
            bt[c] = -e_t * ut0
            wnn[c] = inv_mass[i] + inv_mass[j]
            wtt[c] = (wnn[c] + radius[i] * radius[i] * inv_inertia[i]
                      + radius[j] * radius[j] * inv_inertia[j])
            height[c] = y[j] + radius[j] * nyc
        if sweep_order == 0:
            order = _order_by_height(height, True)
        elif sweep_order == 1:
            order = _order_by_height(height, False)
        else:
            order = np.arange(nc)
        order, bounds = _split_strips(order, ci, cj, x, n_strips, box_length)
        slot = _grain_slots(x, n_strips, box_length)
        # ---- free velocities, warm start, and the contacts packed in sweep order ----
        for a in range(n):
            vx0[a] = vx[a]
            vy0[a] = vy[a]
            om0[a] = omega[a]
            vel[slot[a], 0] = vx[a]
            vel[slot[a], 1] = vy[a]
            vel[slot[a], 2] = omega[a]
        for a in range(n_free):
            vel[slot[a], 0] += dt * gx
            vel[slot[a], 1] += dt * gy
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
        # ---- nonlinear Gauss–Seidel ----
        every = coarse_every if coarse_slab > 0.0 else 0
        if every > 0:
            slab, n_slabs, lo, n_slots = _slabs(s_i, s_j, order, height, n, coarse_slab)
            for a in range(n):
                inv_m_s[slot[a]] = inv_mass[a]
                inv_i_s[slot[a]] = inv_inertia[a]
        else:
            slab, n_slabs, lo, n_slots = np.zeros(0, dtype=np.int64), 1, np.zeros(0, dtype=np.int64), 1
        polish_idx, polish_bounds = _top_zone(order, bounds, height, polish_depth)
        it, quad, residual, max_viol, visits = _solve(
            vel, s_i, s_j, s_f, s_p, mu, shifted_friction, relaxation, tol, max_iterations,
            min_iterations, overlap_tol / (theta * dt), method, bounds,
            n_strips > 1 and nc >= parallel_from, every, slab, n_slabs, lo, n_slots, inv_m_s,
            inv_i_s, skip_open_every, polish_idx, polish_bounds, polish_tol, polish_max)
        for kk in range(nc):
            c = order[kk]
            pn[c] = s_p[kk, 0]
            pt[c] = s_p[kk, 1]
        for a in range(n):
            vx[a] = vel[slot[a], 0]
            vy[a] = vel[slot[a], 1]
            omega[a] = vel[slot[a], 2]
        # ---- positions ----
        ke = 0.0
        sum_vx = 0.0
        for a in range(n_free):
            x[a] = wrap(x[a] + dt * ((1.0 - theta) * vx0[a] + theta * vx[a]), box_length)
            y[a] += dt * ((1.0 - theta) * vy0[a] + theta * vy[a])
            angle[a] += dt * ((1.0 - theta) * om0[a] + theta * omega[a])
            ke += 0.5 * mass[a] * (vx[a] * vx[a] + vy[a] * vy[a])
            if inv_inertia[a] > 0.0:
                ke += 0.5 * omega[a] * omega[a] / inv_inertia[a]
            sum_vx += vx[a]
        # ---- diagnostics and new contact state (sorted by key, as built) ----
        n_act = 0
        n_bond = 0
        wfx = 0.0
        wfy = 0.0
        for c in range(nc):
            if pn[c] != 0.0 or pt[c] != 0.0 or bond[c] != 0:
                n_act += 1
            if bond[c] != 0:
                n_bond += 1
            if cj[c] >= n_free:
                wfx += pn[c] * cnx[c] - pt[c] * cny[c]
                wfy += pn[c] * cny[c] + pt[c] * cnx[c]
        row = diag_row + step
        diag[row, 0] = it
        diag[row, 1] = residual
        diag[row, 2] = quad
        diag[row, 3] = theta * dt * max_viol
        diag[row, 4] = largest_overlap
        diag[row, 5] = ke
        diag[row, 6] = sum_vx / max(n_free, 1)
        diag[row, 7] = n_act
        diag[row, 8] = n_bond
        diag[row, 9] = wfx / dt
        diag[row, 10] = wfy / dt
        diag[row, 11] = nc
        diag[row, 12] = visits
        c_key = keys
        c_pn = pn
        c_pt = pt
        c_bond = bond
        c_nx = cnx
        c_ny = cny
        c_gap = cgap
        prof_par[3] += 1.0  # steps since the build
    return (c_key, c_pn, c_pt, c_bond, c_nx, c_ny, c_gap, nb_i, nb_j, ref_x, ref_y, nb_extra,
            ref_u, prof_u, prof_par, n_rebuilds)
