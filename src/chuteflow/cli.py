"""Command line: ``chuteflow pack`` and ``chuteflow simulate``.

Parameters come from an optional YAML file (``--config``, sections ``geometry`` and ``run`` as in
config.yaml) and from options, options winning. Everything is validated before anything is
written; an invalid parameter exits with status 2 and a message naming it.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import time

import yaml

from .config import ConfigError, geometry_from_dict, merge_config, run_from_dict


def _load_yaml(path):
    if path is None:
        return {}
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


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
    """``--set solver.tol=1e-5`` → nested dict (values parsed as YAML scalars)."""
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        node = out
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = yaml.safe_load(value)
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


def cmd_pack(args) -> int:
    from .engine.packing import make_packing, write_packing

    cfg = merge_config(_load_yaml(args.config), _parse_set(args.set))
    geom = _geometry_from(args, cfg)
    _check_writable(args.out)  # before the deposition, which can take minutes
    t0 = time.time()
    packing = make_packing(geom, progress=not args.quiet)
    write_packing(packing, args.out)
    d = geom.d_mean
    print(f"{args.out}: {packing.n_free} free + {packing.n_fixed} glued grains, "
          f"L = {packing.box_length / d:.2f} d, H = {packing.height / d:.2f} d; "
          f"{time.time() - t0:.1f} s")
    return 0


def cmd_simulate(args) -> int:
    from .engine.run import simulate

    cfg = merge_config(_load_yaml(args.config), _parse_set(args.set))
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
    expect = geometry_from_dict(_section(cfg, "geometry")) if "geometry" in cfg else None
    if not os.path.exists(args.packing):
        raise ConfigError(f"invalid parameter '--packing': {args.packing} does not exist")
    _check_writable(args.out)
    # Ctrl-C (SIGINT) asks the run to stop at its next chunk boundary, never inside a write
    interrupted = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: interrupted.append(signum))
    try:
        summary = simulate(args.packing, run_cfg, args.out, expect_geometry=expect,
                           progress=not args.quiet, resume=not args.no_resume,
                           start_from=args.start_from, stop_requested=lambda: bool(interrupted),
                           log=None)  # the progress bar (or --quiet) instead of log lines
    except ValueError as exc:  # a packing of another geometry, a start_from run of another one
        raise ConfigError(str(exc)) from exc
    finally:
        signal.signal(signal.SIGINT, previous)
    if summary is None:  # stopped by Ctrl-C (a run that completed meanwhile is reported)
        step = _checkpoint_step(args.out)
        where = (f"the last checkpoint is at step {step}" if step is not None
                 else "no checkpoint was written yet")
        print(f"chuteflow simulate: interrupted; {where}; resume with the same command",
              file=sys.stderr)
        return 130
    print(summary.line())
    return 0


def _checkpoint_step(out: str):
    """The step of the run's last checkpoint (``<out>.parts/checkpoint.h5``), or None."""
    import h5py

    path = os.path.join(out + ".parts", "checkpoint.h5")
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs["step"])
    except (OSError, KeyError):
        return None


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
    sm.set_defaults(func=cmd_simulate)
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
