"""Command line: ``chuteflow pack``, ``chuteflow simulate`` and ``chuteflow analyse``.

Parameters come from an optional YAML file (``--config``, sections ``geometry``, ``run``,
``health`` and ``analysis``) and from options, options winning. Everything is validated before
anything is written; an unknown key or section, or an invalid value, exits with status 2 and a
message naming it (and the key it could have meant). A run beyond the health thresholds
(section ``health``, chuteflow.config.HealthConfig) exits with status 3 unless --keep-unfit.
Ctrl-C (SIGINT) exits with 130, SIGTERM with 143, each with one line.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import sys
import tempfile
import time

import yaml

from .config import (ConfigError, _ALL_SECTIONS, check_time_step, close_matches,
                     geometry_from_dict, health_from_dict, merge_config, number_from_text,
                     run_from_dict)

#: the sections of a configuration file (and of --set KEY=VALUE's first part)
SECTIONS = ("geometry", "run", "health", "analysis")
EXIT_UNFIT = 3


def _check_sections(data: dict, where: str) -> None:
    """Refuse a top-level key that is not a section, naming it and what it could have meant:
    a section of the run (``solver`` → run.solver), a parameter of a section, or a close
    spelling (``runn`` → run)."""
    for key in data:
        if key in SECTIONS:
            continue
        hint = ""
        if f"run.{key}" in _ALL_SECTIONS:
            hint = f" (a section of 'run': write run.{key}.…)"
        else:
            homes = [name for name, cls in _ALL_SECTIONS.items()
                     if key in {f.name for f in dataclasses.fields(cls)}]
            if homes:
                hint = " (a parameter of " + " or ".join(f"'{h}': write {h}.{key}"
                                                         for h in homes) + ")"
            else:
                hint = close_matches(key, SECTIONS)
        raise ConfigError(f"unknown section '{key}' in {where}{hint}; the sections are "
                          f"{', '.join(SECTIONS)}")


def _load_yaml(path):
    if path is None:
        return {}
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    _check_sections(data, f"--config {path}")
    return data


def _config(args) -> dict:
    """The configuration file merged with the --set values, every section present checked
    (also those this command does not read: a typo anywhere is refused)."""
    cfg = merge_config(_load_yaml(args.config), _parse_set(args.set))
    for name, build in (("geometry", geometry_from_dict), ("run", run_from_dict),
                        ("health", health_from_dict)):
        if name in cfg:
            build(_section(cfg, name))
    if "analysis" in cfg:
        from .analysis.one_run import analysis_settings_from_dict
        try:
            analysis_settings_from_dict(_section(cfg, "analysis"))
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    return cfg


def _section(cfg: dict, name: str, where: str = "--config") -> dict:
    """The mapping ``cfg[name]`` (a copy; {} when absent); anything else is a ConfigError."""
    value = cfg.get(name, {})
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"invalid section '{name}' in {where}: expected a mapping of "
                          f"parameters, got {type(value).__name__} {value!r}")
    return dict(value)


def _check_writable(path: str) -> None:
    """Refuse an output path whose directory is missing or cannot be written, before any work."""
    out_dir = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(out_dir):
        raise ConfigError(f"invalid parameter '--out': directory {out_dir} does not exist")
    try:
        with tempfile.NamedTemporaryFile(dir=out_dir, prefix=".chuteflow-write-test-"):
            pass
    except OSError as exc:
        raise ConfigError(f"invalid parameter '--out': cannot write in {out_dir} "
                          f"({exc.strerror or exc})") from exc


def _parse_set(items):
    """``--set run.solver.tol=1e-5`` → nested dict (values parsed as YAML scalars; a number
    YAML 1.1 reads as a string, such as 1e-5, is read as a number)."""
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        parts = key.split(".")
        if not all(parts):
            raise ConfigError(f"--set {item!r}: empty part in the key {key!r}")
        _check_sections({parts[0]: None}, f"--set {item}")
        if len(parts) == 1:
            raise ConfigError(f"--set {item!r}: {key!r} is a section; set one of its "
                              f"parameters, e.g. {key}.<name>=<value>")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {item!r}: {p!r} was set to a value before")
        parsed = yaml.safe_load(value)
        node[parts[-1]] = number_from_text(parsed) if isinstance(parsed, str) else parsed
    return out


def _geometry_args(p):
    g = p.add_argument_group("geometry (default: the paper's)")
    g.add_argument("--n-free", type=int, help="number of free grains (paper: 5280)")
    g.add_argument("--length-d", type=float, help="box length L in mean diameters (paper: 80)")
    g.add_argument("--d-mean", type=float, help="mean diameter d in m (paper: 5e-3)")
    g.add_argument("--size-ratio", type=float, help="d_max/d_min (paper: 1.5)")
    g.add_argument("--rho", type=float, help="grain density in kg/m^3 (default 2600)")
    g.add_argument("--seed", type=int, help="seed of the diameters (default 1)")


def _geometry_from(args, cfg):
    geo = _section(cfg, "geometry")
    for opt, key in (("n_free", "n_free"), ("length_d", "length_d"), ("d_mean", "d_mean"),
                     ("size_ratio", "size_ratio"), ("rho", "rho"), ("seed", "seed")):
        v = getattr(args, opt, None)
        if v is not None:
            geo[key] = v
    return geometry_from_dict(geo)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(signum)


def cmd_pack(args) -> int:
    from .engine.packing import make_packing, write_packing

    cfg = _config(args)
    geom = _geometry_from(args, cfg)
    _check_writable(args.out)  # before the deposition, which can take minutes
    t0 = time.time()
    # SIGTERM as Ctrl-C: the deposition stops, nothing is written (write_packing is atomic)
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        packing = make_packing(geom, progress=not args.quiet)
        write_packing(packing, args.out)
    except KeyboardInterrupt as exc:
        sig = exc.args[0] if exc.args else signal.SIGINT
        print(f"\nchuteflow pack: interrupted ({signal.Signals(sig).name}); {args.out} not "
              f"written", file=sys.stderr)
        return 128 + int(sig)
    finally:
        signal.signal(signal.SIGTERM, previous)
    d = geom.d_mean
    print(f"{args.out}: {packing.n_free} free + {packing.n_fixed} glued grains, "
          f"L = {packing.box_length / d:.2f} d, H = {packing.height / d:.2f} d; "
          f"{time.time() - t0:.1f} s")
    return 0


def cmd_simulate(args) -> int:
    from .engine.run import checkpoint_step, simulate

    cfg = _config(args)
    run = _section(cfg, "run")
    contact = _section(run, "contact", "the 'run' section")
    for opt, key, target in (("theta", "theta_deg", run), ("dt", "dt", run),
                             ("n_steps", "n_steps", run), ("record_every", "record_every", run),
                             ("checkpoint_every", "checkpoint_every", run),
                             ("bog", "bog", contact), ("mu", "mu", contact),
                             ("restitution", "e_n", contact)):
        v = getattr(args, opt)
        if v is not None:
            target[key] = v
    if args.restitution is not None:
        contact["e_t"] = args.restitution
    run["contact"] = contact
    if args.threads is not None:
        run["solver"] = _section(run, "solver", "the 'run' section")
        run["solver"]["threads"] = args.threads
    run_cfg = run_from_dict(run)
    health = health_from_dict(_section(cfg, "health"))
    expect = geometry_from_dict(_section(cfg, "geometry")) if "geometry" in cfg else None
    if not os.path.exists(args.packing):
        raise ConfigError(f"invalid parameter '--packing': {args.packing} does not exist")
    from .engine.packing import read_packing
    try:
        packing = read_packing(args.packing, expect=expect)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    # a time step unsafe for these grains: refused (or warned of) before the run starts
    warning = check_time_step(run_cfg.dt, packing.geometry.d_mean, packing.geometry.g,
                              packing.height, health)
    if warning:
        print(f"chuteflow simulate: {warning}", file=sys.stderr)
    _check_writable(args.out)
    # Ctrl-C (SIGINT) and SIGTERM ask the run to stop at its next chunk boundary, never inside
    # a write: the last checkpoint is kept, the lock released, no .tmp left
    interrupted = []
    previous = {sig: signal.signal(sig, lambda signum, frame: interrupted.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        summary = simulate(args.packing, run_cfg, args.out, expect_geometry=expect,
                           progress=not args.quiet, resume=not args.no_resume,
                           start_from=args.start_from, stop_requested=lambda: bool(interrupted),
                           log=None)  # the progress bar (or --quiet) instead of log lines
    except ValueError as exc:  # a packing of another geometry, a start_from run of another one
        raise ConfigError(str(exc)) from exc
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if summary is None:  # stopped by a signal (a run that completed meanwhile is reported)
        step = checkpoint_step(args.out)
        where = (f"the last checkpoint is at step {step}" if step is not None
                 else "no checkpoint was written yet")
        sig = interrupted[0] if interrupted else signal.SIGINT
        print(f"chuteflow simulate: interrupted ({signal.Signals(sig).name}); {where}; resume "
              f"with the same command", file=sys.stderr)
        return 128 + int(sig)
    print(summary.line())
    return _verdict(args, args.out, health, "simulate")


def _verdict(args, path, health, command) -> int:
    """The health of the run file ``path``: one line and EXIT_UNFIT when it is unfit (the
    simulate command moves the file to ``<path>.unfit`` so that nothing takes it for a result),
    unless --keep-unfit."""
    from .analysis.health import run_health

    h = run_health(path, health)
    if h["fit"]:
        return 0
    if args.keep_unfit:
        print(f"chuteflow {command}: warning: {path} is numerically unfit ({h['health_note']}); "
              f"kept (--keep-unfit)", file=sys.stderr)
        return 0
    where = path
    if command == "simulate":
        where = path + ".unfit"
        os.replace(path, where)
    print(f"chuteflow {command}: {path} is numerically unfit ({h['health_note']}); "
          + (f"moved to {where}; " if where != path else "")
          + "--keep-unfit keeps it as a result", file=sys.stderr)
    return EXIT_UNFIT


def cmd_analyse(args) -> int:
    """The tables of one run, with the workflow's code (chuteflow.analysis.one_run)."""
    from .analysis.health import RunFileError
    from .analysis.one_run import analyse_run, analysis_settings_from_dict, meta_from_file

    cfg = _config(args)
    health = health_from_dict(_section(cfg, "health"))
    try:
        settings = analysis_settings_from_dict(_section(cfg, "analysis"))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    for name in ("window_start", "window_end"):
        v = getattr(args, name)
        if v is not None and not (v == v and abs(v) != float("inf") and v >= 0):
            raise ConfigError(f"invalid parameter '--{name.replace('_', '-')}': must be a "
                              f"finite number ≥ 0, got {v}")
    if args.window_end is not None and not args.window_end > args.window_start:
        raise ConfigError(f"invalid parameter '--window-end': {args.window_end} is not after "
                          f"--window-start {args.window_start}")
    if not os.path.exists(args.run):
        raise ConfigError(f"invalid parameter 'RUN': {args.run} does not exist")
    out = args.out
    if out is None:
        base = os.path.dirname(os.path.abspath(args.run))
        out = (base if os.path.basename(args.run) == "run.h5"
               else os.path.splitext(os.path.abspath(args.run))[0] + "_tables")
    os.makedirs(out, exist_ok=True)
    _check_writable(os.path.join(out, "run_scalars.csv"))
    try:
        meta = meta_from_file(args.run, run_id=args.run_id)
        row = analyse_run(args.run, out, meta=meta, analysis=settings,
                          window_star=(args.window_start, args.window_end), health=health,
                          check_identity=False)
    except RunFileError as exc:
        print(f"chuteflow analyse: error: {exc}", file=sys.stderr)
        return 1
    print(f"{out}: tables of {meta['run_id']} ({'analysed' if row['analysed'] else row['analysis_note']})")
    return _verdict(args, args.run, health, "analyse")


