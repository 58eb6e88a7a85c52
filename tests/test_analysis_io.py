"""HDF5 reader (docs/run-format.md), tables (CSV + JSON sidecars), and a paper-size timing run."""
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from chuteflow.analysis import Frames, RunAnalysis, read_table, write_run_tables
from test_analysis_synth import (D, G, eq10_profile, square_lattice, static_column_contacts,
                                 write_run_h5)


def _run_file(tmp_path, F=80, n_cols=30, n_rows=20, theta=21.0, seed=0):
    H = n_rows * D
    u = lambda yrel: math.sqrt(G * H) * eq10_profile(np.asarray(yrel) / H, 1.5, 0.4, 0.05)
    fk = square_lattice(n_cols, n_rows, F=F, theta_deg=theta, vx_of_y=u, noise=0.002,
                        rho_t=0.3, seed=seed)
    c = static_column_contacts(n_cols, n_rows, F, theta_deg=theta)
    # make frame sizes differ: drop the last contact in odd frames
    M = c["offset"][1]
    keep = np.ones(c["i"].size, bool)
    keep[(np.arange(F)[1::2] + 1) * M - 1] = False
    counts = np.full(F, M) - (np.arange(F) % 2)
    c = {k: (v[keep] if k != "offset" else np.r_[0, np.cumsum(counts)]) for k, v in c.items()}
    path = tmp_path / "run.h5"
    write_run_h5(path, fk, c, bog=15.0)
    return path, fk, c


def test_reader_window_and_contacts(tmp_path):
    path, fk, c = _run_file(tmp_path)
    fr = Frames.from_h5(path, t_min=3.05)
    sel = fk["time"] >= 3.05
    f0 = int(np.argmax(sel))
    assert fr.n_frames == sel.sum() == 80 - 31
    assert np.array_equal(fr.time, fk["time"][sel])
    assert np.array_equal(fr.x, fk["x"][sel]) and np.array_equal(fr.vx, fk["vx"][sel])
    assert np.allclose(fr.x_fixed, fk["x_fixed"]) and np.allclose(fr.r_fixed, fk["r_fixed"])
    assert fr.theta == pytest.approx(math.radians(21.0))
    assert fr.rho == 2000.0 and fr.L == pytest.approx(fk["L"]) and fr.d_mean == D
    assert fr.offset[0] == 0 and fr.offset[-1] == fr.i.size
    r0 = c["offset"][f0]
    assert np.array_equal(fr.offset, c["offset"][f0:] - r0)
    assert np.array_equal(fr.fn, c["fn"][r0:]) and np.array_equal(fr.j, c["j"][r0:])
    assert fr.attrs["regime"] == "steady" and fr.attrs["bog"] == 15.0
    assert fr.attrs["window_t_min"] == pytest.approx(fk["time"][f0])
    # the same selection through Frames.window
    fw = Frames.from_h5(path).window(t_min=3.05)
    assert np.array_equal(fw.offset, fr.offset) and np.array_equal(fw.ft, fr.ft)
    with pytest.raises(ValueError, match="no frame"):
        Frames.from_h5(path, t_min=1e6)


