"""The phase boundaries: the bisection (chuteflow.boundaries) on synthetic classifiers with a
known boundary, the continuum model's onset, the table, and the workflow's `phase_boundaries`
(schema, bad input, one smoke-sized search end to end)."""
import math

import numpy as np
import pytest

from chuteflow import boundaries as B


def synthetic(theta_start, theta_acc):
    """A classifier with known boundaries (degrees): no flow below theta_start, accelerating at
    and above theta_acc, steady between."""
    def classify(theta):
        if theta < theta_start:
            return "no_flow"
        return "steady" if theta < theta_acc else "accelerating"
    return classify


@pytest.mark.parametrize("boundary, true", [("theta_start", 19.37), ("theta_acc", 26.81)])
def test_bisection_converges_to_the_known_boundary_within_the_tolerance(boundary, true):
    st = B.bisect(synthetic(19.37, 26.81), boundary, [15.0, 31.0], 0.25)
    assert st.status == "converged"
    assert st.lo < true <= st.hi
    assert st.hi - st.lo <= 0.25
    assert abs(st.estimate - true) <= 0.125
    # [15, 31] halved to 0.25: the two ends and 6 midpoints
    assert len(st.runs) == 8


def test_bisection_on_random_boundaries_and_tolerances():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = sorted(rng.uniform(12.0, 40.0, 2))
        tol = float(rng.choice([0.05, 0.1, 0.25, 0.5, 1.0]))
        f = synthetic(a, b)
        for boundary, true in (("theta_start", a), ("theta_acc", b)):
            st = B.bisect(f, boundary, [10.0, 45.0], tol)
            assert st.status == "converged"
            assert st.lo < true <= st.hi and st.hi - st.lo <= tol + 1e-9
            # bisection: at most 2 + ceil(log2(width / tol)) runs (the grid's rounding is far
            # below every tolerance here)
            assert len(st.runs) <= 2 + math.ceil(math.log2(35.0 / tol))


def test_brackets_are_nested_and_every_run_is_inside_the_last_bracket():
    f = synthetic(21.3, 27.9)
    runs, brackets = {}, []
    while True:
        st = B.search_state(runs, "theta_start", [14.0, 32.0], 0.1)
        if st.lo is not None and st.hi is not None:
            brackets.append((st.lo, st.hi))
        if st.next_theta is None:
            break
        if brackets:
            assert brackets[-1][0] < st.next_theta < brackets[-1][1]
        runs[st.next_theta] = f(st.next_theta)
    for (a0, b0), (a1, b1) in zip(brackets, brackets[1:]):
        assert a0 <= a1 < b1 <= b0
        assert b1 - a1 <= 0.5 * (b0 - a0) + B.ANGLE_GRID
    assert st.status == "converged" and st.lo < 21.3 <= st.hi


def test_an_interrupted_search_resumes_where_it_stopped():
    f = synthetic(18.7, 25.2)
    full = B.bisect(f, "theta_acc", [15.0, 31.0], 0.25)
    order = []
    runs = {}
    while (st := B.search_state(runs, "theta_acc", [15.0, 31.0], 0.25)).next_theta is not None:
        order.append(st.next_theta)
        runs[st.next_theta] = f(st.next_theta)
    for k in range(len(order)):  # stop after k runs, resume from what was made
        made = {t: f(t) for t in order[:k]}
        st = B.search_state(made, "theta_acc", [15.0, 31.0], 0.25)
        assert st.next_theta == order[k]
        assert B.bisect(f, "theta_acc", [15.0, 31.0], 0.25, runs=made) == full


def test_the_two_searches_share_their_first_three_angles():
    f = synthetic(19.0, 27.0)
    a = [t for t, _ in B.bisect(f, "theta_start", [15.0, 31.0], 0.25).runs]
    b = [t for t, _ in B.bisect(f, "theta_acc", [15.0, 31.0], 0.25).runs]
    assert {15.0, 31.0, 23.0} <= set(a) & set(b)


def test_one_sided_brackets_say_so():
    st = B.bisect(synthetic(10.0, 40.0), "theta_start", [15.0, 31.0], 0.25)
    assert st.status == "below_range" and st.lo is None and st.hi == 15.0
    assert math.isnan(st.estimate) and len(st.runs) == 2
    st = B.bisect(synthetic(10.0, 40.0), "theta_acc", [15.0, 31.0], 0.25)
    assert st.status == "above_range" and st.hi is None and st.lo == 31.0


