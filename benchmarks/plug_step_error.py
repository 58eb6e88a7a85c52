"""The solver's one-step error in the layer velocity profile of a developed flow (the plug's).

settings_at_depth.py found that the default solver (``nncg``, Quad < 1.666e-4) makes the plug of
a cohesive flow at the paper's depth 5.6 ± 1.2 % thinner at the finest cutoff (H_c where
|ΔV/V| < 0.005, eq. 18 of the paper) than the tight setting (Quad < 1e-6). A flow average needs
hours of runs per setting to see that; this benchmark measures its cause directly. The plug
rule reads the layer profile V_l (the mean of vx over the grains of layer l) through the layer
differences (ΔV/V)_l = (V_(l+1) − V_l)/V_l (analysis/plug.py); a solver that leaves a step short
of its solution leaves a small shear in the nearly rigid plug, and the mean of that error over
the steps is the bias of the time-averaged profile.

So: from a developed flow (``--run``: a finished run's frame ``--frame``, ``--settle`` steps on
with the run's own solver to rebuild the contact impulses and bonds a frame does not hold), the
run's solver advances ``--states`` × ``--stride`` steps and keeps a state every ``--stride``
steps. From each state one step is solved by every setting and by a converged reference (NNCG,
Quad < 1e-10, overlap guard 1e-10 d, up to 200 000 sweeps). For each setting:

* δV_l = V_l − V_l,ref per layer (layers of d from the tops of the glued grains, as the
  analysis cuts them; √(g d)), and δ(ΔV/V)_l, both averaged over the states (their standard
  errors from the states' scatter);
* ``max_dDV_over_cutoff``: the largest |mean δ(ΔV/V)_l| over the layers below the surface
  layer, divided by the finest cutoff (0.005): the size of the solver's error against the
  threshold that decides H_c (1 would move the plug's base by about a layer where (ΔV/V)
  crosses the cutoff over a layer);
* the rms over the free grains of |v − v_ref| (√(g d), as step_accuracy.py; per layer in the
  layers' table: the random part of the error, which a flow average does not remove but
  feels as an agitation), and over two zones: the plug (the ``--plug-layers`` top layers) and
  the base (the layers below twice as deep);
* how smooth the error is in each zone: the rms of its mean over cells of ``--cell-d`` d ×
  ``--cell-d`` layers, beside what independent grain errors would leave after that averaging
  (the grains' rms over √(grains per cell)); a smooth error (pieces of the layer moving against
  each other) keeps its rms, grain-scale noise loses it;
* the coordination Z and Z_c of the step's contacts, counted as the analysis counts a frame
  (analysis/contacts.py: contacts carrying an impulse or a bond; Z_c the tensile ones), as the
  mean relative difference from the reference's, with its standard error over the states: a
  solver that biases Z_c per step biases the flow's (the contact impulses of a rigid packing
  are not unique, so Z_c depends on the path by which a solver reaches a step's solution);
* the contacts' status at the end of the step (open at the bound, sliding on the Coulomb
  cone, sticking: :func:`contact_status`) against the converged step's, per zone: the
  fraction that differs, and the fraction of the converged step's sliding contacts the setting
  left sticking (a solver short of its solution in a nearly rigid plug may leave friction
  unmobilised where the solution slides);
* how much of the plug's error is pieces of it moving rigidly: the fraction of its
  kinetic-energy norm that a rigid motion of each cell of ``--rigid-d`` d × ``--rigid-d``
  layers holds (:func:`rigid_cell_fraction`); a coarse correction of the two-level kind
  (rigid aggregates) can remove at most that share in one go;
* sweeps per step, full-sweep equivalents per step (contact visits over the solver's
  contacts: a sweep of the polished zone counts its share), and ms per step (one core;
  machine and load as they are); the reference's
  largest Quad and sweeps, and on how many states it reached its cap (where it did, the
  tightest settings' errors are partly the reference's own).

    python benchmarks/plug_step_error.py --run results/deep_steady/runs/theta26.0_bog30_e0.00 \\
        --settings nncg nncg_tol5e-05 nncg_tol2e-05

Writes results/benchmarks/plug_step_error_<run>.csv (one row per setting) and
plug_step_error_<run>_layers.csv (one row per setting and layer), rows of other settings kept
(give the same --frame, --settle, --states and --stride to compare them), and prints the
first. The states are the same for every call with the same options: the trajectory is
deterministic.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys

import h5py
import numpy as np
import pandas as pd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from engine_then_and_now import SETTING, SETTING_FORM, setting_keys  # noqa: E402
from timing import timed_steps  # noqa: E402

from chuteflow.analysis.plug import DEFAULT_CUTOFFS  # noqa: E402

CONVERGED = dict(method="nncg", tol=1e-10, overlap_tol_d=1e-10, max_iterations=200000)


def grain_layers(scene, d: float) -> np.ndarray:
    """The layer of each free grain: layers of thickness d (m) from y₀ = the mean top (y + r)
    of the glued grains; grains below y₀ count in layer 0 (analysis/profiles.py cuts the
    layers so)."""
    nf = scene.n_free
    y0 = float(np.mean(scene.y[nf:] + scene.radius[nf:]))
    return np.maximum(np.floor((scene.y[:nf] - y0) / d).astype(int), 0)


def layer_mean(layer: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The mean of ``values`` over the grains of each layer (NaN for an empty one)."""
    n = np.bincount(layer)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.bincount(layer, weights=values, minlength=len(n)) / n


