# Configuration: schema validation, the selected preset, the run table.
#
# Everything here runs when the Snakefile is parsed, so a bad value stops the workflow before any
# job, with a message naming the key (schema path, then chuteflow.config's own checks).
import copy
import math
import os
import sys
import types
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from chuteflow.analysis.plug import DEFAULT_CUTOFFS
from chuteflow.config import (REMOVED, ConfigError, check_time_step, close_matches,
                              drop_inert_solver_keys, geometry_from_dict, health_from_dict,
                              merge_config, non_finite_numbers, run_from_dict,
                              scalars_from_text)


def _schema_error(exc):
    """The jsonschema message with the path of the offending key, e.g. presets.smoke.run.n_steps;
    an unknown key is named with the known keys closest to it."""
    cause = exc
    while cause is not None and not hasattr(cause, "absolute_path"):
        cause = cause.__cause__ or cause.__context__
    if cause is not None:
        where = ".".join(str(p) for p in cause.absolute_path) or "<top level>"
        if cause.validator == "additionalProperties" and isinstance(cause.instance, dict):
            known = cause.schema.get("properties", {})
            extra = [k for k in cause.instance if k not in known]
            hints = "; ".join(f"'{k}'{close_matches(k, known)}" for k in extra)
            return (f"invalid config value at '{where}': unknown key(s) {hints} (known: "
                    f"{', '.join(sorted(known))})")
        return f"invalid config value at '{where}': {cause.message}"
    return str(exc)


# Snakemake's --config gives every scalar of a nested mapping as a string ('0.0001', 'true'):
# numbers, booleans and null written so are read as such (chuteflow.config.scalars_from_text),
# before the schema checks their types. A value of the config file is already typed: unchanged.
config.update(scalars_from_text(dict(config)))


def _refuse_removed_solver_keys(cfg):
    """A WorkflowError naming the first key of a removed solver option (config.REMOVED) in a
    preset's run section or a campaign block's, before the schema reports it as unknown."""
    removed = REMOVED["SolverConfig"]
    for name, preset in (cfg.get("presets") or {}).items():
        if not isinstance(preset, dict):
            continue
        runs = [(f"presets.{name}.run", preset.get("run"))]
        runs += [(f"presets.{name}.campaign.{k}.run", block.get("run"))
                 for k, block in enumerate(preset.get("campaign") or [])
                 if isinstance(block, dict)]
        for where, run in runs:
            solver = run.get("solver") if isinstance(run, dict) else None
            for key in solver if isinstance(solver, dict) else ():
                if key in removed:
                    raise WorkflowError(
                        f"invalid config value at '{where}.solver.{key}': {removed[key]} was "
                        "removed from the solver (no preset used it; its code and measurements "
                        "are at commit 0351b56); delete the key")


_refuse_removed_solver_keys(config)
try:
    validate(config, "../schemas/config.schema.yaml")
except WorkflowError as exc:
    raise WorkflowError(_schema_error(exc)) from None
# the schema's bounds let NaN through (every comparison with NaN is false) and infinities
# through its one-sided bounds: every number of the configuration must be finite
_NON_FINITE = non_finite_numbers(dict(config))
if _NON_FINITE:
    raise WorkflowError(f"invalid config value at '{_NON_FINITE[0]}': must be a finite number"
                        + (f" (also: {', '.join(_NON_FINITE[1:])})" if _NON_FINITE[1:] else ""))
try:  # thresholds of the numerical health (not part of any run's identity)
    HEALTH = health_from_dict(config.get("health"))
except ConfigError as exc:
    raise WorkflowError(f"invalid config value in 'health': {exc}") from None

if config["preset"] not in config["presets"]:
    raise WorkflowError(
        f"invalid config value at 'preset': {config['preset']!r} is not a preset "
        f"(known: {', '.join(sorted(config['presets']))})"
    )

