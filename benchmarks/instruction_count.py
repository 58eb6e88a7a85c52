"""Instructions per step of the engine, counted by valgrind: a speed measure the VM cannot blur.

The 2-core VM this project runs on changes speed by up to 1.5x within minutes (docs/results.md,
"Speed"), so a change to the engine that saves 10 % cannot be shown by wall time with a few
repeats. The number of instructions the CPU executes for a step is deterministic: this
benchmark counts them with valgrind's cachegrind (``--cache-sim=no``: the instruction count only)
for the engine of one or more ``src`` folders (``--src``: the current checkout by default, or a
checkout of another commit, e.g. ``git worktree add /tmp/then <commit>``), from one state:

* the state: as benchmarks/engine_then_and_now.py makes it (``--run`` a finished run, tiled
  ``--tile`` times and developed ``--warmup`` steps with today's default solver; or ``--state`` a
  state of benchmarks/flow_states.py), written once with its contact impulses (.npz, no pickle);
* each engine runs the worker of engine_then_and_now.py under valgrind three times: 1 step
  (which fills the cache, so that nothing is compiled in the two counts), ``--steps`` steps,
  and 1 step again; the difference of the last two counts, over ``--steps`` − 1, is the
  engine's instructions per step (start-up and imports cancel out);
* the worker's digest of the final state says whether two engines made the same trajectory
  (then their counts compare the same work), and its diagnostics give the sweeps and contacts,
  hence the instructions per contact-sweep (the work outside the sweeps included).

Numba caches its compiled code per CPU, and valgrind presents its own, so the first count of a
source folder compiles the engine under valgrind (~10-15 min) into a cache of its own
(results/benchmarks/numba_valgrind/, never the source tree's, which native runs use); later
counts reuse it.
A count of 10 steps at 5280 grains takes ~2-4 min.

    python benchmarks/instruction_count.py --run results/deep_steady/runs/theta22.0_bog0_e0.00/run.h5 \\
        --tile 4 --src /tmp/then/src src --labels then now

Writes results/benchmarks/instruction_count.csv (rows of other states and labels kept).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import pandas as pd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from engine_then_and_now import SETTING, make_state  # noqa: E402

WORKER = os.path.join(HERE, "engine_then_and_now.py")


def count(state, steps, method, src):
    """(instructions, the worker's JSON line) of ``steps`` steps (plus the worker's warm-up)
    of the engine in ``src``, under valgrind."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        raise SystemExit("instruction_count.py needs valgrind on PATH")
    # A numba cache of its own for each engine under valgrind: valgrind presents another CPU,
    # and two processes writing one cache folder for two CPUs at once can leave entries that
    # crash the other (seen here in session 11: a native run segfaulted on kernels a valgrind
    # run had cached beside it; numba/numba#4807, #10128)
    cache = os.path.join(os.path.abspath(os.path.join("results", "benchmarks", "numba_valgrind")),
                         hashlib.sha256(os.path.abspath(src).encode()).hexdigest()[:12])
    env = dict(os.environ, PYTHONPATH=src, NUMBA_NUM_THREADS="1", NUMBA_CACHE_DIR=cache)
    # the interpreter itself, not a launcher script (valgrind follows no child processes)
    cmd = [valgrind, "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
           os.path.realpath(sys.executable), WORKER, "--worker", state, "--steps", str(steps),
           "--method", method]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    return instructions_in(out.stderr), json.loads(out.stdout.strip().splitlines()[-1])


def instructions_in(valgrind_stderr):
    """The instruction count ("I refs") of cachegrind's summary on stderr."""
    m = re.search(r"I\s+refs:\s+([\d,]+)", valgrind_stderr)
    if m is None:
        raise RuntimeError(f"no instruction count in valgrind's output:\n{valgrind_stderr[-2000:]}")
    return int(m.group(1).replace(",", ""))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", help="a finished run file (run.h5) whose last frame is the state")
    p.add_argument("--state", help="instead of --run: a state of benchmarks/flow_states.py")
    p.add_argument("--tile", type=int, default=1)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--steps", type=int, default=11, help="steps of the long count (>= 2)")
    p.add_argument("--src", nargs="+", default=[os.path.join(os.path.dirname(HERE), "src")],
                   help="src folders of the engines to count")
    p.add_argument("--labels", nargs="+", help="their names in the table (default: the folders)")
    p.add_argument("--method", default="nncg",
                   help="the solver: nncg, nlgs, <method>_skip<k> (engine_then_and_now.py's "
                   "settings) or default (each engine's own default)")
    p.add_argument("--out", default=os.path.join("results", "benchmarks",
                                                 "instruction_count.csv"))
    a = p.parse_args(argv)
    if a.method != "default" and not SETTING.match(a.method):
        p.error(f"--method: unknown setting {a.method!r}")
    if bool(a.run) == bool(a.state):
        p.error("one of --run, --state is required")
    if a.steps < 2 or a.tile < 1 or a.warmup < 0:
        p.error("--steps must be >= 2, --tile >= 1, --warmup >= 0")
    labels = a.labels or a.src
    if len(labels) != len(a.src):
        p.error("--labels needs one name per --src folder")
    for src in a.src:
        if not os.path.isfile(os.path.join(src, "chuteflow", "engine", "solver.py")):
            p.error(f"--src {src!r} is not a chuteflow src folder (no chuteflow/engine/solver.py)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        state = os.path.join(tmp, "state.npz")
        if a.state and a.tile != 1:
            p.error("--tile applies to --run only")
        make_state(state, a.run, a.state, a.tile, a.warmup)
        for label, src in zip(labels, a.src):
            src = os.path.abspath(src)
            count(state, 1, a.method, src)  # fills the cache: the two counts compile nothing
            n_long, r = count(state, a.steps, a.method, src)
            n_short, _ = count(state, 1, a.method, src)
            per_step = (n_long - n_short) / (a.steps - 1)
            row = dict(
                state=(os.path.basename(a.state) if a.state else
                       os.path.basename(os.path.dirname(os.path.abspath(a.run)))),
                tile=a.tile, warmup_steps=0 if a.state else a.warmup, engine=label,
                solver=a.method, steps_counted=a.steps - 1,
                instructions_per_step=per_step, mean_sweeps=r["mean_sweeps"],
                # over the mean sweeps × contacts a step of the long count (the work outside
                # the sweeps included)
                instructions_per_contact_sweep=per_step * a.steps / r["contact_sweeps"],
                # over the contacts the sweeps visited (fewer when open ones are skipped)
                instructions_per_contact_visit=(per_step * a.steps
                                                / r.get("contact_visits", r["contact_sweeps"])),
                state_sha256=r["state_sha256"], chuteflow=r["chuteflow"],
                date=time.strftime("%Y-%m-%d %H:%M"))
            print(row, flush=True)
            rows.append(row)
    new = pd.DataFrame(rows)
    if os.path.exists(a.out):
        old = pd.read_csv(a.out)
        keep = ~(old["state"].isin(new["state"]) & old["tile"].isin(new["tile"])
                 & old["engine"].isin(new["engine"]) & old["solver"].isin(new["solver"]))
        new = pd.concat([old[keep], new], ignore_index=True)
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    new.to_csv(a.out, index=False)
    print(new.to_string(index=False))


if __name__ == "__main__":
    main()
