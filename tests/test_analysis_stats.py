"""Coordination numbers (exact counts) and block-bootstrap errors (AR(1) with known answer)."""
import math

import numpy as np
import pytest

from chuteflow.analysis import Coordination, Frames, RunAnalysis, bootstrap_error
from chuteflow.stats import (block_weights, check_window, half_drift, integrated_autocorr_time,
                             mean_and_error)
from test_analysis_synth import D, ar1, square_lattice


def _contact_frames(seed=0, F=25, n=60, n_fixed=10):
    rng = np.random.default_rng(seed)
    fk = square_lattice(6, 10, F=F)
    fk["x_fixed"] = np.arange(n_fixed) * D
    fk["y_fixed"] = np.full(n_fixed, D / 2)
    fk["r_fixed"] = np.full(n_fixed, D / 2)
    counts = dict(ff=rng.integers(50, 90, F), fg=rng.integers(3, 10, F))
    rows = []
    exp = dict(Z=[], Zc=[], Zb=[], Zfull=[], Zexcl=[])
    for f in range(F):
        nff, nfg = counts["ff"][f], counts["fg"][f]
        i1 = rng.integers(0, n - 1, nff)
        j1 = i1 + 1 + rng.integers(0, n - 1 - i1)
        i2 = rng.integers(0, n, nfg)
        j2 = n + rng.integers(0, n_fixed, nfg)
        i, j = np.r_[i1, i2], np.r_[j1, j2]
        fn = rng.normal(1.0, 1.0, i.size)          # some tensile (fn < 0)
        bonded = rng.random(i.size) < 0.6
        wall = j >= n
        exp["Z"].append((2 * np.sum(~wall) + np.sum(wall)) / n)
        t = fn < 0
        exp["Zc"].append((2 * np.sum(~wall & t) + np.sum(wall & t)) / n)
        exp["Zb"].append((2 * np.sum(~wall & bonded) + np.sum(wall & bonded)) / n)
        exp["Zfull"].append(2 * i.size / n)
        exp["Zexcl"].append(2 * np.sum(~wall) / n)
        rows.append((i, j, fn, bonded))
    off = np.r_[0, np.cumsum([r[0].size for r in rows])]
    cat = lambda k: np.concatenate([r[k] for r in rows])
    M = off[-1]
    fk.update(offset=off, i=cat(0), j=cat(1), fn=cat(2), ft=np.zeros(M), nx=np.zeros(M),
              ny=np.ones(M), bonded=cat(3))
    return Frames(**fk), {k: np.array(v) for k, v in exp.items()}


def test_coordination_exact_counts():
    fr, exp = _contact_frames()
    c = Coordination().compute(fr)
    assert np.array_equal(c.Z_t * fr.n_free, exp["Z"] * fr.n_free)
    assert np.allclose(c.Z_t, exp["Z"], rtol=0, atol=1e-15)
    assert np.allclose(c.Zc_t, exp["Zc"], rtol=0, atol=1e-15)
    assert np.allclose(c.Z_bonded_t, exp["Zb"], rtol=0, atol=1e-15)
    assert c.Z == pytest.approx(exp["Z"].mean(), abs=1e-14)
    assert c.Z_std == pytest.approx(exp["Z"].std(), abs=1e-14)
    assert c.Zc == pytest.approx(exp["Zc"].mean(), abs=1e-14)
    cb = Coordination(adhesive="bonded").compute(fr)
    assert np.allclose(cb.Zc_t, exp["Zb"], atol=1e-15)
    assert np.allclose(Coordination(glued="full").compute(fr).Z_t, exp["Zfull"], atol=1e-15)
    assert np.allclose(Coordination(glued="exclude").compute(fr).Z_t, exp["Zexcl"], atol=1e-15)
    with pytest.raises(ValueError):
        Coordination(glued="sometimes")


def test_tau_int_white_and_ar1():
    rng = np.random.default_rng(11)
    assert integrated_autocorr_time(rng.standard_normal(20000)) == pytest.approx(0.5, abs=0.05)
    rho = 0.8
    x = ar1(50000, rho, rng)
    tau_exact = 0.5 * (1 + rho) / (1 - rho)
    assert integrated_autocorr_time(x) == pytest.approx(tau_exact, rel=0.1)
    assert integrated_autocorr_time(np.full(100, 3.0)) == 0.5