def test_the_check_reruns_the_runs_a_result_rests_on():
    """Both ends of a converged bracket; the range end of a one-sided search (the result
    theta > theta_max rests on the run at theta_max being below the boundary)."""
    conv = B.bisect(synthetic(19.37, 26.81), "theta_start", [15.0, 31.0], 0.25)
    assert B.check_ends(conv.status, conv.lo, conv.hi) == [("below", conv.lo), ("above", conv.hi)]
    up = B.bisect(synthetic(10.0, 40.0), "theta_acc", [15.0, 31.0], 0.25)
    assert B.check_ends(up.status, up.lo, up.hi) == [("below", 31.0)]
    down = B.bisect(synthetic(10.0, 40.0), "theta_start", [15.0, 31.0], 0.25)
    assert B.check_ends(down.status, down.lo, down.hi) == [("above", 15.0)]
    assert B.check_ends("undetermined", 20.0, None) == []
    assert B.check_ends("non_monotone", 25.0, 20.0) == []


def test_a_boundary_beyond_the_range_in_every_realisation_is_a_bound():
    searches = [dict(bog=0, seed=s, boundary="theta_acc", status="above_range", lo=35.0,
                     hi=None, n_runs=2) for s in (1, 2)]
    row = B.summarise(searches).iloc[0]
    assert math.isnan(row["mean"]) and row["statuses"] == "above_range"
    assert B.one_sided_bound(row["statuses"], row["lo_max"], row["hi_min"]) == "> 35"
    assert B.one_sided_bound("below_range", math.nan, 15.0) == "< 15"
    # one realisation converged or stopped otherwise: no common bound
    assert B.one_sided_bound("above_range, converged", 35.0, 30.0) == ""
    assert B.one_sided_bound("above_range, undetermined", 35.0, math.nan) == ""


def test_an_undetermined_run_inside_the_bracket_stops_the_search():
    def f(theta):
        return "undetermined" if abs(theta - 23.0) < 1e-9 else synthetic(20.0, 27.0)(theta)
    st = B.bisect(f, "theta_start", [15.0, 31.0], 0.25)
    assert st.status == "undetermined" and "23" in st.note and st.next_theta is None
    # outside the bracket it does not matter: (15 no flow, 31 acc, 23 steady, 19 no flow, 21...)
    runs = {15.0: "no_flow", 31.0: "accelerating", 23.0: "steady", 28.0: "undetermined"}
    st = B.search_state(runs, "theta_start", [15.0, 31.0], 0.25)
    assert st.status == "running" and st.next_theta == 19.0


def test_non_monotone_runs_are_reported_not_bisected():
    runs = {15.0: "no_flow", 31.0: "accelerating", 23.0: "steady", 27.0: "no_flow"}
    st = B.search_state(runs, "theta_start", [15.0, 31.0], 0.25)
    assert st.status == "non_monotone" and st.next_theta is None
    assert "27" in st.note and "23" in st.note


@pytest.mark.parametrize("kwargs, match", [
    (dict(boundary="theta_stop"), "boundary 'theta_stop'"),
    (dict(theta_range=[31.0, 15.0]), "0 < min < max < 90"),
    (dict(theta_range=[0.0, 30.0]), "0 < min < max < 90"),
    (dict(theta_range=[15.0, 95.0]), "0 < min < max < 90"),
    (dict(theta_range=[15.0]), "two angles"),
    (dict(theta_range=[15.0001, 30.0]), "multiples of 0.001"),
    (dict(tolerance=0.0), "tolerance 0"),
    (dict(tolerance=20.0), "below the width"),
    (dict(tolerance=float("nan")), "tolerance nan"),
    (dict(runs={20.0: "flowing"}), "regime 'flowing'"),
    (dict(runs={40.0: "steady"}), "outside theta_range"),
    (dict(runs={float("inf"): "steady"}), "finite"),
])
def test_bad_input_is_refused_naming_what_is_wrong(kwargs, match):
    args = dict(runs={}, boundary="theta_start", theta_range=[15.0, 31.0], tolerance=0.25)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        B.search_state(**args)


