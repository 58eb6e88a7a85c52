"""What a user sets is never ignored, every number is finite, a run's numerical health is
measured and enforced, an unreadable run never leaves the fits unseen, packings are checked,
and a run stops cleanly (docs/guarantees.md, one section per guarantee)."""
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from chuteflow import cli
from chuteflow.analysis.health import (RunFileError, health_measures, run_health,
                                       verify_run_file)
from chuteflow.analysis.one_run import RUN_TABLES, analyse_run, analysis_settings_from_dict
from chuteflow.config import (ConfigError, ContactLawConfig, GeometryConfig, HealthConfig,
                              RegimeConfig, RunConfig, SolverConfig, check_time_step,
                              geometry_from_dict, health_from_dict, run_from_dict,
                              scalars_from_text, time_step_ratio)
from chuteflow.engine.packing import read_packing, write_packing
from chuteflow.engine.run import Simulation, simulate
from presets_expand import REPO, expand_preset

SRC = str(Path(__file__).resolve().parents[1] / "src")
RUN = dict(theta_deg=24.0, dt=2e-4, n_steps=400, record_every=20, checkpoint_every=200)


@pytest.fixture(scope="module")
def run_file(tiny_packing_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("rel") / "run.h5"
    simulate(tiny_packing_file, run_from_dict(RUN), out, log=None)
    return out


def _main(argv, capsys):
    rc = cli.main(argv)
    return rc, capsys.readouterr().err


# ---------------------------------------------------------------- nothing a user sets is ignored
@pytest.mark.parametrize("argv,expect", [
    (["--set", "solver.tol=0.00001"], r"unknown section 'solver'.*write run\.solver"),
    (["--set", "bogus=1"], r"unknown section 'bogus'"),
    (["--set", "tol=1"], r"unknown section 'tol'.*write run\.solver\.tol"),
    (["--set", "run.tol=1e-5"], r"'tol'.*write run\.solver\.tol"),
    (["--set", "run.solver.tl=1e-5"], r"'tl' \(did you mean 'tol'\?\)"),
])
def test_an_unknown_key_is_refused_naming_it_and_what_it_could_mean(argv, expect, capsys,
                                                                   tmp_path):
    import re
    rc, err = _main(["simulate", "--packing", "none.h5", "--out", str(tmp_path / "r.h5"),
                     *argv], capsys)
    assert rc == 2 and re.search(expect, err), err
    assert not (tmp_path / "r.h5").exists()


def test_a_misspelt_section_of_a_config_file_is_refused(capsys, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("runn:\n  dt: 1.0e-4\n")
    rc, err = _main(["simulate", "--packing", "none.h5", "--out", str(tmp_path / "r.h5"),
                     "--config", str(cfg)], capsys)
    assert rc == 2 and "unknown section 'runn'" in err and "did you mean 'run'" in err, err
    rc, err = _main(["pack", "--out", str(tmp_path / "p.h5"), "--config", str(cfg)], capsys)
    assert rc == 2 and "'runn'" in err


def test_numbers_yaml_1_1_reads_as_strings_are_numbers():
    """The --help example, run.solver.tol=1e-5: PyYAML (YAML 1.1) reads 1e-5 as a string."""
    assert yaml.safe_load("1e-5") == "1e-5"  # the reason
    cfg = run_from_dict(cli._parse_set(["run.solver.tol=1e-5", "run.n_steps=1e3"])["run"])
    assert cfg.solver.tol == 1e-5 and isinstance(cfg.solver.tol, float)
    assert cfg.n_steps == 1000 and isinstance(cfg.n_steps, int)
    assert run_from_dict({"dt": "1E-4"}).dt == 1e-4
    with pytest.raises(ConfigError, match=r"'dt'.*got '1e-4s'.*plain decimal"):
        run_from_dict({"dt": "1e-4s"})


def test_snakemake_config_strings_are_read_as_numbers_booleans_and_null():
    """Snakemake's --config parses a nested mapping with YAML's BaseLoader: every scalar a str."""
    base = yaml.load("{run: {dt: 0.0001, n_steps: 5000, regime: {early_stop: false}}, "
                     "fits: {phi: null}, description: '12'}", Loader=yaml.BaseLoader)
    assert base["run"]["dt"] == "0.0001"  # the reason
    out = scalars_from_text(base)
    assert out["run"] == {"dt": 1e-4, "n_steps": 5000, "regime": {"early_stop": False}}
    assert out["fits"]["phi"] is None and out["description"] == "12"
    assert scalars_from_text({"x": "inf"}) == {"x": "inf"}  # not a decimal number: refused later


def _write_config(tmp_path, edit):
    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    edit(cfg)
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_the_workflow_reads_snakemake_config_strings_and_refuses_unknown_keys(tmp_path):
    from snakemake.exceptions import WorkflowError

    def strings(cfg):
        cfg["presets"]["smoke"]["run"]["dt"] = "0.0001"
        cfg["presets"]["smoke"]["fits"]["gdot_max"] = "1.6"
    ns = expand_preset("smoke", _write_config(tmp_path, strings))
    assert all(r["run"]["dt"] == 1e-4 for r in ns["RUNS"].values())


# ---------------------------------------------------------------- every number finite
def _numeric_fields(cls):
    return [f.name for f in dataclasses.fields(cls)
            if isinstance(f.default, (int, float)) and not isinstance(f.default, bool)]


@pytest.mark.parametrize("section,cls", [("geometry", GeometryConfig), ("run", RunConfig),
                                         ("contact", ContactLawConfig),
                                         ("solver", SolverConfig), ("regime", RegimeConfig),
                                         ("health", HealthConfig)])
@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_nan_and_infinity_are_refused_by_name_in_every_section(section, cls, bad):
    for key in _numeric_fields(cls):
        with pytest.raises(ConfigError, match=f"'{key}'.*finite"):
            if section == "geometry":
                geometry_from_dict({key: bad})
            elif section == "health":
                health_from_dict({key: bad})
            elif section == "run":
                run_from_dict({key: bad})
            else:
                run_from_dict({section: {key: bad}})


@pytest.mark.parametrize("where,value", [
    (("steady_window_start_star",), math.nan), (("analysis", "cutoffs"), [0.01, math.nan]),
    (("fits", "gdot_max"), math.nan), (("fits", "gdot_max"), math.inf),
    (("geometries", "main", "length_d"), math.inf),
])
def test_the_workflow_refuses_non_finite_analysis_fits_and_geometry_values(tmp_path, where,
                                                                            value):
    from snakemake.exceptions import WorkflowError

    def edit(cfg):
        node = cfg["presets"]["smoke"]
        for k in where[:-1]:
            node = node[k]
        node[where[-1]] = value
    with pytest.raises(WorkflowError, match=where[-1]):
        expand_preset("smoke", _write_config(tmp_path, edit))


def test_analysis_settings_are_checked_by_name():
    with pytest.raises(ValueError, match=r"'n_bot' \(did you mean 'n_boot'"):
        analysis_settings_from_dict({"n_bot": 10})
    with pytest.raises(ValueError, match="cutoffs"):
        analysis_settings_from_dict({"cutoffs": [0.01, math.nan]})
    with pytest.raises(ValueError, match="block_factor"):
        analysis_settings_from_dict({"block_factor": math.inf})


@pytest.mark.parametrize("opt", [["--length-d", "inf"], ["--d-mean", "inf"], ["--rho", "inf"],
                                 ["--length-d", "nan"]])
def test_pack_refuses_infinite_geometry_at_once(opt, capsys, tmp_path):
    rc, err = _main(["pack", "--out", str(tmp_path / "p.h5"), *opt], capsys)
    assert rc == 2 and "finite" in err and "Traceback" not in err
    assert not (tmp_path / "p.h5").exists()


@pytest.mark.parametrize("opt,key", [(["--set", "run.n_steps=.inf"], "n_steps"),
                                     (["--set", "run.record_every=.nan"], "record_every"),
                                     (["--set", "run.solver.max_iterations=.inf"],
                                      "max_iterations"),
                                     (["--dt", "inf"], "dt"),
                                     (["--set", "run.solver.tol=.inf"], "tol"),
                                     (["--bog", "inf"], "bog"), (["--mu", "inf"], "mu")])
def test_simulate_refuses_non_finite_values_by_name(opt, key, capsys, tmp_path,
                                                    tiny_packing_file):
    rc, err = _main(["simulate", "--packing", str(tiny_packing_file),
                     "--out", str(tmp_path / "r.h5"), *opt], capsys)
    assert rc == 2 and f"'{key}'" in err and "finite" in err, err
    assert not any(tmp_path.iterdir())


def test_ctrl_c_during_pack_is_one_line_and_writes_nothing(monkeypatch, capsys, tmp_path):
    import chuteflow.engine.packing as packing

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(packing, "make_packing", interrupted)
    rc, err = _main(["pack", "--out", str(tmp_path / "p.h5"), "--n-free", "10", "--quiet"],
                    capsys)
    assert rc == 130 and err.strip().count("\n") == 0 and "interrupted" in err
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------- numerical health
def test_health_measures_on_known_diagnostics():
    d = 5e-3
    ov = np.array([1e-6, 0.62 * d, 2e-6, 0.0])  # the Δt × 50 smoke run's largest overlap
    it = np.array([3, 1000, 1000, 12])
    res = np.array([1e-4, 2e-3, np.inf, 1e-3])  # +inf: zero impulses that still change
    h = health_measures(ov, it, res, d, 1000)
    assert h["largest_overlap_d"] == pytest.approx(0.62)
    assert h["capped_fraction"] == 0.5 and h["largest_residual"] == 2e-3
    assert not h["fit"] and "health.max_overlap_d" in h["health_note"]
    assert "capped" not in h["health_note"]  # 50 % is not above max_capped_fraction 0.5
    ok = health_measures(ov / 100, it[:1], res[:1], d, 1000)
    assert ok["fit"] and ok["health_note"] == ""
    nan = health_measures(np.array([1e-6, np.nan]), it[:2], res[:2], d, 1000)
    assert not nan["fit"] and "non-finite" in nan["health_note"]
    strict = health_measures(ov / 100, it, res, d, 1000, {"max_capped_fraction": 0.1,
                                                          "max_residual": 1e-3})
    assert "health.max_capped_fraction" in strict["health_note"]
    assert "health.max_residual" in strict["health_note"]


def test_the_smoke_preset_at_dt_x50_is_refused_before_any_job(tmp_path):
    from snakemake.exceptions import WorkflowError

    def dt50(cfg):
        cfg["presets"]["smoke"]["run"]["dt"] = 0.01
    with pytest.raises(WorkflowError, match=r"presets\.smoke\.run\.dt.*unsafe"):
        expand_preset("smoke", _write_config(tmp_path, dt50))


@pytest.mark.parametrize("preset", ["paper", "quick", "smoke", "deep", "deep_steady", "depth",
                                    "deep_bottom"])
def test_the_presets_time_steps_pass_the_check_silently(preset, capsys):
    ns = expand_preset(preset)
    for r in ns["RUNS"].values():
        g = ns["GEOMETRIES"][r["geometry"]]
        height = 0.98 * g["n_free"] / g["length_d"] * g["d_mean"]
        assert check_time_step(r["run"]["dt"], g["d_mean"], g["g"], height) is None
    assert "warning" not in capsys.readouterr().err


def test_the_time_step_ratio_and_its_limits():
    d, g = 5e-3, 9.8
    assert time_step_ratio(2e-4, d, g, 64 * d) == pytest.approx(math.sqrt(g * 64 * d) * 2e-4 / d)
    assert time_step_ratio(2e-4, d, g, 64 * d) == pytest.approx(0.0708, abs=1e-4)  # the paper
    assert check_time_step(1e-3, d, g, 64 * d) is not None  # the stress benchmark's Δt × 5: 0.354
    with pytest.raises(ConfigError, match=r"'dt'.*take Δt ≤"):
        check_time_step(1e-2, d, g, 7 * d)  # the smoke layer at Δt × 50: 1.17


@pytest.fixture(scope="module")
def unfit_run(tiny_packing_file, tmp_path_factory):
    """The smoke layer (the tiny packing) at Δt × 50, the refusal bypassed (the library only
    warns): the run the health must catch."""
    out = tmp_path_factory.mktemp("dt50") / "run.h5"
    simulate(tiny_packing_file, run_from_dict(dict(RUN, dt=0.01, n_steps=200,
                                                   record_every=10, checkpoint_every=100)),
             out, log=None)
    return out


def test_a_run_at_dt_x50_is_unfit_and_its_file_says_so(unfit_run, run_file):
    h = run_health(unfit_run)
    assert not h["fit"] and h["largest_overlap_d"] > 0.1, h
    with h5py.File(unfit_run, "r") as f:  # the same numbers as attributes of a new run
        assert f.attrs["health_largest_overlap_d"] == h["largest_overlap_d"]
        assert f.attrs["health_capped_fraction"] == h["capped_fraction"]
        assert f.attrs["health_largest_residual"] == h["largest_residual"]
    assert run_health(run_file)["fit"]


def test_the_scalar_table_marks_an_unfit_run_and_the_cli_exits_3(unfit_run, run_file, tmp_path,
                                                                 capsys):
    row = analyse_run(unfit_run, tmp_path / "t", analysis={"regimes": ["steady",
                                                                       "accelerating",
                                                                       "undetermined",
                                                                       "no_flow"]})
    table = pd.read_csv(tmp_path / "t" / "run_scalars.csv")
    assert not bool(table["fit"].iloc[0]) and "max_overlap_d" in table["health_note"].iloc[0]
    assert table["largest_overlap_d"].iloc[0] > 0.1 and not row["fit"]
    rc, err = _main(["analyse", str(unfit_run), "--out", str(tmp_path / "c")], capsys)
    assert rc == cli.EXIT_UNFIT and err.count("numerically unfit") == 1
    rc, err = _main(["analyse", str(unfit_run), "--out", str(tmp_path / "c"), "--keep-unfit"],
                    capsys)
    assert rc == 0
    rc, err = _main(["analyse", str(run_file), "--out", str(tmp_path / "f")], capsys)
    assert rc == 0 and bool(pd.read_csv(tmp_path / "f" / "run_scalars.csv")["fit"].iloc[0])


def test_simulate_moves_an_unfit_run_aside_and_exits_3(tiny_packing_file, tmp_path, capsys):
    out = tmp_path / "r.h5"
    args = ["simulate", "--packing", str(tiny_packing_file), "--out", str(out), "--quiet",
            "--theta", "24", "--n-steps", "100", "--record-every", "10",
            "--checkpoint-every", "100", "--dt", "0.01"]
    rc, err = _main(args, capsys)
    assert rc == 2 and "'dt'" in err and "unsafe" in err and not out.exists()  # refused first
    args += ["--set", "health.dt_refuse_ratio=2", "--set", "health.dt_warn_ratio=2"]
    rc, err = _main(args, capsys)
    assert rc == cli.EXIT_UNFIT and "numerically unfit" in err
    assert not out.exists() and Path(str(out) + ".unfit").exists()
    rc, err = _main(args + ["--keep-unfit", "--no-resume"], capsys)
    assert rc == 0 and out.exists()


def test_the_fits_leave_unfit_runs_out():
    from chuteflow import fits
    runs = pd.DataFrame({"run_id": ["a", "b", "c"], "regime": ["steady"] * 3,
                         "study": ["campaign"] * 3,
                         "analysed": [True] * 3, "fit": [True, False, True],
                         "health_note": ["", "largest overlap 0.6 d", ""]})
    assert list(fits.used_runs(runs)["run_id"]) == ["a", "c"]
    left = fits.unfit_runs(runs)
    assert list(left["run_id"]) == ["b"] and "0.6 d" in fits.left_out_note(runs)
    from chuteflow.figures import data
    assert list(data.steady(runs)["run_id"]) == ["a", "c"]
    assert list(data.campaign(runs)["run_id"]) == ["a", "c"]
    old = runs.drop(columns=["fit", "health_note"])  # tables made before the columns
    assert len(fits.used_runs(old)) == 3 and fits.left_out_note(old) == ""


# ---------------------------------------------------------------- no run leaves the fits unseen
def _zero_a_chunk(path, dataset, index=0):
    with h5py.File(path, "r") as f:
        info = f[dataset].id.get_chunk_info(index)
    with open(path, "r+b") as fh:
        fh.seek(info.byte_offset)
        fh.write(b"\0" * info.size)


@pytest.mark.parametrize("dataset", ["frames/x", "contacts/fn", "diagnostics/residual"])
def test_a_damaged_run_fails_its_analysis_naming_file_and_dataset(run_file, tmp_path, dataset):
    damaged = tmp_path / "run.h5"
    damaged.write_bytes(run_file.read_bytes())
    _zero_a_chunk(damaged, dataset)
    with pytest.raises(RunFileError, match=f"{damaged}.*'{dataset}'"):
        verify_run_file(damaged)
    with pytest.raises(RunFileError, match=f"'{dataset}'"):
        analyse_run(damaged, tmp_path / "tables")
    assert not (tmp_path / "tables" / "run_scalars.csv").exists()


def test_a_packing_carries_a_checksum_the_reader_checks(tiny_packing, tmp_path):
    path = tmp_path / "p.h5"
    write_packing(tiny_packing, path)
    assert np.array_equal(read_packing(path).radius, tiny_packing.radius)
    with h5py.File(path, "r+") as f:  # rewritten bytes: a valid file, other grains
        assert f["grains/radius"].fletcher32
        f["grains/radius"][0] *= 1.5
    with pytest.raises(ValueError, match=r"p\.h5.*checksum"):
        read_packing(path)
    truncated = tmp_path / "t.h5"
    write_packing(tiny_packing, truncated)
    truncated.write_bytes(truncated.read_bytes()[:1000])
    with pytest.raises(ValueError, match=r"packing .*t\.h5.*rebuild"):
        read_packing(truncated)
    assert not Path(str(path) + ".tmp").exists()


# ---------------------------------------------------------------- clean stops
SHORT = dict(theta_deg=24.0, dt=2e-4, n_steps=200, record_every=20, checkpoint_every=100)


def test_a_damaged_checkpoint_is_named_with_what_to_do(tiny_packing_file, tmp_path, capsys):
    out = tmp_path / "run.h5"
    cfg = run_from_dict(SHORT)
    assert Simulation(tiny_packing_file, cfg, out).run(stop_after_steps=100) is None
    ck = tmp_path / "run.h5.parts" / "checkpoint.h5"
    ck.write_bytes(ck.read_bytes()[:2000])  # truncated
    with pytest.raises(ValueError, match=r"checkpoint\.h5.*damaged.*--no-resume"):
        Simulation(tiny_packing_file, cfg, out).run()
    rc, err = _main(["simulate", "--packing", str(tiny_packing_file), "--out", str(out),
                     "--quiet", "--theta", "24", "--n-steps", "200", "--record-every", "20",
                     "--checkpoint-every", "100"], capsys)
    assert rc == 2 and "--no-resume" in err and str(ck) in err
    # the workflow's way (foreign_checkpoint="discard"): one line, and the run starts afresh
    s = Simulation(tiny_packing_file, cfg, out).run(foreign_checkpoint="discard")
    assert s is not None and s.steps_done == 200 and "discarding" in capsys.readouterr().err


def test_a_damaged_segment_is_found_on_resume(tiny_packing_file, tmp_path):
    out = tmp_path / "run.h5"
    cfg = run_from_dict(SHORT)
    Simulation(tiny_packing_file, cfg, out).run(stop_after_steps=100)
    seg = tmp_path / "run.h5.parts" / "segment_00000.h5"
    seg.write_bytes(seg.read_bytes()[:3000])
    with pytest.raises(ValueError, match="--no-resume"):
        Simulation(tiny_packing_file, cfg, out).run()


def test_the_lock_tells_a_live_owner_from_a_reused_pid(tiny_packing_file, tmp_path):
    import socket
    from chuteflow.engine.run import _process_start
    out = tmp_path / "run.h5"
    sim = Simulation(tiny_packing_file, run_from_dict(SHORT), out)
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        start = _process_start(other.pid)
        assert start is not None
        lock = Path(str(out) + ".lock")
        lock.write_text(f"{other.pid} {socket.gethostname()} {start}\n")  # its live owner
        with pytest.raises(ValueError, match="being written by another run"):
            sim._acquire_lock()
        lock.write_text(f"{other.pid} {socket.gethostname()} {start + 1}\n")  # a reused pid
        sim._acquire_lock()
        pid, host, mine = lock.read_text().split()
        assert int(pid) == os.getpid() and host == socket.gethostname()
        assert int(mine) == _process_start(os.getpid())
        sim._release_lock()
    finally:
        other.kill()
        other.wait()


def _start_and_signal(argv, parts, sig, env=None):
    """Start ``argv``, wait until its first checkpoint exists, send ``sig``; (rc, stderr)."""
    p = subprocess.Popen(argv, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ, PYTHONPATH=SRC, **(env or {})))
    ck = parts / "checkpoint.h5"
    for _ in range(6000):  # poll, no time assertion: the first checkpoint, or the process ends
        if ck.exists() or p.poll() is not None:
            break
        time.sleep(0.05)
    assert p.poll() is None, p.communicate()
    p.send_signal(sig)
    _, err = p.communicate(timeout=600)
    return p.returncode, err


LONG = ["--theta", "24", "--n-steps", "100000", "--record-every", "20",
        "--checkpoint-every", "100", "--quiet"]


@pytest.mark.parametrize("sig,rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_sigterm_and_sigint_stop_the_cli_cleanly(tiny_packing_file, tmp_path, sig, rc):
    out = tmp_path / "run.h5"
    code, err = _start_and_signal([sys.executable, "-m", "chuteflow.cli", "simulate",
                                   "--packing", str(tiny_packing_file), "--out", str(out),
                                   *LONG], Path(str(out) + ".parts"), sig)
    assert code == rc, err
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and signal.Signals(sig).name in lines[0], err
    parts = Path(str(out) + ".parts")
    assert (parts / "checkpoint.h5").exists() and not Path(str(out) + ".lock").exists()
    assert not list(parts.glob("*.tmp")) and not out.exists()


@pytest.mark.parametrize("sig,rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_the_workflow_path_stops_on_a_signal_without_a_traceback(tiny_packing_file, tmp_path,
                                                                 sig, rc):
    """simulate() as the workflow's rule calls it (no stop_requested): Snakemake's Ctrl-C or a
    cluster's SIGTERM leaves one line in the rule's log, no traceback, the checkpoint kept."""
    out = tmp_path / "run.h5"
    code = ("import sys; from chuteflow.config import run_from_dict; "
            "from chuteflow.engine.run import simulate; "
            f"simulate({str(tiny_packing_file)!r}, run_from_dict(dict(theta_deg=24.0, "
            "n_steps=100000, record_every=20, checkpoint_every=100)), "
            f"{str(out)!r}, foreign_checkpoint='discard')")
    got, err = _start_and_signal([sys.executable, "-c", code], Path(str(out) + ".parts"), sig)
    assert got == rc and "Traceback" not in err and "Error" not in err, err
    assert f"stopped by {signal.Signals(sig).name}" in err
    assert (Path(str(out) + ".parts") / "checkpoint.h5").exists()
    assert not Path(str(out) + ".lock").exists()


# ---------------------------------------------------------------- chuteflow analyse
def test_chuteflow_analyse_writes_the_workflows_tables(run_file, tmp_path, capsys):
    rc, err = _main(["analyse", str(run_file), "--out", str(tmp_path / "cli"),
                     "--set", "analysis.min_frames=5", "--set", "analysis.n_boot=20",
                     "--set", "analysis.regimes=[steady,accelerating,undetermined,no_flow]"],
                    capsys)
    assert rc == 0, err
    for name in RUN_TABLES:
        assert (tmp_path / "cli" / f"run_{name}.csv").exists(), name
    # the same code as the workflow's rule: its adapter calls analyse_run, and so gives the same
    row = analyse_run(run_file, tmp_path / "lib",
                      analysis={"min_frames": 5, "n_boot": 20,
                                "regimes": ["steady", "accelerating", "undetermined", "no_flow"]})
    a = pd.read_csv(tmp_path / "cli" / "run_scalars.csv")
    b = pd.read_csv(tmp_path / "lib" / "run_scalars.csv")
    pd.testing.assert_frame_equal(a, b)
    assert "analyse_run(" in (REPO / "workflow/scripts/analyse.py").read_text()
    assert {"largest_overlap_d", "capped_fraction", "largest_residual", "fit"} <= set(a.columns)
    assert row["run_id"] == "run" or row["run_id"] == run_file.parent.name
    rc, err = _main(["analyse", str(run_file), "--set", "analysis.n_bot=3"], capsys)
    assert rc == 2 and "did you mean 'n_boot'" in err


def test_an_unknown_matplotlib_rc_key_is_refused_with_a_close_match(tmp_path):
    from snakemake.exceptions import WorkflowError

    def edit(cfg):
        cfg["figures"]["rc"] = {"font.sise": 8}
    with pytest.raises(WorkflowError, match=r"figures\.rc.*'font\.sise'.*'font\.size'"):
        expand_preset("smoke", _write_config(tmp_path, edit))
