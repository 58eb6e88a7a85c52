"""The Snakemake workflow: smoke preset end to end, paper preset DAG, config validation, reruns.

The workflow files are copied into a temporary directory and run there, so the tests neither
write into the repository's results/ nor touch its files (the touch test touches the copy).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
if not os.path.exists(SNAKEMAKE):
    SNAKEMAKE = shutil.which("snakemake") or "snakemake"

pytestmark = pytest.mark.slow


def _env(tmp):
    """The SLURM executor plugin runs `scontrol show config` (10 s timeout) when snakemake loads
    its plugins; with the SLURM client installed and no controller up, every snakemake call would
    wait for it. A stub `scontrol` that fails at once avoids that (local runs never use SLURM)."""
    fake = tmp / "fakebin"
    fake.mkdir(exist_ok=True)
    stub = fake / "scontrol"
    stub.write_text("#!/bin/sh\nexit 1\n")
    stub.chmod(0o755)
    env = dict(os.environ, PATH=f"{fake}{os.pathsep}{os.environ.get('PATH', '')}")
    return env


def _copy_workflow(dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(REPO / "Snakefile", dest / "Snakefile")
    shutil.copy2(REPO / "config.yaml", dest / "config.yaml")
    for sub in ("rules", "schemas", "scripts", "report", "profiles", "envs"):
        if (REPO / "workflow" / sub).exists():
            shutil.copytree(REPO / "workflow" / sub, dest / "workflow" / sub,
                            ignore=shutil.ignore_patterns("__pycache__"))
    # the package's sources are code inputs of the analysis, fits and figure rules (the code
    # that runs is the installed package)
    shutil.copytree(REPO / "src" / "chuteflow", dest / "src" / "chuteflow",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _smk(wd: Path, *args, env=None, check=True, timeout=300):
    p = subprocess.run([SNAKEMAKE, *args], cwd=wd, env=env, capture_output=True, text=True,
                       timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({p.returncode}):\n"
                             f"{p.stdout[-4000:]}\n{p.stderr[-4000:]}")
    return p


def _job_counts(text: str) -> dict:
    """{rule: count} from the 'Job stats' table of a dry run."""
    counts, on = {}, False
    for line in text.splitlines():
        if line.startswith("Job stats"):
            on = True
            continue
        if on:
            m = re.match(r"^(\S+)\s+(\d+)\s*$", line)
            if m:
                counts[m.group(1)] = int(m.group(2))
            elif counts and not line.strip():
                break
    return counts


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The smoke preset run once with --cores 2 in a copy of the workflow."""
    tmp = tmp_path_factory.mktemp("wf")
    wd = _copy_workflow(tmp / "wf")
    env = _env(tmp)
    _smk(wd, "--cores", "2", "--config", "preset=smoke", env=env)
    return wd, env


