"""What the benchmarks share: their command line (``--out`` and the description), the presets
of config.yaml, the naming of solver settings, and the machine a timing was taken on."""
from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import re

import yaml

#: where the benchmarks write their tables
OUT_DIR = os.path.join("results", "benchmarks")


def parser(doc: str, out: str | None = None, what: str = "output file",
           root: str = OUT_DIR) -> argparse.ArgumentParser:
    """An argument parser with ``doc`` (the script's docstring) as its help, and, given
    ``out``, the option ``--out`` (``what`` it names) defaulting to <root>/<out> (``out=""``:
    the folder ``root`` itself; root: results/benchmarks unless told)."""
    p = argparse.ArgumentParser(description=doc,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    if out is not None:
        p.add_argument("--out", default=os.path.join(root, out) if out else root,
                       help=f"{what} (default: %(default)s)")
    return p


def preset_config(name: str, config_path: str = "config.yaml") -> dict:
    """The preset ``name`` of the workflow's configuration file (a ValueError naming the
    presets if it has none of that name)."""
    with open(config_path) as f:
        presets = yaml.safe_load(f)["presets"]
    if name not in presets:
        raise ValueError(f"no preset {name!r} in {config_path} (known: {', '.join(presets)})")
    return presets[name]


def solver_with(solver, **keys):
    """The SolverConfig ``solver`` with ``keys`` replaced, validated."""
    out = dataclasses.replace(solver, **keys)
    out.validate()
    return out


#: the form of a solver setting's name (:func:`setting_keys`)
SETTING_FORM = "<method>[_tol<x>][_cap<n>][_relax<r>]"
SETTING = re.compile(r"^(nlgs|nncg|nesterov)"
                     r"(?:_tol([0-9]+(?:\.[0-9]+)?e-[0-9]+))?(?:_cap([1-9][0-9]*))?"
                     r"(?:_relax([0-9]+(?:\.[0-9]+)?))?$")


def setting_keys(name: str) -> dict:
    """The solver keys of a setting's name, :data:`SETTING_FORM`: the method ``nncg``,
    ``nlgs`` or ``nesterov``, optionally with solver.tol: x (written as 1e-04, 1.666e-04),
    solver.max_iterations: n (the sweep cap) and the sweep's relaxation (solver.relaxation: r).
    A name of another form is a ValueError naming the form."""
    m = SETTING.match(name)
    if not m:
        raise ValueError(f"unknown setting {name!r}: {SETTING_FORM}, method nlgs, nncg or "
                         "nesterov")
    keys = {"method": m.group(1)}
    if m.group(2):
        keys["tol"] = float(m.group(2))
    if m.group(3):
        keys["max_iterations"] = int(m.group(3))
    if m.group(4):
        keys["relaxation"] = float(m.group(4))
    return keys


def cpu_model() -> str:
    """The processor's model name (/proc/cpuinfo), else what platform knows: the machine a
    timing was taken on."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_label() -> str:
    """``<cpu model>, <n> cores``: the machine column of the timing tables."""
    return f"{cpu_model()}, {os.cpu_count()} cores"
