"""Snakemake adapter: the per-run tables of one run (chuteflow.analysis).

See workflow/rules/analyse.smk for which runs are measured; the others get a scalar row with
their regime, the reason and NaN measurements, and header-only profile/correlation/PDF tables.
"""
import json
import math
import sys
from pathlib import Path

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow.analysis import (TIME_SERIES_UNITS, Frames, RunAnalysis,  # noqa: E402
                                check_run_identity, velocity_time_series, write_run_tables)
from chuteflow.analysis.plug import DEFAULT_CUTOFFS  # noqa: E402
from chuteflow.analysis.surface import surface_grains  # noqa: E402

sm = snakemake  # noqa: F821
out = sm.output
meta = dict(sm.params.meta)
settings = dict(sm.params.analysis)
regimes = settings.pop("regimes", ["steady"])
cutoffs = [float(c) for c in settings.pop("cutoffs", DEFAULT_CUTOFFS)]
path = sm.input.run

# the file must be the run it stands for (θ, Bo_g, e), before anything is written
a = check_run_identity(path, meta["theta_deg"], meta["bog"], meta["e"])
H, g, d = float(a["height"]), float(a["g"]), float(a["d_mean"])
t_unit = math.sqrt(H / g)
v_unit = math.sqrt(g * d)
ident = dict(theta_deg=meta["theta_deg"], Bo_g=meta["bog"], run_id=meta["run_id"],
             geometry=meta["geometry"], study=meta["study"], e=meta["e"],
             start=meta.get("start_from") or "rest",
             regime=a["regime"], regime_reason=a["regime_reason"],
             stopped_early=bool(a["stopped_early"]), n_steps_done=int(a["n_steps_done"]),
             config_hash=str(a["config_hash"]),
             H_packing_star=H / d)

# ---- time series V(t), every run
series = velocity_time_series(path)
series.to_csv(out.timeseries, index=False)
time_s = series["t_s"].to_numpy()
Path(out.timeseries + ".json").write_text(json.dumps({
    "table": "mean velocity of the free grains at each recorded frame",
    "units": TIME_SERIES_UNITS, "run": ident, "source": path}, indent=2))

# ---- snapshot of the last frame with its surface grains, every run
last = Frames.from_h5(path, t_min=float(time_s[-1]))
surf = surface_grains(last)[0]
snap = pd.DataFrame({"x_star": np.mod(last.x[0], last.L) / d, "y_star": last.y[0] / d,
                     "r_star": last.radius / d, "glued": False, "surface": surf,
                     "vx_star": last.vx[0] / v_unit})
glued = pd.DataFrame({"x_star": last.x_fixed / d, "y_star": last.y_fixed / d,
                      "r_star": last.r_fixed / d, "glued": True, "surface": False, "vx_star": 0.0})
pd.concat([snap, glued], ignore_index=True).to_csv(out.snapshot, index=False)
Path(out.snapshot + ".json").write_text(json.dumps({
    "table": "grains of the last recorded frame (surface: chuteflow.analysis.surface rule)",
    "units": {"x_star": "d", "y_star": "d", "r_star": "d", "vx_star": "sqrt(g d)"},
    "L_star": last.L / d, "H_star": H / d, "t_star": float(time_s[-1]) / t_unit,
    "run": ident, "source": path}, indent=2))

# ---- measurements over the steady window
PROFILE_COLS = ["y_star", "y_over_H", "n_samples", "V_star", "V_star_err", "phi", "phi_err",
                "gdot_star", "I", "dV_over_V", "P_over_star", "tau_over_star"]

note = None
w0, w1 = sm.params.window_star  # sqrt(H/g); w1 None = the end of the run
t_min = float(w0) * t_unit
t_max = None if w1 is None else float(w1) * t_unit
if a["regime"] not in regimes:
    note = f"not analysed: regime {a['regime']} not in {regimes}"
else:
    try:
        frames = Frames.from_h5(path, t_min=t_min, t_max=t_max)
        ra = RunAnalysis(cutoffs=cutoffs, **settings).compute(frames)
    except ValueError as exc:
        note = f"not analysed: {exc}"

prefix = str(Path(out.scalars).parent / "run")
if note is None:
    write_run_tables(ra, frames, prefix, extra=dict(ident, analysed=True, analysis_note=""),
                     source_path=path)
    print(f"{meta['run_id']}: analysed {ra.meta['n_frames']} frames from t = "
          f"{ra.meta['t_start_star']:.1f} sqrt(H/g)")
else:
    row = dict(**ident, analysed=False,
               analysis_note=note)
    for k in RunAnalysis.scalar_names(cutoffs):
        row[k] = float("nan")
        row[k + "_err"] = float("nan")
    row.update({k: float("nan") for k in RunAnalysis.DIAGNOSTIC_SCALARS})
    pd.DataFrame([row]).to_csv(out.scalars, index=False)
    side = {"table": "per-run scalars", "analysed": False, "note": note, "run": ident,
            "source": path, "window_star": [w0, w1]}
    Path(out.scalars + ".json").write_text(json.dumps(side, indent=2))
    for name, cols in (("profiles", PROFILE_COLS),
                       ("correlation", ["r_star", "K_over_d2", "K_over_K1d", "n_pairs"]),
                       ("eta_pdf", ["eta_star", "pdf", "gaussian_fit"])):
        pd.DataFrame(columns=cols).to_csv(out[name], index=False)
        Path(out[name] + ".json").write_text(json.dumps(side, indent=2))
    print(f"{meta['run_id']}: {note}")