def test_smoke_outputs_exist_and_are_not_empty(smoke):
    wd, _ = smoke
    root = wd / "results" / "smoke"
    cfg = yaml.safe_load((wd / "config.yaml").read_text())["presets"]["smoke"]
    n_runs = sum(len(b["theta_deg"]) * len(b["bog"]) * len(b.get("e", [0])) for b in cfg["campaign"])
    runs = sorted(p.name for p in (root / "runs").iterdir())
    assert len(runs) == n_runs
    for rid in runs:
        for name in ("run.h5", "run_scalars.csv", "run_profiles.csv", "run_correlation.csv",
                     "run_eta_pdf.csv", "run_timeseries.csv", "run_snapshot.csv"):
            f = root / "runs" / rid / name
            assert f.is_file() and f.stat().st_size > 0, f
    for geo in cfg["geometries"]:
        assert (root / "packings" / f"{geo}.h5").stat().st_size > 0
        assert (root / "tables" / f"packing_{geo}.csv").stat().st_size > 0
    for name in ("runs.csv", "phase_diagram.csv", "paper_comparison.csv", "paper_comparison.md",
                 "trends.csv", "trends.md"):
        assert (root / "tables" / name).stat().st_size > 0, name
    for name in ("global_fits.csv", "tau_c_per_run.csv", "local_coulomb.csv",
                 "local_coulomb_points.csv"):
        assert (root / "fits" / name).stat().st_size > 0, name
    figs = sorted(f for f in (root / "figures").iterdir() if f.name != "README.md")
    pdfs = [f for f in figs if f.suffix == ".pdf"]
    pngs = [f for f in figs if f.suffix == ".png"]
    data = [f for f in figs if f.name.endswith(".data.csv")]
    assert len(pdfs) == len(pngs) == len(data) == 19
    for f in figs:
        assert re.match(r"fig\d\d_[A-Za-z0-9_]+\.(pdf|png|data\.csv)$", f.name), f.name
        assert f.stat().st_size > 1000 or f in data, f
    for f in data:  # every figure's source data, with its header
        assert f.read_text().startswith("# figure: Fig. "), f
        assert list(pd.read_csv(f, comment="#").columns)[:3] == ["panel", "x_label", "y_label"]
    index = (root / "figures" / "README.md").read_text()
    assert index.count("\n## Fig. ") == 19 and "fig16_slip_length.data.csv" in index
    phase = pd.read_csv(root / "tables" / "phase_diagram.csv")
    assert len(phase) == n_runs
    assert set(phase["regime"]) <= {"no_flow", "steady", "accelerating", "undetermined"}
    comp = pd.read_csv(root / "tables" / "paper_comparison.csv")
    assert {"quantity", "paper_reported", "measured", "uncertainty"} <= set(comp.columns)
    trends = pd.read_csv(root / "tables" / "trends.csv")
    assert len(trends) == 9 and trends["verdict"].notna().all()


def test_a_block_with_start_from_continues_its_source_run(smoke):
    """The smoke preset's run at (26°, 10) starts from the last frame of its (28°, 0) run."""
    import h5py
    import numpy as np

    wd, _ = smoke
    root = wd / "results" / "smoke"
    src, hot = "theta28.0_bog0_e0.00", "theta26.0_bog10_e0.00_fromflow"
    with h5py.File(root / "runs" / src / "run.h5") as f:
        src_hash, last = f.attrs["config_hash"], f["frames/vx"][-1]
        assert f.attrs["start"] == "rest"
    with h5py.File(root / "runs" / hot / "run.h5") as f:
        assert f.attrs["start"] == "run" and f.attrs["start_from_hash"] == src_hash
        assert f.attrs["theta_deg"] == 26.0 and f.attrs["bog"] == 10.0
        np.testing.assert_array_equal(f["frames/vx"][0], last)
    phase = pd.read_csv(root / "tables" / "phase_diagram.csv").set_index("run_id")
    assert phase.loc[hot, "start"] == src and phase.loc[src, "start"] == "rest"


def test_a_block_window_with_an_end_ends_its_runs_there(smoke):
    """The smoke preset's restitution block has window_star [1, 3]: its run ends at its first
    frame at t* >= 3 (regime.end_star, set by the workflow), as the paper's appendix runs end
    at the end of their window; and, the restitution study being measured whenever it flows,
    its regime is never the reason it is not analysed."""
    import json as _json
    import math as _math

    import h5py

    wd, _ = smoke
    run = wd / "results" / "smoke" / "runs" / "theta24.5_bog30_e0.20_restitution"
    with h5py.File(run / "run.h5") as f:
        a = dict(f.attrs)
        t_star = f["frames/time"][()] / _math.sqrt(a["height"] / a["g"])
    assert _json.loads(a["config_json"])["run"]["regime"]["end_star"] == 3.0
    assert a["stop_reason"].startswith("end of the run at t* = ")
    assert t_star[-1] >= 3.0 > t_star[-2]
    # the restitution study is measured whenever it flows (common.smk, analysis_settings), so
    # its regime, whichever it is, is not what keeps it from being analysed
    scalars = pd.read_csv(run / "run_scalars.csv")
    note = str(scalars.loc[0, "analysis_note"]) if not bool(scalars.loc[0, "analysed"]) else ""
    assert scalars.loc[0, "regime"] == "no_flow" or "not in" not in note, note


def test_a_moved_result_tree_is_up_to_date(smoke, tmp_path):
    """The code inputs are relative paths, so a checkout with its results
    copied elsewhere (mtimes kept, as cp -a or rsync -a do) has nothing to rerun."""
    wd, env = smoke
    moved = tmp_path / "elsewhere" / "wf"
    shutil.copytree(wd, moved, symlinks=True, copy_function=shutil.copy2)
    p = _smk(moved, "-n", "--config", "preset=smoke", env=env)
    assert "Nothing to be done" in p.stdout + p.stderr, p.stdout