def cmd_rerun_check(args) -> int:
    """A published run made again from its packing to one of its checkpoints, its state digest
    compared with the published one (chuteflow.publish.rerun_check)."""
    from .publish import rerun_check

    for name, path in (("PROVENANCE", args.provenance), ("--packing", args.packing)):
        if not os.path.exists(path):
            raise ConfigError(f"invalid parameter '{name}': {path} does not exist")
    work = args.work or os.path.join(
        "results", "rerun-check", os.path.basename(os.path.dirname(os.path.abspath(args.provenance))))
    try:
        out = rerun_check(args.provenance, args.packing, work, steps=args.steps,
                          threads=args.threads, log=sys.stdout)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    verdict = "equal" if out["equal"] else "DIFFERENT"
    print(f"{out['run_id']}: step {out['step']}: digest {out['digest'][:16]}… {verdict} to the "
          f"published {str(out['published'])[:16]}… (made by {out['published_commit'][:12]}; "
          f"{out['wall_s']} s)")
    return 0 if out["equal"] else 1


def cmd_readme_results(args) -> int:
    """The README's paper-scale block rewritten from a published campaign's tables
    (chuteflow.publish.readme_results); with --check, only say whether it is up to date."""
    from .publish import readme_results

    for name, path in (("--readme", args.readme),
                       ("--published", os.path.join(args.published, "tables"))):
        if not os.path.exists(path):
            raise ConfigError(f"invalid parameter '{name}': {path} does not exist")
    with open(args.readme, encoding="utf-8") as fh:
        old = fh.read()
    try:
        new = readme_results(old, args.published)
    except ValueError as exc:
        raise ConfigError(f"invalid parameter '--readme': {exc}") from None
    if args.check:
        print(f"{args.readme}: the paper-scale block is "
              + ("up to date" if new == old else f"out of date with {args.published}"))
        return 0 if new == old else 1
    if new != old:
        tmp = args.readme + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(new)
        os.replace(tmp, args.readme)
    print(f"{args.readme}: paper-scale block {'rewritten' if new != old else 'unchanged'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="chuteflow", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    pk = sub.add_parser("pack", help="build and deposit a packing (one per geometry)")
    pk.add_argument("--out", required=True, help="output HDF5 file of the packing")
    pk.add_argument("--config", help="YAML file with a 'geometry' section")
    pk.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a parameter, e.g. geometry.n_free=330 (repeatable)")
    pk.add_argument("--quiet", action="store_true", help="no progress bar")
    _geometry_args(pk)
    pk.set_defaults(func=cmd_pack)

    sm = sub.add_parser("simulate", help="tilt a packing and run the flow, recording to HDF5")
    sm.add_argument("--packing", required=True, help="packing file from 'chuteflow pack'")
    sm.add_argument("--out", required=True, help="output HDF5 run file (written atomically)")
    sm.add_argument("--config", help="YAML file with 'run' (and optionally 'geometry', checked "
                    "against the packing) sections")
    sm.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a parameter, e.g. run.solver.tol=1e-5 (repeatable)")
    sm.add_argument("--theta", type=float, help="inclination θ in degrees, in (0, 90)")
    sm.add_argument("--bog", type=float, help="granular Bond number Bo_g ≥ 0 (F_c = Bo_g m_ij g)")
    sm.add_argument("--mu", type=float, help="Coulomb friction coefficient (paper: 0.2)")
    sm.add_argument("--restitution", type=float,
                    help="restitution e = e_n = e_t in [0, 1] (paper: 0)")
    sm.add_argument("--dt", type=float, help="time step Δt in s (paper: 2e-4)")
    sm.add_argument("--n-steps", type=int, help="number of time steps (paper: 5e5)")
    sm.add_argument("--record-every", type=int, help="record a frame every N steps (paper: 500)")
    sm.add_argument("--checkpoint-every", type=int,
                    help="checkpoint every N steps (a multiple of --record-every)")
    sm.add_argument("--threads", type=int, help="numba threads (default 1)")
    sm.add_argument("--start-from", metavar="RUN.h5",
                    help="start from the last frame of this run (same packing) instead of rest")
    sm.add_argument("--no-resume", action="store_true",
                    help="start afresh even if a checkpoint of this run exists")
    sm.add_argument("--quiet", action="store_true", help="no progress bar")
    sm.add_argument("--keep-unfit", action="store_true",
                    help="keep a run beyond the health thresholds at --out and exit 0 (default: "
                    "it is moved to OUT.unfit and the exit status is 3)")
    sm.set_defaults(func=cmd_simulate)

    an = sub.add_parser("analyse", help="the tables of one run (the workflow's analyse rule)")
    an.add_argument("run", metavar="RUN.h5", help="run file from 'chuteflow simulate'")
    an.add_argument("--out", help="directory of the tables run_<name>.csv (default: the run "
                    "file's directory for run.h5, else RUN_tables/)")
    an.add_argument("--config", help="YAML file with 'analysis' (regimes, cutoffs, min_frames, "
                    "...) and 'health' sections")
    an.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a parameter, e.g. analysis.n_boot=400 (repeatable)")
    an.add_argument("--window-start", type=float, default=0.0,
                    help="start of the analysed window in sqrt(H/g) (default 0)")
    an.add_argument("--window-end", type=float,
                    help="end of the analysed window in sqrt(H/g) (default: the end of the run)")
    an.add_argument("--run-id", help="the run's name in the tables (default: the directory "
                    "of run.h5, else the file's stem)")
    an.add_argument("--keep-unfit", action="store_true",
                    help="exit 0 for a run beyond the health thresholds (default: status 3)")
    an.set_defaults(func=cmd_analyse)

    rc = sub.add_parser("rerun-check", help="make a published run again to one of its "
                        "checkpoints and compare its state digest with the published one")
    rc.add_argument("provenance", metavar="PROVENANCE",
                    help="published/<preset>/runs/<run id>/provenance.json")
    rc.add_argument("--packing", required=True,
                    help="the packing of the run's geometry (results/<preset>/packings/<g>.h5)")
    rc.add_argument("--steps", type=int, help="the checkpoint to stop at (default: the first "
                    "published one; a paper run's is 50 000 steps, ~5 min of one core)")
    rc.add_argument("--work", help="folder of the rerun's checkpoint (default: "
                    "results/rerun-check/<run id>)")
    rc.add_argument("--threads", type=int, default=1, help="numba threads (no result depends "
                    "on them)")
    rc.set_defaults(func=cmd_rerun_check)

    rr = sub.add_parser("readme-results", help="rewrite the README's paper-scale results "
                        "from a published campaign's tables")
    rr.add_argument("--published", default="published/paper",
                    help="the published campaign (default: published/paper)")
    rr.add_argument("--readme", default="README.md", help="the README (default: README.md)")
    rr.add_argument("--check", action="store_true",
                    help="only check: exit 1 if the block is out of date")
    rr.set_defaults(func=cmd_readme_results)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"chuteflow {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, yaml.YAMLError) as exc:
        print(f"chuteflow {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
