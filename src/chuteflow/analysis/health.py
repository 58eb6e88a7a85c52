"""A run's numerical health from its per-step diagnostics, and the run file's integrity.

Three measures, from ``diagnostics/`` of the run file (docs/run-format.md), so that every run
file has them, whatever version of chuteflow made it:

* ``largest_overlap_d``: the largest overlap of any contact at the end of any step, in d
  (``diagnostics/largest_overlap`` (m) over ``d_mean``);
* ``capped_fraction``: the fraction of the steps whose sweep count reached the solver's cap
  (``diagnostics/iterations`` ≥ ``solver.max_iterations`` of ``config_json``);
* ``largest_residual``: the largest per-step residual (``diagnostics/residual``: the max norm of
  the last sweep's change of local velocity over the rms of W·r, dimensionless), over the steps
  where it is finite (it is +inf on a step whose impulses are all zero but still change).

A run beyond any threshold of :class:`chuteflow.config.HealthConfig`, or with a non-finite
overlap (a NaN state), is *unfit* (``fit`` False) and ``health_note`` says why.

:func:`verify_run_file` reads every dataset of a run file, so that each HDF5 chunk's Fletcher32
checksum is checked; a dataset that cannot be read is a :class:`RunFileError` naming the file and
the dataset.
"""
from __future__ import annotations

import json
import math

import numpy as np

from ..config import HealthConfig, health_from_dict

__all__ = ["RunFileError", "HEALTH_COLUMNS", "health_measures", "run_health",
           "verify_run_file", "read_dataset"]

#: the health columns of a run's scalar table, with their units
HEALTH_COLUMNS = {"largest_overlap_d": "d", "capped_fraction": "1", "largest_residual": "1",
                  "fit": "bool", "health_note": "text"}


class RunFileError(ValueError):
    """A run file, or one of its datasets, cannot be read (damaged or truncated). The message
    names the file and the dataset."""


def read_dataset(f, name, sel=()):
    """``f[name][sel]``; an unreadable dataset (an HDF5 checksum or decompression failure, a
    truncated file) is a :class:`RunFileError` naming the file and the dataset."""
    try:
        return f[name][sel]
    except (OSError, KeyError, RuntimeError) as exc:
        raise RunFileError(f"{f.filename}: dataset '{name}' cannot be read ({exc}); the run "
                           f"file is damaged: make the run again (delete the file and rerun)"
                           ) from exc


def _as_health(health) -> HealthConfig:
    if health is None:
        return HealthConfig()
    if isinstance(health, HealthConfig):
        return health
    return health_from_dict(health)


def health_measures(largest_overlap, iterations, residual, d_mean: float, max_iterations: int,
                    health=None) -> dict:
    """The health columns (:data:`HEALTH_COLUMNS`) from per-step arrays: ``largest_overlap``
    (m), ``iterations`` (sweeps), ``residual`` (1); ``d_mean`` (m); the solver's
    ``max_iterations``; ``health`` a :class:`HealthConfig` (or its dict; None: the defaults)."""
    h = _as_health(health)
    ov = np.asarray(largest_overlap, dtype=float)
    it = np.asarray(iterations, dtype=float)
    res = np.asarray(residual, dtype=float)
    notes = []
    if ov.size and not np.all(np.isfinite(ov)):
        notes.append(f"non-finite overlap at {int(np.sum(~np.isfinite(ov)))} steps (a NaN "
                     f"state)")
    fin = ov[np.isfinite(ov)]
    overlap_d = float(fin.max() / d_mean) if fin.size else 0.0
    capped = float(np.mean(it >= max_iterations)) if it.size else 0.0
    rfin = res[np.isfinite(res)]
    resid = float(rfin.max()) if rfin.size else 0.0
    if overlap_d > h.max_overlap_d:
        notes.append(f"largest overlap {overlap_d:.3g} d > {h.max_overlap_d:g} "
                     f"(health.max_overlap_d)")
    if capped > h.max_capped_fraction:
        notes.append(f"{100 * capped:.3g} % of the steps at the sweep cap {max_iterations} > "
                     f"{100 * h.max_capped_fraction:g} % (health.max_capped_fraction)")
    if resid > h.max_residual:
        notes.append(f"largest residual {resid:.3g} > {h.max_residual:g} (health.max_residual)")
    return {"largest_overlap_d": overlap_d, "capped_fraction": capped,
            "largest_residual": resid, "fit": not notes,
            "health_note": "; ".join(notes)}


def run_health(path, health=None) -> dict:
    """The health columns of the run file ``path`` (see the module docstring), computed from its
    ``diagnostics/`` datasets; a dataset that cannot be read is a :class:`RunFileError`."""
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise RunFileError(f"{path}: cannot open the run file ({exc})") from exc
    with f:
        d = float(f.attrs["d_mean"])
        cfg = json.loads(f.attrs["config_json"]) if "config_json" in f.attrs else {}
        cap = int(cfg.get("run", {}).get("solver", {}).get("max_iterations", 1000))
        arrays = {}
        for name in ("largest_overlap", "iterations", "residual"):
            if f"diagnostics/{name}" not in f:
                raise RunFileError(f"{path}: dataset 'diagnostics/{name}' is missing (run "
                                   f"format v1)")
            arrays[name] = read_dataset(f, f"diagnostics/{name}", ())
    return health_measures(arrays["largest_overlap"], arrays["iterations"], arrays["residual"],
                           d, cap, health)


def verify_run_file(path, values_per_read: int = 1 << 22) -> None:
    """Read every dataset of the run file ``path`` (about ``values_per_read`` values at a time,
    32 MB of float64), so that
    every chunk's checksum is checked: a damaged file is a :class:`RunFileError` naming the
    file and the first dataset that fails, before any table is written."""
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise RunFileError(f"{path}: cannot open the run file ({exc}); it is damaged or "
                           f"truncated: make the run again (delete the file and rerun)") from exc
    names = []
    with f:
        f.visititems(lambda name, obj: names.append(name)
                     if isinstance(obj, h5py.Dataset) else None)
        for name in names:
            ds = f[name]
            if ds.shape == () or ds.ndim == 0:
                read_dataset(f, name, ())
                continue
            n = ds.shape[0]
            step = max(1, int(values_per_read) // max(1, int(np.prod(ds.shape[1:]))))
            for start in range(0, max(n, 1), step):
                read_dataset(f, name, np.s_[start:min(start + step, n)])