def _dry_run_with(smoke, edit, check=True):
    """`snakemake -n` on the smoke tree with its config.yaml changed by edit(cfg), restored
    afterwards; returns the finished process."""
    wd, env = smoke
    cfg_path = wd / "config.yaml"
    original = cfg_path.read_text()
    cfg = yaml.safe_load(original)
    edit(cfg)
    try:
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        return _smk(wd, "-n", "--config", "preset=smoke", env=env, check=check)
    finally:
        cfg_path.write_text(original)


def test_checkpoint_interval_and_threads_rerun_nothing(smoke):
    """Neither changes a result, so neither reruns a simulation."""
    def edit(cfg):
        run = cfg["presets"]["smoke"]["run"]
        run["checkpoint_every"] = run["checkpoint_every"] // 2
        run["solver"]["threads"] = 2
    p = _dry_run_with(smoke, edit)
    assert "Nothing to be done" in p.stdout + p.stderr, p.stdout


def test_changing_the_figure_style_reruns_the_figures_only(smoke):
    """The config's figures section is a parameter of the figure rules only."""
    def edit(cfg):
        cfg["figures"]["rc"] = {"font.size": 11}
        cfg["figures"]["double_column_in"] = 6.5
    p = _dry_run_with(smoke, edit)
    counts = _job_counts(p.stdout)
    counts.pop("all", None)
    counts.pop("total", None)
    assert set(counts) == {f"figure_{n:02d}" for n in range(1, 20)}, p.stdout


def test_a_bad_figures_section_is_refused_by_name(smoke):
    for key, value, words in (("formats", ["tiff"], "formats"),
                              ("style", "no-such-style", "figures.style")):
        p = _dry_run_with(smoke, lambda cfg: cfg["figures"].__setitem__(key, value), check=False)
        assert p.returncode != 0 and words in p.stdout + p.stderr, p.stdout + p.stderr


def test_touching_a_figure_module_reruns_only_that_figure(smoke):
    wd, env = smoke
    p = _smk(wd, "-n", "--config", "preset=smoke", env=env)
    assert "Nothing to be done" in p.stdout + p.stderr
    module = wd / "src" / "chuteflow" / "figures" / "fig14_coordination.py"
    # Snakemake 9 skips an input that is newer but has the checksum it had at the last run, so a
    # bare `touch` reruns nothing; an edit of the module (here a comment) reruns its figure only.
    with module.open("a") as fh:
        fh.write("# edited by test_workflow\n")
    p = _smk(wd, "-n", "--config", "preset=smoke", env=env)
    counts = _job_counts(p.stdout)
    counts.pop("all", None)
    counts.pop("total", None)
    assert counts == {"figure_14": 1}, p.stdout


def test_a_touched_or_damaged_packing_deletes_no_finished_run(smoke):
    """The packing is an ancient() input of rule simulate. A packing script newer than the
    packings (a fresh clone, an edit) makes Snakemake rerun the packings (its code trigger for
    a script rule is the script's mtime), and a damaged packing is named with the runs made from
    it; neither reruns a finished simulation, which Snakemake would delete first."""
    wd, env = smoke
    script = wd / "workflow" / "scripts" / "packing.py"
    packing = wd / "results" / "smoke" / "packings" / "main.h5"
    data, st, sst = packing.read_bytes(), packing.stat(), script.stat()
    try:
        os.utime(script)
        packing.write_bytes(data[:1000])  # truncated
        p = _smk(wd, "-n", "--config", "preset=smoke", env=env)
    finally:
        packing.write_bytes(data)
        os.utime(packing, ns=(st.st_atime_ns, st.st_mtime_ns))
        os.utime(script, ns=(sst.st_atime_ns, sst.st_mtime_ns))
    counts = _job_counts(p.stdout)
    # the packing of the other geometry reruns (its script is newer), that of main is damaged
    # and newer than its runs: without ancient() all five simulations would rerun (measured)
    assert counts.get("packing") == 1 and "simulate" not in counts, p.stdout
    err = p.stderr
    assert "packings/main.h5" in err and "4 finished run(s) made from it are kept" in err, err
    assert "theta24.0_bog0_e0.00" in err