def layer_velocity(scene, d: float) -> np.ndarray:
    """V_l (m/s): mean vx of the free grains whose centres lie in layer l (:func:`grain_layers`)."""
    return layer_mean(grain_layers(scene, d), scene.vx[:scene.n_free])


def relative_steps(V: np.ndarray) -> np.ndarray:
    """(ΔV/V)_l = (V_(l+1) − V_l)/V_l (eq. 14 of the paper), l = 0 … len(V) − 2."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (V[1:] - V[:-1]) / V[:-1]


def grain_cells(x: np.ndarray, layer: np.ndarray, box_length: float, d: float,
                cell_d: float) -> tuple[np.ndarray, np.ndarray]:
    """The cell of each grain (positions x (m), layers ``layer``): ``cell_d`` d along x by
    ``cell_d`` layers, numbered 0 … n_cells − 1; returns (cell, grains per cell)."""
    cx = np.floor(np.mod(x, box_length) / (cell_d * d)).astype(np.int64)
    cy = layer.astype(np.int64) // max(int(round(cell_d)), 1)
    _, cell, count = np.unique(cx * (int(cy.max()) + 1) + cy, return_inverse=True,
                               return_counts=True)
    return cell, count


def cell_mean_rms(x: np.ndarray, layer: np.ndarray, err: np.ndarray, box_length: float,
                  d: float, cell_d: float) -> tuple[float, float]:
    """How smooth an error field is: the grains (positions x (m), layers ``layer``) are grouped
    into cells of ``cell_d`` d along x by ``cell_d`` layers; returns (the rms over the cells of
    the cell's mean error vector, what that rms would be if the grains' errors were independent,
    √(⟨|e|²⟩ / ⟨grains per cell⟩)). ``err``: (n, k) error vectors. A smooth field keeps its
    rms under averaging; independent errors fall by √(grains per cell)."""
    cell, count = grain_cells(x, layer, box_length, d, cell_d)
    means = np.stack([np.bincount(cell, weights=err[:, k]) / count
                      for k in range(err.shape[1])], axis=1)
    rms_cells = float(np.sqrt(np.mean(np.sum(means ** 2, axis=1))))
    independent = float(np.sqrt(np.mean(np.sum(err ** 2, axis=1)) / np.mean(count)))
    return rms_cells, independent


def relative_step_change(V: np.ndarray, dV: np.ndarray) -> np.ndarray:
    """The change of (ΔV/V)_l of the mean profile V (m/s, (n,)) when it moves by dV ((k, n), one
    row per state), to first order:
    δ(ΔV/V)_l = (δV_(l+1) − δV_l)/V_l − (V_(l+1) − V_l) δV_l / V_l². Linear in dV, so the mean
    over the rows is the change of the time-averaged profile's (ΔV/V)_l, the quantity the plug
    rule reads, and the rows' scatter its standard error. Returns (k, n − 1)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return ((dV[:, 1:] - dV[:, :-1]) / V[:-1]
                - (V[1:] - V[:-1]) * dV[:, :-1] / V[:-1] ** 2)