def test_angles_are_snapped_to_the_grid_of_their_file_names():
    assert B.snap(20.1234) == 20.123 and B.angle_label(20.1) == "20.100"
    assert float(B.angle_label(19.0625)) == B.snap(19.0625)


# --- the continuum model's onset ------------------------------------------------------------

def test_onset_angle_closed_forms():
    # no cohesion: tan theta = mu_s
    assert B.onset_angle(0.12, 0.0, 0.25, 50.0) == pytest.approx(math.degrees(math.atan(0.25)))
    # the condition itself, at the root: (tan - mu) cos (phiH/d) = (pi/4) k Bo_g
    th = B.onset_angle(0.12, 30.0, 0.25, 52.0)
    t = math.radians(th)
    assert (math.tan(t) - 0.25) * math.cos(t) * 52.0 == pytest.approx(math.pi / 4 * 0.12 * 30.0)
    # the same as the plug filling the layer, eq. (9) with H_c = H (model.tau_c_star_full_plug)
    from chuteflow import model
    assert float(model.tau_c_star_full_plug(t, 0.25, 0.82, 52.0 / 0.82)) == pytest.approx(3.6)
    # read backwards
    assert float(B.k_from_onset(th, 30.0, 0.25, 52.0)) == pytest.approx(0.12, rel=1e-9)
    assert np.isnan(B.k_from_onset(20.0, 0.0, 0.25, 52.0))
    # a thinner layer starts higher, a stronger cohesion too
    assert B.onset_angle(0.12, 30.0, 0.25, 13.0) > th > B.onset_angle(0.12, 15.0, 0.25, 52.0)
    # more cohesion than the layer can ever carry: no onset
    assert math.isnan(B.onset_angle(1.0, 100.0, 0.25, 10.0))
    with pytest.raises(ValueError, match="mu_s > 0"):
        B.onset_angle(0.1, 5.0, 0.0, 10.0)


def test_column_area_of_a_known_packing():
    r = np.full(10, 0.5e-3)  # 10 grains of d = 1 mm on L = 5 mm: 10 pi/4 mm^2 / (5 mm x 1 mm)
    assert B.column_area_d(np.r_[r, np.ones(3)], 10, 5e-3, 1e-3) == pytest.approx(
        10 * math.pi / 4 / 5)


def test_summarise_over_realisations():
    s = [dict(bog=5.0, seed=1, boundary="theta_start", status="converged", lo=20.0, hi=20.25,
              n_runs=8),
         dict(bog=5.0, seed=2, boundary="theta_start", status="converged", lo=21.0, hi=21.25,
              n_runs=8),
         dict(bog=5.0, seed=3, boundary="theta_start", status="above_range", lo=31.0, hi=None,
              n_runs=2)]
    row = B.summarise(s).iloc[0]
    assert row["n_real"] == 3 and row["n_converged"] == 2
    assert row["mean"] == pytest.approx(20.625)
    assert row["std"] == pytest.approx(np.std([20.125, 21.125], ddof=1))
    assert (row["min"], row["max"], row["half_width"]) == (20.125, 21.125, 0.125)
    assert row["lo_max"] == 31.0 and row["hi_min"] == 20.25 and row["n_runs"] == 18
    assert row["statuses"] == "above_range, converged"
    with pytest.raises(ValueError, match="key 'lo'"):
        B.summarise([dict(bog=0, seed=1, boundary="theta_start", status="x", hi=1, n_runs=1)])