def test_snakemake_config_strings_are_numbers_and_typos_are_named(smoke):
    """--config parses a nested mapping with YAML's BaseLoader (every scalar a string)."""
    wd, env = smoke
    p = _smk(wd, "-n", "--config", "preset=smoke", "presets={smoke: {run: {dt: 0.0001}}}",
             env=env)
    assert _job_counts(p.stdout).get("simulate") == 5, p.stdout  # a new Δt: new runs
    for value, words in (("{dtt: 0.0001}", "did you mean 'dt'"),
                         ("{dt: 0.01}", "presets.smoke.run.dt"),
                         ("{dt: .nan}", "presets.smoke.run.dt")):
        p = _smk(wd, "-n", "--config", "preset=smoke", f"presets={{smoke: {{run: {value}}}}}",
                 env=env, check=False)
        assert p.returncode != 0 and words in p.stdout + p.stderr, (value, p.stderr[-2000:])
    p = _smk(wd, "-n", "--config", "preset=smoke", "presets={smoke: {run: {dt: 0.01}}}",
             env=env, check=False)
    assert p.returncode != 0 and "is unsafe for grains" in p.stdout + p.stderr


def test_editing_analysis_code_reruns_measurements_not_simulations(smoke):
    wd, env = smoke
    module = wd / "src" / "chuteflow" / "analysis" / "plug.py"
    original = module.read_text()
    try:
        module.write_text(original + "# edited by test_workflow\n")
        p = _smk(wd, "-n", "--config", "preset=smoke", env=env)
    finally:
        module.write_text(original)
    counts = _job_counts(p.stdout)
    cfg = yaml.safe_load((wd / "config.yaml").read_text())["presets"]["smoke"]
    n_runs = sum(len(b["theta_deg"]) * len(b["bog"]) * len(b.get("e", [0])) for b in cfg["campaign"])
    assert counts.get("analyse") == n_runs, p.stdout
    assert counts.get("fits") == 1, p.stdout
    assert "simulate" not in counts and "packing" not in counts, p.stdout


def test_paper_preset_lists_75_simulations(tmp_path):
    wd = _copy_workflow(tmp_path / "wf")
    p = _smk(wd, "-n", "--config", "preset=paper", env=_env(tmp_path))
    counts = _job_counts(p.stdout)
    assert counts["simulate"] == 75, counts
    assert counts["packing"] == 2
    restitution = re.findall(r"runs/(theta24\.5_bog30_e[0-9.]+_restitution)/run\.h5", p.stdout)
    assert len(set(restitution)) == 6


def test_the_runs_key_makes_only_the_selected_runs(tmp_path):
    """--config runs=[...] restricts the campaign: the DAG holds those simulations only; an id
    that is not a run of the preset, or a run selected without the run it starts from, is
    refused by name before anything is written."""
    wd = _copy_workflow(tmp_path / "wf")
    env = _env(tmp_path)
    p = _smk(wd, "-n", "--config", "preset=paper",
             "runs=[theta20.0_bog0_e0.00,theta20.0_bog20_e0.00]", env=env)
    assert _job_counts(p.stdout)["simulate"] == 2
    assert set(re.findall(r"runs/([^/\s]+)/run\.h5", p.stdout)) == {
        "theta20.0_bog0_e0.00", "theta20.0_bog20_e0.00"}
    for runs, expect in (("[theta20.0_bog0_e0.00,theta99.0_bog0_e0.00]", "'theta99.0_bog0_e0.00'"),
                         ("[theta26.0_bog10_e0.00_fromflow]", "which is not selected")):
        p = _smk(wd, "-n", "--config", "preset=smoke", f"runs={runs}", env=env, check=False)
        out = p.stdout + p.stderr
        assert p.returncode != 0 and "'runs'" in out and expect in out, out[-3000:]
    assert not (wd / "results").exists()


