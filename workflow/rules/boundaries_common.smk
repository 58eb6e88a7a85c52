# Settings and input functions of the phase-boundary searches (rules in boundaries.smk).

import json as _json

from chuteflow import boundaries as _bnd

PB = P.get("phase_boundaries")
BRES = f"{RESULTS}/boundaries"
_PBW = f"presets.{PRESET}.phase_boundaries"
BOUNDARY_NAMES = list(_bnd.BOUNDARIES)


def _pb_error(key, msg):
    return WorkflowError(f"invalid config value at '{_PBW}{f'.{key}' if key else ''}': {msg}")


def _pb_range(pb, where):
    """(theta_min, theta_max, tolerance) of a section (or a boundary's settings, key prefix
    `where`), checked by chuteflow.boundaries.check_range; the error names the key."""
    try:
        return _bnd.check_range(pb["theta_range"], pb.get("tolerance_deg", 0.25))
    except ValueError as exc:
        key = "tolerance_deg" if str(exc).startswith("tolerance") else "theta_range"
        raise _pb_error(f"{where}{key}", str(exc)) from None


def _pb_setup(pb):
    """The phase_boundaries section checked beyond the schema (names the key of what is wrong)."""
    geo = pb.get("geometry", "main")
    if geo not in GEOMETRIES:
        raise _pb_error("geometry", f"{geo!r} is not a geometry of the preset (known: "
                                    f"{', '.join(sorted(GEOMETRIES))})")
    lo, hi, tol = _pb_range(pb, "")
    bogs = [float(b) for b in pb["bog"]]
    if len({f"{b:g}" for b in bogs}) != len(bogs):
        raise _pb_error("bog", f"{pb['bog']} names a Bo_g twice")
    seeds = [int(s) for s in pb["seeds"]]
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise _pb_error("seeds", f"{pb['seeds']}: at least two different packing seeds")
    mu_s = pb.get("mu_s", "onset")
    if mu_s == "onset" and 0.0 not in bogs:
        raise _pb_error("mu_s", "'onset' takes mu_s = tan theta_start at Bo_g = 0, which is "
                                "not in bog; add 0 or give mu_s as a number")
    check = dict(pb.get("check", {}))
    cb = [float(b) for b in check.get("bog", bogs)]
    cs = [int(s) for s in check.get("seeds", seeds[:1])]
    if any(b not in bogs for b in cb):
        raise _pb_error("check.bog", f"{[b for b in cb if b not in bogs]} not in bog {bogs}")
    if any(s not in seeds for s in cs):
        raise _pb_error("check.seeds", f"{[s for s in cs if s not in seeds]} not in seeds "
                                       f"{seeds}")
    factor = float(check.get("length_factor", 2.0))
    names = [k for k in BOUNDARY_NAMES if k in pb.get("boundaries", BOUNDARY_NAMES)]
    base_run = pb.get("run", {})
    by = {}
    for k in BOUNDARY_NAMES:  # a boundary's own settings over the section's
        own = dict(pb.get(k, {}))
        blo, bhi, btol = _pb_range(merge_config(dict(theta_range=[lo, hi], tolerance_deg=tol),
                                                own), f"{k}.")
        by[k] = dict(theta_range=[blo, bhi], tolerance=btol,
                     run=merge_config(base_run, own.get("run", {})),
                     stages=({kind: f"{kind}_{k}" for kind in ("runs", "check")} if own.get("run")
                             else dict(runs="runs", check="check")))
    out = dict(boundaries=names, geometry=geo, bogs=bogs, seeds=seeds, e=float(pb.get("e", 0.0)),
               run=base_run, by=by, mu_s=mu_s,
               check_bogs=cb, check_seeds=cs, check_factor=factor)
    for s in seeds:  # every packing and run configuration the searches can make, checked now
        _chuteflow_check(f"{_PBW}.seeds", geometry_from_dict,
                         dict(GEOMETRIES[geo], seed=s))
    for k in names:
        where = f"presets.{PRESET}.run" + (f" with {_PBW}.run" if base_run else "") + (
            f" and {_PBW}.{k}.run" if pb.get(k, {}).get("run") else "")
        for stage in by[k]["stages"].values():
            _chuteflow_check(where, run_from_dict,
                             _boundary_run(out, by[k]["theta_range"][0], bogs[-1], stage))
    return out


STAGES = ("runs", "check") + tuple(f"{kind}_{k}" for k in BOUNDARY_NAMES
                                   for kind in ("runs", "check"))


def _stage_run(pb, stage):
    """(kind, run keys over the preset's run) of a stage: "runs" / "check" are the runs the
    searches share, "runs_<boundary>" / "check_<boundary>" those of a boundary with its own run
    keys."""
    kind, _, name = stage.partition("_")
    if kind not in ("runs", "check") or (name and name not in pb["by"]):
        raise WorkflowError(f"unknown stage {stage!r} of the phase-boundary runs "
                            f"(known: {', '.join(STAGES)})")
    return kind, (pb["by"][name]["run"] if name else pb["run"])


