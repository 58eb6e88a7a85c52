"""Surface grains, η statistics, K(r) and l_x on synthetic surfaces with known answers."""
import math

import numpy as np
import pytest

from chuteflow.analysis import Frames, SurfaceRoughness
from chuteflow.analysis.surface import surface_grains, correlation_length
from test_analysis_synth import D, G, gp_surface_frames


def _frames(x, y, r, L, contacts=None):
    x, y = np.atleast_2d(x), np.atleast_2d(y)
    kw = dict(x=x, y=y, vx=0 * x, vy=0 * x, radius=r, x_fixed=[], y_fixed=[], r_fixed=[],
              L=L, time=np.arange(x.shape[0]) * 1.0, g=G, d_mean=D, theta=0.3)
    if contacts:
        kw.update(contacts)
    return Frames(**kw)


def test_surface_rule_columns_overhang_and_flying_grain():
    # three columns of two grains; a grain resting across columns 1-2 on top (overhang)
    xs = np.array([0.5, 0.5, 1.5, 1.5, 2.5, 2.5, 1.9, 6.0]) * D
    ys = np.array([1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 2.87, 1.0]) * D
    r = np.full(8, D / 2)
    m = surface_grains(_frames(xs, ys, r, 8 * D), detach_gap=None)[0]
    # col 0 top (1) visible; grain 6 (footprint 1.4 d < x < 2.4 d) hides col 1's top (3) but
    # not col 2's top (5); the lone grain 7 is visible
    assert m.tolist() == [False, True, False, False, False, True, True, True]
    # a grain in flight above column 0 (2 d above the pile) hides grain 1 unless detached grains
    # are dropped; the rule uses positions only (the contact list below plays no part)
    xs2 = np.r_[xs, 0.5 * D]
    ys2 = np.r_[ys, 5.0 * D]
    r2 = np.full(9, D / 2)
    # contacts: every grain except the flying one (index 8) is in some contact
    pairs = [(0, 1), (2, 3), (4, 5), (3, 6), (5, 6), (7, 6)]
    i = np.array([min(p) for p in pairs]); j = np.array([max(p) for p in pairs])
    c = dict(offset=[0, len(pairs)], i=i, j=j, fn=np.ones(len(pairs)), ft=np.zeros(len(pairs)),
             nx=np.zeros(len(pairs)), ny=np.ones(len(pairs)), bonded=np.zeros(len(pairs), bool))
    fr = _frames(xs2, ys2, r2, 8 * D, c)
    m_all = surface_grains(fr, detach_gap=None)[0]
    m_att = surface_grains(fr)[0]
    assert m_all[8] and not m_all[1]
    assert not m_att[8] and m_att[1]
    # a grain 0.1 d above the pile (closer than detach_gap = 0.25 d) is not in flight
    ys3 = np.r_[ys, 2.0 * D + D + 0.1 * D]
    m_near = surface_grains(_frames(xs2, ys3, r2, 8 * D))[0]
    assert m_near[8] and not m_near[1]


def test_surface_rule_periodic_wrap():
    # a grain at x = L - 0.2 d covers x = 0.1 d across the periodic boundary
    xs = np.array([0.1, 7.8]) * D
    ys = np.array([1.0, 1.6]) * D
    m = surface_grains(_frames(xs, ys, np.full(2, D / 2), 8 * D), detach_gap=None)[0]
    assert m.tolist() == [False, True]