PRESET = config["preset"]
P = config["presets"][PRESET]
RESULTS = f"{config.get('results_dir', 'results').rstrip('/')}/{PRESET}"
ANALYSIS = P["analysis"]
# The restitution study is measured over its fixed window whenever its layer flows, steady or
# not: the paper's Fig. 19(b) shows the profiles of e = 0.5 and 0.8 over t* in [100, 120]
# "since the stationary regime was not attained for e = 0.5 and e = 0.8, we cannot conclude on
# the basis of the corresponding profiles" (appendix). Their regime stays in every table; the
# fits use the campaign's runs only.
RESTITUTION_REGIMES = ["steady", "accelerating", "undetermined"]


def analysis_settings(rid):
    """The analysis section for run ``rid``: the preset's, with the regimes it measures widened
    to RESTITUTION_REGIMES for the restitution study."""
    if RUNS[rid]["study"] != "restitution":
        return ANALYSIS
    regimes = list(ANALYSIS.get("regimes", ["steady"]))
    return dict(ANALYSIS, regimes=regimes + [r for r in RESTITUTION_REGIMES if r not in regimes])
FITS = P["fits"]
CUTOFFS = [float(c) for c in ANALYSIS.get("cutoffs", DEFAULT_CUTOFFS)]

# A run ended by the precision stop (engine.regime) has >= 20 integrated autocorrelation times
# of V in its window; the analysis bootstraps series up to ~2x slower than V in blocks of
# block_factor tau_int and needs min_blocks of them, so with the stop on, min_blocks x
# block_factor must leave that room, or its runs would stop too early to be analysed.
from chuteflow.engine.regime import PRECISION_MIN_TAU as _PRECISION_TAU
if float(P["run"].get("regime", {}).get("target_rel_error", 0.0)) > 0:
    _need = (int(ANALYSIS.get("min_blocks", 3)) * float(ANALYSIS.get("block_factor", 5.0))
             * 2.0)
    if _need > _PRECISION_TAU:
        raise WorkflowError(
            f"invalid config value at 'presets.{PRESET}.analysis.block_factor': with the "
            f"precision stop (run.regime.target_rel_error > 0) a run may end with "
            f"{_PRECISION_TAU:g} tau_int of V; min_blocks x block_factor x 2 (the analysis' "
            f"slowest series) = {_need:g} must not exceed that (block_factor <= "
            f"{_PRECISION_TAU / 2.0 / int(ANALYSIS.get('min_blocks', 3)):.3g})")


def _figure_style():
    """The figures section over its defaults (chuteflow.figures.style.DEFAULTS), and the style
    file it names (an input of every figure rule, so that editing it reruns the figures)."""
    import matplotlib.style
    from chuteflow.figures.style import DEFAULTS

    fs = dict(DEFAULTS, **config.get("figures", {}))
    unknown = [k for k in fs.get("rc") or {} if k not in matplotlib.rcParams]
    if unknown:  # the schema leaves rc free-form: Matplotlib's own keys, checked here
        raise WorkflowError(
            "invalid config value at 'figures.rc': unknown Matplotlib rcParams "
            + "; ".join(f"'{k}'{close_matches(k, matplotlib.rcParams.keys())}" for k in unknown))
    files = []
    if fs["style"]:
        path = Path(workflow.basedir) / fs["style"]
        if path.is_file():
            fs["style"] = os.path.relpath(path)
            files.append(fs["style"])
        elif fs["style"] not in matplotlib.style.available:
            raise WorkflowError(
                f"invalid config value at 'figures.style': {fs['style']!r} is neither a file "
                f"(relative to {workflow.basedir}) nor a Matplotlib style "
                f"({', '.join(sorted(matplotlib.style.available)[:5])}, ...)")
    return fs, files


FIGURE_STYLE, FIGURE_STYLE_FILES = _figure_style()


def _chuteflow_check(where, build, data):
    try:
        return build(data)
    except ConfigError as exc:
        raise WorkflowError(f"invalid config value in '{where}': {exc}") from None


# --- geometries: one packing each ----------------------------------------------------------------
GEOMETRIES = {
    name: _chuteflow_check(f"presets.{PRESET}.geometries.{name}", geometry_from_dict, g).to_dict()
    for name, g in P["geometries"].items()
}


