"""The tables of one run: what the workflow's ``analyse`` rule and ``chuteflow analyse`` write.

:func:`analyse_run` writes ``<dir>/run_<name>.csv`` (+ ``.json`` sidecars) for ``name`` in
:data:`RUN_TABLES`. Every run gets all of them: the time series V(t) and the last-frame
snapshot always; a run whose regime is not in ``regimes``, or whose window is too short for a
block-bootstrap error, gets its scalar row with the regime, the reason (``analysis_note``) and
NaN measurements, and header-only profile, correlation and PDF tables. Every scalar row holds
the run's numerical health (:mod:`.health`: ``largest_overlap_d``, ``capped_fraction``,
``largest_residual``, ``fit``, ``health_note``).

A run file that cannot be read (a damaged chunk, a truncated file) is never a "not analysed"
row: it is a :class:`.health.RunFileError` naming the file and the dataset, raised before any
table is written (:func:`.health.verify_run_file` reads every dataset first).

Units: the tables' (lengths / d, velocities / √(g d), times / √(H/g), H of the packing).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .frames import Frames, check_run_identity
from .health import HEALTH_COLUMNS, RunFileError, run_health, verify_run_file
from .plug import DEFAULT_CUTOFFS
from .run import RunAnalysis
from .surface import surface_grains
from .tables import TIME_SERIES_UNITS, velocity_time_series, write_run_tables

__all__ = ["RUN_TABLES", "PROFILE_COLS", "analyse_run", "meta_from_file",
           "analysis_settings_from_dict"]

REGIMES = ("no_flow", "steady", "accelerating", "undetermined")
#: the analysis section's keys (as the workflow's schema has them) and their kinds
ANALYSIS_KEYS = {"regimes": "regimes", "cutoffs": "cutoffs", "min_frames": "int",
                 "min_blocks": "int", "n_boot": "int", "seed": "int", "block_factor": "float",
                 "coordination": "mapping", "plug": "mapping"}


def analysis_settings_from_dict(data) -> dict:
    """The analysis section (regimes, cutoffs, min_frames, min_blocks, n_boot, seed,
    block_factor, coordination, plug), checked: an unknown key is refused with the closest known
    one, every number must be finite and in range, and the settings are those
    :class:`.run.RunAnalysis` accepts. A ValueError names the key."""
    from ..config import close_matches, number_from_text

    data = dict(data or {})
    out = {}
    for key, value in data.items():
        kind = ANALYSIS_KEYS.get(key)
        if kind is None:
            raise ValueError(f"unknown parameter in analysis: '{key}'"
                             f"{close_matches(key, ANALYSIS_KEYS)} (known: "
                             f"{', '.join(sorted(ANALYSIS_KEYS))})")
        if kind == "regimes":
            if not isinstance(value, list) or any(v not in REGIMES for v in value):
                raise ValueError(f"invalid parameter 'analysis.regimes': a list of "
                                 f"{', '.join(REGIMES)}, got {value!r}")
        elif kind == "cutoffs":
            if not isinstance(value, list) or not value:
                raise ValueError(f"invalid parameter 'analysis.cutoffs': a list of numbers in "
                                 f"(0, 1), got {value!r}")
            value = [number_from_text(v) for v in value]
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < 1
                   for v in value):  # NaN fails 0 < v
                raise ValueError(f"invalid parameter 'analysis.cutoffs': every cutoff must be a "
                                 f"finite number in (0, 1), got {value!r}")
        elif kind in ("int", "float"):
            value = number_from_text(value)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or (kind == "int" and int(value) != value):
                raise ValueError(f"invalid parameter 'analysis.{key}': expected a finite "
                                 f"{'integer' if kind == 'int' else 'number'}, got {value!r}")
            low = {"min_frames": 2, "min_blocks": 1, "n_boot": 2, "seed": 0}.get(key)
            if (low is not None and value < low) or (key == "block_factor" and value <= 0):
                raise ValueError(f"invalid parameter 'analysis.{key}': must be "
                                 f"{'> 0' if low is None else f'≥ {low}'}, got {value!r}")
            value = int(value) if kind == "int" else float(value)
        elif not isinstance(value, dict):
            raise ValueError(f"invalid parameter 'analysis.{key}': expected a mapping, got "
                             f"{value!r}")
        out[key] = value
    settings = {k: v for k, v in out.items() if k not in ("regimes", "cutoffs")}
    try:
        RunAnalysis(cutoffs=out.get("cutoffs", DEFAULT_CUTOFFS), **settings)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"invalid analysis settings: {exc}") from None
    return out

RUN_TABLES = ["scalars", "profiles", "correlation", "eta_pdf", "timeseries", "snapshot"]
PROFILE_COLS = ["y_star", "y_over_H", "n_samples", "V_star", "V_star_err", "phi", "phi_err",
                "gdot_star", "I", "dV_over_V", "P_over_star", "tau_over_star"]


def meta_from_file(path, run_id=None) -> dict:
    """What the workflow knows of a run (run_id, geometry, study, theta_deg, bog, e,
    start_from), read from the run file's attributes: for a run made outside the workflow.
    ``run_id``: default the name of the file's directory when the file is ``run.h5``, else
    the file's stem."""
    import h5py

    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise RunFileError(f"{path}: cannot open the run file ({exc})") from exc
    with f:
        a = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    for k in ("theta_deg", "bog", "e_n"):
        if k not in a:
            raise RunFileError(f"{path}: attribute '{k}' is missing (not a chuteflow run file)")
    if run_id is None:
        run_id = path.parent.name if path.name == "run.h5" and path.parent.name else path.stem
    return dict(run_id=run_id, geometry="", study="campaign", theta_deg=float(a["theta_deg"]),
                bog=float(a["bog"]), e=float(a["e_n"]),
                start_from=None if a.get("start", "rest") == "rest"
                else f"run {a.get('start_from_hash', '')}")