def test_reader_rejects_bad_files(tmp_path):
    import h5py
    p = tmp_path / "x.h5"
    with h5py.File(p, "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(ValueError, match="chuteflow-run"):
        Frames.from_h5(p)
    with pytest.raises(ValueError, match="shape"):
        Frames(x=np.zeros((3, 4)), y=np.zeros((3, 5)), vx=np.zeros((3, 4)), vy=np.zeros((3, 4)),
               radius=np.ones(4), x_fixed=[], y_fixed=[], r_fixed=[], L=1, time=np.arange(3),
               g=G, d_mean=D, theta=0.3)


def test_full_analysis_and_tables(tmp_path):
    path, fk, c = _run_file(tmp_path)
    fr = Frames.from_h5(path, t_min=1.0)
    ra = RunAnalysis(n_boot=100, seed=7).compute(fr)
    s = ra.scalars
    # the library names its scalars (the workflow fills a not-analysed run's row with them)
    names = RunAnalysis.scalar_names(ra.cutoffs)
    assert set(s) == set(names) | {n + "_err" for n in names} | set(RunAnalysis.DIAGNOSTIC_SCALARS)
    assert s["H_star"] == pytest.approx(20.0, abs=1e-6)
    assert s["Z"] == pytest.approx(np.mean(2 * np.diff(fr.offset) - 30) / fr.n_free, abs=1e-12)
    # the plug of the eq. (10) profile the file was built with (K1 = 1.5, K2 = 0.4, u_slip 0.05,
    # H = 20 d): ΔV/V per layer ≈ (d/H)(K1 √s − K2/√s)/f(s) at depth s = 1 − y/H falls below the
    # cutoff c at s*(c), found here by root finding on the closed form; H_c/H must be s* to half
    # a layer (d/H = 0.05), 0.305 / 0.293 / 0.285 for c = 0.01 / 0.007 / 0.005
    from scipy.optimize import brentq
    K1, K2, us = 1.5, 0.4, 0.05
    f = lambda q: (2 / 3) * K1 * (1 - q ** 1.5) - 2 * K2 * (1 - q ** 0.5) + us
    for cut in (0.01, 0.007, 0.005):
        s_star = brentq(lambda q: 0.05 * (K1 * math.sqrt(q) - K2 / math.sqrt(q)) / f(q) - cut,
                        K2 / K1 + 1e-9, 1.0)
        assert s[f"Hc_over_H_{cut:g}"] == pytest.approx(s_star, abs=0.025), cut
    # static-column forces: Love-Weber pressure equals the overburden in every filled layer
    p = ra.profiles
    # (layers 18-19 lose one contact in odd frames by construction)
    assert np.allclose(p["P_lw_star"][:18], p["P_over_star"][:18], rtol=1e-9)
    assert p["P_lw_star"][18] < p["P_over_star"][18]
    paths = write_run_tables(ra, fr, tmp_path / "out" / "run001", extra={"run_id": "run001"})
    df = pd.read_csv(paths["scalars_csv"])
    assert len(df) == 1 and df.loc[0, "run_id"] == "run001"
    for col in ("u_max_star", "u_max_star_err", "Hc_star_0.01", "sigma_eta_star", "l_x_star",
                "Z", "Z_err", "Zc", "Z_std", "u_slip_star", "gdot_b_star", "I_mid", "phi_bulk",
                "H_star", "Bo_g", "theta_deg"):
        assert col in df.columns, col
    assert df.loc[0, "u_max_star"] == pytest.approx(s["u_max_star"])
    side = json.loads(paths["scalars_json"].read_text())
    assert side["provenance"]["input_sha256"] == hashlib.sha256(Path(path).read_bytes()).hexdigest()
    assert side["provenance"]["window"]["n_frames"] == fr.n_frames
    assert side["units"]["u_max_star"] == "sqrt(g d)" and side["units"]["Hc_star_0.01"] == "d"
    assert side["analysis"]["block_length_frames"] >= 1
    prof, pside = read_table(paths["profiles_csv"])
    assert len(prof) == len(p["V_star"])
    assert np.allclose(prof["V_star"].to_numpy()[:20], p["V_star"][:20])
    assert "phi" in prof.columns and "I" in prof.columns and "n_samples" in prof.columns
    assert pside["units"]["V_star"] == "sqrt(g d)"
    kdf, kside = read_table(paths["correlation_csv"])
    assert kdf["r_star"].iloc[1] == 1.0 and kside["units"]["r_star"] == "d"
    edf, eside = read_table(paths["eta_pdf_csv"])
    # the lattice's top row is flat: exactly no roughness, and no Gaussian density for a delta
    # (σ* of rough surfaces is tested against known ones in test_analysis_surface.py)
    assert s["sigma_eta_star"] == 0.0 and eside["fit"]["sigma_star"] == 0.0
    assert edf["gaussian_fit"].isna().all()
    assert np.trapezoid(edf["pdf"], edf["eta_star"]) == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
def test_a_paper_size_window_is_analysed():
    """5280 grains, 600 frames, one contact per grain per frame: the analysis completes with
    finite errors (its speed is a benchmark's business, not a test's)."""
    F, n_cols, n_rows = 600, 80, 66
    fk = square_lattice(n_cols, n_rows, F=F, vx_of_y=lambda y: 0.1 + 3 * y, noise=0.01,
                        rho_t=0.5, seed=1)
    rng = np.random.default_rng(0)
    fk["y"] += rng.normal(0, 0.05 * D, fk["y"].shape)
    fk.update(static_column_contacts(n_cols, n_rows, F))
    fr = Frames(**fk)
    ra = RunAnalysis().compute(fr)
    assert np.isfinite(ra.scalars["u_max_star_err"])


def test_velocity_time_series_of_a_run_file(tmp_path):
    """V(t) of a run file: the mean vx of the free grains at every frame, in √(g d) and √(g H)
    (H: the file's height attribute), time in √(H/g)."""
    from chuteflow.analysis import velocity_time_series
    path, fk, _ = _run_file(tmp_path)
    ts = velocity_time_series(path)
    import h5py
    with h5py.File(path, "r") as f:
        H = float(f.attrs["height"])
    np.testing.assert_allclose(ts["t_s"], fk["time"])
    np.testing.assert_allclose(ts["V_star"], fk["vx"].mean(axis=1) / math.sqrt(G * D),
                               rtol=1e-12)
    np.testing.assert_allclose(ts["V_over_sqrt_gH"] * math.sqrt(G * H),
                               ts["V_star"] * math.sqrt(G * D), rtol=1e-12)
    np.testing.assert_allclose(ts["t_star"], fk["time"] / math.sqrt(H / G), rtol=1e-12)