def _boundary_run(pb, theta, bog, stage):
    """The run configuration of a search's run at (theta in degrees, Bo_g). A check stage makes
    it pb["check_factor"] x longer and without early or precision stops (n_steps and, if set,
    regime.end_star scaled; regime.early_stop off, regime.target_rel_error 0): the run goes to
    at least twice the time of the one it checks (which stopped at n_steps, or earlier), and
    its regime is the rule's classification over its last windows."""
    kind, keys = _stage_run(pb, stage)
    cfg = merge_config(P["run"], keys)
    cfg["theta_deg"] = float(theta)
    cfg.setdefault("contact", {}).update(bog=float(bog), e_n=pb["e"], e_t=pb["e"])
    regime = cfg.setdefault("regime", {})
    if regime.get("target_rel_error", 0) > 0:  # the precision stop averages where the analysis would
        regime.setdefault("average_from_star", float(P["steady_window_start_star"]))
    if kind == "check":
        f = pb["check_factor"]
        cfg["n_steps"] = int(math.ceil(cfg["n_steps"] * f))
        regime["early_stop"] = False
        regime["target_rel_error"] = 0.0
        regime.pop("average_from_star", None)
        if regime.get("end_star", 0.0) > 0:
            regime["end_star"] = regime["end_star"] * f
    return cfg


PBS = _pb_setup(PB) if PB is not None else None


def _need_pb():
    if PBS is None:
        raise WorkflowError(f"preset {PRESET!r} has no phase_boundaries section (config.yaml; "
                            f"the quick, smoke, deep and paper presets have one)")
    return PBS


def boundary_physics(theta, bog, stage):
    """The tracked parameters of a search's run (as physics_params for the campaign's runs)."""
    cfg = _boundary_run(_need_pb(), float(theta), float(bog), stage)
    cfg = run_from_dict(cfg).to_dict()
    cfg.pop("checkpoint_every", None)
    drop_inert_solver_keys(cfg.get("solver", {}))
    regime = cfg.get("regime", {})
    if not regime.get("end_star", 0.0):
        regime.pop("end_star", None)
    return cfg


def boundary_geometry(seed):
    return dict(GEOMETRIES[_need_pb()["geometry"]], seed=int(seed))


def boundary_packing(seed):
    """The packing of a seed: the campaign's own when the seed is the geometry's."""
    geo = _need_pb()["geometry"]
    if int(seed) == int(GEOMETRIES[geo]["seed"]):
        return f"{RESULTS}/packings/{geo}.h5"
    return f"{BRES}/packings/{geo}_seed{int(seed)}.h5"


def _bog_label(bog):
    return f"{float(bog):g}"


def _run_path(stage, seed, bog, theta, name):
    pb = _need_pb()
    return (f"{BRES}/{stage}/{pb['geometry']}_seed{int(seed)}/bog{_bog_label(bog)}/"
            f"theta{_bnd.angle_label(theta)}/{name}")


def search_inputs(wc):
    """The regimes of a search's runs, in the order made, up to the run the search waits for
    (its regime is then not yet there: the checkpoint raises and Snakemake makes that run)."""
    pb = _need_pb()
    by = pb["by"][wc.boundary]
    runs, files = {}, []
    for _ in range(_bnd.MAX_RUNS + 1):
        st = _bnd.search_state(runs, wc.boundary, by["theta_range"], by["tolerance"])
        if st.next_theta is None:
            return files
        f = checkpoints.boundary_regime.get(stage=by["stages"]["runs"], geometry=wc.geometry,
                                            seed=wc.seed,
                                            bog=wc.bog, theta=_bnd.angle_label(st.next_theta))
        with open(f.output[0]) as fh:
            runs[st.next_theta] = _json.load(fh)["regime"]
        files.append(f.output[0])
    raise WorkflowError(f"search {wc.boundary} at Bo_g = {wc.bog}, seed {wc.seed} did not end "
                        f"within {_bnd.MAX_RUNS} runs")


def search_files():
    pb = _need_pb()
    return [f"{BRES}/searches/{pb['geometry']}_seed{s}/bog{_bog_label(b)}/{k}.json"
            for b in pb["bogs"] for s in pb["seeds"] for k in pb["boundaries"]]


def check_inputs(wc):
    """The searches of the check's Bo_g and seeds, and the regime of the run and of the longer
    run at the ends of every bracket among them (chuteflow.boundaries.check_ends: both ends of
    a converged bracket, the one end of a one-sided one)."""
    pb = _need_pb()
    searches, regimes = [], []
    for b in pb["check_bogs"]:
        for s in pb["check_seeds"]:
            for k in pb["boundaries"]:
                f = checkpoints.boundary_search.get(geometry=pb["geometry"], seed=str(s),
                                                    bog=_bog_label(b), boundary=k).output[0]
                searches.append(f)
                with open(f) as fh:
                    st = _json.load(fh)
                stages = pb["by"][k]["stages"]
                for _, theta in _bnd.check_ends(st["status"], st["lo"], st["hi"]):
                    regimes += [_run_path(stages["runs"], s, b, theta, "regime.json"),
                                _run_path(stages["check"], s, b, theta, "regime.json")]
    return dict(searches=searches, regimes=sorted(set(regimes)))


localrules:
    boundary_regime,
    boundary_search,
    phase_boundaries_table,
    phase_boundaries_figure,
    phase_boundaries_check_table,
    phase_boundaries_comparison_table,


def stage_run_section(stage):
    """The preset's run section with a stage's keys over it (the rules' threads, checkpoints)."""
    return merge_config(P["run"], _stage_run(_need_pb(), stage)[1])


def _boundary_sim_runtime(wc, attempt):
    run = boundary_physics(wc.theta, wc.bog, wc.stage)
    geom = GEOMETRIES[wc.geometry]
    est = SIM_TIME_SAFETY * _expected_steps(run, geom) * _step_ms(geom) / 60e3 + SIM_STARTUP_MIN
    return _capped(est, P["resources"]["runtime"], attempt)


def _paper_k():
    from chuteflow.fits import PAPER_REFERENCE_VALUES
    return {k: float(v) for k, v in PAPER_REFERENCE_VALUES.items() if k.startswith("k_")}