# --- runs: the campaign blocks, expanded --------------------------------------------------------
FROM_FLOW = "fromflow"  # run-id suffix of runs that start from another run's last frame


def run_id(theta, bog, e, geometry, from_flow=False):
    """theta20.0_bog15_e0.00, with _<geometry> appended for geometries other than `main`, and
    _fromflow for runs that start from the last frame of another run (block key start_from)."""
    rid = f"theta{theta:.1f}_bog{bog:g}_e{e:.2f}"
    rid = rid if geometry == "main" else f"{rid}_{geometry}"
    return f"{rid}_{FROM_FLOW}" if from_flow else rid


_DT_WARNED = set()


def _check_dt(where, run, geometry, rid):
    """Refuse (or warn of) a time step unsafe for the grains' sizes and speeds, before any job
    (chuteflow.config.check_time_step), with the layer height estimated from the geometry as
    the runtime model does (H ~ 0.98 N / (L/d) d; the packing does not exist yet)."""
    height = 0.98 * geometry["n_free"] / geometry["length_d"] * geometry["d_mean"]
    try:
        warning = check_time_step(run["dt"], geometry["d_mean"], geometry["g"], height, HEALTH)
    except ConfigError as exc:
        raise WorkflowError(f"invalid config value at '{where}.dt' (run {rid}): {exc}") from None
    if warning and (where, run["dt"]) not in _DT_WARNED:
        _DT_WARNED.add((where, run["dt"]))
        print(f"{where}.dt: {warning}", file=sys.stderr)


def _expand_campaign():
    runs = {}
    for k, block in enumerate(P["campaign"]):
        where = f"presets.{PRESET}.campaign.{k}"
        geo = block["geometry"]
        if geo not in GEOMETRIES:
            raise WorkflowError(
                f"invalid config value at '{where}.geometry': {geo!r} is not a geometry of the "
                f"preset (known: {', '.join(sorted(GEOMETRIES))})"
            )
        study = block.get("study", "campaign")
        window = block.get("window_star")
        if window is not None and window[0] is None:
            raise WorkflowError(f"invalid config value at '{where}.window_star': no start")
        if window is not None and window[1] is not None and not window[1] > window[0]:
            raise WorkflowError(
                f"invalid config value at '{where}.window_star': the end ({window[1]}) must be "
                f"after the start ({window[0]})"
            )
        window = ([float(P["steady_window_start_star"]), None] if window is None
                  else [float(window[0]), None if window[1] is None else float(window[1])])
        start = block.get("start_from")
        for theta in block["theta_deg"]:
            for bog in block["bog"]:
                for e in block.get("e", [0.0]):
                    rid = run_id(float(theta), float(bog), float(e), geo, start is not None)
                    if rid in runs:
                        raise WorkflowError(f"invalid config value at '{where}': run {rid} twice")
                    cfg = merge_config(P["run"], block.get("run", {}))
                    cfg["theta_deg"] = float(theta)
                    contact = cfg.setdefault("contact", {})
                    contact.update(bog=float(bog), e_n=float(e), e_t=float(e))
                    if window[1] is not None:
                        # a window with an end is the last moments of the flow (the paper's
                        # appendix: [100, 120]): the run ends there
                        cfg.setdefault("regime", {})["end_star"] = window[1]
                    if cfg.get("regime", {}).get("target_rel_error", 0) > 0:
                        # the precision stop averages where the analysis does (one source)
                        cfg["regime"]["average_from_star"] = window[0]
                    run_where = (f"presets.{PRESET}.run" + (f" with {where}.run" if "run" in block
                                                             else ""))
                    cfg = _chuteflow_check(run_where, run_from_dict, cfg).to_dict()
                    _check_dt(run_where, cfg, GEOMETRIES[geo], rid)
                    runs[rid] = dict(run_id=rid, geometry=geo, theta_deg=float(theta),
                                     bog=float(bog), e=float(e), run=cfg,
                                     window_star=window, study=study, start_from=start,
                                     where=where)
    for rid, r in runs.items():
        src = r["start_from"]
        if src is None:
            continue
        at = f"invalid config value at '{r['where']}.start_from'"
        if src not in runs:
            raise WorkflowError(f"{at}: {src!r} is not a run of the preset")
        if runs[src]["start_from"] is not None:
            raise WorkflowError(f"{at}: {src!r} itself starts from another run; a source must "
                                f"start from rest")
        if runs[src]["geometry"] != r["geometry"]:
            raise WorkflowError(f"{at}: {src!r} is on geometry {runs[src]['geometry']!r}, "
                                f"the block on {r['geometry']!r}")
    return runs


