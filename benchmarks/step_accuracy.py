"""Accuracy of one step's solution against the converged one, for each solver setting.

From a common flowing state (benchmarks/flow_states.py), the reference solver (NLGS, default
tolerance) advances ``--states`` × ``--stride`` steps; every ``--stride`` steps the state is kept.
From each kept state, one step is solved by every setting and by a converged reference (NNCG,
Quad < 1e-10, overlap guard 1e-10 d, up to 200000 sweeps), and the end-of-step velocities are
compared: rms and max over the free grains of |v − v_ref| in √(gd) (ω r counted with v). This
is the solver's own error, free of the statistical noise of a flow average: it says how far from
the solution of the same discrete problem each setting stops. Two signed errors say whether a
setting errs one way: the mean over the free grains of vx − vx_ref (in √(gd)) and the relative
error of the free grains' kinetic energy (translation + rotation), each averaged over the states
with its standard error (a bias shows as a mean several standard errors from zero).

    python -m benchmarks.step_accuracy --case 330,20,22,0,10
    python -m benchmarks.step_accuracy --case 1320,20,20,0,5 --states 5
    python -m benchmarks.step_accuracy --case 1320,20,20,0,5 --settings nncg_tol1.666e-04 nncg_tol1e-04

Writes results/benchmarks/step_accuracy_<case>.csv (one row per setting) and prints it.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd

from chuteflow.config import SolverConfig

from .common import parser
from .flow_states import flowing_state, make_engine, packing_for
from .timing import timed_steps

SETTINGS = {
    "nlgs_tol1.666e-04": dict(method="nlgs", tol=1.666e-4),
    "nlgs_tol1e-03": dict(method="nlgs", tol=1e-3),
    "nlgs_tol1e-05": dict(method="nlgs", tol=1e-5, max_iterations=20000),
    "nncg_tol1.666e-04": dict(method="nncg", tol=1.666e-4),
    "nncg_tol1e-03": dict(method="nncg", tol=1e-3),
    "nncg_tol1e-05": dict(method="nncg", tol=1e-5, max_iterations=20000),
    "nncg_tol1e-04": dict(method="nncg", tol=1e-4),
}
CONVERGED = dict(method="nncg", tol=1e-10, overlap_tol_d=1e-10, max_iterations=200000)


def _velocities(eng):
    s = eng.scene
    nf = s.n_free
    return np.c_[s.vx[:nf], s.vy[:nf], s.omega[:nf] * s.radius[:nf]]


def _kinetic(eng, v):
    """Kinetic energy (J/m) of the free grains with velocities v = (vx, vy, ω r)."""
    s = eng.scene
    nf = s.n_free
    m = s.mass[:nf]
    return float(np.sum(0.5 * m * (v[:, 0] ** 2 + v[:, 1] ** 2) + 0.25 * m * v[:, 2] ** 2))


def main(argv=None):
    p = parser(__doc__, out="", what="output folder")
    p.add_argument("--case", default="330,20,22,0,10",
                   help="n_free,L/d,theta,bog,develop_star (default %(default)s)")
    p.add_argument("--states", type=int, default=10)
    p.add_argument("--stride", type=int, default=20)
    p.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS),
                   help="the settings to compare (default: all)")
    a = p.parse_args(argv)
    settings = {name: SETTINGS[name] for name in a.settings}
    n, length, theta, bog, dev = (float(v) for v in a.case.split(","))
    n = int(n)
    packing = packing_for(n, length)
    v_unit = math.sqrt(packing.geometry.g * packing.geometry.d_mean)
    traj = make_engine(packing, theta, bog, SolverConfig(method="nlgs"))
    traj.set_state(flowing_state(n, length, theta, bog, dev))
    states = []
    for _ in range(a.states):
        traj.step(a.stride)
        states.append(traj.get_state())
    results = {name: [] for name in settings}
    for st in states:
        ref = make_engine(packing, theta, bog, SolverConfig(**CONVERGED))
        ref.set_state(st)
        d = ref.step(1)[0]
        v_ref = _velocities(ref)
        for name, kw in settings.items():
            eng = make_engine(packing, theta, bog, SolverConfig(**kw))
            diag, wall = timed_steps(eng, st, 1)
            dg = diag[0]
            v = _velocities(eng)
            err = np.linalg.norm(v - v_ref, axis=1) / v_unit
            results[name].append(dict(rms=float(np.sqrt(np.mean(err**2))), max=float(err.max()),
                                      vx_bias=float(np.mean(v[:, 0] - v_ref[:, 0])) / v_unit,
                                      ke_bias=_kinetic(eng, v) / _kinetic(ref, v_ref) - 1.0,
                                      sweeps=dg[0], quad=dg[2], ms=1e3 * wall,
                                      ref_quad=d[2], capped=dg[0] >= kw.get(
                                          "max_iterations", SolverConfig().max_iterations)))
    rows = []
    for name, res in results.items():
        r = pd.DataFrame(res)
        rows.append(dict(setting=name, n_free=n, theta_deg=theta, bog=bog, states=len(r),
                         rms_velocity_error_star=r.rms.mean(),
                         max_velocity_error_star=r["max"].max(),
                         median_max_velocity_error_star=r["max"].median(),
                         mean_vx_bias_star=r.vx_bias.mean(),
                         mean_vx_bias_star_err=r.vx_bias.std(ddof=1) / math.sqrt(len(r)),
                         kinetic_energy_bias=r.ke_bias.mean(),
                         kinetic_energy_bias_err=r.ke_bias.std(ddof=1) / math.sqrt(len(r)),
                         mean_sweeps=r.sweeps.mean(), capped_steps=int(r.capped.sum()),
                         ms_per_step=r.ms.mean(), reference_quad_max=r.ref_quad.max()))
    out = pd.DataFrame(rows)
    os.makedirs(a.out, exist_ok=True)
    tag = a.case.replace(",", "_")
    out.to_csv(os.path.join(a.out, f"step_accuracy_{tag}.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(out.to_string(index=False))


if __name__ == "__main__":
    main()