def test_deep_steady_runs_the_deep_points_with_the_papers_protocol(tmp_path):
    """deep (the budget's grid, 100 sqrt(H/g) from rest) and deep_steady (the paper's protocol)
    share the geometry, and every point of deep is in deep_steady, which runs the paper
    preset's steps, regime rule (with its precision stop) and steady window."""
    wd = _copy_workflow(tmp_path / "wf")
    ids = {}
    for preset in ("deep", "deep_steady"):
        p = _smk(wd, "-n", "--config", f"preset={preset}", env=_env(tmp_path))
        ids[preset] = set(re.findall(r"runs/([^/\s]+)/run\.h5", p.stdout))
    assert len(ids["deep"]) == 5 and len(ids["deep_steady"]) == 18
    assert ids["deep"] <= ids["deep_steady"]
    presets = yaml.safe_load((wd / "config.yaml").read_text())["presets"]
    deep, steady, paper = presets["deep"], presets["deep_steady"], presets["paper"]
    assert deep["geometries"]["main"] == steady["geometries"]["main"]
    assert steady["run"]["n_steps"] == paper["run"]["n_steps"]
    assert steady["run"]["regime"] == paper["run"]["regime"]
    # both stop a steady run by its precision rather than at n_steps
    assert 0.0 < steady["run"]["regime"]["target_rel_error"] <= 0.05
    assert steady["steady_window_start_star"] == paper["steady_window_start_star"]


def _set_n_steps(smoke):
    smoke["run"]["n_steps"] = -5


def _points(preset):
    return {(float(t), float(b), float(e)) for block in preset["campaign"]
            if block.get("study", "campaign") == "campaign"
            for t in block["theta_deg"] for b in block["bog"] for e in block.get("e", [0.0])}


def test_deep_bottom_differs_from_deep_steady_in_the_bottom_only(tmp_path):
    """deep_bottom (the paper's monodisperse bottom at its depth) is a like-for-like comparison:
    its runs are points of deep_steady, on the same box and packing seed, with the run settings
    deep_steady's runs were made with (3.06e5 steps, blocks of 2 tau_int); only the glued grains
    differ."""
    wd = _copy_workflow(tmp_path / "wf")
    presets = yaml.safe_load((wd / "config.yaml").read_text())["presets"]
    bottom, steady = presets["deep_bottom"], presets["deep_steady"]
    geo = dict(bottom["geometries"]["main"])
    assert geo.pop("bottom") == "monodisperse"
    assert geo == steady["geometries"]["main"] and "bottom" not in steady["geometries"]["main"]
    assert _points(bottom) <= _points(steady) and len(_points(bottom)) == 2
    run = dict(bottom["run"])
    assert run.pop("n_steps") == 306000
    assert run == {k: v for k, v in steady["run"].items() if k != "n_steps"}
    assert bottom["analysis"] == dict(steady["analysis"], block_factor=2.0)
    assert bottom["steady_window_start_star"] == steady["steady_window_start_star"]
    p = _smk(wd, "-n", "--config", "preset=deep_bottom", env=_env(tmp_path))
    assert _job_counts(p.stdout)["simulate"] == 2


def _set_mu_string(smoke):
    smoke["run"]["contact"]["mu"] = "lots"


def _set_block_run_typo(smoke):
    smoke["campaign"][0]["run"] = {"n_step": 100}


def _set_block_window_backwards(smoke):
    smoke["campaign"][0]["window_star"] = [5.0, 2.0]


def _set_block_study(smoke):
    smoke["campaign"][0]["study"] = "appendix"


def _set_start_from_unknown(smoke):
    smoke["campaign"][0]["start_from"] = "theta99.0_bog0_e0.00"


def _set_start_from_chain(smoke):
    smoke["campaign"][1]["start_from"] = "theta26.0_bog10_e0.00_fromflow"


def _set_plug_height(smoke):
    smoke["analysis"]["plug"] = {"height": "surface"}


def _set_rumpf_fit(smoke):
    smoke["fits"]["rumpf_fit"] = "median"


def _set_blocks_too_long_for_the_precision_stop(smoke):
    smoke["run"].setdefault("regime", {})["target_rel_error"] = 0.02
    smoke["analysis"]["block_factor"] = 5.0   # 3 blocks x 5 tau_int x 2 = 30 > 20


def _set_a_removed_solver_option(smoke):
    smoke["campaign"][0]["run"] = {"solver": {"polish_top_d": 2.0}}