def test_the_figure_shows_the_table_the_model_and_the_paper_points():
    """The error bars are the table's boundaries ± std; the model lines solve the onset
    condition; the paper's reference points are PAPER_STEADY_POINTS."""
    import matplotlib
    matplotlib.use("Agg")
    import pandas as pd
    from chuteflow.figures import phase_boundaries as figmod, source_data, style

    table = pd.DataFrame(dict(Bo_g=[0.0, 5.0], theta_start=[19.0, 23.5],
                              theta_start_std=[0.2, 0.4], theta_start_min=[18.8, 23.1],
                              theta_start_max=[19.2, 23.9], theta_acc=[30.0, 31.0],
                              theta_acc_std=[0.5, np.nan], theta_acc_min=[29.5, 31.0],
                              theta_acc_max=[30.5, 31.0], mu_s=[0.344, 0.344],
                              phiH_d=[13.0, 13.0]))
    runs = pd.DataFrame(dict(Bo_g=[0.0, 0.0, 5.0], theta_deg=[15.0, 25.0, 35.0],
                             regime=["no_flow", "steady", "accelerating"]))
    fig = figmod.plot(table, runs, {"k_umax": 0.08, "k_Hc_0.01": 0.12, "k_rumpf_Zc": 0.067})
    d = source_data.figure_data(fig)
    style.plt.close(fig)
    # a boundary above the range at a Bo_g is drawn at the range's end, labelled so
    bounded = pd.concat([table, pd.DataFrame(dict(Bo_g=[7.5], theta_acc=[np.nan],
                                                  theta_acc_bound=["> 35"]))])
    fig = figmod.plot(bounded, runs)
    db = source_data.figure_data(fig)
    style.plt.close(fig)
    mark = db[db.series == f"{figmod.BOUNDARY_STYLE['theta_acc']['label']} > the searched range"]
    assert list(zip(mark["x"], mark["y"])) == [(35.0, 7.5)]
    # a run made for theta_start alone is drawn as "flows", not by its steady/accelerating class
    runs2 = runs.assign(searches=["theta_start theta_acc", "theta_start", "theta_acc"],
                        regime=["no_flow", "accelerating", "accelerating"])
    fig = figmod.plot(table, runs2)
    d2 = source_data.figure_data(fig)
    style.plt.close(fig)
    assert list(d2[d2.series.str.startswith("run: flows")]["x"]) == [25.0]
    assert list(d2[d2.series == "run: accelerating"]["x"]) == [35.0]
    eb = d[d.kind == "errorbar"]
    for k in ("theta_start", "theta_acc"):
        pts = eb[eb.series == figmod.BOUNDARY_STYLE[k]["label"]].sort_values("y")
        np.testing.assert_allclose(pts["x"], table[k])
        np.testing.assert_allclose(pts["x_high"] - pts["x"], table[f"{k}_std"].fillna(0.0))
    line = d[(d.kind == "line") & d.series.str.contains("model onset, paper's k \\$H_c")]
    assert len(line) == 60
    t = np.radians(line["x"].to_numpy(float))
    np.testing.assert_allclose((np.tan(t) - 0.344) * np.cos(t) * 13.0,
                               np.pi / 4 * 0.12 * line["y"].to_numpy(float), atol=1e-8)
    ref = d[d.series.str.startswith("paper: steady flows")]
    assert sorted(zip(ref["y"], ref["x"])) == sorted(figmod.PAPER_STEADY_POINTS)
    assert set(d[d.series.str.startswith("run:")]["x"]) == {15.0, 25.0, 35.0}

# --- the workflow -------------------------------------------------------------------------------
import copy  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
from pathlib import Path  # noqa: E402

import pandas as pd  # noqa: E402
import yaml  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def _config():
    with open(REPO / "config.yaml") as fh:
        return yaml.safe_load(fh)


def _validate(cfg):
    from snakemake.utils import validate
    validate(cfg, str(SCHEMA))


@pytest.mark.parametrize("change, match", [
    (dict(seeds=[7]), "seeds"),
    (dict(bog=[]), "bog"),
    (dict(bog=[-1.0]), "bog"),
    (dict(bog=[0, 0]), "bog"),
    (dict(theta_range=[12.0]), "theta_range"),
    (dict(theta_range=[12.0, 95.0]), "theta_range"),
    (dict(tolerance_deg=0.001), "tolerance_deg"),
    (dict(mu_s="static"), "mu_s"),
    (dict(boundaries=["theta_stop"]), "boundaries"),
    (dict(check=dict(length_factor=1.0)), "length_factor"),
    (dict(unknown_key=1), "unknown_key"),
    (dict(theta_acc=dict(run=dict(n_steps=0))), "n_steps"),
    (dict(theta_acc=dict(tolerance=0.5)), "tolerance"),
    (dict(theta_start=dict(theta_range=[12.0, 95.0])), "theta_range"),
])
def test_the_schema_refuses_a_bad_phase_boundaries_section(change, match):
    cfg = _config()
    _validate(copy.deepcopy(cfg))  # the shipped config is valid
    cfg["presets"]["smoke"]["phase_boundaries"].update(change)
    with pytest.raises(Exception, match=match):
        _validate(cfg)