def _outputs(out) -> dict:
    """{table name: csv path}: ``out`` a mapping of them or a directory (run_<name>.csv)."""
    if isinstance(out, (str, Path)):
        return {name: str(Path(out) / f"run_{name}.csv") for name in RUN_TABLES}
    missing = [n for n in RUN_TABLES if n not in out]
    if missing:
        raise ValueError(f"analyse_run: outputs missing for {missing}")
    return {n: str(out[n]) for n in RUN_TABLES}


def analyse_run(path, out, meta=None, analysis=None, window_star=(0.0, None), health=None,
                check_identity=True) -> dict:
    """Write the tables of one run (see the module docstring); returns its scalar row.

    path         the run file (docs/run-format.md)
    out          a directory (tables ``run_<name>.csv`` in it) or {name: csv path}
    meta         run_id, geometry, study, theta_deg (deg), bog, e, start_from; None: from the
                 file (:func:`meta_from_file`, and no identity check)
    analysis     the workflow's analysis section: regimes (default [steady]), cutoffs, and the
                 :class:`.run.RunAnalysis` settings
    window_star  [start, end] of the analysed window in √(H/g) (H of the packing; end None:
                 the end of the run)
    health       :class:`chuteflow.config.HealthConfig` or its dict (None: the defaults)
    """
    import pandas as pd

    path = str(path)
    outs = _outputs(out)
    verify_run_file(path)  # every chunk's checksum, before anything is written
    if meta is None:
        meta = meta_from_file(path)
        check_identity = False
    meta = dict(meta)
    settings = dict(analysis or {})
    regimes = settings.pop("regimes", ["steady"])
    cutoffs = [float(c) for c in settings.pop("cutoffs", DEFAULT_CUTOFFS)]
    settings.pop("health", None)
    RunAnalysis(cutoffs=cutoffs, **settings)  # bad settings refused before anything is written
    if check_identity:  # the file must be the run it stands for (θ, Bo_g, e)
        a = check_run_identity(path, meta["theta_deg"], meta["bog"], meta["e"])
    else:
        a = check_run_identity(path, meta["theta_deg"], meta["bog"])
    H, g, d = float(a["height"]), float(a["g"]), float(a["d_mean"])
    t_unit = math.sqrt(H / g)
    v_unit = math.sqrt(g * d)
    ident = dict(theta_deg=meta["theta_deg"], Bo_g=meta["bog"], run_id=meta["run_id"],
                 geometry=meta.get("geometry", ""), study=meta.get("study", "campaign"),
                 e=meta["e"], start=meta.get("start_from") or "rest",
                 regime=a["regime"], regime_reason=a["regime_reason"],
                 stopped_early=bool(a["stopped_early"]), n_steps_done=int(a["n_steps_done"]),
                 config_hash=str(a["config_hash"]), H_packing_star=H / d)
    ident.update(run_health(path, health))
    for name in outs.values():
        Path(name).parent.mkdir(parents=True, exist_ok=True)

    # ---- time series V(t), every run
    series = velocity_time_series(path)
    series.to_csv(outs["timeseries"], index=False)
    time_s = series["t_s"].to_numpy()
    Path(outs["timeseries"] + ".json").write_text(json.dumps({
        "table": "mean velocity of the free grains at each recorded frame",
        "units": TIME_SERIES_UNITS, "run": ident, "source": path}, indent=2))

    # ---- snapshot of the last frame with its surface grains, every run
    last = Frames.from_h5(path, t_min=float(time_s[-1]))
    surf = surface_grains(last)[0]
    snap = pd.DataFrame({"x_star": np.mod(last.x[0], last.L) / d, "y_star": last.y[0] / d,
                         "r_star": last.radius / d, "glued": False, "surface": surf,
                         "vx_star": last.vx[0] / v_unit})
    glued = pd.DataFrame({"x_star": last.x_fixed / d, "y_star": last.y_fixed / d,
                          "r_star": last.r_fixed / d, "glued": True, "surface": False,
                          "vx_star": 0.0})
    pd.concat([snap, glued], ignore_index=True).to_csv(outs["snapshot"], index=False)
    Path(outs["snapshot"] + ".json").write_text(json.dumps({
        "table": "grains of the last recorded frame (surface: chuteflow.analysis.surface rule)",
        "units": {"x_star": "d", "y_star": "d", "r_star": "d", "vx_star": "sqrt(g d)"},
        "L_star": last.L / d, "H_star": H / d, "t_star": float(time_s[-1]) / t_unit,
        "run": ident, "source": path}, indent=2))

    # ---- measurements over the steady window
    note = None
    w0, w1 = window_star
    t_min = float(w0) * t_unit
    t_max = None if w1 is None else float(w1) * t_unit
    if a["regime"] not in regimes:
        note = f"not analysed: regime {a['regime']} not in {regimes}"
    else:
        try:
            frames = Frames.from_h5(path, t_min=t_min, t_max=t_max)
            ra = RunAnalysis(cutoffs=cutoffs, **settings).compute(frames)
        except RunFileError:
            raise
        except ValueError as exc:  # a window too short for an error: said in the row
            note = f"not analysed: {exc}"

    if note is None:
        prefix = str(Path(outs["scalars"]).parent / "run")
        write_run_tables(ra, frames, prefix, extra=dict(ident, analysed=True, analysis_note=""),
                         source_path=path)
        row = pd.read_csv(outs["scalars"]).iloc[0].to_dict()
        print(f"{meta['run_id']}: analysed {ra.meta['n_frames']} frames from t = "
              f"{ra.meta['t_start_star']:.1f} sqrt(H/g)")
    else:
        row = dict(**ident, analysed=False, analysis_note=note)
        for k in RunAnalysis.scalar_names(cutoffs):
            row[k] = float("nan")
            row[k + "_err"] = float("nan")
        row.update({k: float("nan") for k in RunAnalysis.DIAGNOSTIC_SCALARS})
        pd.DataFrame([row]).to_csv(outs["scalars"], index=False)
        side = {"table": "per-run scalars", "analysed": False, "note": note, "run": ident,
                "units": {k: u for k, u in HEALTH_COLUMNS.items()},
                "source": path, "window_star": [w0, w1]}
        Path(outs["scalars"] + ".json").write_text(json.dumps(side, indent=2))
        for name, cols in (("profiles", PROFILE_COLS),
                           ("correlation", ["r_star", "K_over_d2", "K_over_K1d", "n_pairs"]),
                           ("eta_pdf", ["eta_star", "pdf", "gaussian_fit"])):
            pd.DataFrame(columns=cols).to_csv(outs[name], index=False)
            Path(outs[name] + ".json").write_text(json.dumps(side, indent=2))
        print(f"{meta['run_id']}: {note}")
    if not ident["fit"]:
        print(f"{meta['run_id']}: numerically unfit: {ident['health_note']}")
    return row