@pytest.mark.parametrize("change, expect", [
    (_set_n_steps, "presets.smoke.run.n_steps"),
    (_set_a_removed_solver_option,
     "presets.smoke.campaign.0.run.solver.polish_top_d': the plug polish was removed"),
    (_set_plug_height, "presets.smoke.analysis.plug.height"),
    (_set_rumpf_fit, "presets.smoke.fits.rumpf_fit"),
    (_set_blocks_too_long_for_the_precision_stop, "presets.smoke.analysis.block_factor"),
    (_set_mu_string, "presets.smoke.run.contact.mu"),
    (_set_block_run_typo, "presets.smoke.campaign.0.run"),
    (_set_block_window_backwards, "presets.smoke.campaign.0.window_star"),
    (_set_block_study, "presets.smoke.campaign.0.study"),
    (_set_start_from_unknown, "presets.smoke.campaign.0.start_from"),
    (_set_start_from_chain, "presets.smoke.campaign.1.start_from"),
])
def test_bad_config_value_is_refused_naming_the_key(tmp_path, change, expect):
    wd = _copy_workflow(tmp_path / "wf")
    cfg = yaml.safe_load((wd / "config.yaml").read_text())
    change(cfg["presets"]["smoke"])
    (wd / "config.yaml").write_text(yaml.safe_dump(cfg))
    p = _smk(wd, "-n", "--config", "preset=smoke", env=_env(tmp_path), check=False)
    assert p.returncode != 0
    out = p.stdout + p.stderr
    assert expect in out, out[-3000:]
    assert not (wd / "results").exists()


def test_unknown_preset_is_refused(tmp_path):
    wd = _copy_workflow(tmp_path / "wf")
    p = _smk(wd, "-n", "--config", "preset=huge", env=_env(tmp_path), check=False)
    assert p.returncode != 0
    assert "'preset'" in p.stdout + p.stderr


def test_chuteflow_checks_what_the_schema_cannot(tmp_path):
    """checkpoint_every must be a multiple of record_every: chuteflow.config names it."""
    wd = _copy_workflow(tmp_path / "wf")
    cfg = yaml.safe_load((wd / "config.yaml").read_text())
    cfg["presets"]["smoke"]["run"]["checkpoint_every"] = 1001
    (wd / "config.yaml").write_text(yaml.safe_dump(cfg))
    p = _smk(wd, "-n", "--config", "preset=smoke", env=_env(tmp_path), check=False)
    assert p.returncode != 0
    assert "checkpoint_every" in p.stdout + p.stderr


def test_the_simulate_script_is_unchanged():
    """Snakemake reruns every simulation whose run.h5 is older than the simulate rule's script
    (its code trigger for script rules is the script's mtime), so editing
    workflow/scripts/simulate.py would rerun every campaign a user has made (a paper-size run
    costs hours). Its behaviour lives in chuteflow.engine.run; if the script really must change,
    update this checksum and say in the release notes that all simulations will rerun."""
    import hashlib
    path = REPO / "workflow" / "scripts" / "simulate.py"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == (
        "591877e46e03d4cd708167000207b07af86fad547e2df82a26c5d38dadfc584d")



def test_bench_is_a_target_of_its_own_and_not_part_of_all(tmp_path):
    """`snakemake bench` (run time against error): the seeds'
    packings once, one job per scene (two cores, two scenes), one job that combines them; the
    default target makes none of them."""
    wd = _copy_workflow(tmp_path / "wf")
    bench = _job_counts(_smk(wd, "-n", "bench", env=_env(tmp_path)).stdout)
    assert bench == {"bench_packings": 1, "bench_scene": 2, "bench": 1, "total": 4}
    default = _job_counts(_smk(wd, "-n", "--config", "preset=smoke", env=_env(tmp_path)).stdout)
    assert not {"bench_packings", "bench_scene", "bench"} & set(default)


def _data_lines(path: Path) -> list[str]:
    """A figure's source-data CSV without its '#' header (which names the input paths)."""
    return [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]


