"""The comparison tool of benchmarks/ on known inputs (what a run's analysis table would hold)."""
import json
import math
import os
import sys

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "benchmarks"))
import compare_runs  # noqa: E402
import instruction_count  # noqa: E402


def _scalars(tmp_path, name, **values):
    folder = tmp_path / name
    folder.mkdir()
    pd.DataFrame([values]).to_csv(folder / "run_scalars.csv", index=False)
    return str(folder)


def test_differences_are_in_units_of_the_combined_error(tmp_path):
    a = _scalars(tmp_path, "a", run_id="a", Z=3.0, Z_err=0.03, u_max_star=50.0,
                 u_max_star_err=0.5)
    b = _scalars(tmp_path, "b", run_id="b", Z=3.1, Z_err=0.04, u_max_star=45.0,
                 u_max_star_err=1.2)
    rows = [compare_runs.read_scalars(a), compare_runs.read_scalars(b)]
    t = compare_runs.compare(rows, ["a", "b"], ["Z", "u_max_star", "not_a_column"]).set_index(
        "quantity")
    assert list(t.index) == ["Z", "u_max_star"]  # a quantity the tables lack is left out
    assert t.loc["Z", "b_minus_a_sigma"] == pytest.approx(0.1 / 0.05)
    assert t.loc["u_max_star", "b_minus_a_sigma"] == pytest.approx(-5.0 / 1.3)
    assert t.loc["u_max_star", "b_over_a"] == pytest.approx(0.9)
    assert t.loc["Z", "b_err"] == pytest.approx(0.04)


def test_a_missing_error_gives_nan_not_a_verdict(tmp_path):
    a = _scalars(tmp_path, "a", run_id="a", Z=3.0, Z_err=0.03)
    b = _scalars(tmp_path, "b", run_id="b", Z=3.1)
    t = compare_runs.compare([compare_runs.read_scalars(a), compare_runs.read_scalars(b)],
                             ["a", "b"], ["Z"])
    assert math.isnan(t.loc[0, "b_minus_a_sigma"])


def test_an_unanalysed_run_is_refused_by_name(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="empty.*run_scalars.csv"):
        compare_runs.read_scalars(str(tmp_path / "empty"))


def _rve_rows(scene="cohesive"):
    import runtime_vs_error as rve
    rows = []
    for seed, delta in zip((1, 2, 3), (1.0, 2.0, 3.0)):
        for setting, shift, err in ((rve.REFERENCE, 0.0, 0.4), ("nncg_tol1e-03", delta, 0.3)):
            row = dict(scene="cohesive", seed=seed, setting=setting,
                       wall_s_per_simulated_s=10.0, mean_sweeps=50.0, capped_steps=0)
            for q in rve.QUANTITIES:
                row[q], row[q + "_err"] = 1.0, err
            row["u_max_star"] = 40.0 + seed + shift
            row["scene"] = scene
            rows.append(row)
    return rows


def test_runtime_vs_error_gives_the_difference_in_both_sigmas():
    """Known input, 3 seeds: a setting higher than the reference by 1.0, 2.0, 3.0 on u_max has
    mean difference 2.0; in bootstrap σ (errors 0.3 and 0.4 on every run: σ = √(3·0.25)/3) and
    in the seed scatter of the paired differences (std 1.0, so 1/√3)."""
    import runtime_vs_error as rve
    e = rve.errors(pd.DataFrame(_rve_rows())).set_index(["setting", "quantity"])
    r = e.loc[("nncg_tol1e-03", "u_max_star")]
    assert r.difference == pytest.approx(2.0)
    assert r.sigma == pytest.approx(math.sqrt(3 * 0.25) / 3)
    assert r.error_in_sigma == pytest.approx(2.0 / (math.sqrt(0.75) / 3))
    assert r.sigma_seeds == pytest.approx(1.0 / math.sqrt(3))
    assert r.error_in_sigma_seeds == pytest.approx(2.0 * math.sqrt(3))
    # a quantity equal on every run: no difference and no scatter, so no ratio
    z = e.loc[("nncg_tol1e-03", "Z")]
    assert z.difference == 0.0 and math.isnan(z.error_in_sigma_seeds)


def test_runtime_vs_error_combines_the_scenes_runs_and_refuses_a_run_twice(tmp_path):
    """--combine (the bench target's last job): the errors of the runs of both files, as if
    they had been made in one call; the same (scene, seed, setting) in two files is refused."""
    import runtime_vs_error as rve
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pd.DataFrame(_rve_rows("cohesive")).to_csv(a, index=False)
    pd.DataFrame(_rve_rows("noncohesive")).to_csv(b, index=False)
    rve.main(["--combine", str(a), str(b), "--out", str(tmp_path / "out")])
    err = pd.read_csv(tmp_path / "out" / "runtime_vs_error.csv")
    assert set(err.scene) == {"cohesive", "noncohesive"}
    u = err[(err.quantity == "u_max_star") & (err.setting == "nncg_tol1e-03")]
    assert list(u.difference) == pytest.approx([2.0, 2.0])
    assert (tmp_path / "out" / "runtime_vs_error.png").stat().st_size > 0
    assert len(pd.read_csv(tmp_path / "out" / "runtime_vs_error_runs.csv")) == 12
    with pytest.raises(SystemExit):
        rve.main(["--combine", str(a), str(a), "--out", str(tmp_path / "again")])


def test_runtime_vs_error_summary_tests_all_quantities_at_once():
    """Known z's: a setting with |z| = 0.5 on every quantity but one at 2.0 is consistent with
    the reference by both tests (2.0 < the Šidák threshold; χ² small) although it fails the
    literal 1σ-or-1 % rule; one with a single z = 4 is not. The threshold for n = 11 at 95 % is
    Φ⁻¹(1 − (1 − 0.95^(1/11))/2) ≈ 2.83."""
    from scipy import stats

    import runtime_vs_error as rve
    qs = rve.QUANTITIES
    rows = []
    for setting, zs in (("mild", [2.0] + [0.5] * (len(qs) - 1)),
                        ("biased", [4.0] + [0.0] * (len(qs) - 1)),
                        ("same runs", [0.0] * len(qs))):
        for q, z in zip(qs, zs):
            rows.append(dict(scene="cohesive", setting=setting, quantity=q, error_in_sigma=z,
                             difference=0.1 * z, relative_error=0.05 * z,
                             wall_s_per_simulated_s=3.0, mean_sweeps=80.0))
    s = rve.summary(pd.DataFrame(rows)).set_index("setting")
    assert "same runs" not in s.index  # identical to the reference: not a test of anything
    n = len(qs)
    thr = stats.norm.isf((1 - 0.95 ** (1 / n)) / 2)
    assert s.loc["mild", "sidak_threshold"] == pytest.approx(thr) and 2.8 < thr < 2.9
    assert s.loc["mild", "consistent_max_z"] and s.loc["mild", "consistent_chi2"]
    assert not s.loc["mild", "within_1sigma_or_1pct"]  # z = 2 with a 10 % relative error
    assert s.loc["mild", "chi2"] == pytest.approx(4.0 + 0.25 * (n - 1))
    assert s.loc["biased", "worst_quantity"] == qs[0] and s.loc["biased", "max_abs_z"] == 4.0
    assert not s.loc["biased", "consistent_max_z"]
    assert s.loc["biased", "p_chi2"] == pytest.approx(stats.chi2.sf(16.0, n))


