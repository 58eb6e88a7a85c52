"""The workflow on SLURM: workflow/profiles/slurm, its conda environment, and a real run.

The real run (test_smoke_on_slurm_matches_a_local_run) starts a single-node SLURM cluster with
workflow/cluster/local-slurm.sh (munged, MariaDB, slurmdbd, slurmctld, slurmd), runs the smoke
preset through `snakemake --profile workflow/profiles/slurm`, runs it again locally with
`--cores 2`, and checks that both give the same files and the same per-run tables (the engine is
deterministic). It stops the cluster afterwards if it started it. It runs only when asked:
CHUTEFLOW_TEST_SLURM=1, as root (it installs Debian packages if missing and starts daemons).
Measured on the 2-core machine (shared): 7 min 25 s in all; cluster start 4.6 s, SLURM run 331 s
(287 s on a quieter machine; 35 jobs, ~10-20 s each of which most is the job's own snakemake
start-up, two at a time on 2 CPUs), local run 104 s (68 s), stop ~2 s. A later run, on a warm
machine, took 2 min 8 s for this file and tests/test_local_slurm_script.py. It is not part of the
default run: `.ci/run-slurm` runs it as a job of its own.

The other tests here are cheap and always run: the conda environment's pins agree with
environment-lock.txt, and the profile parses and gives the simulations their scaled resources.
"""
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "workflow" / "cluster" / "local-slurm.sh"
PROFILE = "workflow/profiles/slurm"
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
if not os.path.exists(SNAKEMAKE):
    SNAKEMAKE = shutil.which("snakemake") or "snakemake"
SLURM_TIMEOUT = 1200  # s, for the whole SLURM run (measured ~290 s); `timeout -s INT`


