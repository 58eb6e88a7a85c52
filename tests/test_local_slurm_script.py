"""Cheap checks of workflow/cluster/local-slurm.sh: no root, no SLURM, no daemons.

Every call points LOCAL_SLURM_STATE_DIR at a temporary directory, so the real state under
/var/lib/local-slurm (and any daemons it records) is never read or touched. The full-cluster run
(`start`, sbatch, snakemake --executor slurm, `stop`) is not done here.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "workflow" / "cluster" / "local-slurm.sh"
DAEMONS = ["slurmd", "slurmctld", "slurmdbd", "mariadbd", "munged"]

pytestmark = pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")


def run(*args: str, state: Path, timeout: float = 30) -> subprocess.CompletedProcess:
    env = dict(os.environ, LOCAL_SLURM_STATE_DIR=str(state))
    return subprocess.run(
        ["bash", str(SCRIPT), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_script_exists_and_parses():
    assert SCRIPT.is_file()
    subprocess.run(["bash", "-n", str(SCRIPT)], check=True)
    text = SCRIPT.read_text()
    assert "set -euo pipefail" in text
    code = "\n".join(line.split("#", 1)[0] for line in text.splitlines())
    # Never stop processes by name, never remove packages.
    for banned in ("pkill", "killall", "purge", "apt-get remove", "autoremove"):
        assert banned not in code, banned


@pytest.mark.skipif(shutil.which("shellcheck") is None, reason="shellcheck not installed")
def test_shellcheck_clean():
    subprocess.run(["shellcheck", "-S", "warning", str(SCRIPT)], check=True)


def test_usage_on_unknown_subcommand(tmp_path):
    res = run("bogus", state=tmp_path)
    assert res.returncode == 2
    assert "start" in res.stderr and "stop" in res.stderr and "status" in res.stderr


def test_help(tmp_path):
    res = run("--help", state=tmp_path)
    assert res.returncode == 0
    assert "LOCAL_SLURM_STATE_DIR" in res.stdout


def test_status_with_nothing_recorded(tmp_path):
    res = run("status", state=tmp_path)
    assert res.returncode == 3, res
    assert "not running" in res.stdout
    assert res.stderr == ""


def test_stop_with_nothing_recorded(tmp_path):
    res = run("stop", state=tmp_path)
    assert res.returncode == 0, res
    assert "nothing to stop" in res.stdout
    assert res.stderr == ""


def test_reused_pid_is_never_signalled(tmp_path):
    """A pid file naming a live process that is not the daemon: reported dead, left alive."""
    other = subprocess.Popen(["sleep", "60"])
    try:
        pids = tmp_path / "pids"
        pids.mkdir()
        (pids / "munged.pid").write_text(f"{other.pid}\n")
        res = run("status", state=tmp_path)
        assert res.returncode == 1, res
        assert f"munged     not running (recorded pid {other.pid})" in res.stdout
        res = run("stop", state=tmp_path)
        assert res.returncode == 0, res
        assert "was not running" in res.stdout
        assert not (pids / "munged.pid").exists()
        assert other.poll() is None, "stop signalled a process that is not munged"
    finally:
        other.kill()
        other.wait()


def test_stop_terminates_recorded_daemon(tmp_path):
    """A process whose comm is 'munged' (a copy of sleep) is stopped by its recorded PID."""
    fake = tmp_path / "munged"
    shutil.copy(shutil.which("sleep"), fake)
    proc = subprocess.Popen([str(fake), "60"])
    try:
        deadline = time.monotonic() + 5
        comm = Path(f"/proc/{proc.pid}/comm")
        while comm.read_text().strip() != "munged" and time.monotonic() < deadline:
            time.sleep(0.05)
        pids = tmp_path / "pids"
        pids.mkdir()
        (pids / "munged.pid").write_text(f"{proc.pid}\n")
        res = run("status", state=tmp_path)
        assert res.returncode == 0, res
        assert f"munged     running (pid {proc.pid})" in res.stdout
        res = run("stop", state=tmp_path)
        assert res.returncode == 0, res
        assert f"munged stopped (pid {proc.pid})" in res.stdout
        assert proc.wait(timeout=5) is not None
        assert not (pids / "munged.pid").exists()
        res = run("status", state=tmp_path)
        assert res.returncode == 3
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.skipif(sys.platform != "linux", reason="needs /proc")
def test_start_refuses_without_root(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("running as root: start would really start the cluster")
    res = run("start", state=tmp_path)
    assert res.returncode == 1
    assert "must run as root" in res.stderr