def test_every_preset_section_of_the_shipped_config_passes_the_library_checks():
    for name, p in _config()["presets"].items():
        pb = p.get("phase_boundaries")
        if pb is None:
            continue
        lo, hi, tol = B.check_range(pb["theta_range"], pb.get("tolerance_deg", 0.25))
        assert len(set(pb["seeds"])) >= 2, name
        assert pb.get("geometry", "main") in p["geometries"], name


# the workflow end to end, on the smoke layer (tests/test_workflow.py's helpers)
from test_workflow import _copy_workflow, _env, _smk  # noqa: E402


def _write_config(wd, edit):
    cfg = _config()
    edit(cfg)
    with open(wd / "config.yaml", "w") as fh:
        yaml.safe_dump(cfg, fh, sort_keys=False)


@pytest.mark.slow
@pytest.mark.parametrize("edit, match", [
    (lambda pb: pb.update(theta_range=[30.0, 20.0]), r"phase_boundaries\.theta_range'.*min < max"),
    (lambda pb: pb.update(tolerance_deg=30.0), r"phase_boundaries\.tolerance_deg'.*below the width"),
    (lambda pb: pb.update(bog=[1, 2]), r"phase_boundaries\.mu_s'.*not in bog"),
    (lambda pb: pb.update(check=dict(bog=[3])), r"phase_boundaries\.check\.bog'"),
    (lambda pb: pb.update(geometry="deep"), r"phase_boundaries\.geometry'.*'deep'"),
    (lambda pb: pb.update(theta_acc=dict(theta_range=[30.0, 20.0])),
     r"phase_boundaries\.theta_acc\.theta_range'.*min < max"),
    (lambda pb: pb.update(theta_acc=dict(tolerance_deg=40.0)),
     r"phase_boundaries\.theta_acc\.tolerance_deg'.*below the width"),
    (lambda pb: pb.update(theta_acc=dict(run=dict(record_every=7))),
     r"phase_boundaries\.theta_acc\.run"),
])
def test_the_workflow_refuses_a_bad_section_before_any_job(tmp_path, edit, match):
    wd = _copy_workflow(tmp_path / "wf")
    _write_config(wd, lambda c: edit(c["presets"]["smoke"]["phase_boundaries"]))
    p = _smk(wd, "-n", "phase_boundaries", "--config", "preset=smoke",
             f"results_dir={tmp_path / 'res'}", env=_env(tmp_path), check=False)
    assert p.returncode != 0
    import re
    assert re.search(match, p.stdout + p.stderr), (p.stdout + p.stderr)[-2000:]
    assert not (tmp_path / "res").exists()