@pytest.fixture(scope="module")
def published_smoke(smoke, tmp_path_factory):
    """The smoke campaign published (`snakemake publish`) and rebuilt from what was published
    (`from_published`) into another results tree."""
    wd, env = smoke
    pub = tmp_path_factory.mktemp("pub") / "published" / "smoke"
    _smk(wd, "publish", "--cores", "1", "--config", "preset=smoke", f"publish_to={pub}", env=env)
    dry = _smk(wd, "-n", "--config", "preset=smoke", f"from_published={pub}",
               "results_dir=regen", env=env)
    _smk(wd, "--cores", "2", "--config", "preset=smoke", f"from_published={pub}",
         "results_dir=regen", env=env)
    return wd, env, pub, dry.stdout


def test_publish_writes_every_run_with_its_provenance(published_smoke):
    import json

    import h5py

    from chuteflow.publish import verify_digests

    wd, _, pub, _ = published_smoke
    campaign = pd.read_csv(pub / "campaign.csv")
    runs = sorted(p.name for p in (wd / "results" / "smoke" / "runs").iterdir())
    assert sorted(campaign["run_id"]) == runs
    assert set(campaign["status"]) == {"done"}
    for rid in runs:
        prov = json.loads((pub / "runs" / rid / "provenance.json").read_text())
        h5 = wd / "results" / "smoke" / "runs" / rid / "run.h5"
        assert prov["run_h5"]["bytes"] == h5.stat().st_size
        assert prov["digests"] and verify_digests(h5, prov) == []
        # checkpoints every 1000 steps of the smoke preset, and the last frame
        steps = [d["step"] for d in prov["digests"]]
        assert steps[-1] == prov["n_steps_done"] and all(s % 1000 == 0 for s in steps[:-1])
        assert prov["cost"]["stepping_wall_s"] > 0 and prov["cost"]["sweeps_per_step"] >= 2
        # the run file records its own stepping cost, over every step it kept
        with h5py.File(h5, "r") as f:
            assert prov["cost"]["stepping_wall_s"] == round(float(f.attrs["stepping_wall_s"]), 1)
        assert prov["cost"]["steps_logged"] == prov["n_steps_done"]
        assert prov["cost"]["cost_note"] == ""
        assert not list((pub / "runs" / rid).glob("*.h5"))
    assert list(campaign["steps_logged"]) == list(campaign["n_steps_done"])


def test_regeneration_from_published_tables_runs_no_simulation(published_smoke):
    _, _, _, dry = published_smoke
    counts = _job_counts(dry)
    assert counts.get("published_run_tables") == 5
    for rule in ("simulate", "packing", "analyse", "packing_table"):
        assert rule not in counts, counts


def test_regenerated_tables_and_figure_data_equal_the_simulated(published_smoke):
    wd, _, _, _ = published_smoke
    made, regen = wd / "results" / "smoke", wd / "regen" / "smoke"
    for rel in ("tables/runs.csv", "tables/phase_diagram.csv", "tables/paper_comparison.csv",
                "tables/trends.csv", "fits/global_fits.csv", "fits/tau_c_per_run.csv",
                "fits/local_coulomb.csv", "tables/packing_main.csv"):
        assert (regen / rel).read_bytes() == (made / rel).read_bytes(), rel
    data = sorted((made / "figures").glob("*.data.csv"))
    assert len(data) == 19
    for f in data:
        assert _data_lines(regen / "figures" / f.name) == _data_lines(f), f.name


def test_from_published_refuses_a_run_made_with_another_configuration(published_smoke, tmp_path):
    import json

    wd, env, pub, _ = published_smoke
    other = tmp_path / "other"
    shutil.copytree(pub, other)
    prov_path = next((other / "runs").glob("*/provenance.json"))
    prov = json.loads(prov_path.read_text())
    prov["config"]["run"]["contact"]["mu"] = 0.3
    prov_path.write_text(json.dumps(prov))
    p = _smk(wd, "-n", "--config", "preset=smoke", f"from_published={other}",
             "results_dir=regen2", env=env, check=False)
    assert p.returncode != 0
    assert f"run {prov_path.parent.name}" in p.stdout + p.stderr
    assert "another configuration" in p.stdout + p.stderr