def _select_runs(runs, selected):
    """The runs named by the config key ``runs`` (all when it is absent), checked: every id must
    be a run of the preset, and a run that starts from another run needs its source selected."""
    if selected is None:
        return runs, ""
    unknown = [r for r in selected if r not in runs]
    if unknown:
        raise WorkflowError(
            f"invalid config value at 'runs': {', '.join(map(repr, unknown))} "
            f"{'is not a run' if len(unknown) == 1 else 'are not runs'} of preset {PRESET!r} "
            f"(known: {', '.join(sorted(runs))})")
    for rid in selected:
        src = runs[rid]["start_from"]
        if src is not None and src not in selected:
            raise WorkflowError(f"invalid config value at 'runs': {rid!r} starts from {src!r}, "
                                f"which is not selected")
    note = (f"Made from {len(selected)} of the preset's {len(runs)} runs (config `runs`: "
            f"{', '.join(sorted(selected))}).")
    return {rid: runs[rid] for rid in selected}, note


def _run_identity(run_cfg):
    """A run configuration as the tracked parameters see it (physics_params): without
    checkpoint_every, the inert solver keys (threads among them) and a zero end_star (no end
    before n_steps: runs made before the key keep their parameters)."""
    cfg = copy.deepcopy(run_cfg)
    cfg.pop("checkpoint_every", None)
    drop_inert_solver_keys(cfg.get("solver", {}))
    regime = cfg.get("regime", {})
    if not regime.get("end_star", 0.0):
        regime.pop("end_star", None)
    return cfg


def _published_selection(runs, folder):
    """The runs of the preset published in ``folder`` (from_published), each checked against
    the preset: a published run made with another run configuration or geometry is refused by
    name. Returns the selected runs and the note the tables carry (what is not published)."""
    from chuteflow.publish import published_runs

    if not Path(folder).is_dir():
        raise WorkflowError(f"invalid config value at 'from_published': {folder!r} is not a "
                            f"folder (a published campaign, written by `snakemake publish`)")
    published = published_runs(folder)
    foreign = sorted(set(published) - set(runs))
    if foreign:
        raise WorkflowError(f"invalid config value at 'from_published': {folder} holds "
                            f"{', '.join(foreign)}, not runs of preset {PRESET!r}")
    for rid, prov in published.items():
        mine = _run_identity(runs[rid]["run"])
        theirs = _run_identity(prov["config"]["run"])
        geo = GEOMETRIES[runs[rid]["geometry"]]
        if mine != theirs or prov["config"]["geometry"] != geo:
            raise WorkflowError(
                f"invalid config value at 'from_published': run {rid} in {folder} was made with "
                f"another configuration than preset {PRESET!r} gives it (config_hash "
                f"{prov['config_hash'][:12]}); publish it again or restore the preset")
    selected = {rid: r for rid, r in runs.items() if rid in published}
    missing = sorted(set(runs) - set(selected))
    note = (f"Made from the {len(selected)} of the preset's {len(runs)} runs published in "
            f"{folder}" + (f"; not published: {', '.join(missing)}." if missing else "."))
    return selected, note


PUBLISHED = config.get("from_published")
if PUBLISHED:
    _all = _expand_campaign()
    if config.get("runs") is not None:
        _all, _ = _select_runs(_all, config.get("runs"))
    RUNS, SELECTION_NOTE = _published_selection(_all, PUBLISHED)
else:
    RUNS, SELECTION_NOTE = _select_runs(_expand_campaign(), config.get("runs"))