def test_the_instruction_count_is_read_from_cachegrinds_summary():
    stderr = ("==6590== Cachegrind, a cache and branch-prediction profiler\n"
              "==6590== \n==6590== I   refs:      58,241,485,017\n")
    assert instruction_count.instructions_in(stderr) == 58_241_485_017
    with pytest.raises(RuntimeError, match="no instruction count"):
        instruction_count.instructions_in("==1== valgrind: failed to start tool\n")


def test_a_setting_name_gives_its_solver_keys():
    import engine_then_and_now as ttn
    assert ttn.setting_keys("nncg") == {"method": "nncg"}
    assert ttn.setting_keys("nesterov_tol1e-06") == {"method": "nesterov", "tol": 1e-6}
    assert ttn.setting_keys("nlgs_skip3") == {"method": "nlgs", "skip_open_every": 3}
    assert ttn.setting_keys("nncg_skip12") == {"method": "nncg", "skip_open_every": 12}
    assert ttn.setting_keys("nncg_skip4_tol1e-04") == {"method": "nncg", "skip_open_every": 4,
                                                       "tol": 1e-4}
    assert ttn.setting_keys("nlgs_tol1.666e-04") == {"method": "nlgs", "tol": 1.666e-4}
    assert ttn.setting_keys("nncg_tol1e-06_cap20000") == {"method": "nncg", "tol": 1e-6,
                                                          "max_iterations": 20000}
    assert ttn.setting_keys("nncg_cap200") == {"method": "nncg", "max_iterations": 200}
    assert ttn.setting_keys("nncg_slabs2") == {"method": "nncg", "coarse_slab_d": 2.0}
    assert ttn.setting_keys("nncg_polish25_1e-06_max50") == {
        "method": "nncg", "polish_top_d": 25.0, "polish_tol": 1e-6, "polish_max_iterations": 50}
    assert ttn.setting_keys("nncg_polish25_3e-05") == {"method": "nncg", "polish_top_d": 25.0,
                                                       "polish_tol": 3e-5}
    assert ttn.setting_keys("nncg_tol5e-05_slabs0.5_every10") == {
        "method": "nncg", "tol": 5e-5, "coarse_slab_d": 0.5, "coarse_every": 10}
    assert ttn.setting_keys("nncg_tol1e-06_cap200_relax1.3") == {
        "method": "nncg", "tol": 1e-6, "max_iterations": 200, "relaxation": 1.3}
    for bad in ("nncg_skip0", "nncg_skip", "pgs", "nncg_skip4x", "nncg_tol", "nncg_tol1e4",
                "nncg_tol1e-04_skip4", "nncg_cap0", "nncg_cap20000_tol1e-06", "nncg_cap",
                "nncg_every10", "nncg_slabs2_tol1e-04", "nncg_slabs", "nncg_polish25",
                "nncg_polish25_1e-06_max0", "nncg_max50", "nncg_relax", "nncg_relax1.3_tol1e-04"):
        with pytest.raises(ValueError, match="unknown setting"):
            ttn.setting_keys(bad)


def test_realisations_are_summarised_by_their_paired_scatter():
    import settings_at_depth

    rows = []
    # three realisations; the setting differs from the reference by +1 %, +3 %, +2 %
    for frame, rel in ((-1, 0.01), (-41, 0.03), (-81, 0.02)):
        for setting, value in (("nncg", 10.0), ("nncg_skip4", 10.0 * (1 + rel))):
            rows.append(dict(run="r", setting=setting, reference="nncg", start_frame=frame,
                             quantity="u_max_star", relative_error=(value - 10.0) / 10.0,
                             error_in_sigma=rel / 0.001))
    s = settings_at_depth.over_realisations(pd.DataFrame(rows))
    assert len(s) == 1  # the reference against itself is not a comparison
    r = s.iloc[0]
    assert r["realisations"] == 3 and r["mean_relative_error"] == pytest.approx(0.02)
    assert r["standard_error"] == pytest.approx(0.01 / math.sqrt(3))  # sample sd 0.01
    assert r["t"] == pytest.approx(0.02 / (0.01 / math.sqrt(3)))
    one = settings_at_depth.over_realisations(pd.DataFrame(rows[:2]))
    assert one.iloc[0]["realisations"] == 1 and math.isnan(one.iloc[0]["t"])


def test_a_comparison_run_checkpoints_within_its_length_and_leaves_the_source_alone():
    import settings_at_depth

    source = {"n_steps": 500000, "record_every": 500, "checkpoint_every": 50000,
              "solver": {"method": "nncg", "tol": 1.666e-4, "max_iterations": 1000},
              "regime": {"early_stop": True, "target_rel_error": 0.02,
                         "average_from_star": 255.0, "end_star": 0.0}}
    kept = json.dumps(source, sort_keys=True)
    cfg = settings_at_depth.setting_run_config(source, "nncg_tol1e-06", 18000, 5000)
    assert json.dumps(source, sort_keys=True) == kept  # the source unchanged
    assert cfg["n_steps"] == 18000
    assert cfg["solver"] == {"method": "nncg", "tol": 1e-6, "max_iterations": 1000}
    assert cfg["regime"] == {"early_stop": False, "target_rel_error": 0.0,
                             "average_from_star": 0.0}
    assert cfg["checkpoint_every"] == 5000  # the source's 50 000 would never be reached
    # rounded down to the recording interval, never below one recording
    assert settings_at_depth.setting_run_config(source, "nncg", 18000, 5200)[
        "checkpoint_every"] == 5000
    assert settings_at_depth.setting_run_config(source, "nncg", 18000, 100)[
        "checkpoint_every"] == 500
    # a source that checkpoints more often than asked keeps its interval
    often = dict(source, checkpoint_every=1000)
    assert settings_at_depth.setting_run_config(often, "nncg", 18000, 5000)[
        "checkpoint_every"] == 1000