@pytest.mark.slow
def test_a_smoke_search_end_to_end(tmp_path):
    """One Bo_g, two seeds, the check: every search ends in a state its own runs give, a
    converged bracket is ended by a run below and a run above, the table is the summary of the
    searches, and an interrupted search resumes with the runs it has. theta_acc has its own run
    length: its runs are its own (runs_theta_acc/), twice as long as theta_start's."""
    wd = _copy_workflow(tmp_path / "wf")

    def edit(cfg):
        # one midpoint (24 deg) per search: three runs per seed and boundary
        cfg["presets"]["smoke"]["phase_boundaries"].update(
            bog=[0], tolerance_deg=12.0, check=dict(bog=[0]),
            theta_acc=dict(run=dict(n_steps=4000)))
    _write_config(wd, edit)
    res = tmp_path / "res"
    env = _env(tmp_path)
    args = ("--cores", "2", "--config", "preset=smoke", f"results_dir={res}")
    _smk(wd, "phase_boundaries", "phase_boundaries_check", *args, env=env, timeout=600)
    bres = res / "smoke" / "boundaries"
    pb = dict(_config()["presets"]["smoke"]["phase_boundaries"], tolerance_deg=12.0)
    stages = dict(theta_start=("runs", "check"), theta_acc=("runs_theta_acc", "check_theta_acc"))
    steps = dict(theta_start=2000, theta_acc=4000)
    searches = sorted((bres / "searches").glob("*/*/*.json"))
    assert len(searches) == 2 * 2  # 2 seeds x 2 boundaries at one Bo_g
    for path in searches:
        s = json.loads(path.read_text())
        runs = {r["theta_deg"]: r["regime"] for r in s["runs"]}
        st = B.search_state(runs, s["boundary"], pb["theta_range"], pb["tolerance_deg"])
        assert st.next_theta is None and st.status == s["status"]
        assert [r["theta_deg"] for r in s["runs"]][:2] == pb["theta_range"]
        for r in s["runs"]:  # the regime the search read is the run file's
            import h5py
            assert Path(r["run"]).relative_to(bres).parts[0] == stages[s["boundary"]][0]
            with h5py.File(r["run"]) as f:
                assert f.attrs["regime"] == r["regime"]
                assert float(f.attrs["theta_deg"]) == r["theta_deg"]
                assert f.attrs["start"] == "rest"
                if r["stop_reason"] == "completed n_steps":
                    assert int(f.attrs["n_steps_done"]) == steps[s["boundary"]]
        if s["status"] == "converged":
            assert B.side(runs[s["lo"]], s["boundary"]) == "below"
            assert B.side(runs[s["hi"]], s["boundary"]) == "above"
            assert 0 < s["hi"] - s["lo"] <= pb["tolerance_deg"]
    table = pd.read_csv(bres / "boundaries.csv")
    st_rows = pd.read_csv(bres / "boundary_searches.csv")
    assert list(table["Bo_g"]) == [0.0]
    for k in B.BOUNDARIES:
        ok = st_rows[(st_rows["boundary"] == k) & (st_rows["status"] == "converged")]
        mids = 0.5 * (ok["lo"] + ok["hi"])
        if len(ok):
            assert table[k].iloc[0] == pytest.approx(mids.mean())
        else:
            assert np.isnan(table[k].iloc[0])
        assert table[f"{k}_n"].iloc[0] == f"{len(ok)}/2"
    runs = pd.read_csv(bres / "boundary_runs.csv")
    # each boundary its own runs (theta_start's shared by nothing else here): one row per run
    assert len(runs) == len(set(runs["run"])) == sum(
        json.loads(p.read_text())["n_runs"] for p in searches)
    assert set(runs["searches"]) == {"theta_start", "theta_acc"}
    assert table["n_runs"].iloc[0] == len(runs)
    for fmt in ("pdf", "png"):
        assert (bres / f"phase_boundaries.{fmt}").stat().st_size > 1000
    # the check: one row per end a search's result rests on (both of a converged bracket, the
    # range end of a one-sided one), the longer run made 2x as long
    check = pd.read_csv(bres / "boundary_check.csv")
    n_ends = sum(len(B.check_ends(d["status"], d["lo"], d["hi"]))
                 for d in (json.loads(p.read_text()) for p in searches if "seed7" in str(p)))
    assert n_ends >= 2 and (check["end"].isin(["below", "above"])).sum() == n_ends
    for r in check[check["end"].isin(["below", "above"])].itertuples():
        assert r.same == (r.side == r.side_long == r.end)
        assert r.side == r.end
        short_dir, long_dir = stages[r.boundary]
        long = json.loads((bres / long_dir / f"main_seed{r.seed}" / "bog0"
                           / f"theta{B.angle_label(r.theta_deg)}" / "regime.json").read_text())
        short = json.loads((bres / short_dir / f"main_seed{r.seed}" / "bog0"
                            / f"theta{B.angle_label(r.theta_deg)}" / "regime.json").read_text())
        # the longer run goes to 2 x n_steps without an early stop: at least twice as long
        assert long["n_steps_done"] == 2 * steps[r.boundary]
        assert long["stop_reason"] == "completed n_steps"
        assert long["t_end_star"] >= 2 * short["t_end_star"] - 0.1
    # nothing left to do
    p = _smk(wd, "-n", "phase_boundaries", "phase_boundaries_check", *args, env=env)
    assert "Nothing to be done" in p.stdout + p.stderr
    # interrupted in its last run: that run, the search's state and the tables not yet there;
    # the search resumes with the runs it has and makes the last one only
    s = json.loads(searches[0].read_text())
    last = Path(s["runs"][-1]["run"]).parent
    import shutil
    shutil.rmtree(last)
    searches[0].unlink()
    for name in ("boundaries.csv", "boundaries.md", "boundary_searches.csv", "boundary_runs.csv"):
        (bres / name).unlink()
    p = _smk(wd, "phase_boundaries", *args, env=env, timeout=300)
    out = p.stdout + p.stderr
    assert out.count("rule boundary_simulate:") == 1, out[-3000:]
    assert json.loads(searches[0].read_text()) == s