@pytest.mark.parametrize("sigma,ell,kernel", [(0.5, 3.0, "exp"), (1.2, 2.0, "gauss")])
def test_gp_surface_sigma_and_lx(sigma, ell, kernel):
    fk, C = gp_surface_frames(n_cols=200, F=300, sigma=sigma, ell=ell, kernel=kernel, seed=7)
    sr = SurfaceRoughness().compute(Frames(**fk))
    assert np.all(sr.n_surface == 200)
    # expected moments of eta = h - mean(h): centred covariance C - row/col means + grand mean
    n = C.shape[0]
    Cc = C - C.mean(0)[None, :] - C.mean(1)[:, None] + C.mean()
    assert sr.sigma_star == pytest.approx(math.sqrt(np.trace(Cc) / n), rel=0.03)
    assert abs(sr.eta_mean_star) < 1e-9
    # expected K(r): mean of Cc over pairs at periodic distance k
    k = np.arange(n)
    dist = np.minimum(np.abs(k[:, None] - k[None, :]), n - np.abs(k[:, None] - k[None, :]))
    Kexp = np.array([Cc[dist == r].mean() for r in range(int(sr.r_star.size))])
    lx_exp = correlation_length(sr.r_star, Kexp)
    scale = Kexp[0]
    assert np.allclose(sr.K_star2[1:12], Kexp[1:12], atol=0.06 * scale)  # K(0): no distinct pairs
    assert sr.l_x_star == pytest.approx(lx_exp, rel=0.08)
    if kernel == "exp":  # analytic: C(r) - cbar = 0.1 (C(1) - cbar), cbar = mean of C
        q = C.mean() / sigma ** 2
        lx_ana = -ell * math.log(0.1 * math.exp(-1 / ell) + 0.9 * q)
        assert sr.l_x_star == pytest.approx(lx_ana, rel=0.1)
    c, dens, gfit = sr.pdf
    assert np.trapezoid(dens, c) == pytest.approx(1.0, abs=0.03)
    assert np.max(np.abs(dens - gfit)) < 0.15 * gfit.max()


def test_correlation_length_interpolation():
    r = np.arange(6.0)
    K = np.array([2.0, 1.0, 0.5, 0.2, 0.05, 0.0])
    # K/K(1) = 0.2 at r=3, 0.05 at r=4 -> 0.1 at r = 3 + (0.2-0.1)/(0.15) = 3.667
    assert correlation_length(r, K) == pytest.approx(3 + 0.1 / 0.15)
    assert math.isnan(correlation_length(r, np.ones(6)))


def test_a_roughness_drifting_across_the_window_is_flagged():
    """RunAnalysis's sigma_drift_sigma: independent Gaussian-process surfaces (σ = 0.5 d, 400
    columns, 200 frames) give a drift within noise; the same surfaces with their heights'
    deviations scaled by a factor growing linearly from 1 to 1.2 across the window give a drift
    far beyond it, and the relative change between the halves' mean rms heights is the
    factor's, 1.15 / 1.05 − 1 = 0.095. (A faster growth makes the window too short to analyse:
    the trend lengthens the roughness's autocorrelation time, the block length follows it.)"""
    from chuteflow.analysis import RunAnalysis

    n_cols, F = 400, 200
    fk, _ = gp_surface_frames(n_cols=n_cols, F=F, sigma=0.5, ell=3.0)
    steady = RunAnalysis(n_boot=20, contacts=False).compute(Frames(**fk)).scalars
    assert abs(steady["sigma_drift_sigma"]) < 3.0
    assert abs(steady["sigma_half_change"]) < 0.02
    grow = np.linspace(1.0, 1.2, F)[:, None]
    tops = fk["y"][:, :n_cols]  # the top grain of each column; the rows below follow it
    shift = (tops - 20.0 * D) * (grow - 1.0)
    drifting = dict(fk)
    drifting["y"] = fk["y"] + np.tile(shift, (1, fk["y"].shape[1] // n_cols))
    s = RunAnalysis(n_boot=20, contacts=False).compute(Frames(**drifting)).scalars
    assert s["sigma_drift_sigma"] > 4.0
    assert s["sigma_half_change"] == pytest.approx(1.15 / 1.05 - 1.0, abs=0.03)


def test_gaussian_fit_and_density_are_scipys_to_the_bit():
    """The surface's Gaussian (mean, population σ) and its density: the numbers of
    scipy.stats.norm.fit and norm.pdf exactly, on samples of 2 to 10⁴ values; a non-finite
    value is refused."""
    from scipy import stats

    from chuteflow.analysis.surface import gaussian_density, gaussian_fit

    rng = np.random.default_rng(11)
    c = np.linspace(-4.0, 4.0, 41)
    for n in (2, 3, 17, 1000, 10_000):
        x = rng.normal(rng.normal(), 0.05 + abs(rng.normal()), n)
        ref = tuple(float(v) for v in stats.norm.fit(x))
        assert gaussian_fit(x) == ref
        assert np.array_equal(gaussian_density(c, *ref), stats.norm.pdf(c, *ref))
    m, s = gaussian_fit([1.0, 3.0])
    assert (m, s) == (2.0, 1.0)
    with pytest.raises(ValueError, match="non-finite"):
        gaussian_fit([0.0, np.nan])