def test_campaign_projection_decides_outcomes_by_monotonicity():
    import campaign_projection as cp

    facts = [(10.0, 20.0, True), (20.0, 22.0, False)]  # (Bo_g, θ, flows)
    assert cp.decide(20.0, 10.0, facts) == "flows"
    assert cp.decide(24.0, 5.0, facts) == "flows"       # steeper and less cohesive
    assert cp.decide(18.0, 10.0, facts) == "undecided"  # gentler: the fact says nothing
    assert cp.decide(22.0, 20.0, facts) == "no_flow"
    assert cp.decide(20.0, 30.0, facts) == "no_flow"    # gentler and more cohesive
    assert cp.decide(24.0, 20.0, facts) == "undecided"
    assert cp.decide(12.0, 0.0, []) == "no_flow"        # below the static friction
    with pytest.raises(ValueError, match="contradictory"):
        cp.decide(20.0, 15.0, [(20.0, 20.0, True), (10.0, 22.0, False)])


def test_campaign_projection_brackets_the_restitution_runs():
    import campaign_projection as cp

    m = pd.DataFrame(dict(study="restitution", e=[0.0, 0.2, 0.5],
                          regime=["no_flow", "accelerating", "steady"]))
    assert cp.restitution_outcome(m, 0.0) == "no_flow"
    assert cp.restitution_outcome(m, 0.1) == "undecided"
    assert cp.restitution_outcome(m, 0.3) == "flows"
    assert cp.restitution_outcome(m, 0.8) == "flows"    # beyond the range: the nearest


def test_campaign_projection_lengthens_a_capped_run_to_its_autocorrelation_need():
    import campaign_projection as cp

    src = dict(stopped_early=False, regime="steady", stop_reason="completed n_steps",
               t_end_star=336.0, average_from_star=255.0, v_frames_per_tau=10.0)
    # 81 √(H/g) of average hold 10 τ_int; the stop needs 20: 162, so 255 + 162 = 417
    assert cp.run_length_star(src, 555.0, low=True) == pytest.approx(417.0)
    assert cp.run_length_star(src, 400.0, low=True) == pytest.approx(400.0)  # the preset's end
    assert cp.run_length_star(src, 555.0, low=False) == pytest.approx(555.0)
    stopped = dict(src, stopped_early=True, t_end_star=305.0)
    assert cp.run_length_star(stopped, 555.0, low=False) == pytest.approx(305.0)
    # continued to its stop (extend_to_precision.py): where it stopped, in both projections
    for low in (True, False):
        assert cp.run_length_star(dict(src, ext_t_end_star=380.0, ext_stopped=True), 555.0,
                                  low=low) == pytest.approx(380.0)
        assert cp.run_length_star(dict(src, ext_t_end_star=555.2, ext_stopped=False), 555.0,
                                  low=low) == pytest.approx(555.0)
    assert cp.run_length_star(dict(src, ext_t_end_star=float("nan")), 555.0,
                              low=True) == pytest.approx(417.0)


def test_campaign_projection_joins_continuations_by_run_and_refuses_strangers(tmp_path):
    import campaign_projection as cp

    measured = pd.DataFrame({"run": ["a", "b"], "t_end_star": [336.0, 300.0]})
    ext = tmp_path / "ext.csv"
    pd.DataFrame({"run": ["a"], "t_end_star": [401.0], "stopped": [True],
                  "contact_sweeps_per_step": [2.5e5], "wall_seconds": [9.0]}).to_csv(ext)
    got = cp.read_extended(measured, [ext]).set_index("run")
    assert got.loc["a", "ext_t_end_star"] == 401.0 and bool(got.loc["a", "ext_stopped"])
    assert math.isnan(got.loc["b", "ext_t_end_star"]) and got.loc["b", "t_end_star"] == 300.0
    with pytest.raises(ValueError, match="continued twice"):
        cp.read_extended(measured, [ext, ext])
    other = tmp_path / "other.csv"
    pd.DataFrame({"run": ["z"], "t_end_star": [1.0], "stopped": [False],
                  "contact_sweeps_per_step": [1.0]}).to_csv(other)
    with pytest.raises(ValueError, match="not among the measured"):
        cp.read_extended(measured, [other])


def test_campaign_projection_reads_only_probes_at_the_papers_depth(tmp_path):
    import campaign_projection as cp

    path = tmp_path / "probe.csv"
    pd.DataFrame(dict(theta_deg=[20.0, 22.0, 24.5, 26.0, 18.0],
                      Bo_g=[15.0, 20.0, 30.0, 30.0, 5.0], e=[0.0, 0.0, 0.0, 0.5, 0.0],
                      verdict=["flows", "no_flow", "no_flow", "flows", "undetermined"],
                      H_over_d=[63.5, 64.9, 55.1, 64.0, 64.0],
                      L_over_d=[79.1, 19.6, 19.6, 19.6, 19.6])).to_csv(path, index=False)
    # the 55 d layer, the restitution run and the undetermined point decide nothing
    assert cp.read_probes([path]) == [(15.0, 20.0, 80, True), (20.0, 22.0, 20, False)]


