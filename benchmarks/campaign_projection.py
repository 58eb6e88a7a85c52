"""The paper campaign's cost on this machine, projected from runs made at the paper's depth.

`snakemake -n --config preset=paper` prints the runtime model's projection (workflow/rules/
common.smk): every one of the 75 runs charged to its n_steps, a bound for a cluster's time limits,
not an expectation. This script projects what the campaign would cost, from measurements:

* **Which runs flow.** The outcomes measured at the paper's depth (H ≈ 64 d; ``deep_steady``'s
  runs, whose regime each run file records, and the onset probes of docs/results.md, "Which points
  flow from rest at the paper's depth", listed in ``PROBES`` below), extended over the paper
  preset's grid by monotonicity: a pile that flows at (θ, Bo_g) flows at any steeper θ and any
  smaller Bo_g; one that does not flow does not at any gentler θ or larger Bo_g. θ = 12° at
  Bo_g = 0 does not flow (tan 12° = 0.21 is below the static friction of the layer, μ(I → 0) ≈
  0.25, measured by the fits; the preset's own comment). What neither rule decides is counted
  both ways: as a pile at rest in the low projection, as a flow in the high one.
  These outcomes come from the 20 d box; on the paper's 80 d box the onset moves by ~5 in Bo_g at
  20° ((15, 20°) flows there, docs/results.md), which the high projection covers by
  counting every undecided point as a flow, and ``--box80`` applies by counting as undecided
  every no-flow outcome of the 20 d box that the 80 d box has not confirmed.
* **How long a run lasts.** A flowing run lasts what its nearest ``deep_steady`` flow lasted
  (nearest in (θ / 2°, Bo_g / 10)), in √(H/g): the precision stop where it stopped, and for a run
  that reached its cap (306 000 steps, 336 √(H/g)) without stopping, either (low) the time
  at which V's average would hold the 20 integrated autocorrelation times the stop requires, at
  the τ_int measured at the cap, or (high) the preset's n_steps (5·10⁵, 555 √(H/g)); with
  ``--extended`` (the CSV files of benchmarks/extend_to_precision.py, at commit 0351b56: such
  runs continued until their stop) where the continuation stopped, or the preset's end if it did
  not, in both. A pile at rest stops at the early stop (``deep_steady``'s (20°, 20): 200 √(H/g), the regime rule's
  min_time_star). The restitution runs end at 120 √(H/g) (end_star).
* **What a step costs.** The paper's box is the 20 d box four times over (L = 80 d against 20 d,
  the same depth: 4.0× the solver's pairs, the same sweeps per step in developed flow; measured
  on tiled states of the 20 d box and on the paper run at (26°, 30)), so a paper
  run makes ``--box-factor`` (4) times the contact-sweeps of its ``deep_steady`` run per step; a
  contact-sweep costs ``--ns-per-contact-sweep`` ns (the whole step included: 24.7–24.9 ns in the
  paper run's developed stretches, 23.9–27.8 in whole ``deep_steady`` runs, one core with the other
  busy, as in a campaign running two at once; AMD EPYC, 2026-12-17), plus ``--ns-per-grain``
  per grain and step outside the solver (0.10 ms per step at 330 grains, engine_benchmark.py),
  which is what a pile at rest costs.

    python -m benchmarks.campaign_projection            # results/benchmarks/campaign_projection.csv

Prints the totals (core-hours; hours on 2 cores with two runs at once) for the low and the high
projection and writes one row per run of the paper preset.
"""
from __future__ import annotations

import glob
import json
import math
import os

import h5py
import numpy as np
import pandas as pd
import yaml

from chuteflow.engine.regime import PRECISION_MIN_TAU
from chuteflow.stats import mean_and_error

from .common import parser

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the repository

