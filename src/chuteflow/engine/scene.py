"""The scene (grains and their state) and the stepping object that lifts the numba kernels.

Units: SI per unit depth — positions m, velocities m/s, angles rad, masses kg/m (m = ρ π r²),
moments of inertia kg·m (I = m r²/2), forces N/m.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numba
import numpy as np

from ..config import SOLVER_METHODS, SWEEP_ORDERS, ContactLawConfig, SolverConfig
from .solver import (DIAGNOSTICS, N_DIAG, ContactLaw, Contacts, Grains, NeighbourList, Solver,
                     State, Stepping, advance)


def _empty_neighbour_list() -> NeighbourList:
    """A neighbour list the next step rebuilds (engine.solver.NeighbourList)."""
    return NeighbourList(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0),
                         np.zeros(0), 0.0, np.zeros(0), np.zeros(1), np.zeros(4))


def set_threads(threads: int) -> None:
    """Run the solver's parallel strips on ``threads`` numba threads (at most NUMBA_NUM_THREADS).

    With more than one thread, OpenMP's wait policy is set to PASSIVE unless the environment
    already sets ``OMP_WAIT_POLICY``: between the ~170 parallel sweeps of a step the idle thread
    then sleeps instead of spinning. Measured on a 2-core VM (docs/results.md, "Two threads,
    measured again in a developed flow"): with the spinning default two threads gave no gain in
    a developed flow at 5280 grains, with PASSIVE 1.05–1.4×. The policy is read when numba
    starts its threads, i.e. at the first call of this function in a process; the result never
    depends on it."""
    if threads > 1:
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


@dataclass
class Scene:
    """Grains 0 … n_free−1 are free; the others are glued (never move, infinite inertia).

    Arrays have shape (N,). ``box_length`` is the period L (m) in x; positions are wrapped into
    [0, L). ``rho`` (kg/m³) sets masses m = ρ π r² per unit depth.
    """

    x: np.ndarray
    y: np.ndarray
    radius: np.ndarray
    n_free: int
    box_length: float
    rho: float = 2600.0
    angle: np.ndarray = None
    vx: np.ndarray = None
    vy: np.ndarray = None
    omega: np.ndarray = None

    def __post_init__(self):
        n = len(self.x)
        self.x = np.ascontiguousarray(self.x, dtype=np.float64) % self.box_length
        self.y = np.ascontiguousarray(self.y, dtype=np.float64).copy()
        self.radius = np.ascontiguousarray(self.radius, dtype=np.float64)
        for name in ("angle", "vx", "vy", "omega"):
            v = getattr(self, name)
            v = np.zeros(n) if v is None else np.ascontiguousarray(v, dtype=np.float64).copy()
            setattr(self, name, v)
        if not (len(self.y) == len(self.radius) == n):
            raise ValueError("x, y and radius must have the same length")
        if not 0 <= self.n_free <= n:
            raise ValueError(f"n_free must be in [0, {n}], got {self.n_free}")
        if np.any(self.radius <= 0):
            raise ValueError("every radius must be > 0")
        self.vx[self.n_free:] = 0.0
        self.vy[self.n_free:] = 0.0
        self.omega[self.n_free:] = 0.0

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def mass(self) -> np.ndarray:
        """m = ρ π r² (kg/m), for every grain (glued ones too: it enters m_ij of eq. 1)."""
        return self.rho * math.pi * self.radius**2

    @property
    def inv_mass(self) -> np.ndarray:
        inv = 1.0 / self.mass
        inv[self.n_free:] = 0.0
        return inv

    @property
    def inv_inertia(self) -> np.ndarray:
        inv = 2.0 / (self.mass * self.radius**2)
        inv[self.n_free:] = 0.0
        return inv


@dataclass
class ContactState:
    """Contacts of the last step, sorted by key i·N + j (i < j).

    pn, pt: impulses (N·s/m) over the last step; bonded: adhesive bond active;
    nx, ny: unit normal from j to i; gap: gap (m) at the start of the last step.
    """

    key: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    pn: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pt: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bonded: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint8))
    nx: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ny: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gap: np.ndarray = field(default_factory=lambda: np.zeros(0))


class ContactDynamics:
    """Moreau–Jean / NLGS integrator of a :class:`Scene` (see :mod:`chuteflow.engine.solver`).

    Parameters
    ----------
    scene : Scene — modified in place by :meth:`step`.
    gravity : (gx, gy) in m/s² (the incline frame: g (sin θ, −cos θ)).
    dt : time step (s).
    contact, solver : the contact law and solver settings.
    g_abs : |g| (m/s²) entering F_c = Bo_g m_ij g (default: the norm of ``gravity``).
    """

    def __init__(self, scene: Scene, gravity, dt: float, contact: ContactLawConfig,
                 solver: SolverConfig, d_ref: float | None = None, g_abs: float | None = None):
        self.scene = scene
        self.gx, self.gy = float(gravity[0]), float(gravity[1])
        self.dt = float(dt)
        self.contact = contact
        self.solver = solver
        self.g_abs = float(g_abs) if g_abs is not None else math.hypot(self.gx, self.gy)
        self.d_ref = float(d_ref) if d_ref is not None else 2.0 * float(np.mean(scene.radius))
        self.contacts = ContactState()
        self._nlist = _empty_neighbour_list()  # built on the first step
        self.n_rebuilds = 0
        self._mass = scene.mass
        self._inv_mass = scene.inv_mass
        self._inv_inertia = scene.inv_inertia
        c = contact
        self._rupture_factor = c.k_r if c.rupture_length_basis == "diameter" else 0.5 * c.k_r

    # below this many contacts a strip, starting the threads costs more than the sweep saves;
    # the result does not depend on it (the strips share no grain)
    parallel_min_contacts = 500

    def step(self, n_steps: int = 1) -> np.ndarray:
        """Advance ``n_steps`` steps; returns the (n_steps, len(DIAGNOSTICS)) diagnostics."""
        s, c, v = self.scene, self.contact, self.solver
        diag = np.zeros((n_steps, N_DIAG))
        if v.threads > 1:
            set_threads(v.threads)
        else:
            # numba's threading layer started before the kernel runs, even on one thread: the
            # kernel holds the parallel strip sweep, and an engine compiled with one
            # specialisation of that sweep, loaded from the on-disk cache into a process whose
            # threading layer was never started, crashed (segmentation fault) on its first
            # step (measured on the solver before its split). Starting it changes no result.
            numba.get_num_threads()
        contacts, nlist, nreb = advance(
            State(s.x, s.y, s.angle, s.vx, s.vy, s.omega),
            Grains(s.radius, self._mass, self._inv_mass, self._inv_inertia, s.n_free,
                   s.box_length),
            ContactLaw(c.mu, c.e_n, c.e_t, c.bog, self.g_abs, self._rupture_factor,
                       c.friction_threshold == "shifted", c.adhesion_onset == "wet_thickness",
                       v.open_contact_bound == "next_prediction"),
            Stepping(self.gx, self.gy, self.dt, v.theta_mj, v.alert_d * self.d_ref,
                     v.verlet_skin_d * self.d_ref),
            Solver(v.tol, v.max_iterations, v.min_iterations, v.overlap_tol_d * self.d_ref,
                   v.relaxation, SWEEP_ORDERS.index(v.sweep_order),
                   SOLVER_METHODS.index(v.method), v.strips,
                   self.parallel_min_contacts * v.strips if v.threads > 1 else 2 ** 62),
            Contacts(*(getattr(self.contacts, k) for k in
                       ("key", "pn", "pt", "bonded", "nx", "ny", "gap"))),
            self._nlist, n_steps, diag, 0,
        )
        self._nlist = nlist
        self.contacts = ContactState(*contacts)
        self.n_rebuilds += nreb
        return diag

    def contact_table(self, active_only: bool = True) -> dict:
        """The last step's contacts as arrays i, j, fn, ft (N/m), nx, ny, gap (m), bonded.

        fn > 0 compressive, < 0 adhesive; ``active_only`` keeps contacts that carry a force or a
        bond (those counted in Z).
        """
        cs = self.contacts
        n = self.scene.n
        i = cs.key // n
        j = cs.key % n
        keep = np.ones(len(i), dtype=bool)
        if active_only:
            keep = (cs.pn != 0) | (cs.pt != 0) | (cs.bonded != 0)
        return {
            "i": i[keep].astype(np.int32), "j": j[keep].astype(np.int32),
            "fn": cs.pn[keep] / self.dt, "ft": cs.pt[keep] / self.dt,
            "nx": cs.nx[keep], "ny": cs.ny[keep], "gap": cs.gap[keep],
            "bonded": cs.bonded[keep].astype(bool),
        }

    # --- restart support: everything the next step depends on ---
    def get_state(self) -> dict:
        s, cs = self.scene, self.contacts
        return {
            "x": s.x.copy(), "y": s.y.copy(), "angle": s.angle.copy(), "vx": s.vx.copy(),
            "vy": s.vy.copy(), "omega": s.omega.copy(), "c_key": cs.key.copy(),
            "c_pn": cs.pn.copy(), "c_pt": cs.pt.copy(), "c_bonded": cs.bonded.copy(),
        }

    def set_state(self, st: dict) -> None:
        s = self.scene
        for name in ("x", "y", "angle", "vx", "vy", "omega"):
            getattr(s, name)[:] = st[name]
        self.contacts = ContactState(
            np.asarray(st["c_key"], dtype=np.int64), np.asarray(st["c_pn"], dtype=np.float64),
            np.asarray(st["c_pt"], dtype=np.float64), np.asarray(st["c_bonded"], dtype=np.uint8))
        self._nlist = _empty_neighbour_list()  # a rebuild; contacts do not depend on it


__all__ = ["Scene", "ContactState", "ContactDynamics", "DIAGNOSTICS"]