def test_a_continuation_starts_from_the_recorded_contacts_and_resumes_exactly(
        tiny_packing_file, tmp_path):
    """extend_to_precision.py: the state rebuilt from a run file's last frame is the run's own
    final state (positions and velocities exactly, the active contacts' impulses to rounding);
    a continuation killed after a checkpoint and resumed makes the steps of one uninterrupted."""
    import h5py
    import numpy as np

    import extend_to_precision as ext
    from chuteflow.config import run_from_dict
    from chuteflow.engine.run import Simulation

    run_dir = tmp_path / "runs" / "r"
    run_dir.mkdir(parents=True)
    cfg = run_from_dict(dict(theta_deg=24.0, dt=2e-4, n_steps=300, record_every=50,
                             checkpoint_every=100, contact={"bog": 10.0}))
    sim = Simulation(tiny_packing_file, cfg, run_dir / "run.h5")
    sim.run()
    final = sim.engine.get_state()
    nf = sim.scene.n_free
    fresh = Simulation(tiny_packing_file, cfg, tmp_path / "unused.h5")
    st = ext.last_frame_state(str(run_dir / "run.h5"), fresh.engine, nf)
    for k in ("x", "y", "angle", "vx", "vy", "omega"):
        np.testing.assert_array_equal(st[k], final[k], err_msg=k)
    active = (final["c_pn"] != 0) | (final["c_pt"] != 0) | (final["c_bonded"] != 0)
    assert active.sum() > 10 and np.any(final["c_bonded"][active])
    np.testing.assert_array_equal(st["c_key"], final["c_key"][active])
    np.testing.assert_array_equal(st["c_bonded"], final["c_bonded"][active])
    for k in ("c_pn", "c_pt"):
        np.testing.assert_allclose(st[k], final[k][active], rtol=1e-14, atol=0, err_msg=k)

    whole = ext.continue_run(str(run_dir), str(tmp_path / "w1"), 10_000, tiny_packing_file,
                             max_steps=200, log=open(os.devnull, "w"))
    part = ext.continue_run(str(run_dir), str(tmp_path / "w2"), 10_000, tiny_packing_file,
                            max_steps=100, log=open(os.devnull, "w"))
    assert part["steps"] == 400 and (tmp_path / "w2" / "r.checkpoint.h5").exists()
    with h5py.File(tmp_path / "w2" / "r.checkpoint.h5", "r") as f:
        assert int(f.attrs["step"]) == 400 and len(f["t"]) == 2
    # (resumed by a longer continuation: the same trajectory, whatever the preset's end)
    rest = ext.continue_run(str(run_dir), str(tmp_path / "w2"), 20_000, tiny_packing_file,
                            max_steps=200, log=open(os.devnull, "w"))
    assert rest["resumed_from"] == 400 and whole["steps"] == rest["steps"] == 500
    for k in ("sweeps_per_step", "contact_sweeps_per_step", "v_end_star"):
        assert rest[k] == whole[k], k
    assert not whole["stopped"] and whole["source_steps"] == 300
    # the preset's end is not a multiple of record_every: the continuation ends on it
    short = ext.continue_run(str(run_dir), str(tmp_path / "w3"), 420, tiny_packing_file,
                             log=open(os.devnull, "w"))
    assert short["steps"] == 420 and not short["stopped"]
    # a run that stopped by its own rules has nothing to continue
    with h5py.File(run_dir / "run.h5", "r+") as f:
        f.attrs["stopped_early"] = True
    with pytest.raises(ValueError, match="stopped by its own rules"):
        ext.continue_run(str(run_dir), str(tmp_path / "w4"), 10_000, tiny_packing_file)


def test_campaign_rate_divides_each_logged_interval_by_its_own_contact_visits(tmp_path):
    """A log of a run started, killed after one line, resumed: each interval's ns per
    contact-sweep is its ms per step over the mean contact visits of exactly its steps, read
    from the segments of a run in progress; an interval beyond the diagnostics is left out."""
    import h5py
    import numpy as np

    import campaign_rate
    from chuteflow.engine.solver import DIAGNOSTICS

    log = tmp_path / "r.log"
    log.write_text(
        "2026-12-18 01:00:00 run.h5: started of 400 (5280 free grains)\n"
        "2026-12-18 01:10:00 step 100/400: t* = 1.5, V = 0.25 sqrt(g d), 90 sweeps and"
        " 20 ms per step over the last 100 steps\n"
        "2026-12-18 02:00:00 run.h5: resumed at step 100 of 400 (5280 free grains)\n"
        "2026-12-18 02:10:00 step 200/400: t* = 3, V = 1.5 sqrt(g d), 100 sweeps and"
        " 10 ms per step over the last 100 steps\n"
        "2026-12-18 02:20:00 step 300/400: t* = 4.5, V = 2 sqrt(g d), 100 sweeps and"
        " 10 ms per step over the last 100 steps\n")
    parts = tmp_path / "runs" / "r" / "run.h5.parts"
    parts.mkdir(parents=True)
    visits_col = DIAGNOSTICS.index("contact_visits")
    sweeps_col = DIAGNOSTICS.index("iterations")
    for k, visits in enumerate((1e5, 2e5)):  # steps 1-100 and 101-200 only
        d = np.zeros((100, len(DIAGNOSTICS)))
        d[:, visits_col] = visits
        d[:, sweeps_col] = 50.0 * (k + 1)
        d[::2, visits_col] *= 3.0  # every other step costs 3x: the mean is 2x
        with h5py.File(parts / f"segment_{k:05d}.h5", "w") as f:
            f["diagnostics"] = d
    out = tmp_path / "rate.csv"
    campaign_rate.main(["--runs", str(tmp_path / "runs" / "r"), "--logs", str(log),
                        "--out", str(out)])
    t = pd.read_csv(out)
    assert list(t["step_to"]) == [100, 200]  # the third interval has no diagnostics yet
    assert t["ns_per_contact_sweep"].tolist() == pytest.approx(
        [1e6 * 20 / 2e5, 1e6 * 10 / 4e5])
    assert t["sweeps_per_step"].tolist() == pytest.approx([50.0, 100.0])
    assert t["log_time"].iloc[1] == "2026-12-18 02:10:00"
    # a pause of 0.5 s within the second interval (and one outside every interval) comes off
    # its wall time: 10 ms x 100 steps = 1 s, of which 0.5 s ran
    pauses = tmp_path / "pauses.csv"
    pd.DataFrame([dict(run="r", start="2026-12-18 02:05:00", end="2026-12-18 02:05:00.5"),
                  dict(run="r", start="2026-12-18 01:20:00", end="2026-12-18 01:30:00"),
                  dict(run="other", start="2026-12-18 01:00:00", end="2026-12-18 03:00:00")]
                 ).to_csv(pauses, index=False)
    campaign_rate.main(["--runs", str(tmp_path / "runs" / "r"), "--logs", str(log),
                        "--pauses", str(pauses), "--out", str(out)])
    t = pd.read_csv(out)
    assert t["paused_s"].tolist() == pytest.approx([0.0, 0.5])
    assert t["ms_per_step"].tolist() == pytest.approx([20.0, 5.0])
    assert t["ns_per_contact_sweep"].tolist() == pytest.approx([1e6 * 20 / 2e5, 1e6 * 5 / 4e5])
    assert t["ms_per_step_logged"].tolist() == pytest.approx([20.0, 10.0])