def step_coordination(contacts, n_free: int, n_grains: int) -> tuple[float, float]:
    """(Z, Z_c) of one step's contacts as the analysis counts a recorded frame
    (analysis/contacts.py, its defaults): the contacts carrying an impulse or a bond, a
    free–free one counted for both grains and a free–glued one for its free grain, per free
    grain; Z_c the same over the tensile ones (P_n < 0). ``contacts``: the engine's
    ContactState (key i·N + j with i < j, N = ``n_grains``; glued grains from ``n_free``)."""
    j = contacts.key % n_grains
    weight = np.where(j >= n_free, 1.0, 2.0)
    carrying = (contacts.pn != 0.0) | (contacts.pt != 0.0) | (contacts.bonded != 0)
    return (float(np.sum(weight[carrying])) / n_free,
            float(np.sum(weight[carrying & (contacts.pn < 0.0)])) / n_free)


#: contact status codes of :func:`contact_status`
OPEN, SLIDING, STICKING = 0, 1, 2


def contact_status(contacts, mass: np.ndarray, bog: float, g_abs: float, dt: float,
                   mu: float) -> np.ndarray:
    """The status of each contact of one step, from its impulse (N·s/m) and its bond: OPEN at
    its bound (P_n + A = 0, so P_t = 0), SLIDING on the Coulomb cone (|P_t| = μ (P_n + A)),
    STICKING inside it; A = Bo_g m_ij g Δt for a bonded contact, 0 otherwise (the engine's
    adhesive impulse, engine/solver.py; m_ij = 2 / (1/m_i + 1/m_j), masses in kg/m). The shifted
    friction threshold (the default) is assumed. A relative 1e-9 decides "on the cone" and
    1e-12 "at the bound", far below any solver tolerance (the engine clamps to both exactly).
    ``contacts``: the engine's ContactState (key i·N + j, N = len(mass))."""
    n = len(mass)
    i = contacts.key // n
    j = contacts.key % n
    mij = 2.0 / (1.0 / mass[i] + 1.0 / mass[j])
    A = np.where(contacts.bonded != 0, bog * mij * g_abs * dt, 0.0)
    total = contacts.pn + A
    scale = np.abs(contacts.pn) + A
    status = np.full(len(total), STICKING, dtype=np.int64)
    status[np.abs(contacts.pt) >= (1.0 - 1e-9) * mu * total] = SLIDING
    status[total <= 1e-12 * scale] = OPEN
    return status


def rigid_cell_fraction(x: np.ndarray, y: np.ndarray, layer: np.ndarray, r: np.ndarray,
                        err: np.ndarray, weight: np.ndarray, box_length: float, d: float,
                        cell_d: float) -> float:
    """How much of an error field is a motion of rigid pieces: the grains (centres x, y in m,
    layers ``layer``, radii r in m) are grouped into cells as :func:`cell_mean_rms` groups them;
    in each cell the rigid motion (translation and rotation about the cell's centre of mass)
    nearest the grains' errors ``err`` ((n, 3): δv_x, δv_y, r δω, any one velocity unit) in
    the kinetic-energy norm (``weight`` (n, 3): m, m, I/r²) is fitted by weighted least squares.
    Returns the fraction of the field's energy Σ w e² the fits hold: 1 for a field rigid on
    every cell, about 3/(3 n_cell) for independent errors (n_cell grains a cell: the fit's
    three degrees of freedom among 3 n_cell)."""
    cell, _ = grain_cells(x, layer, box_length, d, cell_d)
    total = float(np.sum(weight * err ** 2))
    if total == 0.0:
        return float("nan")
    held = 0.0
    for c in range(int(cell.max()) + 1):
        k = cell == c
        m = weight[k, 0]
        dx = x[k] - np.average(x[k], weights=m)
        dx -= box_length * np.round(dx / box_length)  # a cell never spans the periodic seam
        dy = y[k] - np.average(y[k], weights=m)
        n = int(k.sum())
        B = np.zeros((3 * n, 3))
        B[0::3, 0] = 1.0
        B[1::3, 1] = 1.0
        B[0::3, 2] = -dy
        B[1::3, 2] = dx
        B[2::3, 2] = r[k]
        sw = np.sqrt(weight[k].reshape(-1))
        coef, *_ = np.linalg.lstsq(B * sw[:, None], err[k].reshape(-1) * sw, rcond=None)
        held += float(np.sum(weight[k].reshape(-1) * (B @ coef) ** 2))
    return held / total