PUBLISH_TO = config.get("publish_to") or f"published/{PRESET}"
RUN_IDS = sorted(RUNS)
CAMPAIGN_IDS = [r for r in RUN_IDS if RUNS[r]["study"] == "campaign"]
RESTITUTION_IDS = [r for r in RUN_IDS if RUNS[r]["study"] == "restitution"]


def _check_packings():
    """A packing that exists but cannot be read (damaged, truncated, its grains' checksum
    failing) is named at once, with the finished runs made from it: they are kept (the packing
    is an ancient() input of rule simulate), and the runs still to make from it would fail."""
    from chuteflow.engine.packing import read_packing

    for geo in sorted(GEOMETRIES):
        path = f"{RESULTS}/packings/{geo}.h5"
        if not os.path.exists(path):
            continue
        try:
            read_packing(path)
        except (OSError, ValueError) as exc:
            made = [r for r in RUN_IDS if RUNS[r]["geometry"] == geo
                    and os.path.exists(f"{RESULTS}/runs/{r}/run.h5")]
            todo = [r for r in RUN_IDS if RUNS[r]["geometry"] == geo and r not in made]
            print(f"warning: {exc}\nwarning: {len(made)} finished run(s) made from it are "
                  f"kept, not rerun: {', '.join(made) or 'none'}; {len(todo)} still to make "
                  f"from it: {', '.join(todo) or 'none'} (rebuilding the packing reruns none "
                  f"of the finished ones)", file=sys.stderr)


_check_packings()

# The tables of one run (rule analyse). Every run gets all of them; a run that is not analysed
# (regime not in analysis.regimes, or a window too short) gets its scalar row with the regime, the
# reason and NaN measurements, and header-only profile / correlation / PDF tables.
RUN_TABLES = ["scalars", "profiles", "correlation", "eta_pdf", "timeseries", "snapshot"]


def physics_params(rid):
    """The run configuration of ``rid`` without the keys that do not change its result
    (checkpoint_every, solver.threads): as a tracked parameter, changing those reruns nothing."""
    return _run_identity(RUNS[rid]["run"])


def io_params(rid):
    """What the run needs besides its physics. A SimpleNamespace, not a builtin value, so that
    Snakemake does not track it for reruns (it compares the repr of builtin parameter values
    only), and picklable, so that the script receives it."""
    return types.SimpleNamespace(checkpoint_every=int(RUNS[rid]["run"]["checkpoint_every"]))


def run_dir(rid):
    return f"{RESULTS}/runs/{rid}"


def threads_of(rid):
    return int(RUNS[rid]["run"]["solver"]["threads"])