def test_campaign_rate_refuses_a_log_whose_intervals_do_not_join(tmp_path):
    import campaign_rate

    log = tmp_path / "r.log"
    log.write_text(
        "2026-12-18 01:00:00 run.h5: started of 400 (5280 free grains)\n"
        "2026-12-18 01:10:00 step 100/400: t* = 1.5, V = 0.25 sqrt(g d), 90 sweeps and"
        " 20 ms per step over the last 90 steps\n")
    with pytest.raises(ValueError, match="step 100 covers 90 steps"):
        campaign_rate.read_intervals(str(log))


def test_the_plug_error_is_the_change_of_the_layer_steps_of_the_mean_profile():
    """plug_step_error.py: layers cut as the analysis cuts them, and δ(ΔV/V) to first order."""
    import types

    import numpy as np
    import plug_step_error as pse
    d = 1e-3
    # 4 free grains over 2 glued ones whose tops are at y0 = 0.6 mm (mean of 0.5 and 0.7)
    scene = types.SimpleNamespace(
        n_free=4, y=np.array([0.0004, 0.0011, 0.0019, 0.0032, 0.0002, 0.0004]),
        radius=np.full(6, 0.0003), vx=np.array([1.0, 2.0, 4.0, 8.0, 0.0, 0.0]))
    # layer 0 holds the grain below y0 and the one 0.5 mm above it; layers 1 and 2 one each
    assert pse.grain_layers(scene, d).tolist() == [0, 0, 1, 2]
    V = pse.layer_velocity(scene, d)
    assert V.tolist() == [1.5, 4.0, 8.0]
    assert np.allclose(pse.relative_steps(V), [2.5 / 1.5, 1.0])
    # the first-order change matches the exact change of (ΔV/V) for a small perturbation, row
    # by row, and is linear (the mean of the rows is the change of the mean profile)
    V = np.array([2.0, 3.0, 3.3, 3.31])
    dV = 1e-6 * np.array([[1.0, -2.0, 0.5, 3.0], [-1.0, 4.0, 2.0, 0.0]])
    got = pse.relative_step_change(V, dV)
    exact = np.array([pse.relative_steps(V + row) - pse.relative_steps(V) for row in dV])
    assert np.allclose(got, exact, rtol=1e-4, atol=1e-12)
    assert np.allclose(got.mean(0), pse.relative_step_change(V, dV.mean(0, keepdims=True))[0])
    # a uniform shift of the whole profile changes ΔV/V by −(ΔV/V) δ/V, not by zero
    shift = pse.relative_step_change(V, np.full((1, 4), 1e-6))[0]
    assert np.allclose(shift, -pse.relative_steps(V) * 1e-6 / V[:-1])


def test_the_delassus_operator_of_two_disks_is_the_solver_s_diagonal():
    """factorisation_cost.py: W = H M⁻¹ Hᵀ of one contact is diag(W_nn, W_tt) (engine/solver.py:
    W_nn = 1/m_i + 1/m_j, W_tt = W_nn + r_i²/I_i + r_j²/I_j); a glued grain adds nothing; two
    contacts on one grain couple through it, across the periodic boundary too."""
    import numpy as np
    import factorisation_cost as fc
    r = np.array([0.5e-3, 0.6e-3, 0.55e-3])
    m = 2500.0 * np.pi * r**2
    inv_m, inv_i = 1.0 / m, 1.0 / (0.5 * m * r**2)
    # grain 1 touches grain 0 from above-right (n at 30°) and grain 2 (glued) across x = 0/L
    L = 0.01
    x = np.array([0.0, 1.1e-3 * np.cos(np.pi / 6), L - 1.05e-3])
    y = np.array([0.0, 1.1e-3 * np.sin(np.pi / 6), 0.0])
    key = np.array([1 * 3 + 0, 0 * 3 + 2])
    for n_free, active in ((2, np.array([True, False])), (2, np.array([False, True]))):
        W, H = fc.delassus(x, y, r, np.where(np.arange(3) < n_free, inv_m, 0.0),
                           np.where(np.arange(3) < n_free, inv_i, 0.0), n_free, L, key, active)
        W = W.toarray()
        if active[0]:
            wnn = inv_m[1] + inv_m[0]
            assert np.allclose(W, np.diag([wnn, wnn + r[1] ** 2 * inv_i[1] + r[0] ** 2 * inv_i[0]]))
            # n points from j = 0 to i = 1: a unit vx of grain 1 opens the contact by cos 30°
            v = np.zeros(6)
            v[3] = 1.0
            assert np.allclose(H @ v, [np.cos(np.pi / 6), -np.sin(np.pi / 6)])
        else:  # grain 2 is glued: only grain 0's terms; n points from 2 to 0 across the boundary
            assert np.allclose(W, np.diag([inv_m[0], inv_m[0] + r[0] ** 2 * inv_i[0]]))
            v = np.zeros(6)
            v[0] = 1.0
            assert np.allclose(H @ v, [1.0, 0.0])
    W, _ = fc.delassus(x, y, r, np.where(np.arange(3) < 2, inv_m, 0.0),
                       np.where(np.arange(3) < 2, inv_i, 0.0), 2, L, key, np.array([True, True]))
    W = W.toarray()
    assert np.allclose(W, W.T) and np.all(np.linalg.eigvalsh(W) > 0)
    assert abs(W[0, 2]) > 0  # both normals move grain 0


def test_the_smoothness_test_tells_a_smooth_error_from_independent_ones():
    """plug_step_error.cell_mean_rms: a field constant over each cell keeps its rms under cell
    averaging; alternating signs within a cell average to zero; the independent expectation is
    the grains' rms over √(grains per cell)."""
    import numpy as np
    import plug_step_error as pse
    d, L = 1.0, 20.0
    # 4 cells of 10 d × 10 layers, 4 grains each (x in two columns, layers 0-9 and 10-19)
    x = np.tile(np.repeat([2.0, 12.0], 4), 2)
    layer = np.repeat([3, 14], 8)
    cell = (x >= 10).astype(int) + 2 * (layer >= 10)
    smooth = np.c_[np.array([1.0, -2.0, 0.5, 3.0])[cell], np.zeros(16)]
    rms, indep = pse.cell_mean_rms(x, layer, smooth, L, d, 10.0)
    assert rms == pytest.approx(np.sqrt(np.mean([1.0, 4.0, 0.25, 9.0])))
    assert indep == pytest.approx(np.sqrt(np.mean(smooth[:, 0] ** 2) / 4))
    noise = np.c_[np.tile([1.0, -1.0], 8), np.tile([0.5, -0.5], 8)]
    rms, indep = pse.cell_mean_rms(x, layer, noise, L, d, 10.0)
    assert rms == pytest.approx(0.0, abs=1e-15)
    assert indep == pytest.approx(np.sqrt(1.25 / 4))
    # positions beyond the box are folded back (periodic in x): the same cells
    assert pse.cell_mean_rms(x + L, layer, smooth, L, d, 10.0)[0] == pytest.approx(
        pse.cell_mean_rms(x, layer, smooth, L, d, 10.0)[0])