#: onset probes from rest at the paper's depth (docs/results.md, "Which points flow from rest at
#: the paper's depth"; benchmarks/onset_probe.py): (Bo_g, θ in degrees, box L/d) -> flows
PROBES = [(0, 16.0, 20, True), (10, 20.0, 20, True), (10, 22.0, 20, True),
          (15, 20.0, 20, False), (15, 20.0, 40, True), (15, 20.0, 80, True),
          (20, 20.0, 20, False), (20, 20.0, 40, False), (20, 20.0, 80, False),
          (20, 22.0, 20, False), (20, 24.0, 20, True), (20, 26.0, 20, True),
          (30, 24.0, 20, False), (50, 26.0, 20, False), (50, 28.0, 20, False)]
#: the paper's layer depth (H / d), Sec. II
PAPER_DEPTH_D = 64.0
#: tan(12°) = 0.21 < μ_s: no flow without cohesion, hence none with it
NO_FLOW_BY_FRICTION_DEG = 12.0
#: the precision stop trusts V's error from this many integrated autocorrelation times on
MIN_TAU = PRECISION_MIN_TAU


def paper_grid(config_path: str, preset: str) -> list[dict]:
    """The preset's campaign blocks expanded into runs (θ, Bo_g, e, study)."""
    with open(config_path) as f:
        cfg = yaml.safe_load(f)
    p = cfg["presets"][preset]
    runs = []
    for block in p["campaign"]:
        for th in block["theta_deg"]:
            for b in block["bog"]:
                for e in block["e"]:
                    runs.append(dict(theta_deg=float(th), bog=float(b), e=float(e),
                                     study=block.get("study", "campaign"),
                                     geometry=block["geometry"]))
    return runs, p