@pytest.mark.parametrize("rho", [0.0, 0.6, 0.85])
def test_block_bootstrap_ar1_error_size(rho):
    """Error of the mean of an AR(1) series: exact σ²/N · (1+ρ)/(1−ρ) (large-N limit)."""
    N = 20000
    rng = np.random.default_rng(int(rho * 100) + 1)
    x = ar1(N, rho, rng, sigma=2.0)
    exact = 2.0 * math.sqrt((1 + rho) / (1 - rho) / N)
    _, err, b, tau = bootstrap_error(x, n_boot=400, seed=3)
    # default block factor 5: expected downward bias ~ tau/b ~ 10 % in the error bar
    assert 0.75 * exact < err < 1.2 * exact
    if rho > 0.5:  # an iid bootstrap would be far too small: the test can fail
        naive = 2.0 / math.sqrt(N)
        assert err > 1.5 * naive
        assert b >= 5 * 0.5 * (1 + rho) / (1 - rho) * 0.8


def test_block_weights_sum_and_seed():
    w = block_weights(103, 10, 50, np.random.default_rng(1))
    assert w.shape == (50, 103) and np.all(w.sum(1) == 103)
    assert np.array_equal(w, block_weights(103, 10, 50, np.random.default_rng(1)))
    assert not np.array_equal(w, block_weights(103, 10, 50, np.random.default_rng(2)))


def test_too_short_window_raises():
    with pytest.raises(ValueError, match="too short.*min_frames"):
        check_window(10, 1)
    with pytest.raises(ValueError, match="only 2 block"):
        check_window(50, 20)
    fr = Frames(**square_lattice(10, 8, F=12, vx_of_y=lambda y: 1.0 + y))
    with pytest.raises(ValueError, match="too short: 12 frames"):
        RunAnalysis(surface=False).compute(fr)
    # enough frames but strongly correlated series -> fewer than 3 blocks
    fr2 = Frames(**square_lattice(10, 8, F=40, vx_of_y=lambda y: 1.0 + y, noise=0.05,
                                  rho_t=0.97, seed=3))
    with pytest.raises(ValueError, match="block"):
        RunAnalysis(surface=False).compute(fr2)
    with pytest.raises(ValueError, match="too short"):
        bootstrap_error(np.arange(5.0))
    # raising min_frames is honoured
    fr3 = Frames(**square_lattice(10, 8, F=30, vx_of_y=lambda y: 1.0 + y))
    with pytest.raises(ValueError, match="min_frames=50"):
        RunAnalysis(surface=False, min_frames=50).compute(fr3)


def test_mean_and_error_and_half_drift_on_known_series():
    rng = np.random.default_rng(11)
    x = 3.0 + 0.5 * rng.standard_normal(4000)  # white: τ_int = ½, error 0.5/√F
    m, e, tau = mean_and_error(x)
    assert m == pytest.approx(3.0, abs=4 * 0.5 / math.sqrt(4000))
    assert e == pytest.approx(0.5 / math.sqrt(4000), rel=0.1) and tau == pytest.approx(0.5, abs=0.1)
    # stationary: |z| of order 1; a step from 1 to 2 between the halves: relative change 1/1.5
    rel, z = half_drift(x)
    assert abs(z) < 3 and abs(rel) < 0.01
    step = np.r_[np.ones(100), 2 * np.ones(100)] + 0.01 * rng.standard_normal(200)
    rel, z = half_drift(step)
    assert rel == pytest.approx(1 / 1.5, rel=1e-2) and z > 100
    # a flow speeding up by 20 %: flagged (|z| > 2), though the trend itself inflates the
    # τ_int estimate and so the errors (z ≈ 4.7 here, not the ≈ 60 of white-noise errors)
    ramp = np.linspace(1.0, 1.2, 1000) + 0.01 * rng.standard_normal(1000)
    assert half_drift(ramp)[1] > 3 and half_drift(-ramp)[1] < -3
    assert all(np.isnan(half_drift(np.ones(5))))
    assert half_drift(np.ones(50)) == (0.0, 0.0)
    assert half_drift(np.r_[np.ones(25), 2 * np.ones(25)])[1] == math.inf