def test_plug_step_error_counts_a_steps_coordination_as_the_analysis_counts_a_frame():
    """plug_step_error.step_coordination on known contacts: 4 free grains, 2 glued (N = 6);
    free–free contacts count twice, free–glued once, contacts without impulse or bond not at
    all; Z_c counts the tensile ones (P_n < 0): Z = (2·4 + 1·2)/4, Z_c = (2·1 + 1·1)/4."""
    import numpy as np
    import plug_step_error as pse
    from chuteflow.engine.scene import ContactState

    N = 6
    pairs = [(0, 1), (0, 2), (1, 3), (2, 3), (2, 4), (3, 5), (1, 5)]
    pn = np.array([1.0, -0.5, 0.0, 0.0, -0.2, 0.3, 0.0])
    pt = np.array([0.1, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0])
    bonded = np.array([0, 1, 1, 0, 1, 0, 0], dtype=np.uint8)
    c = ContactState(key=np.array([i * N + j for i, j in pairs]), pn=pn, pt=pt, bonded=bonded)
    # carrying: (0,1) (0,2) (1,3: bond) (2,3: pt) free-free = 4 -> 8; (2,4) (3,5) free-glued -> 2
    Z, Zc = pse.step_coordination(c, 4, N)
    assert Z == pytest.approx(10 / 4)
    assert Zc == pytest.approx((2 * 1 + 1 * 1) / 4)


def test_campaign_projection_charges_the_polish_from_its_start_to_the_runs_that_polish():
    """A block's polish_from_star over the preset's run section; None where the block does not
    polish; the extra work is (factor − 1) × the developed work over the polished steps only."""
    import campaign_projection as cp
    preset = {"run": {"solver": {"threads": 2}}}
    assert cp.polish_from_star(preset, {"bog": [0]}) is None
    block = {"run": {"solver": {"polish_top_d": 25.0, "polish_from_star": 235.0}}}
    assert cp.polish_from_star(preset, block) == 235.0
    assert cp.polish_from_star({"run": {"solver": {"polish_top_d": 25.0}}}, {}) == 0.0
    assert cp.polish_from_star({"run": {"solver": {"polish_top_d": 25.0}}},
                               {"run": {"solver": {"polish_top_d": 0.0}}}) is None
    assert cp.polished_extra_work(1000, 400, 2.0e6, 1.82) == pytest.approx(600 * 2.0e6 * 0.82)
    assert cp.polished_extra_work(300, 400, 2.0e6, 1.82) == 0.0   # stopped before the polish
    # a preset whose cohesive blocks polish: the grid carries each run's start
    cfg = {"presets": {"p": {"run": {"solver": {}}, "campaign": [
        {"geometry": "main", "theta_deg": [20.0], "bog": [0], "e": [0.0]},
        {"geometry": "main", "theta_deg": [20.0, 22.0], "bog": [30], "e": [0.0],
         "run": {"solver": {"polish_top_d": 25.0, "polish_from_star": 235.0}}}]}}}
    import tempfile
    import yaml
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        yaml.safe_dump(cfg, f)
    try:
        grid, _ = cp.paper_grid(f.name, "p")
    finally:
        os.unlink(f.name)
    assert [r["polish_from_star"] for r in grid] == [None, 235.0, 235.0]


def test_a_steps_contact_status_is_read_from_its_impulses_and_bonds():
    """plug_step_error.contact_status on known contacts: N = 4 grains of mass 2 (m_ij = 2),
    Bo_g = 10, g = 10, Δt = 1e-3, so a bonded contact's A = 0.2; μ = 0.5."""
    import plug_step_error as pse
    from chuteflow.engine.scene import ContactState

    n = 4
    key = np.array([0 * n + 1, 0 * n + 2, 1 * n + 2, 1 * n + 3, 2 * n + 3, 0 * n + 3])
    pn = np.array([-0.2, 0.0, 0.3, 0.1, -0.1, 0.2])
    pt = np.array([0.0, 0.0, 0.25, 0.01, -0.05, -0.1])
    bonded = np.array([1, 0, 1, 0, 1, 0], dtype=np.uint8)
    c = ContactState(key, pn, pt, bonded, np.zeros(6), np.zeros(6), np.zeros(6))
    status = pse.contact_status(c, np.full(n, 2.0), 10.0, 10.0, 1e-3, 0.5)
    # at the bond's bound; unbonded, no impulse; on the cone 0.5·(0.3 + 0.2); inside
    # 0.5·0.1; on the cone 0.5·(−0.1 + 0.2) with P_n < 0 (bonded, tensile); on the cone 0.5·0.2
    assert status.tolist() == [pse.OPEN, pse.OPEN, pse.SLIDING, pse.STICKING, pse.SLIDING,
                               pse.SLIDING]


def test_the_rigid_cell_fit_holds_a_rigid_field_and_little_of_independent_errors():
    """plug_step_error.rigid_cell_fraction: a field made of a translation and a rotation per
    cell is held whole; independent errors about 3 / (3 n_cell) of theirs."""
    import plug_step_error as pse

    rng = np.random.default_rng(7)
    d, L, cell = 1.0, 20.0, 5.0
    n = 4000
    x = rng.uniform(0, L, n)
    layer = rng.integers(0, 20, n)
    r = rng.uniform(0.4, 0.6, n)
    m = r ** 2
    weight = np.c_[m, m, 0.5 * m]  # disks: I / r² = m / 2
    cx = np.floor(x / cell).astype(int)
    cy = layer // 5
    y = (layer + rng.uniform(0, 1, n)) * d
    err = np.zeros((n, 3))
    for key in set(zip(cx.tolist(), cy.tolist())):
        k = (cx == key[0]) & (cy == key[1])
        u, v, om = rng.normal(size=3)
        xc = np.average(x[k], weights=m[k])
        yc = np.average(y[k], weights=m[k])
        err[k, 0] = u - om * (y[k] - yc)
        err[k, 1] = v + om * (x[k] - xc)
        err[k, 2] = om * r[k]
    held = pse.rigid_cell_fraction(x, y, layer, r, err, weight, L, d, cell)
    assert held == pytest.approx(1.0, abs=1e-12)
    noise = rng.normal(size=(n, 3))
    per_cell = n / (len(set(zip(cx.tolist(), cy.tolist()))))
    held = pse.rigid_cell_fraction(x, y, layer, r, noise, weight, L, d, cell)
    assert 0.5 / per_cell < held < 2.0 / per_cell


