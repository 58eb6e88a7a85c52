"""Per-run measurements in the paper's normalisations (freud-style: settings in the
constructor, ``compute(...)`` returns self, results as properties).

Units: lengths / d, velocities / √(g d), shear rates / √(g/d), stresses / (m g/d) with the 2D
grain mass m = ρ π d²/4, times / √(H/g). See each module for its conventions:

* :mod:`.frames`    — :class:`Frames` (arrays of a steady window) and the HDF5 reader;
* :mod:`.profiles`  — layer profiles V, φ, γ̇, P, τ (overburden and Love–Weber), I, H;
* :mod:`.plug`      — ΔV/V, Y_c, H_c, u_max, u_slip, γ̇_b;
* :mod:`.surface`   — surface grains, η, σ, K(r), l_x;
* :mod:`.contacts`  — Z, Z_c;
* :mod:`chuteflow.stats` — τ_int, block bootstrap, too-short-window checks (shared with the
  engine's precision stop);
* :mod:`.run`       — :class:`RunAnalysis`, everything with errors;
* :mod:`.tables`    — CSV + JSON sidecar output.
"""
from ..stats import bootstrap_error, integrated_autocorr_time
from .contacts import Coordination
from .frames import Frames, Units, check_run_identity
from .plug import BottomSlip, PlugAnalysis
from .profiles import LayerProfiles
from .run import RunAnalysis
from .surface import SurfaceRoughness
from .tables import TIME_SERIES_UNITS, read_table, velocity_time_series, write_run_tables

__all__ = ["Frames", "Units", "check_run_identity", "LayerProfiles", "PlugAnalysis",
           "BottomSlip",
           "SurfaceRoughness", "Coordination", "RunAnalysis", "write_run_tables", "read_table",
           "bootstrap_error", "integrated_autocorr_time"]
