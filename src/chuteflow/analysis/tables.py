"""Per-run tables: scalars as a one-row CSV, profiles as a CSV (one row per layer), each with a
JSON sidecar (``<csv>.json``) holding units, conventions and provenance (input file sha256, steady
window, chuteflow version). Both CSVs read with plain ``pandas.read_csv``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .frames import Frames, file_sha256

__all__ = ["write_run_tables", "read_table", "velocity_time_series", "SCALAR_UNITS",
           "PROFILE_COLUMN_UNITS"]

SCALAR_UNITS = {
    "H_star": "d", "phi_bulk": "1", "u_max_star": "sqrt(g d)", "u_slip_star": "sqrt(g d)",
    "gdot_b_star": "sqrt(g/d)", "lambda_slip_star": "d", "I_mid": "1", "sigma_eta_star": "d",
    "l_x_star": "d", "Z": "1", "Zc": "1", "Z_bonded": "1", "Z_std": "1", "Zc_std": "1",
    "V_half_change": "1", "V_drift_sigma": "standard errors",
    "sigma_half_change": "1", "sigma_drift_sigma": "standard errors",
    "theta_deg": "deg", "Bo_g": "1",
    "largest_overlap_d": "d", "capped_fraction": "1", "largest_residual": "1",
}
PROFILE_COLUMN_UNITS = {
    "y_star": "d (above the layer origin)", "y_over_H": "1", "n_samples": "count",
    "V_star": "sqrt(g d)", "V_star_err": "sqrt(g d)", "Vy_star": "sqrt(g d)", "phi": "1",
    "phi_err": "1", "gdot_star": "sqrt(g/d)", "I": "1", "dV_over_V": "1",
}

CONVENTIONS = {
    "layers": "thickness d (d_mean); origin y0 = mean over glued grains of (y + r); layer l is "
              "y0 + l d <= y < y0 + (l+1) d; grain centres below y0 count in layer 0",
    "phi": "exact disk-strip intersection areas of free grains / (L d)",
    "P_over, tau_over": "eq. (2) with measured phi: rho g (cos, sin) theta * integral_y^inf phi",
    "Love-Weber": "sigma = (1/(L d)) [sum_c f_i<-j (x) (x_i - x_j) * fraction of branch y-extent in "
                  "layer + sum_p m delta v (x) delta v]; compression positive; P_lw = sigma_yy, "
                  "tau_lw = -sigma_xy",
    "I": "d gdot / sqrt(P_over / rho)",
    "H": "height where phi (interpolated between layer centres) last drops below phi_bulk/2; "
         "phi_bulk = mean phi over layer centres in [0.25 H, 0.75 H]",
    "Y_c": "dV/V_l = (V_{l+1}-V_l)/V_l placed at y=(l+1)d for l <= l_s-2 (l_s = ceil(H/d)-1, the "
           "sparse surface layer); Y_c = start of the uppermost run of |dV/V| < cutoff that reaches "
           "l_s-2, linearly interpolated from the last difference above the cutoff; no such run: "
           "H_c = 0; every difference below: Y_c = d; H_c = H - Y_c (chuteflow.analysis.plug)",
    "u_max": "V of the second-to-last layer below the surface layer ceil(H/d)-1",
    "surface": "grains visible from above (no higher grain covers their centre line); a grain "
               "farther than 0.25 d from every other free grain (in flight) neither counts nor "
               "hides the grains below it (chuteflow.analysis.surface); eta = y - mean y of the "
               "frame's surface grains",
    "K(r)": "eq. (16), r = k d, window |r - r_ij| < d/2, periodic horizontal distance",
    "l_x": "first r where K/K(1d) < 0.1, linear interpolation",
    "Z": "(2 N_ff + N_fg)/N_free per frame (default); Zc: contacts with fn < 0 (default)",
    "errors": "circular moving-block bootstrap; block length = ceil(block_factor * max tau_int) "
              "of the driver series; *_err = std of replicates",
    "stress unit": "m g / d with m = rho pi d^2 / 4",
    "time unit": "sqrt(H/g) with the measured H",
}


def _clean(v):
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def _provenance(frames: Frames, analysis, source_path=None) -> dict:
    from chuteflow import __version__

    src = source_path or frames.source
    prov = {"chuteflow_version": __version__, "input_file": str(src) if src else None,
            "input_sha256": file_sha256(src) if src and Path(src).exists() else None,
            "run_chuteflow_version": frames.attrs.get("chuteflow_version"),
            "config_hash": frames.attrs.get("config_hash"),
            "regime": frames.attrs.get("regime"),
            "n_frames_in_file": frames.attrs.get("n_frames_in_file")}
    prov["window"] = {k: analysis.meta[k] for k in ("n_frames", "t_start_s", "t_end_s",
                                                   "t_start_star", "t_end_star", "duration_star")}
    return prov


def write_run_tables(analysis, frames: Frames, out_prefix, extra: dict | None = None,
                     source_path=None) -> dict:
    """Write ``<prefix>_scalars.csv`` (+ ``.json``) and ``<prefix>_profiles.csv`` (+ ``.json``).

    ``analysis`` is a computed :class:`chuteflow.analysis.run.RunAnalysis`; ``extra`` adds
    identifying columns (e.g. ``theta_deg``, ``Bo_g``, ``run_id``) to the scalar row.
    Returns the four paths."""
    import pandas as pd

    out_prefix = Path(out_prefix)
    out_prefix.parent.mkdir(parents=True, exist_ok=True)
    row = {"theta_deg": math.degrees(frames.theta)}
    bog = frames.attrs.get("bog")
    if bog is not None:
        row["Bo_g"] = bog
    row.update(extra or {})
    row.update(analysis.scalars)
    row["window_start_star"] = analysis.meta["t_start_star"]  # analysed frames, in sqrt(H/g)
    row["window_end_star"] = analysis.meta["t_end_star"]
    row.update({"block_length_frames": analysis.meta["block_length_frames"],
                "n_frames": analysis.meta["n_frames"]})
    sc_csv = out_prefix.with_name(out_prefix.name + "_scalars.csv")
    pr_csv = out_prefix.with_name(out_prefix.name + "_profiles.csv")
    pd.DataFrame([row]).to_csv(sc_csv, index=False)
    units = {}
    for k in row:
        base = k[:-4] if k.endswith("_err") else k
        if base in SCALAR_UNITS:
            units[k] = SCALAR_UNITS[base]
        elif base.startswith(("Yc_star_", "Hc_star_")):
            units[k] = "d"
        elif base.startswith("Hc_over_H_"):
            units[k] = "1"
    prov = _provenance(frames, analysis, source_path)
    meta = {"table": "per-run scalars", "units": units, "conventions": CONVENTIONS,
            "provenance": prov, "analysis": analysis.meta,
            "columns_note": "<name>_err = block-bootstrap standard error of <name>; "
                            "Z_std, Zc_std = time standard deviation; V_half_change, "
                            "V_drift_sigma = drift of the mean velocity between the halves of "
                            "the window, relative and in standard errors (chuteflow.stats."
                            "half_drift; |V_drift_sigma| > 2: the flow is still changing); "
                            "sigma_half_change, sigma_drift_sigma = the same for the surface "
                            "grains' rms height per frame (|sigma_drift_sigma| > 2: the "
                            "roughness is still changing and sigma_eta_star_err understates "
                            "its uncertainty)"}
    Path(str(sc_csv) + ".json").write_text(json.dumps(_clean(meta), indent=2))

    cols = {k: np.asarray(v) for k, v in analysis.profiles.items() if np.ndim(v) == 1}
    first = ["y_star", "y_over_H", "n_samples", "V_star", "V_star_err", "phi", "phi_err",
             "gdot_star", "I", "dV_over_V"]
    order = [c for c in first if c in cols] + sorted(c for c in cols if c not in first)
    pd.DataFrame({c: cols[c] for c in order}).to_csv(pr_csv, index=False)
    punits = {c: PROFILE_COLUMN_UNITS.get(c, "m g / d" if c.endswith("_star") else "1")
              for c in order}
    pmeta = {"table": "layer profiles (one row per layer of thickness d)", "units": punits,
             "conventions": CONVENTIONS, "provenance": prov,
             "scalars": {k: analysis.scalars.get(k) for k in ("H_star", "phi_bulk")}}
    Path(str(pr_csv) + ".json").write_text(json.dumps(_clean(pmeta), indent=2))
    paths = {"scalars_csv": sc_csv, "scalars_json": Path(str(sc_csv) + ".json"),
             "profiles_csv": pr_csv, "profiles_json": Path(str(pr_csv) + ".json")}
    surf = getattr(analysis, "surface", None)
    if surf is not None:
        k_csv = out_prefix.with_name(out_prefix.name + "_correlation.csv")
        pd.DataFrame({"r_star": surf.r_star, "K_over_d2": surf.K_star2,
                      "K_over_K1d": surf.K_norm,
                      "n_pairs": surf.pairs_per_distance}).to_csv(k_csv, index=False)
        Path(str(k_csv) + ".json").write_text(json.dumps(_clean({
            "table": "surface two-point correlation K(r), eq. (16)",
            "units": {"r_star": "d", "K_over_d2": "d^2", "K_over_K1d": "1", "n_pairs": "count"},
            "conventions": {k: CONVENTIONS[k] for k in ("surface", "K(r)", "l_x")},
            "l_x_star": analysis.scalars.get("l_x_star"), "provenance": prov}), indent=2))
        c, dens, gfit = surf.pdf
        e_csv = out_prefix.with_name(out_prefix.name + "_eta_pdf.csv")
        pd.DataFrame({"eta_star": c, "pdf": dens, "gaussian_fit": gfit}).to_csv(e_csv, index=False)
        Path(str(e_csv) + ".json").write_text(json.dumps(_clean({
            "table": "PDF of the surface fluctuation eta, eq. (15), with its Gaussian fit",
            "units": {"eta_star": "d", "pdf": "1/d", "gaussian_fit": "1/d"},
            "fit": {"eta_mean_star": surf.eta_mean_star, "sigma_star": surf.sigma_star,
                    "method": "maximum-likelihood Gaussian: mean and population standard "
                              "deviation (scipy.stats.norm.fit's arithmetic)",
                    "n_samples": int(surf.eta_star.size)},
            "provenance": prov}), indent=2))
        paths.update(correlation_csv=k_csv, eta_pdf_csv=e_csv)
    return paths


#: units of the columns of :func:`velocity_time_series`
TIME_SERIES_UNITS = {"t_s": "s", "t_star": "sqrt(H/g), H of the packing", "V_star": "sqrt(g d)",
                     "V_over_sqrt_gH": "sqrt(g H)"}


def velocity_time_series(path):
    """V(t), the mean x-velocity of the free grains at every recorded frame of a run file, as a
    table (columns TIME_SERIES_UNITS): time in s and in √(H/g) (H the packing's height, the
    run's ``height`` attribute), V in √(g d) and in √(g H). Reads only frames/time and
    frames/vx."""
    import h5py
    import pandas as pd

    with h5py.File(path, "r") as f:
        a = f.attrs
        H, g, d = float(a["height"]), float(a["g"]), float(a["d_mean"])
        time_s = f["frames/time"][()]
        vx = f["frames/vx"][()]
    V = vx.mean(axis=1) if vx.size else np.zeros(len(time_s))
    return pd.DataFrame({"t_s": time_s, "t_star": time_s / math.sqrt(H / g),
                         "V_star": V / math.sqrt(g * d), "V_over_sqrt_gH": V / math.sqrt(g * H)})


def read_table(csv_path):
    """(DataFrame, sidecar dict) of a table written by :func:`write_run_tables`."""
    import pandas as pd

    return pd.read_csv(csv_path), json.loads(Path(str(csv_path) + ".json").read_text())