def _copy_workflow(dest: Path) -> Path:
    """The files a run needs, so that the test writes nothing into the repository."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("Snakefile", "config.yaml", "environment-lock.txt"):
        shutil.copy2(REPO / name, dest / name)
    shutil.copytree(REPO / "workflow", dest / "workflow",
                    ignore=shutil.ignore_patterns("__pycache__", ".snakemake"))
    # the package's sources are code inputs of the analysis, fits and figure rules (the code
    # that runs is the installed package)
    shutil.copytree(REPO / "src" / "chuteflow", dest / "src" / "chuteflow",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _env_without_controller(tmp: Path) -> dict:
    """A stub `scontrol` that fails at once: the SLURM plugin runs `scontrol show config` when
    snakemake loads it, and waits 10 s for it when no controller runs (see test_workflow.py)."""
    fake = tmp / "fakebin"
    fake.mkdir(exist_ok=True)
    (fake / "scontrol").write_text("#!/bin/sh\nexit 1\n")
    (fake / "scontrol").chmod(0o755)
    return dict(os.environ, PATH=f"{fake}{os.pathsep}{os.environ.get('PATH', '')}")


def _run(cmd, cwd, env=None, timeout=600):
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    dt = time.monotonic() - t0
    if p.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, cmd))} failed ({p.returncode}) after {dt:.0f} s:\n"
                             f"{p.stdout[-4000:]}\n{p.stderr[-6000:]}")
    return p, dt


def _pins(lines):
    out = {}
    for line in lines:
        m = re.match(r"^\s*(?:-\s*)?([A-Za-z0-9_.\-]+)==([^\s#]+)", line)
        if m:
            out[m.group(1).lower().replace("_", "-")] = m.group(2)
    return out


# --- cheap checks ------------------------------------------------------------------------------
def test_conda_env_pins_agree_with_the_lock_file():
    env = yaml.safe_load((REPO / "workflow" / "envs" / "chuteflow.yaml").read_text())
    assert "python=3.11" in env["dependencies"]
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    pinned = _pins(pip)
    lock = _pins((REPO / "environment-lock.txt").read_text().splitlines())
    assert pinned, pip
    wrong = {k: (v, lock.get(k)) for k, v in pinned.items() if lock.get(k) != v}
    assert not wrong, f"envs/chuteflow.yaml pin != environment-lock.txt: {wrong}"
    # chuteflow's direct dependencies are all in the environment
    for dep in ("numpy", "numba", "scipy", "pandas", "h5py", "matplotlib", "pyyaml", "tqdm",
                "jsonschema"):
        assert dep in pinned, dep


def test_every_rule_with_an_action_has_the_conda_env():
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        if smk.name == "figures.smk":  # owned elsewhere; `snakemake --lint` covers it
            continue
        text = smk.read_text()
        n_actions = len(re.findall(r"^\s+(?:script|shell|run):", text, flags=re.M))
        # a rule inside an `if` (analyse.smk, packing.smk: the published sources) is indented
        n_conda = len(re.findall(r'^\s+conda:\n\s+"\.\./envs/chuteflow\.yaml"', text, flags=re.M))
        assert n_conda == n_actions, smk.name


def _smoke_runs():
    """Number of simulations of the smoke preset (from config.yaml)."""
    smoke = yaml.safe_load((REPO / "config.yaml").read_text())["presets"]["smoke"]
    return sum(len(b["theta_deg"]) * len(b["bog"]) * len(b.get("e", [0]))
               for b in smoke["campaign"])


@pytest.mark.slow
def test_profile_parses_and_simulations_get_scaled_resources(tmp_path):
    """A dry run through the profile: it is valid for this snakemake and the plugin, and the
    simulations of the smoke preset ask for the runtime / mem_mb that common.smk estimates."""
    wd = _copy_workflow(tmp_path / "wf")
    p, _ = _run([SNAKEMAKE, "--profile", PROFILE, "-n", "--config", "preset=smoke"], wd,
                env=_env_without_controller(tmp_path), timeout=300)
    out = p.stdout + p.stderr
    blocks = re.findall(r"^rule simulate:\n(.*?)(?:\n\n|\Z)", out, flags=re.M | re.S)
    assert len(blocks) == _smoke_runs(), out[-3000:]
    for b in blocks:
        line = re.search(r"resources: (.*)", b).group(1)
        res = dict(kv.split("=", 1) for kv in line.split(", "))
        assert (res["runtime"], res["mem_mb"], res["slurm_partition"]) == ("5", "754", "debug"), b


# --- the real cluster ----------------------------------------------------------------------------
def _gate():
    if os.environ.get("CHUTEFLOW_TEST_SLURM") != "1":
        return "set CHUTEFLOW_TEST_SLURM=1 to run the smoke preset on a real local SLURM (2-8 min)"
    if os.geteuid() != 0:
        return "needs root: starts munged, MariaDB, slurmdbd, slurmctld and slurmd"
    if shutil.which("apt-get") is None and shutil.which("slurmctld") is None:
        return "no SLURM and no apt-get to install it (Debian only)"
    return None


def _cluster_status():
    return subprocess.run(["bash", str(SCRIPT), "status"], capture_output=True, text=True,
                          timeout=60).returncode


@pytest.fixture(scope="module")
def local_slurm():
    """The local cluster, started for this module and stopped afterwards; a cluster that already
    ran (someone else's) is used and left running."""
    was_running = _cluster_status() == 0
    _, dt = _run(["bash", str(SCRIPT), "start"], REPO, timeout=300)
    print(f"local-slurm start: {dt:.1f} s (was running: {was_running})")
    try:
        yield
    finally:
        if not was_running:
            subprocess.run(["bash", str(SCRIPT), "stop"], timeout=120, check=False)


def _files(root: Path):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


@pytest.mark.slow
@pytest.mark.skipif(_gate() is not None, reason=_gate() or "")
def test_smoke_on_slurm_matches_a_local_run(local_slurm, tmp_path):
    wd_slurm = _copy_workflow(tmp_path / "slurm")
    wd_local = _copy_workflow(tmp_path / "local")

    # Through the profile, as a user would; only the first status check comes sooner (2 s, not
    # the 40 s a busy cluster wants). timeout -s INT: if polling broke, SIGTERM would wait forever.
    p, t_slurm = _run(["timeout", "-s", "INT", "-k", "30", str(SLURM_TIMEOUT), SNAKEMAKE,
                       "--profile", PROFILE, "--config", "preset=smoke",
                       "--slurm-init-seconds-before-status-checks", "2"],
                      wd_slurm, timeout=SLURM_TIMEOUT + 60)
    # The jobs went through SLURM, and its accounting saw them complete.
    submitted = re.findall(
        r"submitted with SLURM jobid (\d+) \(log: \S*/slurm_logs/rule_([A-Za-z0-9_]+)/",
        p.stdout + p.stderr)
    rules = [r for _, r in submitted]
    assert rules.count("simulate") == _smoke_runs() and rules.count("packing") == 2, submitted
    ids = ",".join(j for j, _ in submitted)
    acct = subprocess.run(["sacct", "-n", "-X", "-P", "-j", ids, "-o", "JobID,State"],
                          capture_output=True, text=True, timeout=60).stdout.split()
    states = dict(line.split("|", 1) for line in acct)
    assert set(states) == {j for j, _ in submitted} and set(states.values()) == {"COMPLETED"}, states
    _, t_local = _run([SNAKEMAKE, "--cores", "2", "--config", "preset=smoke"], wd_local,
                      timeout=600)
    print(f"smoke preset: SLURM {t_slurm:.0f} s, local {t_local:.0f} s")

    root_s, root_l = wd_slurm / "results" / "smoke", wd_local / "results" / "smoke"
    files_s, files_l = _files(root_s), _files(root_l)
    assert files_s == files_l, (sorted(set(files_s) ^ set(files_l)))
    assert any(f.startswith("figures/") for f in files_s)
    for f in files_s:
        assert (root_s / f).stat().st_size > 0 or f.startswith("logs/"), f

    # Deterministic engine and seeded bootstrap: the same tables, value for value.
    tables = [f for f in files_s if re.match(r"runs/[^/]+/run_scalars\.csv$", f)]
    assert len(tables) == _smoke_runs(), tables
    tables += [f for f in files_s if f.startswith("runs/") and f.endswith(".csv")]
    tables += ["tables/runs.csv", "tables/phase_diagram.csv"]
    for f in dict.fromkeys(tables):
        a, b = pd.read_csv(root_s / f), pd.read_csv(root_l / f)
        pd.testing.assert_frame_equal(a, b, check_exact=True, obj=f)