def test_the_status_columns_pool_the_states_counts():
    """plug_step_error.status_columns: fractions over all the states' contacts, not means of
    per-state fractions; the rigid share is the states' mean."""
    import plug_step_error as pse

    states = [dict(plug_n=100, plug_differs=10, plug_sliding_left_sticking=6, plug_sliding=20,
                   base_n=50, base_differs=0, base_sliding_left_sticking=0, base_sliding=10,
                   plug_rigid=0.2),
              dict(plug_n=300, plug_differs=10, plug_sliding_left_sticking=4, plug_sliding=60,
                   base_n=50, base_differs=1, base_sliding_left_sticking=1, base_sliding=10,
                   plug_rigid=0.4)]
    c = pse.status_columns(states, 5.0)
    assert c["plug_status_differs"] == pytest.approx(20 / 400)
    assert c["plug_sliding_left_sticking"] == pytest.approx(10 / 80)
    assert c["plug_contacts_per_state"] == pytest.approx(200.0)
    assert c["plug_sliding_share"] == pytest.approx(80 / 400)
    assert c["base_status_differs"] == pytest.approx(1 / 100)
    assert c["base_sliding_left_sticking"] == pytest.approx(1 / 20)
    assert c["plug_rigid5d_fraction"] == pytest.approx(0.3)


def _disk_on_flat_surface(theta_deg, mu, bog=0.0):
    """One free disk (r = 0.5 mm) resting on a glued disk so large that its top is locally flat,
    gravity tilted by θ; the engine (converged solve), its state before the step and after."""
    from chuteflow.config import ContactLawConfig, SolverConfig
    from chuteflow.engine import ContactDynamics, Scene
    r, g, dt = 0.5e-3, 9.81, 2e-4
    big = 1e5 * r
    sc = Scene([5 * big, 5 * big], [r, -big], [r, big], n_free=1, box_length=10 * big)
    th = math.radians(theta_deg)
    eng = ContactDynamics(sc, (g * math.sin(th), -g * math.cos(th)), dt,
                          ContactLawConfig(mu=mu, bog=bog),
                          SolverConfig(method="nncg", tol=1e-12, max_iterations=10000),
                          d_ref=2 * r, g_abs=g)
    eng.step(1)  # the contact forms (and bonds): the next step is a resting one
    before = eng.get_state()
    eng.step(1)
    return eng, before, sc, th, g, dt


@pytest.mark.parametrize("theta_deg,bog", [(20.0, 0.0), (40.0, 0.0), (40.0, 10.0)])
def test_the_accelerated_gradient_solves_the_engines_step_on_a_flat_surface(theta_deg, bog):
    """accelerated_gradient.py: a disk resting on a flat surface, gravity tilted by θ. The
    step's problem as the benchmark builds it (one contact, n up, t = (−1, 0); W_nn = 1/m,
    W_tt = 3/m) and its solution by APGD are the closed forms: P_n = m g cos θ Δt (plus the
    adhesive impulse A = Bo_g m g Δt that the shifted Signorini law adds), and, rolling
    (tan θ < 3μ … with the shifted threshold μ (P_n + A)), P_t = m g sin θ Δt / 3, else sliding
    P_t = μ (P_n + A); the grain's velocities are the engine's own converged step's."""
    import accelerated_gradient as ag
    mu = 0.2
    eng, before, sc, th, g, dt = _disk_on_flat_surface(theta_deg, mu, bog)
    pb = ag.step_problem(eng, before, eng.contacts)
    m = sc.mass[0]
    assert len(pb["ci"]) == 1
    # (the contact point has moved ~1e-9 of the big disk's radius along its top)
    assert pb["nx"][0] == pytest.approx(0.0, abs=1e-6) and pb["ny"][0] == pytest.approx(1.0)
    assert pb["wnn"][0] == pytest.approx(1.0 / m) and pb["wtt"][0] == pytest.approx(3.0 / m)
    # m_ij of the engine is 2 / (1/m_i + 1/m_j) with the grains' own masses, glued or not
    m_ij = 2.0 / (1.0 / sc.mass[0] + 1.0 / sc.mass[1])
    a_imp = bog * m_ij * g * dt
    assert pb["a_imp"][0] == pytest.approx(a_imp)
    lam = ag.largest_eigenvalue(pb)
    assert lam == pytest.approx(1.0)  # one contact: D⁻¹ W is the identity
    pn, pt = pb["pn0"].copy(), pb["pt0"].copy()
    v_ref = ag.grain_velocities(eng)
    v_ref4 = np.c_[v_ref, sc.radius[:1]]
    errors, _ = ag._apgd(pb["v_free"], pb["ci"], pb["cj"], pb["nx"], pb["ny"], pb["ri"],
                         pb["rj"], pb["inv_m"], pb["inv_i"], pb["wnn"], pb["wtt"], pb["bn"],
                         pb["bt"], pb["a_imp"], pb["mu"], 1.0 / lam, pn, pt, 50, 0,
                         np.array([50]), v_ref4, 1, math.sqrt(g * 2 * sc.radius[0]),
                         np.ones(1, bool))
    assert pn[0] == pytest.approx(m * g * math.cos(th) * dt, rel=1e-9)
    rolls = m * g * math.sin(th) * dt / 3.0 <= mu * (pn[0] + a_imp)
    assert rolls == (theta_deg == 20.0 or bog > 0)
    expected_pt = m * g * math.sin(th) * dt / 3.0 if rolls else mu * (pn[0] + a_imp)
    assert pt[0] == pytest.approx(expected_pt, rel=1e-9)
    assert errors[0, 0] < 1e-10 and errors[0, 1] == errors[0, 0]


