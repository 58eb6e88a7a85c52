"""Snakemake adapter: the regime of one run of a phase-boundary search, as JSON.

The regime is the one the run file records (the regime rule of chuteflow.engine.regime, with its
early stops); with it, what the tables show of the run: its end t* (√(H/g)), the mean velocity
V* (√(gd)) over its last frame, the column area φH/d of its packing (chuteflow.boundaries).
"""
import json
import math
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import h5py  # noqa: E402
import numpy as np  # noqa: E402

from chuteflow.boundaries import column_area_d  # noqa: E402

sm = snakemake  # noqa: F821
with h5py.File(sm.input[0], "r") as f:
    a = f.attrs
    t_unit = math.sqrt(float(a["height"]) / float(a["g"]))
    v_unit = math.sqrt(float(a["g"]) * float(a["d_mean"]))
    time = f["frames/time"][()]
    vx = f["frames/vx"][-1] if len(time) else np.array([np.nan])
    out = dict(
        stage=sm.wildcards.stage, geometry=sm.wildcards.geometry, seed=int(sm.wildcards.seed),
        bog=float(a["bog"]), theta_deg=float(a["theta_deg"]), regime=str(a["regime"]),
        regime_reason=str(a["regime_reason"]), stopped_early=bool(a["stopped_early"]),
        stop_reason=str(a["stop_reason"]), n_steps_done=int(a["n_steps_done"]),
        t_end_star=float(time[-1] / t_unit) if len(time) else 0.0,
        V_end_star=float(np.mean(vx) / v_unit),
        H_over_d=float(a["height"]) / float(a["d_mean"]),
        phiH_d=column_area_d(f["grains/radius"][()], int(a["n_free"]), float(a["L"]),
                             float(a["d_mean"])),
        config_hash=str(a["config_hash"]), run=sm.input[0],
    )
with open(sm.output[0], "w") as fh:
    json.dump(out, fh, indent=1, sort_keys=True)
print(json.dumps(out, sort_keys=True))