def zone_columns(zones: list[dict], cell_d: float) -> dict:
    """The summary's zone columns from each state's zone statistics: rms over the states (of
    the grains' error, of the cell means, and of what independent errors would leave)."""
    out = {}
    for zone in ("plug", "base"):
        out[f"{zone}_rms_velocity_error_star"] = math.sqrt(
            np.mean([z[f"{zone}_ms"] for z in zones]))
        out[f"{zone}_cell{cell_d:g}d_rms_star"] = math.sqrt(np.mean([z[f"{zone}_cell"] ** 2
                                                                    for z in zones]))
        out[f"{zone}_cell{cell_d:g}d_rms_if_independent_star"] = math.sqrt(
            np.mean([z[f"{zone}_indep"] ** 2 for z in zones]))
    return out


def status_columns(status: list[dict], rigid_d: float) -> dict:
    """The summary's status columns from each state's counts (:func:`compare`): per zone the
    fraction of its contacts whose status (:func:`contact_status`) differs from the converged
    step's, and the fraction of the converged step's sliding contacts the setting left
    sticking (both over all the states' contacts), with the zone's contacts per state and the
    share of them sliding in the converged step; the plug's rigid-cell fraction, averaged
    over the states."""
    out = {}
    for zone in ("plug", "base"):
        n = sum(t[f"{zone}_n"] for t in status)
        sliding = sum(t[f"{zone}_sliding"] for t in status)
        out[f"{zone}_status_differs"] = sum(t[f"{zone}_differs"] for t in status) / max(n, 1)
        out[f"{zone}_sliding_left_sticking"] = (sum(t[f"{zone}_sliding_left_sticking"]
                                                    for t in status) / max(sliding, 1))
        out[f"{zone}_contacts_per_state"] = n / max(len(status), 1)
        out[f"{zone}_sliding_share"] = sliding / max(n, 1)
    out[f"plug_rigid{rigid_d:g}d_fraction"] = float(np.mean([t["plug_rigid"] for t in status]))
    return out


class RunEngines:
    """Engines on one run's packing and configuration, differing in the solver only."""

    def __init__(self, run_dir: str):
        from chuteflow.config import run_from_dict
        from chuteflow.engine.packing import read_packing
        from chuteflow.config import geometry_from_dict

        self.source = os.path.join(run_dir, "run.h5")
        with h5py.File(self.source, "r") as f:
            full = json.loads(f.attrs["config_json"])
        packing_path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(run_dir))),
                                    "packings", "main.h5")
        self.packing = read_packing(packing_path, expect=geometry_from_dict(full["geometry"]))
        self.cfg = run_from_dict(copy.deepcopy(full["run"]))
        geom = self.packing.geometry
        self.d = geom.d_mean
        self.v_unit = math.sqrt(geom.g * geom.d_mean)

    def engine(self, solver_keys: dict | None = None):
        """A ContactDynamics with the run's settings, its solver updated by ``solver_keys``."""
        from chuteflow.config import SolverConfig
        from chuteflow.engine import ContactDynamics

        geom = self.packing.geometry
        th = math.radians(self.cfg.theta_deg)
        solver = self.cfg.solver
        if solver_keys:
            kw = dict(solver.__dict__)
            kw.update(solver_keys)
            solver = SolverConfig(**kw)
        return ContactDynamics(self.packing.scene(),
                               (geom.g * math.sin(th), -geom.g * math.cos(th)), self.cfg.dt,
                               self.cfg.contact, solver, d_ref=geom.d_mean, g_abs=geom.g)

    def states(self, frame: int, settle: int, n_states: int, stride: int) -> list[dict]:
        """The run's solver from frame ``frame``: ``settle`` steps, then a state every ``stride``
        steps, ``n_states`` of them."""
        from chuteflow.engine.run import read_start_state

        arrays, _ = read_start_state(self.source, self.packing, frame)
        eng = self.engine()
        st = eng.get_state()
        nf = eng.scene.n_free
        for k, v in arrays.items():
            st[k][:nf] = v
        for k in ("c_key", "c_pn", "c_pt", "c_bonded"):
            st[k] = st[k][:0]
        eng.set_state(st)
        eng.step(settle)
        out = []
        for _ in range(n_states):
            eng.step(stride)
            out.append(eng.get_state())
        return out


