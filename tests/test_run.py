"""Runs: the HDF5 file, checkpoints and resume after SIGKILL, early stop, regime rule, CLI."""
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from chuteflow.config import RegimeConfig, config_hash, drop_inert_solver_keys, run_from_dict
from chuteflow.engine.regime import certain_regime, classify, end_reached, precision_reached
from chuteflow.engine.run import Simulation, simulate

RUN = dict(theta_deg=24.0, dt=2e-4, n_steps=600, record_every=50, checkpoint_every=200,
           contact={"bog": 10.0})


def _read_all(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
        out["attrs"] = {k: v for k, v in f.attrs.items()}
    return out


@pytest.fixture(scope="module")
def reference_run(tiny_packing_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run.h5"
    summary = simulate(tiny_packing_file, run_from_dict(RUN), out)
    return out, summary


def test_run_file_contents(reference_run, tiny_packing):
    path, summary = reference_run
    data = _read_all(path)
    a = data["attrs"]
    assert a["format"] == "chuteflow-run" and a["format_version"] == 1
    cfg = json.loads(a["config_json"])
    assert cfg["run"]["theta_deg"] == 24.0 and cfg["run"]["contact"]["bog"] == 10.0
    assert len(a["config_hash"]) == 64
    units = json.loads(a["units_json"])
    assert units["fn"] == "N/m" and units["x"] == "m"
    nf = tiny_packing.n_free
    assert data["frames/x"].shape == (600 // 50 + 1, nf)
    np.testing.assert_array_equal(data["frames/step"], np.arange(0, 601, 50))
    np.testing.assert_allclose(data["frames/time"], np.arange(0, 601, 50) * 2e-4)
    assert data["diagnostics/iterations"].shape == (600,)
    off = data["contacts/offset"]
    assert off[0] == 0 and off[-1] == len(data["contacts/i"]) and np.all(np.diff(off) >= 0)
    # the recorded contacts of a frame are the active ones the diagnostics counted at that step
    steps = data["frames/step"][1:]
    np.testing.assert_array_equal(np.diff(off)[1:], data["diagnostics/n_contacts"][steps - 1])
    assert np.all(data["contacts/i"] < data["contacts/j"])
    assert np.any(data["contacts/bonded"]) and np.any(data["contacts/fn"] < 0)
    np.testing.assert_allclose(np.hypot(data["contacts/nx"], data["contacts/ny"]), 1.0)
    assert a["regime"] in ("no_flow", "steady", "accelerating", "undetermined")
    assert not os.path.exists(str(path) + ".parts")  # cleaned up after success


def test_resume_after_interruption_is_bitwise_identical(reference_run, tiny_packing_file,
                                                        tmp_path):
    ref = _read_all(reference_run[0])
    out = tmp_path / "run.h5"
    cfg = run_from_dict(RUN)
    assert Simulation(tiny_packing_file, cfg, out).run(stop_after_steps=250) is None
    assert not out.exists() and (tmp_path / "run.h5.parts" / "checkpoint.h5").exists()
    Simulation(tiny_packing_file, cfg, out).run()
    got = _read_all(out)
    for k, v in ref.items():
        if k != "attrs":
            np.testing.assert_array_equal(got[k], v, err_msg=k)



def test_the_stepping_cost_is_summed_over_the_jobs_that_made_the_steps(tiny_packing_file,
                                                                       tmp_path):
    """Each segment carries the wall time its steps took in the process that made it; the run
    file's stepping_wall_s is their sum over every job (a kill and a resume included), within
    the jobs' own elapsed time, and stepping_core_s weighs it by the thread count."""
    import time
    import h5py
    out = tmp_path / "run.h5"
    cfg = run_from_dict(RUN)
    t0 = time.time()
    assert Simulation(tiny_packing_file, cfg, out).run(stop_after_steps=250) is None
    with h5py.File(tmp_path / "run.h5.parts" / "segment_00000.h5", "r") as f:
        first = float(f.attrs["wall_s"])
        assert first > 0 and int(f.attrs["threads"]) == 1
    Simulation(tiny_packing_file, cfg, out).run()
    elapsed = time.time() - t0
    with h5py.File(out, "r") as f:
        wall, core = float(f.attrs["stepping_wall_s"]), float(f.attrs["stepping_core_s"])
    assert first < wall < elapsed
    assert core == pytest.approx(wall)


def test_the_progress_log_has_a_line_per_checkpoint_and_says_where_it_resumed(
        reference_run, tiny_packing_file, tmp_path):
    """log=: a line at the start, one per checkpoint with its step, t* and V (those of the run
    file's frame at that step), and "resumed at step" after a kill; the file is the same."""
    import io
    import re
    out = tmp_path / "run.h5"
    cfg = run_from_dict(RUN)
    first, second = io.StringIO(), io.StringIO()
    assert Simulation(tiny_packing_file, cfg, out).run(stop_after_steps=250, log=first) is None
    Simulation(tiny_packing_file, cfg, out).run(log=second)
    a, b = first.getvalue().splitlines(), second.getvalue().splitlines()
    # the first call ran 250 steps, so its last checkpoint is at 200
    assert "started of 600" in a[0] and "resumed at step 200 of 600" in b[0]
    steps = [int(m.group(1)) for line in a[1:] + b[1:]
             for m in [re.search(r" step (\d+)/600: ", line)]]
    assert steps == [200, 400, 600]
    ref = _read_all(reference_run[0])
    t_unit = math.sqrt(float(ref["attrs"]["height"]) / float(ref["attrs"]["g"]))
    v_unit = math.sqrt(float(ref["attrs"]["g"]) * float(ref["attrs"]["d_mean"]))
    for line, step in ((a[1], 200), (b[1], 400), (b[2], 600)):
        k = list(ref["frames/step"]).index(step)
        assert f"t* = {ref['frames/time'][k] / t_unit:.1f}," in line
        assert f"V = {np.mean(ref['frames/vx'][k]) / v_unit:.4g} sqrt(g d)" in line
        assert re.search(r"over the last 200 steps$", line)
    got = _read_all(out)
    np.testing.assert_array_equal(got["frames/x"], ref["frames/x"])


def test_simulate_logs_to_stderr_unless_told(tiny_packing_file, tmp_path, capsys):
    """The workflow's simulate rule gets the progress lines in its log by simulate()'s default
    (its script redirects stderr there and passes nothing: a change of that script would make
    Snakemake rerun every simulation); log=None is silent; a misspelt log is refused."""
    cfg = run_from_dict(dict(RUN, n_steps=200))
    simulate(tiny_packing_file, cfg, tmp_path / "a.h5")
    err = capsys.readouterr().err
    assert "a.h5: started of 200" in err and " step 200/200: " in err
    simulate(tiny_packing_file, cfg, tmp_path / "b.h5", log=None)
    assert capsys.readouterr().err == ""
    with pytest.raises(ValueError, match="log must be"):
        simulate(tiny_packing_file, cfg, tmp_path / "c.h5", log="stdout")
    assert not (tmp_path / "c.h5").exists()

def test_sigkill_then_resume_gives_the_same_file(reference_run, tiny_packing_file, tmp_path):
    ref = _read_all(reference_run[0])
    out = tmp_path / "run.h5"
    args = [sys.executable, "-m", "chuteflow.cli", "simulate", "--packing",
            str(tiny_packing_file), "--out", str(out), "--theta", "24", "--bog", "10",
            "--n-steps", "600", "--record-every", "50", "--checkpoint-every", "200", "--quiet"]
    # a real kill in the middle of the run: wait for the first checkpoint, then SIGKILL
    proc = subprocess.Popen(args)
    ckpt = tmp_path / "run.h5.parts" / "checkpoint.h5"
    t0 = time.time()
    while not ckpt.exists() and proc.poll() is None and time.time() - t0 < 300:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists()  # nothing that looks complete
    assert subprocess.run(args).returncode == 0
    got = _read_all(out)
    for k, v in ref.items():
        if k != "attrs":
            np.testing.assert_array_equal(got[k], v, err_msg=k)


def test_thread_count_does_not_change_the_run_identity(tiny_packing_file, tmp_path):
    a = Simulation(tiny_packing_file, run_from_dict(RUN), tmp_path / "a.h5")
    b = Simulation(tiny_packing_file, run_from_dict(dict(RUN, solver={"threads": 2})),
                   tmp_path / "b.h5")
    c = Simulation(tiny_packing_file, run_from_dict(dict(RUN, solver={"tol": 1e-5})),
                   tmp_path / "c.h5")
    assert a.hash == b.hash != c.hash


def test_more_than_one_thread_sets_the_passive_openmp_wait_unless_the_user_chose(monkeypatch):
    """set_threads: OMP_WAIT_POLICY=PASSIVE for threads > 1 when unset; a user's value is kept;
    one thread leaves the environment alone."""
    import numba

    from chuteflow.engine.scene import set_threads
    monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    try:
        set_threads(1)
        assert "OMP_WAIT_POLICY" not in os.environ
        set_threads(2)
        assert os.environ["OMP_WAIT_POLICY"] == "PASSIVE"
        assert numba.get_num_threads() == min(2, numba.config.NUMBA_NUM_THREADS)
        monkeypatch.setenv("OMP_WAIT_POLICY", "ACTIVE")
        set_threads(2)
        assert os.environ["OMP_WAIT_POLICY"] == "ACTIVE"
    finally:
        set_threads(1)


def test_early_stop_of_a_scene_that_does_not_flow(tiny_packing_file, tmp_path):
    cfg = run_from_dict(dict(theta_deg=5.0, n_steps=200000, record_every=100,
                             checkpoint_every=10000,
                             regime={"window_star": 2.0, "min_time_star": 4.0}))
    s = simulate(tiny_packing_file, cfg, tmp_path / "r.h5")
    assert s.regime == "no_flow" and s.stopped_early and s.steps_done < 200000
    with h5py.File(tmp_path / "r.h5") as f:
        assert f.attrs["regime"] == "no_flow" and f.attrs["stopped_early"]
        assert "early stop" in f.attrs["stop_reason"]


ACCELERATING = dict(theta_deg=24.0, n_steps=40000, record_every=50, checkpoint_every=1000,
                    regime={"window_star": 5.0, "min_time_star": 10.0})


@pytest.mark.slow
def test_an_accelerating_run_stops_early_resumes_to_the_same_stop_and_can_be_a_source(
        tiny_packing_file, tmp_path):
    """The tiny pile at 24° (Bo_g = 0) keeps accelerating: the run stops early as such, well
    before n_steps. Killed before that stop and resumed, it ends at the same step with the same
    file. A run started from its last frame begins there, without the source's contacts (the
    contact memory does not cross runs: no contact at frame 0, and the first steps rebuild them)."""
    out = tmp_path / "acc.h5"
    s = simulate(tiny_packing_file, run_from_dict(ACCELERATING), out)
    assert s.regime == "accelerating" and s.stopped_early and s.steps_done < 40000
    ref = _read_all(out)
    assert ref["attrs"]["stop_reason"].startswith("early stop")
    again = tmp_path / "again.h5"
    assert Simulation(tiny_packing_file, run_from_dict(ACCELERATING), again).run(
        stop_after_steps=s.steps_done // 2) is None
    s2 = Simulation(tiny_packing_file, run_from_dict(ACCELERATING), again).run()
    assert s2.steps_done == s.steps_done and s2.regime == "accelerating"
    got = _read_all(again)
    for k, v in ref.items():
        if k != "attrs":
            np.testing.assert_array_equal(got[k], v, err_msg=k)
    # a run started from the early-stopped one
    follow = tmp_path / "follow.h5"
    simulate(tiny_packing_file, run_from_dict(dict(ACCELERATING, theta_deg=20.0, n_steps=100)),
             follow, start_from=out)
    f = _read_all(follow)
    for k in ("x", "y", "vx", "vy", "omega"):
        np.testing.assert_array_equal(f[f"frames/{k}"][0], ref[f"frames/{k}"][-1], err_msg=k)
    assert ref["contacts/offset"][-1] - ref["contacts/offset"][-2] > 0  # the source had some
    assert f["contacts/offset"][1] - f["contacts/offset"][0] == 0       # frame 0: none
    assert f["contacts/offset"][2] - f["contacts/offset"][1] > 0        # rebuilt by frame 1


@pytest.mark.slow
def test_the_engines_own_run_file_is_what_the_analysis_reads(tiny_packing, tiny_packing_file,
                                                             tmp_path):
    """The analysis on a run file written by the engine itself (not a test writer): it reads
    the packing's height, and its Z (free–glued contacts counted once) and Z_c (tensile
    contacts) are the counts of the file's raw contact arrays, computed here independently."""
    from chuteflow.analysis import Frames, RunAnalysis
    out = tmp_path / "r.h5"
    simulate(tiny_packing_file, run_from_dict(dict(RUN, n_steps=2000)), out)
    frames = Frames.from_h5(out)
    assert frames.attrs["height"] == pytest.approx(tiny_packing.height, rel=1e-12)
    ra = RunAnalysis(min_frames=10, min_blocks=2, n_boot=50, block_factor=1.0).compute(frames)
    with h5py.File(out, "r") as f:
        n_free = int(f.attrs["n_free"])
        off = f["contacts/offset"][()]
        i, j, fn = f["contacts/i"][()], f["contacts/j"][()], f["contacts/fn"][()]
    z, zc = [], []
    for a, b in zip(off[:-1], off[1:]):
        ends = (i[a:b] < n_free).astype(int) + (j[a:b] < n_free).astype(int)
        z.append(ends.sum() / n_free)
        zc.append(ends[fn[a:b] < 0].sum() / n_free)
    assert ra.scalars["Z"] == pytest.approx(np.mean(z), rel=1e-12)
    assert ra.scalars["Zc"] == pytest.approx(np.mean(zc), rel=1e-12, abs=1e-15)
    assert ra.scalars["Zc"] > 0  # Bo_g = 10: some contacts pull


REG = RegimeConfig(window_star=10.0, no_flow_velocity_star=0.01, steady_rel_change=0.05,
                   min_time_star=20.0, accelerating_velocity_star=100.0)


def test_regime_rule_on_synthetic_velocities():
    t = np.linspace(0, 60, 601)
    assert classify(t, np.full_like(t, 5.0), REG)[0] == "steady"
    assert classify(t, 1e-3 * np.ones_like(t), REG)[0] == "no_flow"
    assert classify(t, 0.5 * t, REG)[0] == "accelerating"
    assert classify(t, 10 * np.exp(-t / 5) + 0.02, REG)[0] == "undetermined"  # still slowing
    assert classify(t[:50], np.ones(50), REG)[0] == "undetermined"  # shorter than two windows
    # steady with noise: within the 5 % rule
    rng = np.random.default_rng(1)
    assert classify(t, 5 + 0.2 * rng.standard_normal(t.size), REG)[0] == "steady"


def test_early_stop_rule_on_synthetic_velocities():
    t = np.linspace(0, 60, 601)
    assert certain_regime(t, np.zeros_like(t), REG)[0] == "no_flow"
    assert certain_regime(t, 0.5 * t, REG)[0] == "accelerating"
    assert certain_regime(t, np.full_like(t, 5.0), REG) is None  # steady: run to the end
    assert certain_regime(t[:150], np.zeros(150), REG) is None  # before min_time_star
    # a flow starting up towards a steady state is not stopped as accelerating, even while
    # it still rises by more than 5 % per window
    start_up = 5.0 * (1.0 - np.exp(-t / 40.0))
    assert (start_up[-1] - start_up[-101]) / start_up[-1] > REG.steady_rel_change
    assert certain_regime(t, start_up, REG) is None
    assert certain_regime(t, 0.05 * t**2, REG)[0] == "accelerating"


def test_end_star_rule_on_synthetic_velocities():
    """With end_star = 30 the run ends at its first frame at t* >= 30, classified by the
    regime rule over its last windows; with end_star = 0 never."""
    t = np.linspace(0, 60, 601)  # frames every 0.1
    cfg = dataclasses.replace(REG, end_star=30.0)
    first = next(k for k in range(1, t.size + 1) if end_reached(t[:k], 5 + 0 * t[:k], cfg))
    assert t[first - 1] == pytest.approx(30.0) and t[first - 2] < 30.0
    regime, reason = end_reached(t[:first], np.full(first, 5.0), cfg)
    assert regime == "steady" and reason.startswith("end of the run at t* = 30")
    assert end_reached(t[:first], 1e-3 * np.ones(first), cfg)[0] == "no_flow"
    assert end_reached(t[:first], 0.5 * t[:first], cfg)[0] == "accelerating"
    assert all(end_reached(t[:k], np.ones(k), REG) is None for k in range(1, t.size + 1))


def test_a_run_ends_at_its_end_star_on_the_same_trajectory(reference_run, tiny_packing_file,
                                                            tmp_path):
    """end_star between the 5th and 6th frames of the 600-step reference run: the run ends at
    its 6th frame (step 250), with the reason; its frames are the reference's first six, bit
    for bit; it has the reference's trajectory hash and a hash of its own, while end_star = 0
    keeps the reference's hash; killed on the way, it resumes to the same file; and a
    checkpoint past its end is refused."""
    ref_path, _ = reference_run
    ref = _read_all(ref_path)
    t_unit = math.sqrt(ref["attrs"]["height"] / ref["attrs"]["g"])
    t_star = ref["frames/time"] / t_unit
    end = 0.5 * (t_star[4] + t_star[5])
    ended = run_from_dict(dict(RUN, regime={"end_star": float(end)}))
    out = tmp_path / "ended.h5"
    s = simulate(tiny_packing_file, ended, out)
    assert s.steps_done == 250 and s.stopped_early
    got = _read_all(out)
    assert got["attrs"]["stop_reason"].startswith("end of the run at t* = ")
    assert got["frames/x"].shape[0] == 6
    for name in ("frames/x", "frames/y", "frames/vx", "frames/omega"):
        np.testing.assert_array_equal(got[name], ref[name][:6], err_msg=name)
    plain = Simulation(tiny_packing_file, run_from_dict(RUN), tmp_path / "p.h5")
    zero = Simulation(tiny_packing_file, run_from_dict(dict(RUN, regime={"end_star": 0.0})),
                      tmp_path / "z.h5")
    other = Simulation(tiny_packing_file, ended, tmp_path / "o.h5")
    assert zero.hash == plain.hash == ref["attrs"]["config_hash"]
    assert other.hash != plain.hash and other.trajectory_hash == plain.trajectory_hash
    # killed at step 200 (its checkpoint), then resumed: the same stop, the same file
    again = tmp_path / "again.h5"
    assert Simulation(tiny_packing_file, ended, again).run(stop_after_steps=200) is None
    Simulation(tiny_packing_file, ended, again).run()
    resumed = _read_all(again)
    for name, v in got.items():
        if name != "attrs":
            np.testing.assert_array_equal(resumed[name], v, err_msg=name)
    # a checkpoint at step 400 of the run without an end is beyond this one's end
    past = tmp_path / "past.h5"
    assert Simulation(tiny_packing_file, run_from_dict(RUN), past).run(
        stop_after_steps=400) is None
    with pytest.raises(ValueError, match="beyond this run's end_star"):
        Simulation(tiny_packing_file, ended, past).run()


def _first_stop(t, v, n_c, cfg, every=10):
    """The first frame count at which the precision stop fires, checked every ``every`` frames
    as a run checks it at each record."""
    for k in range(every, t.size + 1, every):
        if precision_reached(t[:k], v[:k], n_c[:k], cfg) is not None:
            return k
    return None


@pytest.mark.parametrize("rho", [0.0, 0.8])
def test_precision_stop_fires_when_the_error_of_the_mean_reaches_the_target(rho):
    """Known answer: an AR(1) series of mean 5 and standard deviation 0.5 (ρ = 0: white) has
    τ_int = (1 + ρ) / (2 (1 − ρ)) frames, so the relative error of its F-frame mean is
    0.1 √(2 τ_int / F); a 1 % target is reached at F* = 200 τ_int frames (100 for white noise,
    900 for ρ = 0.8). The stop must fire near F* (τ and σ are estimated from the data), not
    before the averaging start, and never on a trend or without a target."""
    rng = np.random.default_rng(3)
    n = 4000
    e = rng.standard_normal(n) * math.sqrt(1 - rho**2)
    x = np.empty(n)
    x[0] = rng.standard_normal()
    for k in range(1, n):
        x[k] = rho * x[k - 1] + e[k]
    t0 = 20.0
    n_pre = 200  # frames before the average starts (a start-up, far from the mean)
    t = np.arange(n_pre + n) * 0.1  # frames every 0.1 √(H/g)
    v = np.r_[np.linspace(0.0, 5.0, n_pre), 5.0 + 0.5 * x]
    n_c = np.full(t.size, 400.0)  # a steady contact count (its error is 0)
    cfg = RegimeConfig(window_star=5.0, steady_rel_change=0.05, min_time_star=1.0,
                       target_rel_error=0.01, average_from_star=t0)
    f_star = 200.0 * (1 + rho) / (2 * (1 - rho))
    k = _first_stop(t, v, n_c, cfg)
    assert k is not None
    frames_averaged = k - n_pre
    assert 0.6 * f_star <= frames_averaged <= 1.5 * f_star
    regime, reason = precision_reached(t[:k], v[:k], n_c[:k], cfg)
    assert regime == "steady" and "precision stop" in reason
    # the contact count counts too: a noisy one (20 % relative, white) needs 400 frames
    noisy = 400.0 * (1 + 0.2 * rng.standard_normal(t.size))
    k2 = _first_stop(t, v, noisy, cfg)
    both = max(400.0, f_star)
    assert k2 is not None and 0.6 * both <= k2 - n_pre <= 1.5 * both
    # off without a target; never on a series still rising (not steady)
    assert precision_reached(t, v, n_c, RegimeConfig(window_star=5.0)) is None
    assert _first_stop(t, 5.0 + 0.1 * t + 0.5 * np.r_[np.zeros(n_pre), x], n_c, cfg) is None


PRECISE = dict(theta_deg=22.0, n_steps=12000, record_every=50, checkpoint_every=1000,
               regime={"window_star": 5.0, "min_time_star": 10.0, "average_from_star": 10.0})


@pytest.mark.slow
def test_a_precision_stop_ends_a_steady_run_early_on_the_same_trajectory(tiny_packing_file,
                                                                          tmp_path):
    """The tiny pile at 22° flows steadily over 10–40 √(H/g); with a 3 % target the run stops
    before its n_steps, as steady, with the reason; its frames are, bit for bit, the first
    frames of the full-length run (the target changes when a run stops, not its steps); and a
    run killed on the way resumes to the same stop."""
    full_out = tmp_path / "full.h5"
    simulate(tiny_packing_file, run_from_dict(PRECISE), full_out)
    precise = dict(PRECISE, regime=dict(PRECISE["regime"], target_rel_error=0.03))
    out = tmp_path / "precise.h5"
    s = simulate(tiny_packing_file, run_from_dict(precise), out)
    assert s.regime == "steady" and s.stopped_early and s.steps_done < PRECISE["n_steps"]
    full, got = _read_all(full_out), _read_all(out)
    assert got["attrs"]["stop_reason"].startswith("precision stop")
    assert full["attrs"]["stop_reason"] == "completed n_steps"
    k = got["frames/x"].shape[0]
    assert k < full["frames/x"].shape[0]
    for name in ("frames/x", "frames/y", "frames/vx", "frames/omega"):
        np.testing.assert_array_equal(got[name], full[name][:k], err_msg=name)
    assert (Simulation(tiny_packing_file, run_from_dict(precise), tmp_path / "a.h5")
            .trajectory_hash == Simulation(tiny_packing_file, run_from_dict(PRECISE),
                                           tmp_path / "b.h5").trajectory_hash)
    # where the precision stop's average starts does not change the steps either
    later = dict(precise, regime=dict(precise["regime"], average_from_star=12.0))
    assert (Simulation(tiny_packing_file, run_from_dict(later), tmp_path / "c.h5")
            .trajectory_hash == Simulation(tiny_packing_file, run_from_dict(PRECISE),
                                           tmp_path / "b.h5").trajectory_hash)
    other = dict(PRECISE, dt=PRECISE.get("dt", 2e-4) * 0.5)
    assert (Simulation(tiny_packing_file, run_from_dict(other), tmp_path / "d.h5")
            .trajectory_hash != Simulation(tiny_packing_file, run_from_dict(PRECISE),
                                           tmp_path / "b.h5").trajectory_hash)
    # killed before the stop, then resumed: the same stop, the same file
    again = tmp_path / "again.h5"
    assert Simulation(tiny_packing_file, run_from_dict(precise), again).run(
        stop_after_steps=4000) is None
    Simulation(tiny_packing_file, run_from_dict(precise), again).run()
    resumed = _read_all(again)
    assert resumed["attrs"]["stop_reason"] == got["attrs"]["stop_reason"]
    for name, v in got.items():
        if name != "attrs":
            np.testing.assert_array_equal(resumed[name], v, err_msg=name)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "chuteflow.cli", *args], capture_output=True,
                          text=True)


@pytest.mark.parametrize("args,key", [
    (["--bog", "-1"], "bog"),
    (["--theta", "0"], "theta_deg"),
    (["--theta", "95"], "theta_deg"),
    (["--dt", "0"], "dt"),
    (["--dt", "-1e-4"], "dt"),
    (["--set", "run.solver.tolerance=1e-4"], "tolerance"),
    (["--set", "run.colour=red"], "colour"),
    (["--set", "run.contact.rupture_length_basis=radiuses"], "rupture_length_basis"),
    (["--record-every", "7", "--checkpoint-every", "10"], "checkpoint_every"),
])
def test_simulate_refuses_bad_input_before_writing(tiny_packing_file, tmp_path, args, key):
    out = tmp_path / "r.h5"
    res = _cli("simulate", "--packing", str(tiny_packing_file), "--out", str(out), "--quiet",
               *args)
    assert res.returncode == 2
    assert key in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_simulate_refuses_a_packing_of_another_geometry(tiny_packing_file, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("geometry:\n  n_free: 61\n  length_d: 8.0\n  seed: 7\n"
                   "  deposit_max_steps: 4000\n")
    out = tmp_path / "r.h5"
    res = _cli("simulate", "--packing", str(tiny_packing_file), "--out", str(out), "--config",
               str(cfg), "--quiet")
    assert res.returncode == 2 and "n_free" in res.stderr and "another geometry" in res.stderr
    assert not out.exists()


@pytest.mark.parametrize("args,key", [
    (["--size-ratio", "0.8"], "size_ratio"),
    (["--n-free", "0"], "n_free"),
    (["--d-mean", "-0.005"], "d_mean"),
])
def test_pack_refuses_bad_input_before_writing(tmp_path, args, key):
    res = _cli("pack", "--out", str(tmp_path / "p.h5"), "--quiet", *args)
    assert res.returncode == 2 and key in res.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text,key", [
    ("run: 5\n", "'run'"),
    ("geometry: [1, 2]\n", "'geometry'"),
    ("run:\n  contact: 0.2\n", "'contact'"),
    ("run:\n  n_steps: 1000000000000\n", "n_steps"),
])
def test_simulate_refuses_a_config_section_that_is_not_a_mapping(tiny_packing_file, tmp_path,
                                                                  text, key):
    """A section of the --config file that is not a mapping, or an absurd n_steps, is refused
    by name (exit 2, no traceback, nothing written)."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    out = tmp_path / "out" / "r.h5"
    out.parent.mkdir()
    res = _cli("simulate", "--packing", str(tiny_packing_file), "--out", str(out), "--config",
               str(cfg), "--quiet")
    assert res.returncode == 2 and key in res.stderr and "Traceback" not in res.stderr
    assert list(out.parent.iterdir()) == []


def test_pack_refuses_an_unwritable_place_before_depositing():
    """/proc takes no new files, even for root: refused at once, before the deposition."""
    t0 = time.time()
    res = _cli("pack", "--out", "/proc/chuteflow-packing.h5", "--quiet")
    assert res.returncode == 2 and "cannot write in /proc" in res.stderr
    assert time.time() - t0 < 60  # the default (paper-size) deposition would take minutes


def test_ctrl_c_prints_one_line_and_keeps_the_checkpoint(tiny_packing_file, tmp_path):
    """SIGINT (Ctrl-C): exit 130, one line naming the checkpoint step, no traceback; the same
    command then resumes and completes."""
    out = tmp_path / "run.h5"
    args = [sys.executable, "-m", "chuteflow.cli", "simulate", "--packing",
            str(tiny_packing_file), "--out", str(out), "--theta", "24", "--bog", "10",
            "--n-steps", "20000", "--record-every", "50", "--checkpoint-every", "200", "--quiet"]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, text=True)
    ckpt = tmp_path / "run.h5.parts" / "checkpoint.h5"
    t0 = time.time()
    while not ckpt.exists() and proc.poll() is None and time.time() - t0 < 300:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "interrupted" in lines[0] and "resume" in lines[0]
    assert "at step" in lines[0]
    assert not out.exists() and ckpt.exists()


def test_help_explains_units():
    res = _cli("simulate", "--help")
    assert res.returncode == 0
    for text in ("degrees", "Bo_g", "in s", "Δt"):
        assert text in res.stdout


# ---------------------------------------------------------------- start from another run
def _first_half(reference_run, tiny_packing_file, tmp_path):
    half = tmp_path / "half.h5"
    simulate(tiny_packing_file, run_from_dict(dict(RUN, n_steps=300)), half)
    return half


def test_a_run_started_from_another_starts_at_its_last_frame(reference_run, tiny_packing_file,
                                                             tmp_path):
    half = _first_half(reference_run, tiny_packing_file, tmp_path)
    ref = _read_all(reference_run[0])
    out = tmp_path / "second.h5"
    cfg = run_from_dict(dict(RUN, n_steps=300))
    simulate(tiny_packing_file, cfg, out, start_from=half)
    got = _read_all(out)
    k300 = int(np.flatnonzero(ref["frames/step"] == 300)[0])
    # frame 0 of the new run is frame `step 300` of an uninterrupted run, exactly
    for k in ("x", "y", "angle", "vx", "vy", "omega"):
        np.testing.assert_array_equal(got[f"frames/{k}"][0], ref[f"frames/{k}"][k300], err_msg=k)
    assert got["frames/time"][0] == 0.0
    a = got["attrs"]
    src_hash = _read_all(half)["attrs"]["config_hash"]
    assert a["start"] == "run" and a["start_from_hash"] == src_hash
    start = json.loads(a["config_json"])["start_from"]
    assert start["config_hash"] == src_hash and start["step"] == 300
    assert start["time_s"] == pytest.approx(300 * 2e-4)
    # the same settings from rest are another run (another identity, so no checkpoint is shared)
    assert a["config_hash"] != Simulation(tiny_packing_file, cfg, tmp_path / "x.h5").hash
    assert _read_all(half)["attrs"]["start"] == "rest"


def test_a_started_run_resumes_bit_for_bit(reference_run, tiny_packing_file, tmp_path):
    half = _first_half(reference_run, tiny_packing_file, tmp_path)
    cfg = run_from_dict(dict(RUN, n_steps=300))
    whole = tmp_path / "whole.h5"
    simulate(tiny_packing_file, cfg, whole, start_from=half)
    out = tmp_path / "cut.h5"
    assert Simulation(tiny_packing_file, cfg, out, start_from=half).run(
        stop_after_steps=150) is None
    Simulation(tiny_packing_file, cfg, out, start_from=half).run()
    ref, got = _read_all(whole), _read_all(out)
    for k, v in ref.items():
        if k != "attrs":
            np.testing.assert_array_equal(got[k], v, err_msg=k)


def test_a_run_can_start_from_an_earlier_frame(reference_run, tiny_packing_file, tmp_path):
    ref = _read_all(reference_run[0])
    frames = ref["frames/step"]
    k = int(np.flatnonzero(frames == 300)[0])
    cfg = run_from_dict(dict(RUN, n_steps=100))
    last = Simulation(tiny_packing_file, cfg, tmp_path / "a.h5", start_from=reference_run[0])
    same = Simulation(tiny_packing_file, cfg, tmp_path / "b.h5", start_from=reference_run[0],
                      start_frame=len(frames) - 1)
    # the last frame named by its index is the default start: the same run, the same hash
    assert same.hash == last.hash
    early = Simulation(tiny_packing_file, cfg, tmp_path / "c.h5", start_from=reference_run[0],
                       start_frame=k)
    for q in ("x", "y", "angle", "vx", "vy", "omega"):
        np.testing.assert_array_equal(early._start[q], ref[f"frames/{q}"][k], err_msg=q)
    assert early.full_config["start_from"]["step"] == 300 and early.hash != last.hash
    for bad in (len(frames), -len(frames) - 1):
        with pytest.raises(ValueError, match=f"no frame {bad}"):
            Simulation(tiny_packing_file, cfg, tmp_path / "d.h5", start_from=reference_run[0],
                       start_frame=bad)
    assert not (tmp_path / "d.h5").exists()


def test_start_from_refuses_a_run_of_another_packing(reference_run, tmp_path):
    from chuteflow.config import GeometryConfig
    from chuteflow.engine.packing import make_packing, write_packing

    other = tmp_path / "other.h5"
    write_packing(make_packing(GeometryConfig(n_free=40, length_d=8.0, seed=3,
                                              deposit_max_steps=4000)), other)
    out = tmp_path / "r.h5"
    with pytest.raises(ValueError, match="another packing"):
        Simulation(other, run_from_dict(RUN), out, start_from=reference_run[0])
    with pytest.raises(ValueError, match="does not exist"):
        Simulation(other, run_from_dict(RUN), out, start_from=tmp_path / "missing.h5")
    assert not out.exists() and not (tmp_path / "r.h5.parts").exists()


@pytest.mark.parametrize("theta,bog,e,key", [
    (26.0, 10.0, 0.0, "theta_deg"),
    (24.0, 7.5, 0.0, "bog"),
    (24.0, 10.0, 0.5, "e_n"),
])
def test_a_run_file_in_another_runs_slot_is_refused(reference_run, theta, bog, e, key):
    """The analysis checks the file against the run it stands for: the
    reference run is θ = 24°, Bo_g = 10, e = 0."""
    from chuteflow.analysis import check_run_identity

    path, _ = reference_run
    assert float(check_run_identity(path, 24.0, 10.0, 0.0)["theta_deg"]) == 24.0
    with pytest.raises(ValueError, match=f"has {key} = "):
        check_run_identity(path, theta, bog, e)


# ---------------------------------------------------------------- ownership and resume
def test_a_live_owner_locks_the_output_and_a_dead_one_is_taken_over(tiny_packing_file, tmp_path):
    out = tmp_path / "run.h5"
    lock = tmp_path / "run.h5.lock"
    import socket
    lock.write_text(f"{os.getpid()} {socket.gethostname()}\n")  # this process: alive
    with pytest.raises(ValueError, match="being written by another run"):
        Simulation(tiny_packing_file, run_from_dict(dict(RUN, n_steps=100)), out).run()
    assert not out.exists() and lock.exists()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock.write_text(f"{dead.pid} {socket.gethostname()}\n")  # a finished process: gone
    s = Simulation(tiny_packing_file, run_from_dict(dict(RUN, n_steps=100)), out).run()
    assert s.steps_done == 100 and out.exists() and not lock.exists()


def test_two_cli_runs_on_one_output_the_second_is_refused(tiny_packing_file, tmp_path):
    out = tmp_path / "tw.h5"
    base = [sys.executable, "-m", "chuteflow.cli", "simulate", "--packing",
            str(tiny_packing_file), "--out", str(out), "--bog", "2.5", "--n-steps", "20000",
            "--record-every", "100", "--checkpoint-every", "500", "--quiet"]
    first = subprocess.Popen(base + ["--theta", "24"])
    try:
        t0 = time.time()
        while not (tmp_path / "tw.h5.lock").exists() and time.time() - t0 < 120:
            time.sleep(0.01)
        res = subprocess.run(base + ["--theta", "22"], capture_output=True, text=True)
        assert res.returncode == 2 and "being written by another run" in res.stderr
    finally:
        first.kill()
        first.wait()


def test_a_longer_run_resumes_the_checkpoint_of_a_shorter_one(reference_run, tiny_packing_file,
                                                              tmp_path):
    """Interrupted at 300 of 600 steps, the same run asked for 800 steps and another
    checkpoint interval goes on from step 300, and ends as an uninterrupted 800-step run."""
    ref = tmp_path / "ref800.h5"
    simulate(tiny_packing_file, run_from_dict(dict(RUN, n_steps=800)), ref)
    out = tmp_path / "run.h5"
    assert Simulation(tiny_packing_file, run_from_dict(RUN), out).run(
        stop_after_steps=300) is None
    longer = Simulation(tiny_packing_file,
                        run_from_dict(dict(RUN, n_steps=800, checkpoint_every=100)), out)
    longer.run()
    assert longer.resumed_from_step == 200  # the last checkpoint of the short run
    a, b = _read_all(ref), _read_all(out)
    for k, v in a.items():
        if k != "attrs":
            np.testing.assert_array_equal(b[k], v, err_msg=k)


def test_a_checkpoint_of_another_configuration_is_refused_or_discarded(tiny_packing_file,
                                                                       tmp_path):
    out = tmp_path / "run.h5"
    Simulation(tiny_packing_file, run_from_dict(RUN), out).run(stop_after_steps=200)
    other = run_from_dict(dict(RUN, theta_deg=22.0))
    with pytest.raises(ValueError, match="another configuration"):
        Simulation(tiny_packing_file, other, out).run()
    assert (tmp_path / "run.h5.parts" / "checkpoint.h5").exists()  # kept
    s = Simulation(tiny_packing_file, other, out).run(foreign_checkpoint="discard")
    assert s.steps_done == 600
    with h5py.File(out) as f:
        assert f.attrs["theta_deg"] == 22.0
        assert json.loads(f.attrs["config_json"])["run"]["theta_deg"] == 22.0


def test_a_run_killed_while_assembling_an_early_stop_ends_where_it_would_have(
        tiny_packing_file, tmp_path, monkeypatch):
    cfg = run_from_dict(dict(theta_deg=5.0, n_steps=200000, record_every=100,
                             checkpoint_every=10000,
                             regime={"window_star": 2.0, "min_time_star": 4.0}))
    ref = simulate(tiny_packing_file, cfg, tmp_path / "ref.h5")
    assert ref.stopped_early
    out = tmp_path / "run.h5"

    def killed(self, *args, **kwargs):
        raise KeyboardInterrupt("killed during the assembly")

    with monkeypatch.context() as m:
        m.setattr(Simulation, "_assemble", killed)
        with pytest.raises(KeyboardInterrupt):
            simulate(tiny_packing_file, cfg, out)
    assert not out.exists()
    s = simulate(tiny_packing_file, cfg, out)
    assert s.steps_done == ref.steps_done and s.stopped_early
    a, b = _read_all(tmp_path / "ref.h5"), _read_all(out)
    for k, v in a.items():
        if k != "attrs":
            np.testing.assert_array_equal(b[k], v, err_msg=k)


def test_missing_or_corrupt_data_is_refused_by_name(reference_run, tmp_path):
    """A run file without its contacts, or with a corrupted chunk of
    frames/time (every dataset has a Fletcher32 checksum), is refused naming the file and
    what is wrong; the intact file reads."""
    import shutil

    from chuteflow.analysis import Frames

    src, _ = reference_run
    Frames.from_h5(src)
    no_contacts = tmp_path / "no_contacts.h5"
    shutil.copy(src, no_contacts)
    with h5py.File(no_contacts, "a") as f:
        del f["contacts"]
    with pytest.raises(ValueError, match="'contacts/offset' is missing"):
        Frames.from_h5(no_contacts)
    no_rho = tmp_path / "no_rho.h5"  # the density is needed by every stress: no default
    shutil.copy(src, no_rho)
    with h5py.File(no_rho, "a") as f:
        del f.attrs["rho"]
    with pytest.raises(ValueError, match="rho"):
        Frames.from_h5(no_rho)
    corrupt = tmp_path / "corrupt.h5"
    shutil.copy(src, corrupt)
    with h5py.File(corrupt, "r") as f:
        ds = f["frames/time"]
        assert ds.fletcher32
        info = ds.id.get_chunk_info(0)
    with open(corrupt, "r+b") as fh:  # zero part of the stored chunk
        fh.seek(info.byte_offset + info.size // 2)
        fh.write(b"\0" * max(1, info.size // 4))
    with pytest.raises(ValueError, match=r"corrupt\.h5: cannot read the run file"):
        Frames.from_h5(corrupt)


@pytest.fixture
def tiny_filesystem(tmp_path):
    """A 300 kB tmpfs (root only; skipped where mounting is not allowed)."""
    mnt = tmp_path / "tinyfs"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(mnt)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {res.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_a_full_disk_is_one_line_and_leaves_no_file(tiny_packing_file, tiny_filesystem):
    """No space left: exit ≠ 0, one line naming the path, no traceback, no
    crash, and no file that looks complete."""
    out = tiny_filesystem / "run.h5"
    res = _cli("simulate", "--packing", str(tiny_packing_file), "--out", str(out), "--theta",
               "24", "--bog", "2", "--n-steps", "4000", "--record-every", "20",
               "--checkpoint-every", "1000", "--quiet")
    assert res.returncode not in (0, -11, 139)
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "No space left on device" in lines[0]
    assert str(tiny_filesystem) in lines[0] and "Traceback" not in res.stderr
    assert not out.exists()
    assert not list(tiny_filesystem.glob("**/*.tmp"))


#: the solver keys of the removed options at the values every run written while they existed
#: held (their defaults, off)
REMOVED_AT_OFF = {"coarse_slab_d": 0.0, "coarse_every": 25, "skip_open_every": 0,
                  "polish_top_d": 0.0, "polish_tol": 1e-5, "polish_max_iterations": 500,
                  "polish_from_star": 0.0}


def test_a_run_keeps_the_hashes_of_a_run_written_while_the_removed_options_existed(
        tiny_packing_file, tmp_path):
    """A run's configuration as written while the slab correction, the skipping of open
    contacts and the plug polish were options (their keys in it, off) hashes, with the inert
    keys dropped as the run drops them, to today's config hash and trajectory hash: every run
    and checkpoint made then is still found and resumed."""
    sim = Simulation(tiny_packing_file, run_from_dict(PRECISE), tmp_path / "plain.h5")
    assert not set(sim.full_config["run"]["solver"]) & set(REMOVED_AT_OFF)
    then = json.loads(json.dumps(sim.full_config))
    then["run"]["solver"].update(REMOVED_AT_OFF)
    drop_inert_solver_keys(then["run"]["solver"])
    then["run"]["regime"].pop("end_star")  # inert at 0
    assert config_hash(then) == sim.hash
    for k in ("n_steps", "checkpoint_every"):
        then["run"].pop(k)
    for k in ("target_rel_error", "average_from_star"):
        then["run"]["regime"].pop(k, None)
    assert config_hash(then) == sim.trajectory_hash


def test_a_segment_written_before_a_diagnostics_column_gets_nan_in_it():
    """A run resumed across versions: a segment with fewer diagnostics columns than today's
    (contact_visits came later) is padded with NaN, so the segments concatenate; one with
    every column is left as it is."""
    from chuteflow.engine.run import _diagnostics_columns
    from chuteflow.engine.solver import DIAGNOSTICS
    n = len(DIAGNOSTICS)
    old = np.arange(3.0 * (n - 1)).reshape(3, n - 1)
    got = _diagnostics_columns(old)
    assert got.shape == (3, n)
    np.testing.assert_array_equal(got[:, :n - 1], old)
    assert np.all(np.isnan(got[:, n - 1]))
    now = np.ones((2, n))
    np.testing.assert_array_equal(_diagnostics_columns(now), now)
    assert _diagnostics_columns(np.zeros((0, n - 1))).shape == (0, n)
    assert np.concatenate([got, now]).shape == (5, n)


def test_every_dataset_of_a_run_file_carries_a_checksum(reference_run):
    """Fletcher32 on every dataset (grains, frames, contacts, diagnostics): a damaged chunk of
    any of them fails to read instead of giving numbers."""
    out = []
    with h5py.File(reference_run[0], "r") as f:
        f.visititems(lambda name, obj: out.append((name, obj.fletcher32))
                     if isinstance(obj, h5py.Dataset) else None)
    names = {n for n, _ in out}
    assert {"grains/radius", "grains/x0", "frames/x", "contacts/fn",
            "diagnostics/iterations"} <= names
    assert [n for n, checked in out if not checked] == []