# --- cluster resources (rules simulate and packing) ---------------------------------------------
# What a job asks a cluster for scales with the preset: the estimate below, times the attempt (a
# retried job asks for more), never more than the preset's `resources` (runtime in minutes,
# mem_mb), which act as the per-job limits (a partition's wall-time limit, say). A simulation that
# hits its time limit is not lost: the retry resumes from its last checkpoint (<run.h5>.parts/).
#
# Time: t_step = 2.5 ms x (N / 330) x (h / 16.5)^0.5, one thread, the default solver (nncg),
# with h = N / (L/d) the layer depth in d (H ~ 0.98 h): the cost of a step is the contacts (~N)
# times the sweeps. A developed flow needs as many sweeps at the paper's depth as on a 16 d layer
# (84-102 against 86; benchmarks/developed_flow.py), but the development from rest costs 3-5x
# more per step at 64 d (engine_benchmark.py's states: 362-427 sweeps), so the mean over a whole
# run grows with the depth, roughly as its square root. Calibrated on whole runs, on the slower
# of the two processors measured (x86_64 Xeon, 2 GHz; the AMD EPYC is ~2.5x faster per
# contact-sweep): 330 grains, 16 d: 2.2-2.5 ms; 1320 grains, 65 d (L = 20 d), the deep preset's
# 100 sqrt(H/g) runs from rest: 17.7-24.6 ms (cpu time of the rule's benchmark file over its
# steps), deep_steady's 3e5-step runs: 7.4 ms on the EPYC (~18 ms in Xeon time); the model gives
# 2.5 and 20 ms, and 80 ms at 5280 grains, 64 d (developed flow: 20-23 ms on the EPYC, ~55 ms
# Xeon; from rest more). Until 2026-12-17 the model was linear in h, calibrated on the developing
# states alone (40 ms at 1320 grains, 65 d): 2-5x too long for a whole deep run.
# runtime = 3 x n_steps x t_step + 5 min (start-up, numba
# cache); no credit is taken for threads or for a precision stop. Packing: deposit_max_steps x
# t_step + 5 min, without
# the safety factor (deposition mostly stops early, at rest, and its looser solver tolerance makes
# a step ~4.6x cheaper); packings are not resumable, so their cap is a hard limit.
# Memory: the run holds its frames (6 float64 per grain) and contacts (~2 per grain, 8 fields)
# twice while it assembles run.h5, plus 12 diagnostics per step:
# mem_mb = 1.5 x (500 + 2 x n_frames x 176 N / 1e6 + 2 x n_steps x 96 / 1e6).
# Simulations ask for: smoke 5 min (cap); quick ~7 min; deep_steady ~505 min (5e5 steps of
# 20 ms, times the safety factor: the whole run, measured ~1 h of one core when the precision stop
# does not end it); paper ~2005 min (5e5 steps of 80 ms, times the safety factor; 2880 min is the
# cap, and a retry resumes from the run's checkpoint).
SIM_MS_PER_STEP_330 = 2.5   # 330 grains on a 16 d layer (L = 20 d)
SIM_DEPTH_330 = 16.5        # N / (L/d) of that layer
SIM_TIME_SAFETY = 3.0
SIM_STARTUP_MIN = 5


def _step_ms(geometry):
    """Expected ms per step of a run on ``geometry`` (a GeometryConfig dict), one thread."""
    n = geometry["n_free"]
    return SIM_MS_PER_STEP_330 * (n / 330.0) * (n / geometry["length_d"] / SIM_DEPTH_330) ** 0.5


def _expected_steps(run, geometry):
    """The steps a run makes at most: n_steps, or fewer if its regime.end_star comes first
    (t* = t / sqrt(H/g), with H ~ 0.98 N / (L/d) d before the packing exists)."""
    steps = run["n_steps"]
    end = run.get("regime", {}).get("end_star", 0.0)
    if end > 0:
        height = 0.98 * geometry["n_free"] / geometry["length_d"] * geometry["d_mean"]
        steps = min(steps, math.ceil(end * math.sqrt(height / geometry["g"]) / run["dt"]))
    return steps


def _capped(estimate, cap, attempt):
    return int(min(int(cap), math.ceil(estimate) * max(int(attempt), 1)))


def sim_runtime(wildcards, attempt):
    """Minutes for one simulation."""
    run = RUNS[wildcards.rid]
    steps = _expected_steps(run["run"], GEOMETRIES[run["geometry"]])
    est = SIM_TIME_SAFETY * steps * _step_ms(GEOMETRIES[run["geometry"]]) / 60e3 + SIM_STARTUP_MIN
    return _capped(est, P["resources"]["runtime"], attempt)


def sim_mem_mb(wildcards, attempt):
    """Megabytes for one simulation."""
    run = RUNS[wildcards.rid]["run"]
    n = GEOMETRIES[RUNS[wildcards.rid]["geometry"]]["n_free"]
    n_frames = run["n_steps"] // run["record_every"] + 1
    est = 1.5 * (500 + 2 * n_frames * 176 * n / 1e6 + 2 * run["n_steps"] * 96 / 1e6)
    return _capped(est, P["resources"]["mem_mb"], attempt)


SOURCES = {r["start_from"] for r in RUNS.values() if r["start_from"]}


