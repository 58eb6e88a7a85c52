"""The tools of benchmarks/ on known inputs (what a run's analysis table would hold)."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from benchmarks import common, compare_runs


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
    from benchmarks import runtime_vs_error as rve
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
    from benchmarks import runtime_vs_error as rve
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
    from benchmarks import runtime_vs_error as rve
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

    from benchmarks import runtime_vs_error as rve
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


def test_a_setting_name_gives_its_solver_keys():
    """Known names: the method alone, and with a tolerance, a sweep cap and a relaxation in
    that order; a name of another form (or of a removed option) is refused naming the form."""
    assert common.setting_keys("nncg") == {"method": "nncg"}
    assert common.setting_keys("nesterov_tol1e-06") == {"method": "nesterov", "tol": 1e-6}
    assert common.setting_keys("nlgs_tol1.666e-04") == {"method": "nlgs", "tol": 1.666e-4}
    assert common.setting_keys("nncg_tol1e-06_cap20000") == {"method": "nncg", "tol": 1e-6,
                                                             "max_iterations": 20000}
    assert common.setting_keys("nncg_cap200") == {"method": "nncg", "max_iterations": 200}
    assert common.setting_keys("nncg_tol1e-06_cap200_relax1.3") == {
        "method": "nncg", "tol": 1e-6, "max_iterations": 200, "relaxation": 1.3}
    for bad in ("pgs", "nncg_tol", "nncg_tol1e4", "nncg_cap0", "nncg_cap20000_tol1e-06",
                "nncg_cap", "nncg_relax", "nncg_relax1.3_tol1e-04", "nncg_skip4",
                "nncg_slabs2", "nncg_polish25_1e-06"):
        with pytest.raises(ValueError, match="unknown setting.*<method>"):
            common.setting_keys(bad)


def test_realisations_are_summarised_by_their_paired_scatter():
    from benchmarks import settings_at_depth

    rows = []
    # three realisations; the setting differs from the reference by +1 %, +3 %, +2 %
    for frame, rel in ((-1, 0.01), (-41, 0.03), (-81, 0.02)):
        for setting, value in (("nncg", 10.0), ("nesterov", 10.0 * (1 + rel))):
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
    from benchmarks import settings_at_depth

    source = {"n_steps": 500000, "record_every": 500, "checkpoint_every": 50000,
              "solver": {"method": "nncg", "tol": 1.666e-4, "max_iterations": 1000},
              "regime": {"early_stop": True, "target_rel_error": 0.02,
                         "average_from_star": 255.0, "end_star": 0.0}}
    kept = json.dumps(source, sort_keys=True)
    cfg = settings_at_depth.setting_run_config(source, "nncg_tol1e-06", 18000, 5000)
    assert json.dumps(source, sort_keys=True) == kept  # the source unchanged
    assert cfg["n_steps"] == 18000
    assert cfg["solver"] == {"method": "nncg", "tol": 1e-6, "max_iterations": 1000}
    # a source written while the removed solver options existed (their keys off) runs too
    then = dict(source, solver=dict(source["solver"], coarse_slab_d=0.0, coarse_every=25,
                                    skip_open_every=0, polish_top_d=0.0, polish_tol=1e-5))
    assert settings_at_depth.setting_run_config(then, "nncg_tol1e-06", 18000, 5000) == cfg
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
    from benchmarks import campaign_projection as cp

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
    from benchmarks import campaign_projection as cp

    m = pd.DataFrame(dict(study="restitution", e=[0.0, 0.2, 0.5],
                          regime=["no_flow", "accelerating", "steady"]))
    assert cp.restitution_outcome(m, 0.0) == "no_flow"
    assert cp.restitution_outcome(m, 0.1) == "undecided"
    assert cp.restitution_outcome(m, 0.3) == "flows"
    assert cp.restitution_outcome(m, 0.8) == "flows"    # beyond the range: the nearest


def test_campaign_projection_lengthens_a_capped_run_to_its_autocorrelation_need():
    from benchmarks import campaign_projection as cp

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
    from benchmarks import campaign_projection as cp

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
    from benchmarks import campaign_projection as cp

    path = tmp_path / "probe.csv"
    pd.DataFrame(dict(theta_deg=[20.0, 22.0, 24.5, 26.0, 18.0],
                      Bo_g=[15.0, 20.0, 30.0, 30.0, 5.0], e=[0.0, 0.0, 0.0, 0.5, 0.0],
                      verdict=["flows", "no_flow", "no_flow", "flows", "undetermined"],
                      H_over_d=[63.5, 64.9, 55.1, 64.0, 64.0],
                      L_over_d=[79.1, 19.6, 19.6, 19.6, 19.6])).to_csv(path, index=False)
    # the 55 d layer, the restitution run and the undetermined point decide nothing
    assert cp.read_probes([path]) == [(15.0, 20.0, 80, True), (20.0, 22.0, 20, False)]


def test_campaign_rate_divides_each_logged_interval_by_its_own_contact_visits(tmp_path):
    """A log of a run started, killed after one line, resumed: each interval's ns per
    contact-sweep is its ms per step over the mean contact visits of exactly its steps, read
    from the segments of a run in progress; an interval beyond the diagnostics is left out."""
    import h5py
    import numpy as np

    from benchmarks import campaign_rate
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
    from benchmarks import campaign_rate

    log = tmp_path / "r.log"
    log.write_text(
        "2026-12-18 01:00:00 run.h5: started of 400 (5280 free grains)\n"
        "2026-12-18 01:10:00 step 100/400: t* = 1.5, V = 0.25 sqrt(g d), 90 sweeps and"
        " 20 ms per step over the last 90 steps\n")
    with pytest.raises(ValueError, match="step 100 covers 90 steps"):
        campaign_rate.read_intervals(str(log))