def compare(engines: RunEngines, states: list[dict], settings: dict, plug_layers: int = 20,
            cell_d: float = 10.0, rigid_d: float = 5.0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every setting's one-step error from each state (module docstring). The "plug" zone is
    the ``plug_layers`` layers below the top layer holding grains, the "base" the layers below
    twice as deep (layers < top − 2 ``plug_layers``); their cells of ``cell_d`` d say how smooth
    the error is (:func:`cell_mean_rms`), and rigid cells of ``rigid_d`` d how much of the
    plug's error is pieces moving rigidly (:func:`rigid_cell_fraction`). Returns (summary,
    layers)."""
    from chuteflow.engine.solver import DIAGNOSTICS

    cutoff = min(DEFAULT_CUTOFFS)
    res = {name: dict(dV=[], rms=[], layer_ms=[], sweeps=[], visits=[], ms=[], capped=[],
                      zones=[], dZ=[], dZc=[], status=[])
           for name in settings}
    ref_V, ref_diag, ref_Z = [], [], []
    for st in states:
        ref = engines.engine(CONVERGED)
        ref.set_state(st)
        ref_diag.append(ref.step(1)[0])
        s = ref.scene
        nf = s.n_free
        v_ref = np.c_[s.vx[:nf], s.vy[:nf], s.omega[:nf] * s.radius[:nf]]
        layers = grain_layers(s, engines.d)
        V_ref = layer_mean(layers, s.vx[:nf])
        ref_V.append(V_ref)
        Z_ref, Zc_ref = step_coordination(ref.contacts, nf, s.n)
        ref_Z.append((Z_ref, Zc_ref))
        top = int(layers.max())
        zones = {"plug": layers > top - plug_layers, "base": layers < top - 2 * plug_layers}
        # the contacts' zones, by the layer of their first grain (a free one: i < j, and the
        # glued grains come last)
        c_layer = layers[np.minimum(ref.contacts.key // s.n, nf - 1)]
        c_zones = {"plug": c_layer > top - plug_layers, "base": c_layer < top - 2 * plug_layers}
        status_ref = contact_status(ref.contacts, s.mass, ref.contact.bog, ref.g_abs, ref.dt,
                                    ref.contact.mu)
        weight = np.c_[s.mass[:nf], s.mass[:nf], 1.0 / (s.inv_inertia[:nf] * s.radius[:nf] ** 2)]
        for name, keys in settings.items():
            eng = engines.engine(keys)
            diag, wall = timed_steps(eng, st, 1)
            dg = diag[0]
            s = eng.scene
            V = layer_velocity(s, engines.d)
            n = min(len(V), len(V_ref))
            r = res[name]
            r["dV"].append(V[:n] - V_ref[:n])
            v = np.c_[s.vx[:nf], s.vy[:nf], s.omega[:nf] * s.radius[:nf]]
            err = (v - v_ref) / engines.v_unit
            e2 = np.sum(err ** 2, axis=1)
            r["rms"].append(float(np.sqrt(np.mean(e2))))
            z = {}
            for zone, sel in zones.items():
                z[f"{zone}_ms"] = float(np.mean(e2[sel]))
                z[f"{zone}_cell"], z[f"{zone}_indep"] = cell_mean_rms(
                    s.x[:nf][sel], layers[sel], err[sel], s.box_length, engines.d, cell_d)
            r["zones"].append(z)
            r["layer_ms"].append(layer_mean(layers, e2)[:n])
            # which contacts end the step in another status than the converged step's, and how
            # much of the plug's error rigid cells of rigid_d hold
            if not np.array_equal(eng.contacts.key, ref.contacts.key):
                raise RuntimeError(f"{name}: the step's contacts are not the reference's")
            status = contact_status(eng.contacts, s.mass, eng.contact.bog, eng.g_abs, eng.dt,
                                    eng.contact.mu)
            counts = {}
            for zone, sel in c_zones.items():
                counts[f"{zone}_n"] = int(sel.sum())
                counts[f"{zone}_differs"] = int(np.sum(sel & (status != status_ref)))
                counts[f"{zone}_sliding_left_sticking"] = int(np.sum(
                    sel & (status_ref == SLIDING) & (status == STICKING)))
                counts[f"{zone}_sliding"] = int(np.sum(sel & (status_ref == SLIDING)))
            plug = zones["plug"]
            counts["plug_rigid"] = rigid_cell_fraction(
                s.x[:nf][plug], s.y[:nf][plug], layers[plug], s.radius[:nf][plug], err[plug],
                weight[plug],
                s.box_length, engines.d, rigid_d)
            r["status"].append(counts)
            Z, Zc = step_coordination(eng.contacts, nf, s.n)
            r["dZ"].append(Z - Z_ref)
            r["dZc"].append(Zc - Zc_ref)
            r["sweeps"].append(dg[0])
            r["visits"].append(dg[DIAGNOSTICS.index("contact_visits")]
                               / dg[DIAGNOSTICS.index("n_solver_contacts")])
            r["ms"].append(1e3 * wall)
            # a step at the sweep cap: with the top zone's polish the sweeps also count the
            # zone's, and a capped step is one that stopped at the cap unpolished
            cap = eng.solver.max_iterations
            r["capped"].append(dg[0] == cap if eng.solver.polish_top_d else dg[0] >= cap)
    n_layers = min(len(v) for v in ref_V)
    V_ref_mean = np.mean([v[:n_layers] for v in ref_V], axis=0)
    R_ref_mean = relative_steps(V_ref_mean)
    # the layers below the surface layer: the analysis drops the top one (sparse), and the
    # differences use layers l and l + 1 below it
    n_diff = n_layers - 2
    # how converged the reference is: its largest Quad and sweeps over the states, and how
    # often it stopped at its cap
    ref_quad_max = float(max(r[DIAGNOSTICS.index("quad")] for r in ref_diag))
    ref_sweeps_max = float(max(r[DIAGNOSTICS.index("iterations")] for r in ref_diag))
    ref_capped = int(sum(r[DIAGNOSTICS.index("iterations")] >= CONVERGED["max_iterations"]
                         for r in ref_diag))
    Z_ref_mean, Zc_ref_mean = (float(v) for v in np.mean(ref_Z, axis=0))
    rows, layer_rows = [], []
    k = len(states)
    for name, r in res.items():
        dV = np.array([a[:n_layers] for a in r["dV"]])
        dR = relative_step_change(V_ref_mean, dV)
        dV = dV / engines.v_unit
        dV_mean, dV_err = dV.mean(0), dV.std(0, ddof=1) / math.sqrt(k)
        layer_rms = np.sqrt(np.mean([a[:n_layers] for a in r["layer_ms"]], axis=0))
        dR_mean, dR_err = dR.mean(0), dR.std(0, ddof=1) / math.sqrt(k)
        worst = int(np.nanargmax(np.abs(dR_mean[:n_diff])))
        rows.append(dict(setting=name, states=k, mean_sweeps=float(np.mean(r["sweeps"])),
                         mean_full_sweep_equivalents=float(np.mean(r["visits"])),
                         capped_steps=int(np.sum(r["capped"])),
                         ms_per_step=float(np.mean(r["ms"])),
                         rms_velocity_error_star=float(np.mean(r["rms"])),
                         max_dDV=float(dR_mean[worst]), max_dDV_err=float(dR_err[worst]),
                         max_dDV_layer=worst,
                         max_dDV_over_cutoff=float(abs(dR_mean[worst]) / cutoff),
                         max_dV_star=float(np.nanmax(np.abs(dV_mean[:n_layers - 1]))),
                         mean_dV_star=float(np.nanmean(dV_mean[:n_layers - 1])),
                         **zone_columns(r["zones"], cell_d),
                         **status_columns(r["status"], rigid_d),
                         Z_ref=Z_ref_mean, dZ_rel=float(np.mean(r["dZ"]) / Z_ref_mean),
                         dZ_rel_err=float(np.std(r["dZ"], ddof=1) / math.sqrt(k) / Z_ref_mean),
                         Zc_ref=Zc_ref_mean, dZc_rel=float(np.mean(r["dZc"]) / Zc_ref_mean),
                         dZc_rel_err=float(np.std(r["dZc"], ddof=1) / math.sqrt(k)
                                           / Zc_ref_mean),
                         reference_quad_max=ref_quad_max, reference_sweeps_max=ref_sweeps_max,
                         reference_capped_states=ref_capped))
        for l in range(n_layers):
            layer_rows.append(dict(setting=name, layer=l, V_ref_star=V_ref_mean[l] / engines.v_unit,
                                   dV_star=dV_mean[l], dV_star_err=dV_err[l],
                                   rms_velocity_error_star=layer_rms[l],
                                   DV_ref=R_ref_mean[l] if l < n_layers - 1 else np.nan,
                                   dDV=dR_mean[l] if l < n_layers - 1 else np.nan,
                                   dDV_err=dR_err[l] if l < n_layers - 1 else np.nan))
    return pd.DataFrame(rows), pd.DataFrame(layer_rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", required=True, help="a finished run's folder (run.h5 in it)")
    p.add_argument("--frame", type=int, default=-1)
    p.add_argument("--settle", type=int, default=500)
    p.add_argument("--states", type=int, default=20)
    p.add_argument("--stride", type=int, default=50)
    p.add_argument("--settings", nargs="+", default=["nncg"],
                   help=f"{SETTING_FORM} (engine_then_and_now.py's names)")
    p.add_argument("--plug-layers", type=int, default=20,
                   help="the top layers counted as the plug zone (default %(default)s)")
    p.add_argument("--cell-d", type=float, default=10.0,
                   help="cell size (d) of the smoothness test (default %(default)s)")
    p.add_argument("--rigid-d", type=float, default=5.0,
                   help="cell size (d) of the rigid-piece fit (default %(default)s)")
    p.add_argument("--out", default=os.path.join("results", "benchmarks"))
    a = p.parse_args(argv)
    for name in a.settings:
        if not SETTING.match(name):
            p.error(f"--settings: unknown setting {name!r} ({SETTING_FORM})")
    if a.states < 2 or a.stride < 1 or a.settle < 0:
        p.error("--states must be >= 2, --stride >= 1, --settle >= 0")
    engines = RunEngines(a.run)
    states = engines.states(a.frame, a.settle, a.states, a.stride)
    summary, layers = compare(engines, states, {n: setting_keys(n) for n in a.settings},
                              a.plug_layers, a.cell_d, a.rigid_d)
    tag = os.path.basename(os.path.abspath(a.run))
    os.makedirs(a.out, exist_ok=True)
    for table, name in ((summary, f"plug_step_error_{tag}.csv"),
                        (layers, f"plug_step_error_{tag}_layers.csv")):
        path = os.path.join(a.out, name)
        if os.path.exists(path):  # rows of other settings kept (same run, states as given)
            old = pd.read_csv(path)
            table = pd.concat([old[~old["setting"].isin(table["setting"])], table],
                              ignore_index=True)
        table.to_csv(path, index=False)
    with pd.option_context("display.width", 220, "display.max_columns", 20):
        print(summary.to_string(index=False))


if __name__ == "__main__":
    main()
