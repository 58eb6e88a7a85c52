"""Coordination numbers Z and Z_c (Sec. V D).

Per frame t, with N_p = n_free (free grains only) and the recorded contacts of that frame (the
run file records only contacts carrying a force or a bond):

The paper (Sec. V D): "Z = 2N_contact/N_p, where N_contact refers to the time-averaged contact
number for each flow and N_p to the total number of grains"; it says neither how a contact with
the glued bottom counts nor whether a bonded contact without force does. The
workflow's ``analysis.coordination`` chooses (``glued``, ``adhesive`` below); the effect,
measured on the quick and deep_steady runs: ±1.4 % on Z for the bottom, and Z_c 1.09 (pulling)
against 2.79 (bonded) (benchmarks/definitions.py, docs/results.md).

* N_ff(t): contacts between two free grains; N_fg(t): contacts of a free grain with a glued grain.
* ``glued="per_grain"`` (default): Z(t) = (2 N_ff + N_fg) / N_p, the mean number of contacts per
  free grain (a free–glued contact belongs to one free grain only). This is 2 N_c / N_p with
  N_c = N_ff + N_fg / 2. ``glued="full"``: Z = 2 (N_ff + N_fg)/N_p (every contact counted twice);
  ``glued="exclude"``: Z = 2 N_ff / N_p.
* Z_c(t): the same count restricted to adhesive contacts. ``adhesive="tensile"`` (default): the
  normal force is tensile, fn < 0 (the adhesion is actually pulling); ``adhesive="bonded"``: the
  bond flag is set (a bond may carry a compressive force). Both are always available as
  ``Zc_t`` (per the option) and ``Z_bonded_t``/``Z_tensile_t``.
* Reported: the time mean and the time standard deviation (ddof = 0; the paper's error bars)
  of each series; the block-bootstrap error of the mean is computed by :mod:`.run`.
"""
from __future__ import annotations

import numpy as np

from .frames import Frames

__all__ = ["Coordination"]

_W = {"per_grain": 1.0, "full": 2.0, "exclude": 0.0}


class Coordination:
    """Z and Z_c time series and statistics (module docstring for the conventions).

    Properties after :meth:`compute`: ``Z_t``, ``Zc_t``, ``Z_tensile_t``, ``Z_bonded_t`` (F,);
    ``Z``, ``Z_std``, ``Zc``, ``Zc_std``; ``n_contacts_t`` (F,) raw recorded contact counts.
    """

    def __init__(self, glued: str = "per_grain", adhesive: str = "tensile"):
        if glued not in _W:
            raise ValueError(f"glued must be one of {sorted(_W)}, got {glued!r}")
        if adhesive not in ("tensile", "bonded"):
            raise ValueError(f"adhesive must be 'tensile' or 'bonded', got {adhesive!r}")
        self.glued, self.adhesive = glued, adhesive

    def compute(self, frames: Frames):
        if not frames.has_contacts:
            raise ValueError("Coordination needs the contact arrays (offset, i, j, fn, ...)")
        F, n = frames.n_frames, frames.n_free
        cf = frames.contact_frame
        wall = frames.j >= n
        wt = np.where(wall, _W[self.glued], 2.0)

        def series(sel):
            return np.bincount(cf[sel], wt[sel], F) / n

        allc = np.ones(cf.size, bool)
        self.n_contacts_t = np.bincount(cf, None, F)
        self.Z_t = series(allc)
        self.Z_tensile_t = series(frames.fn < 0)
        self.Z_bonded_t = series(frames.bonded)
        self.Zc_t = self.Z_tensile_t if self.adhesive == "tensile" else self.Z_bonded_t
        self.Z, self.Z_std = float(self.Z_t.mean()), float(self.Z_t.std())
        self.Zc, self.Zc_std = float(self.Zc_t.mean()), float(self.Zc_t.std())
        return self
