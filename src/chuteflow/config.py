"""Validated parameters of a packing and of a run.

Every parameter is SI (m, s, kg per unit depth, N per unit depth) unless its name says otherwise
(``_deg`` for degrees, ``_d`` for multiples of the mean diameter d). Parameters are built from
plain dictionaries (YAML / JSON / CLI) by :func:`geometry_from_dict` and :func:`run_from_dict`,
which refuse unknown keys and out-of-range values with a :class:`ConfigError` naming the key,
before anything is computed or written.

Two choices the paper leaves open (Sec. II's ℓ_r = k_r d with d "the mean radius"; the Coulomb
threshold of a bonded contact, not stated with Fig. 1b) are parameters here:

``rupture_length_basis``
    ``"diameter"`` (default): ℓ_r = k_r (r_i + r_j), k_r times the mean *diameter* of the pair,
    consistent with d meaning the mean diameter everywhere else in the paper;
    ``"radius"``: ℓ_r = k_r (r_i + r_j)/2, the literal reading of Sec. II.
``friction_threshold``
    ``"shifted"`` (default): |T| ≤ μ (N + F_c) for a bonded contact (μ N otherwise), the Coulomb
    cone shifted with the Signorini graph;
    ``"normal"``: |T| ≤ μ max(N, 0), the plain Coulomb graph of Fig. 1(b) read literally: a
    contact under tension (N < 0, possible only while bonded) carries no friction.
    Measured (330 grains, H = 16 d, θ = 20°, Bo_g = 15, 20000 steps): with ``normal`` the layer
    flows almost as without adhesion (V = 3.0 against 3.2 √(gd) at Bo_g = 0) and no plug forms
    (ΔV/V > 0.015 everywhere); with ``shifted`` it does not flow at all, as eq. (17) with the
    paper's τ_c = 0.12 F_c/d predicts (H_c ≈ 16 d, the whole layer). Only the shifted cone gives
    the macroscopic cohesion the paper reports, so it is the default.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass, field, fields
from typing import Any, Mapping


SWEEP_ORDERS = ("top_down", "bottom_up", "key")
SOLVER_METHODS = ("nlgs", "nncg", "nesterov")
ADHESION_ONSETS = ("contact", "wet_thickness")
OPEN_CONTACT_BOUNDS = ("end_of_step", "next_prediction")
MAX_STEPS = 100_000_000  # 2e4 s of flow at the paper's Δt, 200× the paper's runs
MAX_GRAINS = 10_000_000  # 2000× the paper's 5280 free grains
MAX_LENGTH_D = 100_000.0  # box length in d: 1250× the paper's 80 d (the bottom is one grain per d)


# keys renamed since an earlier version: refused with the new name (config class -> old -> new)
RENAMED = {"SolverConfig": {"theta": "theta_mj"}}
#: solver options that were measured, set aside and removed (their code is at commit 0351b56):
#: each option's keys and the value that turned it off (None: a key that only mattered while
#: the option was on)
REMOVED_SOLVER_OPTIONS = {
    "the slab correction": {"coarse_slab_d": 0.0, "coarse_every": None},
    "skipping open contacts": {"skip_open_every": 0},
    "the plug polish": {"polish_top_d": 0.0, "polish_tol": None, "polish_max_iterations": None,
                        "polish_from_star": None},
}
REMOVED = {"SolverConfig": {k: option for option, keys in REMOVED_SOLVER_OPTIONS.items()
                            for k in keys}}
RENAMED_WHY = {"theta_mj": "the Moreau–Jean θ of the time stepping (the incline angle is "
                           "theta_deg)"}


class ConfigError(ValueError):
    """A parameter is missing, unknown, or out of range. The message names it."""


def merge_config(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict:
    """``base`` with the keys of ``override`` replaced, mappings merged key by key at every
    depth (a run's contact / solver / regime sections over a preset's, ``--set`` values over a
    config file); neither input is modified."""
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge_config(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


# A number as text: YAML 1.1 (PyYAML) reads 1e-5 (no dot) as a string, and Snakemake's --config
# passes every value of a nested mapping as a string ('0.0001'); both are read as numbers.
# Only plain decimal forms count: not inf / nan / 1_000 / 0x10, which stay strings and are refused.
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_INTEGER = re.compile(r"[-+]?\d+")


def number_from_text(value):
    """``value`` as an int or float when it is a str spelling a finite decimal number
    (``"1e-5"``, ``"0.0001"``, ``"5000"``: ints stay ints), else ``value`` unchanged."""
    if isinstance(value, str):
        text = value.strip()
        if _INTEGER.fullmatch(text):
            return int(text)
        if _NUMBER.fullmatch(text):
            return float(text)
    return value


_YAML_WORDS = {"true": True, "True": True, "TRUE": True, "false": False, "False": False,
               "FALSE": False, "null": None, "Null": None, "NULL": None, "~": None}


def scalars_from_text(data, skip=("description",)):
    """A copy of ``data`` (nested mappings and lists) with every str that spells a number, a
    boolean or null read as one (:func:`number_from_text`; true/false, null/~ as YAML 1.2
    reads them): Snakemake's ``--config`` gives every scalar of a nested mapping as a string.
    The values of keys in ``skip`` stay as they are."""
    if isinstance(data, Mapping):
        return {k: (v if k in skip else scalars_from_text(v, skip)) for k, v in data.items()}
    if isinstance(data, list):
        return [scalars_from_text(v, skip) for v in data]
    if isinstance(data, str):
        if data in _YAML_WORDS:
            return _YAML_WORDS[data]
        return number_from_text(data)
    return data


def non_finite_numbers(data, where=""):
    """The dotted paths (``presets.smoke.fits.gdot_max``) of every NaN or infinite float in
    nested mappings and lists."""
    out = []
    if isinstance(data, Mapping):
        for k, v in data.items():
            out += non_finite_numbers(v, f"{where}.{k}" if where else str(k))
    elif isinstance(data, (list, tuple)):
        for i, v in enumerate(data):
            out += non_finite_numbers(v, f"{where}.{i}" if where else str(i))
    elif isinstance(data, float) and not math.isfinite(data):
        out.append(where)
    return out


def close_matches(key: str, known) -> str:
    """' (did you mean X?)' for the known names closest to ``key`` (difflib), or ''."""
    near = difflib.get_close_matches(str(key), [str(k) for k in known], n=3, cutoff=0.6)
    if not near:
        return ""
    return " (did you mean " + " or ".join(repr(n) for n in near) + "?)"


def _check(cond: bool, key: str, msg: str) -> None:
    if not cond:
        raise ConfigError(f"invalid parameter '{key}': {msg}")


def _from_dict(cls, data: Mapping[str, Any] | None, where: str, sections=None):
    """Build ``cls`` from a mapping of scalars (type-checked against the field defaults);
    ``sections`` are already-built sub-configurations passed through."""
    data = dict(data or {})
    sections = sections or {}
    known = {f.name: f for f in fields(cls) if f.name not in sections}
    for old, new in RENAMED.get(cls.__name__, {}).items():
        if old in data:
            raise ConfigError(f"parameter '{old}' in {where} was renamed '{new}': {RENAMED_WHY[new]}")
    removed = sorted(set(data) & set(REMOVED.get(cls.__name__, {})))
    if removed:
        name = removed[0]
        raise ConfigError(
            f"parameter '{name}' in {where} was removed: {REMOVED[cls.__name__][name]} is no "
            "longer a solver option (no preset used it; its code and measurements are at "
            "commit 0351b56). Delete the key")
    unknown = sorted(set(data) - set(known))
    if unknown:
        hints = "; ".join(f"'{k}'{_where_else(k, where) or close_matches(k, known)}"
                          for k in unknown)
        raise ConfigError(
            f"unknown parameter(s) in {where}: {hints} (known: {', '.join(sorted(known))})"
        )
    kwargs = {}
    for name, value in data.items():
        default = known[name].default
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            value = number_from_text(value)
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"invalid parameter '{name}' in {where}: must be a finite "
                                  f"number, got {value!r}")
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ConfigError(f"invalid parameter '{name}': expected true/false, got {value!r}")
        elif isinstance(default, int) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or int(value) != value:
                raise ConfigError(f"invalid parameter '{name}': expected an integer, got "
                                  f"{value!r}{_spelling(value)}")
            value = int(value)
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"invalid parameter '{name}': expected a number, got "
                                  f"{value!r}{_spelling(value)}")
            value = float(value)
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise ConfigError(f"invalid parameter '{name}': expected a string, got {value!r}")
        kwargs[name] = value
    obj = cls(**kwargs, **sections)
    obj.validate()
    return obj


def _spelling(value) -> str:
    """How to write a number that was given as a string that is not one."""
    if isinstance(value, str):
        return " (write a plain decimal number, e.g. 1.0e-5, 0.00001 or 5000)"
    return ""


def _where_else(key: str, where: str) -> str:
    """' (it is a parameter of section X: write X.key)' when ``key`` belongs to another
    section of the configuration, else ''."""
    homes = [name for name, cls in _ALL_SECTIONS.items()
             if name != where and key in {f.name for f in fields(cls)}]
    if not homes:
        return ""
    return " (a parameter of " + " or ".join(f"'{h}': write {h}.{key}" for h in homes) + ")"


@dataclass(frozen=True)
class GeometryConfig:
    """The packing: free grains above a rough bottom of glued grains, periodic in x.

    n_free        number of free grains (paper: 5280)
    length_d      target box length L in mean diameters (paper: ≈ 80); the actual L is the sum
                  of the bottom grains' diameters, laid side by side
    d_mean        mean diameter d (m) (paper: 5e-3)
    size_ratio    d_max / d_min (paper: 1.5); diameters uniform in [d_min, d_max]
    rho           grain density (kg/m³); masses per unit depth m = ρ π r²
    seed          seed of the diameters (numpy PCG64)
    deposit_gravity_factor  gravity during deposition, as a fraction of g (reduced gravity)
    deposit_max_steps, deposit_rest_velocity_star  deposition stops when the largest grain
                  speed is below deposit_rest_velocity_star · √(g d) or after the step limit
    bottom        the glued grains of the rough bottom: "polydisperse" (default; diameters drawn
                  like the free grains') or "monodisperse" (all of diameter d, the paper's
                  "grains with the same diameter d", Sec. II), side by side on one line
    deposit_solver_tol  Quad tolerance of the solver during deposition (only the final, resting
                  packing matters). Measured on 330 grains (L = 20 d): 1e-3 deposits 4.6× faster
                  than 1.666e-4, with φ 0.821 instead of 0.819 and the largest overlap 1.1e-4 d
                  instead of 3.3e-5 d
    """

    n_free: int = 5280
    length_d: float = 80.0
    d_mean: float = 5.0e-3
    size_ratio: float = 1.5
    rho: float = 2600.0
    g: float = 9.8
    seed: int = 1
    deposit_gravity_factor: float = 0.1
    deposit_dt: float = 2.0e-4
    deposit_max_steps: int = 200000
    deposit_rest_velocity_star: float = 1.0e-3
    deposit_solver_tol: float = 1.0e-3
    lattice_spacing_factor: float = 1.02
    bottom: str = "polydisperse"

    @property
    def d_min(self) -> float:
        return 2.0 * self.d_mean / (1.0 + self.size_ratio)

    @property
    def d_max(self) -> float:
        return self.size_ratio * self.d_min

    def validate(self) -> None:
        _check(1 <= self.n_free <= MAX_GRAINS, "n_free",
               f"must be in [1, {MAX_GRAINS:.0e}] (the paper: 5280), got {self.n_free}")
        _check(4.0 <= self.length_d <= MAX_LENGTH_D, "length_d",
               f"must be in [4, {MAX_LENGTH_D:.0e}] diameters (the paper: 80), got "
               f"{self.length_d}")
        _check(self.d_mean > 0, "d_mean", f"must be > 0 m, got {self.d_mean}")
        _check(self.size_ratio >= 1.0, "size_ratio",
               f"d_max/d_min must be ≥ 1 (d_max < d_min is impossible), got {self.size_ratio}")
        _check(self.rho > 0, "rho", f"must be > 0 kg/m³, got {self.rho}")
        _check(self.g > 0, "g", f"must be > 0 m/s², got {self.g}")
        _check(self.seed >= 0, "seed", f"must be ≥ 0, got {self.seed}")
        _check(0 < self.deposit_gravity_factor <= 1, "deposit_gravity_factor",
               f"must be in (0, 1], got {self.deposit_gravity_factor}")
        _check(self.deposit_dt > 0, "deposit_dt", f"must be > 0 s, got {self.deposit_dt}")
        _check(self.deposit_max_steps >= 1, "deposit_max_steps", "must be ≥ 1")
        _check(self.deposit_rest_velocity_star > 0, "deposit_rest_velocity_star", "must be > 0")
        _check(self.deposit_solver_tol > 0, "deposit_solver_tol", "must be > 0")
        _check(self.lattice_spacing_factor >= 1.0, "lattice_spacing_factor", "must be ≥ 1")
        _check(self.bottom in ("polydisperse", "monodisperse"), "bottom",
               f"must be polydisperse or monodisperse, got {self.bottom!r}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def hash(self) -> str:
        return config_hash(self.to_dict())


@dataclass(frozen=True)
class ContactLawConfig:
    """Contact law (Fig. 1 of the paper): Signorini with adhesion, Coulomb friction, Newton
    restitution.

    mu              Coulomb friction coefficient μ_gg at every contact (paper: 0.2)
    e_n, e_t        normal and tangential restitution coefficients (paper: 0)
    bog             granular Bond number Bo_g; F_c = Bo_g m_ij g, m_ij = 2 (1/m_i + 1/m_j)⁻¹
    k_r             rupture length factor, ℓ_r = k_r × (diameter or radius, see module doc)
    adhesion_onset  when a pair is adhesive: "contact" (default, the paper's Sec. II: a bond forms
                    only at actual contact — gap ≤ 0 at the start of the step, or a compressive
                    impulse at the previous step — and survives while that gap is ≤ ℓ_r);
                    "wet_thickness" (LMGC90's IQS_WET_DS_CLB, docs/contact-law.md D1, D2, D4):
                    adhesive whenever the gap at the predicted configuration is ≤ ℓ_r, touched
                    before or not, with no memory
    """

    mu: float = 0.2
    e_n: float = 0.0
    e_t: float = 0.0
    bog: float = 0.0
    k_r: float = 5.0e-4
    rupture_length_basis: str = "diameter"
    friction_threshold: str = "shifted"
    adhesion_onset: str = "contact"

    def validate(self) -> None:
        _check(self.mu >= 0, "mu", f"must be ≥ 0, got {self.mu}")
        _check(0 <= self.e_n <= 1, "e_n", f"must be in [0, 1], got {self.e_n}")
        _check(0 <= self.e_t <= 1, "e_t", f"must be in [0, 1], got {self.e_t}")
        _check(self.bog >= 0, "bog", f"Bo_g must be ≥ 0, got {self.bog}")
        _check(self.k_r >= 0, "k_r", f"must be ≥ 0, got {self.k_r}")
        _check(self.rupture_length_basis in ("diameter", "radius"), "rupture_length_basis",
               f"must be 'diameter' or 'radius', got {self.rupture_length_basis!r}")
        _check(self.adhesion_onset in ADHESION_ONSETS, "adhesion_onset",
               f"must be one of {', '.join(ADHESION_ONSETS)}, got {self.adhesion_onset!r}")
        _check(self.friction_threshold in ("normal", "shifted"), "friction_threshold",
               f"must be 'normal' or 'shifted', got {self.friction_threshold!r}")


@dataclass(frozen=True)
class SolverConfig:
    """Moreau–Jean time stepping and the nonlinear Gauss–Seidel (NLGS) contact solver.

    theta_mj        θ of the Moreau–Jean scheme, in [0.5, 1] (was ``theta``). Default 1: positions advance with
                    the end-of-step velocity (as in Radjai & Richefeu 2009), so the anticipated-gap
                    constraint keeps overlaps from growing at impacts; with θ = 0.5 (LMGC90's
                    usual choice) every impact leaves an overlap ≈ (1 − θ) Δt |u_n|, and keeping
                    the gap closed instead would bounce grains back (restitution 1)
    tol             tolerance on the Quad norm (rms change of local velocities per sweep over the
                    rms of W·r); LMGC90's usual value is 1.666e-4
    max_iterations  sweeps per step at most
    overlap_tol_d   max-norm guard: every contact's constraint violation, converted to a length
                    (θ Δt · (b − u_n)), must be below overlap_tol_d · d_mean at convergence
    relaxation      over/under-relaxation ω of the local impulse update, in (0, 2)
    alert_d         contacts are built for pairs with a gap below alert_d · d_mean
    verlet_skin_d   neighbour lists are rebuilt when a grain has moved more than half this skin
    sweep_order     order of the Gauss–Seidel sweep: "top_down" (by height of the contact point),
                    "bottom_up", or "key" (pair order); the direction alternates every sweep
    threads         numba threads for the run: with strips ≥ 2, the strips are swept in
                    parallel, one thread each (threads beyond strips stay idle); the result does
                    not depend on threads (engine.solver, "Strips")
    strips          the sweep is split into this many vertical strips of the box, in [1, 64]
                    (default 1: one serial sweep); contacts within a strip are swept strip by
                    strip, those across strips after them. Changes the sweep order, so the
                    result within the tolerance; 2 strips cost ≈ 5 % more sweeps
    open_contact_bound  the Signorini bound of a contact open at the predicted configuration
                    (gap g_m > 0): "end_of_step" (default), u_n⁺ ≥ −g_m/(θ Δt), so that the gap
                    at the end of the step is ≥ 0; "next_prediction", u_n⁺ ≥ −g_m/Δt, LMGC90's
                    (docs/contact-law.md, D3), so that the next step's predicted gap is ≥ 0. The
                    two coincide at θ = 1
    method          the contact solver: "nncg" (default; the nonsmooth nonlinear conjugate
                    gradient of Silcowitz, Niebe & Erleben 2010 over symmetric Gauss–Seidel
                    sweeps) or "nlgs" (nonlinear Gauss–Seidel, LMGC90's, the reference); both
                    stop on the same test (tol, overlap_tol_d), see engine.solver. At the same
                    tol, nncg stops closer to the converged solution in 2–3× fewer sweeps
                    (benchmarks/step_accuracy.py, README "Speed"); or "nesterov" (the same
                    sweep pair with Nesterov's momentum and an adaptive restart instead of
                    nncg's conjugate direction; engine.solver, docs/results.md)
    """

    theta_mj: float = 1.0
    tol: float = 1.666e-4
    max_iterations: int = 1000
    min_iterations: int = 2
    overlap_tol_d: float = 1.0e-4
    relaxation: float = 1.0
    alert_d: float = 0.05
    verlet_skin_d: float = 0.5
    sweep_order: str = "top_down"
    threads: int = 1
    method: str = "nncg"
    open_contact_bound: str = "end_of_step"
    strips: int = 1

    def validate(self) -> None:
        _check(0.5 <= self.theta_mj <= 1.0, "theta_mj",
               f"must be in [0.5, 1], got {self.theta_mj}")
        _check(self.tol > 0, "tol", f"must be > 0, got {self.tol}")
        _check(self.max_iterations >= 1, "max_iterations", "must be ≥ 1")
        _check(1 <= self.min_iterations <= self.max_iterations, "min_iterations",
               "must be in [1, max_iterations]")
        _check(self.overlap_tol_d > 0, "overlap_tol_d", "must be > 0")
        _check(0 < self.relaxation < 2, "relaxation", f"must be in (0, 2), got {self.relaxation}")
        _check(self.alert_d > 0, "alert_d", "must be > 0")
        _check(self.verlet_skin_d > 0, "verlet_skin_d", "must be > 0")
        _check(self.threads >= 1, "threads", "must be ≥ 1")
        _check(isinstance(self.strips, int) and 1 <= self.strips <= 64, "strips",
               f"must be an integer in [1, 64], got {self.strips!r}")
        _check(self.open_contact_bound in OPEN_CONTACT_BOUNDS, "open_contact_bound",
               f"must be one of {', '.join(OPEN_CONTACT_BOUNDS)}, got "
               f"{self.open_contact_bound!r}")
        _check(self.method in SOLVER_METHODS, "method",
               f"must be one of {', '.join(SOLVER_METHODS)}, got {self.method!r}")
        _check(self.sweep_order in SWEEP_ORDERS, "sweep_order",
               f"must be one of {', '.join(SWEEP_ORDERS)}, got {self.sweep_order!r}")


@dataclass(frozen=True)
class RegimeConfig:
    """Rule that classifies a run from its recorded mean velocity V(t) (see engine.regime).

    Times are in units of √(H/g), velocities in √(g d). The rule compares the means of V over
    adjacent windows taken back from the last frame (engine.regime states it in full).
    window_star          length of those windows
    no_flow_velocity_star  V below this (mean of the last window) is "no flow"
    steady_rel_change    a relative change of the window mean between the last two windows
                         below this is "steady"; above and rising is "accelerating"
    min_time_star        no early or precision stop before this time
    accelerating_velocity_star  a run faster than this and still rising stops as accelerating
    early_stop           stop a run once its regime is certain: no flow over two windows, or
                         accelerating (a rise above steady_rel_change over two successive
                         windows that is not slowing down, i.e. the second rise is at least 0.9
                         of the first, as under a constant acceleration — a fixed part of the
                         rule — or V above accelerating_velocity_star)
    target_rel_error     precision stop (0: off): a steady run stops once the time means of V
                         and of the contact count over [average_from_star, t] both have a
                         relative standard error ≤ this (engine.regime, "Precision stop")
    average_from_star    start of the time average of the precision stop; the workflow sets it
                         to the preset's steady_window_start_star, where the analysis starts
    end_star             the run ends at the first frame with t* ≥ this (0: none, the run goes
                         to n_steps or an early stop); the workflow sets it to the end of a
                         campaign block's window_star: the paper's appendix averages "the last
                         moments of the flow", t* ∈ [100, 120], so its runs end at 120
    """

    window_star: float = 20.0
    no_flow_velocity_star: float = 0.01
    steady_rel_change: float = 0.05
    min_time_star: float = 200.0
    accelerating_velocity_star: float = 200.0
    early_stop: bool = True
    target_rel_error: float = 0.0
    average_from_star: float = 0.0
    end_star: float = 0.0

    def validate(self) -> None:
        for k in ("window_star", "no_flow_velocity_star", "steady_rel_change", "min_time_star",
                  "accelerating_velocity_star"):
            _check(getattr(self, k) > 0, k, f"must be > 0, got {getattr(self, k)}")
        for k in ("target_rel_error", "average_from_star", "end_star"):
            _check(getattr(self, k) >= 0, k, f"must be ≥ 0, got {getattr(self, k)}")


@dataclass(frozen=True)
class RunConfig:
    """One simulation on a packing: tilt, contact law, solver, duration and recording.

    theta_deg       inclination θ in degrees, in (0, 90)
    dt              time step Δt (s) (paper: 2e-4)
    n_steps         number of steps (paper: 5e5)
    record_every    record a frame every this many steps (paper: 500)
    checkpoint_every  write a restart checkpoint every this many steps (a multiple of
                    record_every)
    """

    theta_deg: float = 20.0
    dt: float = 2.0e-4
    n_steps: int = 500000
    record_every: int = 500
    checkpoint_every: int = 50000
    contact: ContactLawConfig = field(default_factory=ContactLawConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    regime: RegimeConfig = field(default_factory=RegimeConfig)

    def validate(self) -> None:
        _check(0 < self.theta_deg < 90, "theta_deg", f"must be in (0°, 90°), got {self.theta_deg}")
        _check(self.dt > 0, "dt", f"Δt must be > 0 s, got {self.dt}")
        _check(1 <= self.n_steps <= MAX_STEPS, "n_steps",
               f"must be in [1, {MAX_STEPS:.0e}] (the paper runs 5e5), got {self.n_steps}")
        _check(self.record_every >= 1, "record_every", f"must be ≥ 1, got {self.record_every}")
        _check(self.checkpoint_every >= 1 and self.checkpoint_every % self.record_every == 0,
               "checkpoint_every",
               f"must be a positive multiple of record_every ({self.record_every}), "
               f"got {self.checkpoint_every}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def hash(self) -> str:
        return config_hash(self.to_dict())


@dataclass(frozen=True)
class HealthConfig:
    """Thresholds of a run's numerical health: not part of a run's identity (not in its
    configuration or hash), so changing them reruns no simulation, only the verdicts.

    Measured by :func:`chuteflow.analysis.health.run_health` from the run file's per-step
    diagnostics; a run beyond any of them is *unfit*: its scalar table says so (column ``fit``),
    the CLI exits non-zero, the fits leave it out and name it. Values from the stress benchmark
    (benchmarks/stress.py; README "Stress": 330 and 1320 grains, the paper's Δt and beyond):

    max_overlap_d       largest overlap of any contact, in d. Measured worst at the paper's Δt
                        1.2e-2 d (ten grains crossing the boundary at 50 √(g d)), 5.3e-2 d at
                        Δt × 5 on the 64 d layer; Δt × 50 on the smoke layer gives 0.62 d.
                        0.1 d: twice the worst measured scene
    max_capped_fraction fraction of the steps that end at the sweep cap (solver.max_iterations).
                        Measured: 9–27 % in the flowing scenes at 64 d from rest, 40 % at Δt × 5,
                        ≤ 0.15 % on the 16 d layer. 0.5: above every measured scene
    max_residual        the largest per-step residual (the solver's max norm of the last sweep's
                        change, relative to the rms of W·r). Measured (the time-step scan below,
                        ten scenes, Δt up to × 50, capped steps included): at most 2.1e-3; a
                        solve stopped after 2–3 sweeps (tol = inf) leaves 0.76. 0.25: 100× the
                        measured, a third of a solve that did not start to converge
    dt_warn_ratio, dt_refuse_ratio  the step's distance scale √(g H) Δt / d (H the layer's
                        height: the speed of a grain falling over the layer, times Δt, in d),
                        checked before a run starts (:func:`check_time_step`): above
                        dt_warn_ratio a warning, above dt_refuse_ratio a refusal. The paper:
                        0.071 (H = 64 d), the quick layer 0.035, the smoke layer 0.023.
                        Measured, the stress benchmark: 0.177 (Δt × 5, 16 d) overlaps 3.6e-4 d;
                        0.354 (Δt × 5, 64 d) 5.3e-2 d and 40 % of the steps at the sweep cap.
                        A time-step scan on the smoke layer (H = 7 d, 60 grains, 0.4 s from
                        rest at (24°, 0) and (22°, 5); docs/guarantees.md): up to 0.47
                        (Δt = 4e-3 s) the largest overlap stays ≤ 1.3e-3 d and ≤ 2 % of the
                        steps reach the cap; at 1.17 (Δt = 1e-2 s, × 50) 0.29 d and 48 %.
                        Warning above 0.18 (beyond it the 64 d layer degrades), refusal above
                        0.5 (beyond every scene measured healthy)
    """

    max_overlap_d: float = 0.1
    max_capped_fraction: float = 0.5
    max_residual: float = 0.25
    dt_warn_ratio: float = 0.18
    dt_refuse_ratio: float = 0.5

    def validate(self) -> None:
        for k in ("max_overlap_d", "max_residual", "dt_warn_ratio", "dt_refuse_ratio"):
            _check(getattr(self, k) > 0, k, f"must be > 0, got {getattr(self, k)}")
        _check(0 < self.max_capped_fraction <= 1, "max_capped_fraction",
               f"must be in (0, 1], got {self.max_capped_fraction}")
        _check(self.dt_warn_ratio <= self.dt_refuse_ratio, "dt_warn_ratio",
               f"must be ≤ dt_refuse_ratio ({self.dt_refuse_ratio}), got {self.dt_warn_ratio}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def health_from_dict(data: Mapping[str, Any] | None) -> HealthConfig:
    """Build and validate a :class:`HealthConfig`; unknown keys are refused."""
    return _from_dict(HealthConfig, data, "health")


def time_step_ratio(dt: float, d_mean: float, g: float, height: float) -> float:
    """√(g H) Δt / d: how far, in mean diameters d, a grain moving at the speed of a fall over
    the layer's height H goes in one step (Δt in s, d and H in m, g in m/s²)."""
    return math.sqrt(g * height) * dt / d_mean


def check_time_step(dt: float, d_mean: float, g: float, height: float,
                    health: HealthConfig | None = None) -> str | None:
    """Refuse (ConfigError naming dt) a time step beyond ``health.dt_refuse_ratio``; return a
    warning line for one beyond ``health.dt_warn_ratio``, else None (see :class:`HealthConfig`;
    units as :func:`time_step_ratio`)."""
    health = health or HealthConfig()
    ratio = time_step_ratio(dt, d_mean, g, height)
    safe = health.dt_warn_ratio * d_mean / math.sqrt(g * height)
    if ratio > health.dt_refuse_ratio:
        raise ConfigError(
            f"invalid parameter 'dt': Δt = {dt:g} s is unsafe for grains of d = {d_mean:g} m on "
            f"a layer of H = {height / d_mean:.3g} d: a grain falling over the layer moves "
            f"{ratio:.3g} d a step (√(g H) Δt / d), beyond the refusal limit "
            f"{health.dt_refuse_ratio:g} (health.dt_refuse_ratio); take Δt ≤ {safe:.3g} s")
    if ratio > health.dt_warn_ratio:
        return (f"warning: Δt = {dt:g} s moves a falling grain {ratio:.3g} d a step "
                f"(√(g H) Δt / d), beyond the measured safe {health.dt_warn_ratio:g} "
                f"(health.dt_warn_ratio); expect large overlaps; Δt ≤ {safe:.3g} s is safe")
    return None


_SECTIONS = {"contact": ContactLawConfig, "solver": SolverConfig, "regime": RegimeConfig}
# every section, by the dotted name a CLI --set or a config file writes it with
_ALL_SECTIONS = {"geometry": GeometryConfig, "run": RunConfig, "health": HealthConfig, "run.contact": ContactLawConfig,
                 "run.solver": SolverConfig, "run.regime": RegimeConfig}


def geometry_from_dict(data: Mapping[str, Any] | None) -> GeometryConfig:
    """Build and validate a :class:`GeometryConfig`; unknown keys are refused."""
    return _from_dict(GeometryConfig, data, "geometry")


def run_from_dict(data: Mapping[str, Any] | None) -> RunConfig:
    """Build and validate a :class:`RunConfig` with its ``contact``, ``solver`` and ``regime``
    sections (each a mapping); unknown keys are refused at every level."""
    data = dict(data or {})
    sections = {}
    for name, cls in _SECTIONS.items():
        value = data.pop(name, None)
        if value is not None and not isinstance(value, Mapping):
            raise ConfigError(f"invalid parameter '{name}': expected a mapping")
        sections[name] = _from_dict(cls, value, f"run.{name}")
    return _from_dict(RunConfig, data, "run", sections)


def drop_removed_solver_keys(solver: dict) -> dict:
    """Remove, in place, the keys of the solver options that were removed (REMOVED_SOLVER_KEYS)
    where they hold their off value, as in the configuration of every run written while the
    options existed (their steps are those of the solver without them). A removed option set
    on stays, for run_from_dict to refuse. Returns ``solver``."""
    for keys in REMOVED_SOLVER_OPTIONS.values():
        off = all(solver.get(k, v) == v for k, v in keys.items() if v is not None)
        if off:
            for k in keys:
                solver.pop(k, None)
    return solver


def drop_inert_solver_keys(solver: dict) -> dict:
    """Remove, in place, the solver keys that do not change a run's steps: ``threads`` (the
    result does not depend on it) and the removed options' keys at their off values
    (:func:`drop_removed_solver_keys`), so that a run keeps its hash and its tracked parameters
    whether its configuration was written before or after their removal. Returns it."""
    solver.pop("threads", None)
    return drop_removed_solver_keys(solver)


def config_hash(data: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON (sorted keys, floats in repr) of a configuration."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=float)
    return hashlib.sha256(text.encode()).hexdigest()