def test_the_accelerated_gradient_converges_to_the_engines_step_in_a_pile():
    """accelerated_gradient.py on a 40-grain pile a few steps after release (many coupled
    contacts, some open): APGD, with or without restart, and the projected Jacobi iteration
    reach the engine's converged step's velocities; a sweep-capped NNCG does not (the test can
    tell a converged method from one that is not)."""
    import accelerated_gradient as ag
    from chuteflow.config import ContactLawConfig, SolverConfig
    from chuteflow.engine import ContactDynamics, Scene
    r, g, dt = 0.5e-3, 9.81, 2e-4
    rng = np.random.default_rng(3)
    n_free, L = 40, 8 * 2 * r
    floor_x = np.arange(8) * 2 * r + r
    fx = (np.arange(n_free) % 8) * 2 * r + r + 0.02 * r * rng.standard_normal(n_free)
    fy = 2 * r + (np.arange(n_free) // 8) * 1.9 * r + r
    radius = np.r_[r * (0.9 + 0.1 * rng.random(n_free)), np.full(8, r)]
    sc = Scene(np.r_[fx % L, floor_x], np.r_[fy, np.zeros(8)], radius, n_free=n_free,
               box_length=L)
    th = math.radians(15.0)
    tight = SolverConfig(method="nncg", tol=1e-12, overlap_tol_d=1e-10, max_iterations=200000)
    eng = ContactDynamics(sc, (g * math.sin(th), -g * math.cos(th)), dt,
                          ContactLawConfig(mu=0.5), tight, d_ref=2 * r, g_abs=g)
    eng.step(300)
    before = eng.get_state()
    eng.step(1)
    v_ref = ag.grain_velocities(eng)
    pb = ag.step_problem(eng, before, eng.contacts)
    assert len(pb["ci"]) > n_free
    v_unit = math.sqrt(g * 2 * r)
    lam = ag.largest_eigenvalue(pb)
    assert 1.0 < lam < 8.0  # Gershgorin: a disk has at most 6 contacts
    checks = np.array([20000])
    for mode in range(3):
        pn, pt = pb["pn0"].copy(), pb["pt0"].copy()
        errors, _ = ag._apgd(pb["v_free"], pb["ci"], pb["cj"], pb["nx"], pb["ny"], pb["ri"],
                             pb["rj"], pb["inv_m"], pb["inv_i"], pb["wnn"], pb["wtt"],
                             pb["bn"], pb["bt"], pb["a_imp"], pb["mu"], 1.0 / lam, pn, pt,
                             20000, mode, checks, np.c_[v_ref, sc.radius[:n_free]], n_free,
                             v_unit, np.arange(n_free) < 8)
        assert errors[0, 0] < 1e-7 and errors[0, 1] < 1e-7, (mode, errors[0])
    capped = ContactDynamics(sc, (g * math.sin(th), -g * math.cos(th)), dt,
                             ContactLawConfig(mu=0.5),
                             SolverConfig(method="nncg", tol=1e-300, max_iterations=2,
                                          min_iterations=1), d_ref=2 * r, g_abs=g)
    capped.set_state(before)
    capped.step(1)
    assert ag.rms_error(ag.grain_velocities(capped), v_ref, v_unit) > 1e-5


def test_sweeps_to_reach_interpolates_the_log_log_curve():
    import accelerated_gradient as ag
    its = [2, 4, 8, 16]
    errs = [1e-1, 1e-2, 1e-3, 1e-4]  # a power law: error = 10 · k^(−log2 10)
    assert ag.sweeps_to_reach(its, errs, 10 ** -2.5) == pytest.approx(math.sqrt(32))
    assert ag.sweeps_to_reach(its, errs, 1.0) == 2.0
    assert math.isnan(ag.sweeps_to_reach(its, errs, 1e-5))


def test_the_sweep_harness_reproduces_the_engines_nncg_step():
    """accelerated_gradient.py's harness of the engine's sweeps (``_momentum_sgs``) packs the
    step as the engine does: after k sweeps its velocities are those of the engine's own NNCG
    (or nesterov) step capped at k sweeps (to rounding), in a 40-grain cohesive pile; with
    Nesterov's momentum it converges to the converged step."""
    import accelerated_gradient as ag
    from chuteflow.config import ContactLawConfig, SolverConfig
    from chuteflow.engine import ContactDynamics, Scene
    r, g, dt = 0.5e-3, 9.81, 2e-4
    rng = np.random.default_rng(5)
    n_free, L = 40, 8 * 2 * r
    fx = (np.arange(n_free) % 8) * 2 * r + r + 0.02 * r * rng.standard_normal(n_free)
    fy = 2 * r + (np.arange(n_free) // 8) * 1.9 * r + r
    radius = np.r_[r * (0.9 + 0.1 * rng.random(n_free)), np.full(8, r)]
    sc = Scene(np.r_[fx % L, np.arange(8) * 2 * r + r], np.r_[fy, np.zeros(8)], radius,
               n_free=n_free, box_length=L)
    th = math.radians(25.0)
    gravity = (g * math.sin(th), -g * math.cos(th))

    def engine(**solver):
        return ContactDynamics(sc, gravity, dt, ContactLawConfig(mu=0.3, bog=5.0),
                               SolverConfig(**solver), d_ref=2 * r, g_abs=g)

    eng = engine(method="nncg", tol=1e-12, overlap_tol_d=1e-10, max_iterations=200000)
    eng.step(200)
    before = eng.get_state()
    eng.step(1)
    v_ref = ag.grain_velocities(eng)
    pb = ag.step_problem(eng, before, eng.contacts)
    v_unit = math.sqrt(g * 2 * r)
    counts = np.array([2, 4, 8, 16, 32])
    zone = np.ones(n_free, bool)
    for method in ("nncg", "nesterov"):
        engine_errors = []
        for k in counts:
            capped = engine(method=method, tol=1e-300, max_iterations=int(k), min_iterations=1)
            capped.set_state(before)
            capped.step(1)
            engine_errors.append(ag.rms_error(ag.grain_velocities(capped), v_ref, v_unit))
        assert engine_errors[0] > 1e-4  # (not yet converged: the comparison can fail)
        s_i, s_j, s_f, s_p, vel = ag.packed_for_sweeps(pb, before)
        errors, _ = ag._momentum_sgs(vel, s_i, s_j, s_f, s_p, pb["mu"], 16, method == "nesterov",
                                     counts, np.c_[v_ref, sc.radius[:n_free]], n_free, v_unit,
                                     zone)
        assert np.allclose(errors[:, 0], engine_errors, rtol=1e-6, atol=1e-12), method
    s_i, s_j, s_f, s_p, vel = ag.packed_for_sweeps(pb, before)
    errors, _ = ag._momentum_sgs(vel, s_i, s_j, s_f, s_p, pb["mu"], 5000, True,
                                 np.array([10000]), np.c_[v_ref, sc.radius[:n_free]], n_free,
                                 v_unit, zone)
    assert errors[0, 0] < 1e-7