def measured_runs(runs_dir: str) -> pd.DataFrame:
    """One row per run of a finished preset at the paper's depth: its outcome, length and the
    solver's work (contact-sweeps per step, the mean of sweeps x pairs over its steps)."""
    rows = []
    for path in sorted(glob.glob(os.path.join(runs_dir, "*", "run.h5"))):
        with h5py.File(path, "r") as f:
            a = f.attrs
            n = int(a["n_steps_done"])
            cfg = json.loads(a["config_json"])["run"]
            t_unit = math.sqrt(float(a["height"]) / float(a["g"]))
            it = f["diagnostics/iterations"][:n]
            pairs = f["diagnostics/n_solver_contacts"][:n]
            work = it * pairs
            t = f["frames/time"][()] / t_unit
            v = f["frames/vx"][()].mean(axis=1) / math.sqrt(float(a["g"]) * float(a["d_mean"]))
            reg = cfg["regime"]
            sel = t >= reg.get("average_from_star", 0.0)
            frames_per_tau = float("nan")
            if sel.sum() > 2:
                _, _, tau = mean_and_error(v[sel])
                frames_per_tau = sel.sum() / tau if tau > 0 else float("nan")
            rows.append(dict(
                run=os.path.basename(os.path.dirname(path)), theta_deg=float(a["theta_deg"]),
                bog=float(a["bog"]), e=float(a["e_n"]), n_free=int(a["n_free"]),
                regime=str(a["regime"]), stop_reason=str(a["stop_reason"]),
                stopped_early=bool(a["stopped_early"]), steps=n, dt=float(a["dt"]),
                t_end_star=n * float(a["dt"]) / t_unit, t_unit=t_unit,
                contact_sweeps_per_step=float(work.mean()),
                contact_sweeps_per_step_last_fifth=float(work[-max(n // 5, 1):].mean()),
                average_from_star=float(reg.get("average_from_star", 0.0)),
                v_frames_per_tau=frames_per_tau,
                study="restitution" if "restitution" in path else "campaign"))
    return pd.DataFrame(rows)


def read_probes(paths) -> list[tuple[float, float, int, bool]]:
    """(Bo_g, θ, box L/d rounded to 20, 40 or 80, flows) of onset_probe.py's CSV files: the
    probes at the paper's depth (H within 10 % of 64 d) without restitution; an
    ``undetermined`` verdict decides nothing and is left out."""
    out = []
    for path in paths:
        t = pd.read_csv(path)
        for r in t.itertuples():
            if (r.verdict in ("flows", "no_flow") and float(r.e) == 0.0
                    and abs(float(r.H_over_d) - PAPER_DEPTH_D) <= 0.1 * PAPER_DEPTH_D):
                box = int(20 * round(float(r.L_over_d) / 20.0))
                out.append((float(r.Bo_g), float(r.theta_deg), box, r.verdict == "flows"))
    return out


def outcome_map(measured: pd.DataFrame, box80: bool, probes=()) -> list[tuple[float, float, bool]]:
    """(Bo_g, θ, flows) facts: the measured runs' regimes and the probes (``PROBES`` and
    ``probes``, from read_probes; the 80 d box's only with ``box80``, which also drops the 20 d
    box's no-flow facts not confirmed on 80 d)."""
    facts = []
    camp = measured[measured["study"] == "campaign"]
    for r in camp.itertuples():
        facts.append((r.bog, r.theta_deg, 20, r.regime != "no_flow"))
    facts += [(b, th, box, flows) for b, th, box, flows in PROBES] + list(probes)
    if not box80:
        return [(b, th, fl) for b, th, box, fl in facts if box == 20]
    confirmed = {(b, th) for b, th, box, fl in facts if box == 80 and not fl}
    out = [(b, th, fl) for b, th, box, fl in facts if box == 80]
    out += [(b, th, fl) for b, th, box, fl in facts
            if box == 20 and (fl or (b, th) in confirmed)
            and not any(b == b8 and th == t8 for b8, t8, _ in out)]
    return out


def decide(theta: float, bog: float, facts) -> str:
    """"flows", "no_flow" or "undecided" by monotonicity from the facts."""
    if bog == 0 and theta <= NO_FLOW_BY_FRICTION_DEG:
        return "no_flow"
    flows = any(fl and theta >= th and bog <= b for b, th, fl in facts)
    rests = any((not fl) and theta <= th and bog >= b for b, th, fl in facts)
    if flows and rests:
        raise ValueError(f"contradictory outcomes around (θ = {theta}, Bo_g = {bog})")
    return "flows" if flows else "no_flow" if rests else "undecided"


def restitution_outcome(measured: pd.DataFrame, e: float) -> str:
    """The appendix runs differ in e alone: a measured e decides; between two measured e with
    different outcomes (e = 0 rests, e = 0.2 flows) the outcome is undecided; beyond the
    measured range, the nearest measured e's."""
    m = measured[measured["study"] == "restitution"].sort_values("e")
    flows = (m["regime"] != "no_flow").to_numpy()
    es = m["e"].to_numpy()
    if m.empty:
        raise ValueError("no measured restitution run")
    if np.any(np.isclose(es, e)):
        return "flows" if flows[np.isclose(es, e)][0] else "no_flow"
    below, above = es < e, es > e
    if below.any() and above.any() and flows[below][-1] != flows[above][0]:
        return "undecided"
    return "flows" if flows[np.argmin(np.abs(es - e))] else "no_flow"


def nearest(measured: pd.DataFrame, theta: float, bog: float, flowing: bool, study: str,
            e: float = 0.0):
    """The measured run of ``study`` nearest to (θ, Bo_g, e) among the flowing (or resting)
    ones: in (θ / 2°, Bo_g / 10, e / 0.1)."""
    m = measured[(measured["study"] == study) & ((measured["regime"] != "no_flow") == flowing)]
    if m.empty:
        raise ValueError(f"no measured {'flowing' if flowing else 'resting'} {study} run")
    d = (((m["theta_deg"] - theta) / 2.0) ** 2 + ((m["bog"] - bog) / 10.0) ** 2
         + ((m["e"] - e) / 0.1) ** 2)
    return m.loc[d.idxmin()]


def read_extended(measured: pd.DataFrame, paths) -> pd.DataFrame:
    """``measured`` with the continuations in the CSV files ``paths`` (columns run, t_end_star,
    stopped, contact_sweeps_per_step, as benchmarks/extend_to_precision.py wrote them)
    joined by run name: ext_t_end_star, ext_stopped, ext_contact_sweeps_per_step (NaN where a
    run was not continued). A run continued twice is refused."""
    cols = ["run", "t_end_star", "stopped", "contact_sweeps_per_step"]
    ext = (pd.concat([pd.read_csv(p)[cols] for p in paths], ignore_index=True) if paths
           else pd.DataFrame(columns=cols))
    if ext["run"].duplicated().any():
        raise ValueError(f"runs continued twice in {list(paths)}: "
                         f"{sorted(set(ext['run'][ext['run'].duplicated()]))}")
    unknown = set(ext["run"]) - set(measured["run"])
    if unknown:
        raise ValueError(f"continuations of runs not among the measured ones: {sorted(unknown)}")
    ext = ext.rename(columns={c: f"ext_{c}" for c in cols[1:]})
    out = measured.merge(ext, on="run", how="left")
    out["ext_stopped"] = out["ext_stopped"].astype("boolean")
    return out


def run_length_star(src, cap_star: float, low: bool) -> float:
    """The run's length in √(H/g) for a run like ``src``: its own, if it stopped; if it was
    continued (``ext_t_end_star``), where the continuation stopped, or the preset's end if it did
    not; else (low) where V's average holds MIN_TAU autocorrelation times at the rate measured,
    or (high) the preset's end; never more than the preset's end."""
    if src["stopped_early"] or src["regime"] == "no_flow" or "end_star" in src["stop_reason"]:
        return float(src["t_end_star"])
    ext = src.get("ext_t_end_star", float("nan"))
    if ext == ext:  # continued
        return float(min(ext, cap_star)) if bool(src["ext_stopped"]) else cap_star
    if not low:
        return cap_star
    span = src["t_end_star"] - src["average_from_star"]
    need = span * MIN_TAU / src["v_frames_per_tau"] if src["v_frames_per_tau"] > 0 else cap_star
    return float(min(max(src["t_end_star"], src["average_from_star"] + need), cap_star))


def project(grid, preset, measured, a) -> pd.DataFrame:
    facts = outcome_map(measured, a.box80, read_probes(a.probes))
    rows = []
    for r in grid:
        if r["study"] == "restitution":
            state = restitution_outcome(measured, r["e"])
        else:
            state = decide(r["theta_deg"], r["bog"], facts)
        out = dict(r, outcome=state)
        for case in ("low", "high"):
            flowing = state == "flows" or (state == "undecided" and case == "high")
            src = nearest(measured, r["theta_deg"], r["bog"], flowing, r["study"], r["e"])
            steps_cap = int(preset["run"]["n_steps"])
            cap_star = steps_cap * src["dt"] / src["t_unit"]
            length = run_length_star(src, cap_star, case == "low")
            steps = min(steps_cap, int(math.ceil(length * src["t_unit"] / src["dt"])))
            # the source's work per step over its own steps, its developed work beyond them
            # (its continuation's, where it was continued)
            own = min(steps, int(src["steps"]))
            beyond = src.get("ext_contact_sweeps_per_step", float("nan"))
            if beyond != beyond:
                beyond = src["contact_sweeps_per_step_last_fifth"]
            work = own * src["contact_sweeps_per_step"] + (steps - own) * beyond
            n_free = a.box_factor * src["n_free"]
            seconds = (a.box_factor * work * a.ns_per_contact_sweep
                       + steps * n_free * a.ns_per_grain) * 1e-9
            out.update({f"{case}_flows": flowing, f"{case}_like": src["run"],
                        f"{case}_steps": steps, f"{case}_t_end_star": length,
                        f"{case}_core_hours": seconds / 3600.0})
        rows.append(out)
    return pd.DataFrame(rows)


def main(argv=None):
    p = parser(__doc__, out="campaign_projection.csv")
    p.add_argument("--config", default=os.path.join(ROOT, "config.yaml"))
    p.add_argument("--preset", default="paper")
    p.add_argument("--measured", default=os.path.join("results", "deep_steady", "runs"),
                   help="finished runs at the paper's depth (run folders with run.h5)")
    p.add_argument("--box-factor", type=float, default=4.0,
                   help="the paper's box over the measured runs' box (L = 80 d / 20 d)")
    p.add_argument("--ns-per-contact-sweep", type=float, default=25.0)
    p.add_argument("--ns-per-grain", type=float, default=300.0,
                   help="per grain and step outside the solver (0.10 ms / 330 grains)")
    p.add_argument("--box80", action="store_true",
                   help="trust only the no-flow outcomes the 80 d box confirmed")
    p.add_argument("--probes", nargs="*", default=[],
                   help="more onset_probe.py CSV files (the appendix's are not read: e = 0 only)")
    p.add_argument("--extended", nargs="*", default=[],
                   help="CSV files of capped runs continued to their stop (run, t_end_star, "
                        "stopped, contact_sweeps_per_step)")
    p.add_argument("--cores", type=int, default=2)
    a = p.parse_args(argv)
    if a.box_factor <= 0 or a.ns_per_contact_sweep <= 0 or a.ns_per_grain < 0 or a.cores < 1:
        p.error("--box-factor and --ns-per-contact-sweep must be > 0, --ns-per-grain >= 0, "
                "--cores >= 1")
    grid, preset = paper_grid(a.config, a.preset)
    measured = measured_runs(a.measured)
    if measured.empty:
        p.error(f"--measured: no run.h5 under {a.measured}")
    try:
        measured = read_extended(measured, a.extended)
    except (ValueError, OSError, KeyError) as err:
        p.error(f"--extended: {err}")
    table = project(grid, preset, measured, a)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    table.to_csv(a.out, index=False)
    with pd.option_context("display.width", 220, "display.max_rows", 200):
        print(table[["theta_deg", "bog", "e", "outcome", "low_like", "low_t_end_star",
                     "low_core_hours", "high_like", "high_t_end_star",
                     "high_core_hours"]].to_string(index=False))
    check = os.path.join(os.path.dirname(os.path.abspath(a.measured)), os.pardir, a.preset,
                         "runs")
    done = measured_runs(check) if os.path.isdir(check) else pd.DataFrame()
    for r in done.itertuples():
        # the model against a run of the preset itself: its own steps and solver work, costed
        # like the projection (a check of the box factor and the run length, not of the ns)
        own = (r.steps * r.contact_sweeps_per_step * a.ns_per_contact_sweep
               + r.steps * r.n_free * a.ns_per_grain) * 1e-9 / 3600.0
        row = table[(table["theta_deg"] == r.theta_deg) & (table["bog"] == r.bog)
                    & (table["e"] == r.e)]
        if len(row):
            print(f"check, {a.preset} run {r.run}: {r.steps} steps ({r.t_end_star:.1f} √(H/g)), "
                  f"{r.contact_sweeps_per_step:.4g} contact-sweeps per step, {own:.2f} core-hours "
                  f"at the same ns; projected {int(row['low_steps'].iloc[0])}–"
                  f"{int(row['high_steps'].iloc[0])} steps, {row['low_core_hours'].iloc[0]:.2f}–"
                  f"{row['high_core_hours'].iloc[0]:.2f} core-hours")
    counts = table["outcome"].value_counts().to_dict()
    for case in ("low", "high"):
        h = table[f"{case}_core_hours"].sum()
        print(f"{case}: {int(table[f'{case}_flows'].sum())} of {len(table)} runs flow; "
              f"{h:.0f} core-hours, {h / a.cores:.0f} h on {a.cores} cores "
              f"({a.ns_per_contact_sweep:g} ns per contact-sweep, box factor "
              f"{a.box_factor:g}{', 80 d box outcomes' if a.box80 else ''})")
    print(f"outcomes: {counts}")


if __name__ == "__main__":
    main()