def test_from_published_names_the_runs_not_published(published_smoke, tmp_path):
    """A partly published campaign is rebuilt from what is there, and its tables say what is
    missing (every fit says how many runs it used and which were left out)."""
    wd, env, pub, _ = published_smoke
    part = tmp_path / "part"
    shutil.copytree(pub, part)
    gone = "theta22.0_bog5_e0.00"
    shutil.rmtree(part / "runs" / gone)
    _smk(wd, "regen3/smoke/tables/paper_comparison.md", "--cores", "2", "--config",
         "preset=smoke", f"from_published={part}", "results_dir=regen3", env=env)
    text = (wd / "regen3" / "smoke" / "tables" / "paper_comparison.md").read_text()
    assert f"Made from the 4 of the preset's 5 runs published in {part}" in text
    assert f"not published: {gone}." in text
    assert gone not in (wd / "regen3" / "smoke" / "tables" / "runs.csv").read_text()


def test_a_published_run_made_again_from_its_packing_has_the_published_digests(published_smoke,
                                                                               tmp_path):
    """A rerun of one published run, from its packing, in a copy of the tree without its run
    file, gives the published state digest at every checkpoint and at its last frame."""
    import json

    from chuteflow.publish import verify_digests

    wd, env, pub, _ = published_smoke
    again = tmp_path / "again" / "wf"
    shutil.copytree(wd, again, symlinks=True, copy_function=shutil.copy2)
    rid = "theta24.0_bog0_e0.00"
    run = again / "results" / "smoke" / "runs" / rid / "run.h5"
    run.unlink()
    _smk(again, str(run.relative_to(again)), "--cores", "1", "--config", "preset=smoke", env=env)
    prov = json.loads((pub / "runs" / rid / "provenance.json").read_text())
    assert verify_digests(run, prov) == []
    # and a different run is told apart
    other = wd / "results" / "smoke" / "runs" / "theta28.0_bog0_e0.00" / "run.h5"
    assert verify_digests(other, prov)


def test_rerun_check_gives_the_published_digest_at_a_checkpoint(published_smoke, tmp_path):
    """chuteflow.publish.rerun_check (``chuteflow rerun-check``): a published run made again
    from its packing up to its first checkpoint has the published digest there; a provenance
    whose digest was altered is told apart, and a step that is no checkpoint is refused."""
    import json

    from chuteflow.publish import rerun_check

    wd, _env, pub, _ = published_smoke
    rid = "theta24.0_bog0_e0.00"
    prov = json.loads((pub / "runs" / rid / "provenance.json").read_text())
    packing = wd / "results" / "smoke" / "packings" / "main.h5"
    first = min(d["step"] for d in prov["digests"])
    out = rerun_check(prov, packing, tmp_path / "a")
    assert out["step"] == first and out["equal"] and out["digest"] == out["published"]
    altered = json.loads(json.dumps(prov))
    altered["digests"][0]["sha256"] = "0" * 64
    assert not rerun_check(altered, packing, tmp_path / "b")["equal"]
    with pytest.raises(ValueError, match="no published digest"):
        rerun_check(prov, packing, tmp_path / "c", steps=first + 1)


def test_publish_results_puts_the_rebuilt_tables_and_figure_data_in_the_published_tree(
        published_smoke):
    """`snakemake publish_results` with from_published: the fits, tables and every figure's
    source data, byte-equal to those the rebuild made, with RESULTS.md naming the runs; no
    image is copied."""
    wd, env, pub, _ = published_smoke
    _smk(wd, "publish_results", "--cores", "1", "--config", "preset=smoke",
         f"from_published={pub}", "results_dir=regen", f"publish_to={pub}", env=env)
    regen = wd / "regen" / "smoke"
    from chuteflow.publish import RESULT_FILES

    for f in RESULT_FILES:
        assert (pub / f).read_bytes() == (regen / f).read_bytes(), f
    import gzip

    data = sorted(p.name for p in (regen / "figures").glob("*.data.csv"))
    assert len(data) == 19
    for name in data:
        got = gzip.decompress((pub / "figures" / f"{name}.gz").read_bytes())
        assert got == (regen / "figures" / name).read_bytes(), name
    assert not list((pub / "figures").glob("*.png")) and not list((pub / "figures").glob("*.pdf"))
    text = (pub / "RESULTS.md").read_text()
    runs = pd.read_csv(regen / "tables" / "runs.csv")
    assert f"from {len(runs)} runs" in text and "commit" in text
