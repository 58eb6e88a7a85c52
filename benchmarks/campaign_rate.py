"""What a contact-sweep costs in the workflow's own runs, checkpoint interval by interval.

benchmarks/campaign_projection.py turns the contact-sweeps a paper campaign needs into hours
with one number, the cost of a contact-sweep (``--ns-per-contact-sweep``, the whole step
included). The benchmarks measure that cost over minutes; a campaign runs for days, two runs at
once on a 2-core machine, on a VM whose speed drifts within the hour. This script measures it
where it matters: in the runs the workflow itself makes.

Every simulation logs one line per checkpoint (chuteflow.engine.run.Simulation, the rule's
``log:``)::

    2026-12-17 11:24:26 step 287000/500000: t* = 318.7, V = 38.97 sqrt(g d), 95 sweeps and
    46.8 ms per step over the last 37000 steps

and its diagnostics hold, per step, the sweeps and the contacts they visited
(``diagnostics/contact_visits``: sweeps × solver contacts). For each logged interval this script
divides the interval's wall time (ms per step × steps) by the contact visits of its steps, read
from the finished run.h5, or, for a run still going, from the segments in ``run.h5.parts/``:

    ns per contact-sweep = 10⁶ · (ms per step) · (steps) / Σ_steps contact_visits

    python -m benchmarks.campaign_rate --runs results/paper/runs/theta20.0_bog0_e0.00 \
        results/paper/runs/theta24.0_bog30_e0.00 --out results/benchmarks/campaign_rate.csv

The log of a run is ``<results>/<preset>/logs/simulate/<run id>.log`` (``--logs`` to name it).
Columns: run, log_time_from and log_time (the clock at the interval's start and end), step_from,
step_to, steps, ms_per_step (less the pauses ``--pauses`` lists: a run stopped with SIGSTOP to
free its core for a while), ms_per_step_logged, paused_s, sweeps_per_step,
contact_visits_per_step, ns_per_contact_sweep, t_star (the interval's end, in √(H/g)), v_star
(√(g d)). An interval whose steps are not all in the diagnostics yet (a run
killed after the line) is left out; one that starts at a resumption starts there.
"""
from __future__ import annotations

import glob
import os

import h5py
import numpy as np
import pandas as pd

from chuteflow.provenance import read_progress

from .common import parser
from .flow_states import sweeps_and_visits

# the progress lines of a simulate log, one dict per logged interval (one parser, the one
# chuteflow.publish uses for a published run's cost)
read_intervals = read_progress


def paused_seconds(pauses: pd.DataFrame, run: str, t_from: str, t_to: str) -> float:
    """Seconds of the run's pauses (rows run, start, end: clock times 'YYYY-mm-dd HH:MM:SS', e.g.
    a SIGSTOP to free a core) that fall within [t_from, t_to]."""
    if pauses is None or t_from is None:
        return 0.0
    a, b = pd.Timestamp(t_from), pd.Timestamp(t_to)
    total = 0.0
    for r in pauses[pauses["run"] == run].itertuples():
        lo, hi = max(a, pd.Timestamp(r.start)), min(b, pd.Timestamp(r.end))
        total += max((hi - lo).total_seconds(), 0.0)
    return total


def read_diagnostics(run_dir: str) -> tuple[np.ndarray, np.ndarray]:
    """(sweeps, contact_visits) per step from step 1 on, of the finished run.h5 or else of the
    segments of the run in progress (``run.h5.parts/segment_*.h5``, in order)."""
    from chuteflow.engine.solver import DIAGNOSTICS

    path = os.path.join(run_dir, "run.h5")
    if os.path.exists(path):
        return sweeps_and_visits(path)
    segs = sorted(glob.glob(os.path.join(path + ".parts", "segment_*.h5")))
    if not segs:
        raise FileNotFoundError(f"{run_dir}: neither run.h5 nor segments in run.h5.parts")
    it, cv, nsc = (DIAGNOSTICS.index(k) for k in
                   ("iterations", "contact_visits", "n_solver_contacts"))
    parts = []
    for s in segs:
        with h5py.File(s, "r") as f:
            parts.append(np.asarray(f["diagnostics"][()], float))
    d = np.concatenate(parts)
    visits = d[:, cv] if d.shape[1] > cv else d[:, it] * d[:, nsc]
    return d[:, it], visits


def interval_rates(intervals: list[dict], sweeps: np.ndarray, visits: np.ndarray,
                   paused=lambda iv: 0.0) -> list[dict]:
    """Each interval with its sweeps and contact visits per step and ns per contact-sweep
    (steps step_from+1..step_to are rows step_from..step_to−1 of the diagnostics); intervals
    beyond the diagnostics are left out. ``paused(interval)``: seconds of the interval during
    which the run was stopped, taken off its wall time (``ms_per_step_logged`` keeps the log's)."""
    rows = []
    for iv in intervals:
        a, b = iv["step_from"], iv["step_to"]
        if b > len(visits) or b <= a:
            continue
        v = visits[a:b]
        stop = paused(iv)
        ms = iv["ms_per_step"] - 1e3 * stop / iv["steps"]
        rows.append(dict(iv, ms_per_step=ms, ms_per_step_logged=iv["ms_per_step"],
                         paused_s=stop, sweeps_per_step=float(sweeps[a:b].mean()),
                         contact_visits_per_step=float(v.mean()),
                         ns_per_contact_sweep=1e6 * ms / float(v.mean())))
    return rows


def main(argv=None):
    p = parser(__doc__, out="campaign_rate.csv")
    p.add_argument("--runs", nargs="+", required=True, help="run folders of the workflow")
    p.add_argument("--logs", nargs="+",
                   help="their simulate logs, in the same order (default: <results>/<preset>/"
                        "logs/simulate/<run id>.log beside runs/)")
    p.add_argument("--pauses", help="CSV (run, start, end: clock times) of the times a run "
                                    "was stopped (SIGSTOP), taken off its intervals")
    a = p.parse_args(argv)
    if a.logs and len(a.logs) != len(a.runs):
        p.error("--logs: one log per run")
    pauses = None
    if a.pauses:
        pauses = pd.read_csv(a.pauses)
        missing = {"run", "start", "end"} - set(pauses.columns)
        if missing:
            p.error(f"--pauses: no column {', '.join(sorted(missing))}")
    rows = []
    for k, run_dir in enumerate(a.runs):
        run_dir = os.path.abspath(run_dir)
        rid = os.path.basename(run_dir)
        log = (a.logs[k] if a.logs else
               os.path.join(os.path.dirname(os.path.dirname(run_dir)), "logs", "simulate",
                            rid + ".log"))
        if not os.path.isfile(log):
            p.error(f"{rid}: no log at {log}")
        sweeps, visits = read_diagnostics(run_dir)
        rows += [dict(run=rid, **r) for r in interval_rates(
            read_intervals(log), sweeps, visits,
            lambda iv, rid=rid: paused_seconds(pauses, rid, iv["log_time_from"], iv["log_time"]))]
    df = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    df.to_csv(a.out, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(df.to_string(index=False))


if __name__ == "__main__":
    main()