def campaign_projection(cores=2):
    """(core-hours, days on ``cores`` cores) of the preset's simulations by the runtime model
    above (no safety factor: the expected time, one thread per run, every run to n_steps or
    its end_star)."""
    hours = sum(_expected_steps(r["run"], GEOMETRIES[r["geometry"]])
                * _step_ms(GEOMETRIES[r["geometry"]]) for r in RUNS.values()) / 3.6e6
    return hours, hours / cores / 24.0


def _dry_run():
    """True for `snakemake -n` (at parse time Snakemake 9 has not yet set workflow.dryrun)."""
    return workflow.dryrun or any(a in ("--dry-run", "--dryrun")
                                  or (a.startswith("-") and not a.startswith("--")
                                      and "n" in a[1:] and a[1:].isalpha())
                                  for a in sys.argv[1:])


if _dry_run():
    _h, _d = campaign_projection()
    print(f"preset {PRESET}: {len(RUNS)} simulations, projected {_h:.3g} core-hours by the "
          f"runtime model of workflow/rules/common.smk: {24 * _d:.3g} h ({_d:.3g} days) on 2 cores "
          f"(every run to n_steps or its end_star, at the slower processor's cost: the bound the "
          f"cluster resources use; early and precision stops end runs sooner, and "
          f"benchmarks/campaign_projection.py projects the paper campaign from measured runs)",
          file=sys.stderr)


def sim_priority(wildcards):
    """Scheduling order of the simulations when cores are short: runs that other runs start
    from first (they gate them), then the longest first (n_steps x t_step, the cost model above),
    so that two cores do not end on one long run."""
    run = RUNS[wildcards.rid]
    cost = (_expected_steps(run["run"], GEOMETRIES[run["geometry"]])
            * _step_ms(GEOMETRIES[run["geometry"]]) / 1e3)
    return round(cost + (1e6 if wildcards.rid in SOURCES else 0.0), 3)


def packing_runtime(wildcards, attempt):
    """Minutes for one packing: deposit_max_steps at the cost of a step."""
    g = GEOMETRIES[wildcards.geometry]
    est = g["deposit_max_steps"] * _step_ms(g) / 60e3 + SIM_STARTUP_MIN
    return _capped(est, P["resources"]["runtime"], attempt)


def packing_mem_mb(wildcards, attempt):
    return _capped(1000, P["resources"]["mem_mb"], attempt)


def src_file(rel):
    """A file of the repository next to the Snakefile (code inputs), as a path relative to the
    working directory: a checkout or result tree moved or copied elsewhere names the same
    inputs, so nothing reruns for the move."""
    return os.path.relpath(Path(workflow.basedir) / rel)


# Code inputs of the measurement stages: editing the analysis package reruns the per-run tables
# (and so the fits and figures), editing the model or the fits reruns the fits and figures; the
# simulations never depend on them. (Engine code is deliberately not an input of `simulate`: a
# refactor must not silently restart a campaign of 50-hour runs. The run files record the
# chuteflow version; rerun with `--forcerun simulate` after a change of the physics.)
ANALYSIS_CODE = sorted(src_file(p.relative_to(workflow.basedir))
                       for p in (Path(workflow.basedir) / "src/chuteflow/analysis").glob("*.py"))
ANALYSIS_CODE.append(src_file("src/chuteflow/stats.py"))  # the block bootstrap the analysis uses
FITS_CODE = [src_file(f"src/chuteflow/{m}.py") for m in ("fits", "model")]


# the files of figure `num` of FIGURES (workflow/rules/figures.smk, the registry)
def figure_output(num, ext):
    """results/<preset>/figures/figNN_<name>.<ext> (ext: a format, or data.csv)."""
    return f"{RESULTS}/figures/fig{num}_{FIGURES[num][0].split('_', 1)[1]}.{ext}"


def figure_outputs(num):
    """Every file of figure ``num``: one per format of the figures section, and its source data."""
    return [figure_output(num, e) for e in FIGURE_STYLE["formats"]] + [figure_output(num, "data.csv")]


wildcard_constraints:
    rid="theta[0-9.]+_bog[0-9.]+_e[0-9.]+(_[A-Za-z0-9]+){0,2}",
    geometry="[A-Za-z0-9]+",
