"""Layer profiles, plug, bottom slip and Love–Weber stress on synthetic lattices."""
import math

import numpy as np
import pytest
from scipy import integrate, optimize

from chuteflow.analysis import Frames, LayerProfiles, PlugAnalysis, BottomSlip, RunAnalysis
from chuteflow.analysis.profiles import disk_strip_area, accumulate_layers, flow_height
from test_analysis_synth import (D, G, eq10_profile, square_lattice, static_column_contacts)


def test_disk_strip_area_exact():
    r, yc = 0.3, 0.1
    for a, b in [(-1, 1), (0.0, 0.2), (-0.25, 0.05), (0.35, 0.5), (0.5, 0.9)]:
        num, _ = integrate.quad(lambda y: 2 * math.sqrt(max(r * r - (y - yc) ** 2, 0.0)),
                                max(a, yc - r), min(b, yc + r)) if b > yc - r and a < yc + r else (0.0, 0)
        assert disk_strip_area(yc, r, a, b) == pytest.approx(num, abs=1e-12)
    # strips tile the disk
    edges = np.linspace(-0.5, 0.5, 11)
    assert disk_strip_area(yc, r, edges[:-1], edges[1:]).sum() == pytest.approx(math.pi * r * r)


def test_phi_square_lattice_exact():
    fr = Frames(**square_lattice(20, 12, F=5))
    p = LayerProfiles().compute(fr)
    # every layer 0..11 holds one full row: phi = pi/4 exactly, then empty
    assert np.allclose(p.phi[:12], math.pi / 4, rtol=1e-12)
    assert np.allclose(p.phi[12:], 0.0)
    assert p.phi_bulk == pytest.approx(math.pi / 4)
    assert p.H_star == pytest.approx(12.0, abs=1e-9)
    assert np.all(p.n_samples[:12] == 20 * 5)
    assert p.origin == pytest.approx(D)


def test_phi_hexagonal_lattice_and_area_conservation():
    """Dense hexagonal packing: phi_bulk = pi / (2 sqrt 3); total area conserved exactly."""
    rng = np.random.default_rng(3)
    n_cols, n_rows = 40, 30
    dy = math.sqrt(3) / 2 * D
    X, Y = np.meshgrid(np.arange(n_cols) * D, D + D / 2 + np.arange(n_rows) * dy)
    X = X + (np.arange(n_rows)[:, None] % 2) * D / 2
    x, y = X.ravel()[None, :], Y.ravel()[None, :]
    fr = Frames(x=x, y=y + 0 * x, vx=0 * x, vy=0 * x, radius=np.full(x.size, D / 2),
                x_fixed=np.arange(n_cols) * D, y_fixed=np.full(n_cols, D / 2),
                r_fixed=np.full(n_cols, D / 2), L=n_cols * D, time=[0.0], g=G, d_mean=D,
                theta=0.3, rho=1.0)
    p = LayerProfiles().compute(fr)
    H = p.H_star
    bulk = (p.y_star > 3) & (p.y_star < H - 3)
    assert np.mean(p.phi[bulk]) == pytest.approx(math.pi / (2 * math.sqrt(3)), rel=0.01)
    assert np.sum(p.phi) * n_cols * D * D == pytest.approx(x.size * math.pi * D * D / 4, rel=1e-12)
    # H: the packing's top edge is at the last row centre + D/2 above y0 = D
    top = (Y.max() + D / 2 - D) / D
    assert abs(H - top) < 0.6
    # random polydisperse positions: area still conserved exactly
    xr = rng.uniform(0, 40 * D, (3, 500))
    yr = rng.uniform(D + 0.6 * D, 20 * D, (3, 500))
    rr = rng.uniform(0.4, 0.6, 500) * D
    fr2 = Frames(x=xr, y=yr, vx=0 * xr, vy=0 * xr, radius=rr, x_fixed=[0.0], y_fixed=[D / 2],
                 r_fixed=[D / 2], L=40 * D, time=[0, 1, 2.0], g=G, d_mean=D, theta=0.3)
    acc = accumulate_layers(fr2, contacts=False)
    assert np.allclose(acc.area.sum(1), np.pi * (rr ** 2).sum(), rtol=1e-12)


def _plug_case(n_rows=40, Hc_over_H=0.3, K1=2.0, slip=0.05, noise_rel=0.0, F=40, seed=0):
    H = n_rows * D
    K2 = Hc_over_H * K1
    u = lambda yrel: math.sqrt(G * H) * eq10_profile(np.asarray(yrel) / H, K1, K2, slip)
    umax = float(u(H))
    fr = Frames(**square_lattice(50, n_rows, F=F, vx_of_y=u, noise=noise_rel * umax,
                                 rho_t=0.5, seed=seed))
    return fr, u, H, K1, K2


def expected_Yc(u, cutoff, H):
    """Continuous version of the rule: the last s (going up) where (u(s+d/2) − u(s−d/2)) /
    u(s−d/2) = cutoff, with s the boundary between two layers."""
    g = lambda s: (u(s + D / 2) - u(s - D / 2)) / u(s - D / 2) - cutoff
    s = np.linspace(D, H - 2 * D, 2000)
    v = np.array([g(t) for t in s])
    k = np.flatnonzero(v >= 0)[-1]
    return optimize.brentq(g, s[k], s[k + 1])


@pytest.mark.parametrize("Hc_over_H", [0.25, 0.4])
def test_velocity_profile_plug_and_bottom(Hc_over_H):
    fr, u, H, K1, K2 = _plug_case(Hc_over_H=Hc_over_H)
    p = LayerProfiles().compute(fr)
    yc = (np.arange(40) + 0.5) * D
    V_exact = np.array([u(y) for y in yc]) / math.sqrt(G * D)
    assert np.allclose(p.V_star[:40], V_exact, rtol=1e-12)
    gd_model = math.sqrt(G / H) * (K1 * (1 - yc / H) ** 0.5 - K2 * (1 - yc / H) ** -0.5)
    gd_model = np.clip(gd_model, 0, None) / math.sqrt(G / D)
    inner = (yc > 2 * D) & (yc < H * (1 - Hc_over_H) - 2 * D)
    assert np.allclose(p.gdot_star[:40][inner], gd_model[inner], rtol=0.03, atol=2e-3)
    pa = PlugAnalysis().compute(p.profile["V"], p.profile["H"], D, D, fr.units.velocity)
    umax = u(H) / math.sqrt(G * D)
    assert pa.u_max_star == pytest.approx(umax, rel=1e-9)
    for c in (0.01, 0.007, 0.005):
        Yc = expected_Yc(u, c, H) / D
        assert pa.Y_c_star[c] == pytest.approx(Yc, abs=0.25)
        assert pa.H_c_star[c] == pytest.approx(40 - Yc, abs=0.25)
        # the cutoff rule puts Y_c below the model's plug base (creep zone counted in)
        assert pa.Y_c_star[c] < 40 * (1 - Hc_over_H) + 0.5
    # smaller cutoff -> higher Y_c -> thinner plug
    assert pa.H_c_star[0.005] < pa.H_c_star[0.007] < pa.H_c_star[0.01]
    b = BottomSlip().compute(fr)
    assert b.u_slip_star == pytest.approx(u(0.5 * D) / math.sqrt(G * D), rel=1e-9)
    assert b.gdot_b_star == pytest.approx((u(1.5 * D) - u(0.5 * D)) / D / math.sqrt(G / D),
                                          rel=1e-9)


def test_plug_rule_stays_below():
    """A single small difference deep in the shear zone does not start the plug: the plug is
    the uppermost run of sub-cutoff differences."""
    from chuteflow.analysis.plug import plug_scalars
    V = np.array([1.0, 1.3, 1.5, 1.5001, 1.7, 1.8, 1.85, 1.85, 1.85, 1.85, 1.85, 1.85, 0.5])
    s = plug_scalars(V, 12.0, 1.0, (0.01,))
    # dV/V: l=0..9 usable (surface layer 11, u_max layer 10); last non-plug difference is
    # l=5 (1.8 -> 1.85, 2.8 %), first plug-like l=6 (0): Y_c between 6 and 7
    a5 = 0.05 / 1.8
    assert s["Y_c_0.01"] == pytest.approx(6 + (a5 - 0.01) / a5, abs=1e-12)
    assert s["H_c_0.01"] == pytest.approx(12 - s["Y_c_0.01"])
    assert s["u_max"] == 1.85
    # no plug if the topmost usable difference is above the cutoff
    V2 = np.linspace(1, 2, 13)
    assert plug_scalars(V2, 12.0, 1.0, (0.01,))["H_c_0.01"] == 0.0


def test_the_plug_definitions_the_paper_leaves_open():
    """difference_at="lower_centre" places (ΔV/V)_l at (l + ½) dl: Y_c moves down by dl/2 where
    there is a plug (H_c up by dl/2), nothing where there is none; H_plug replaces H in
    H_c = H − Y_c only (u_max and the surface layer stay those of H), and H_c is never < 0."""
    from chuteflow.analysis.plug import plug_scalars
    V = np.array([1.0, 1.3, 1.5, 1.5001, 1.7, 1.8, 1.85, 1.85, 1.85, 1.85, 1.85, 1.85, 0.5])
    b = plug_scalars(V, 12.0, 1.0, (0.01,))
    c = plug_scalars(V, 12.0, 1.0, (0.01,), difference_at="lower_centre")
    assert c["Y_c_0.01"] == pytest.approx(b["Y_c_0.01"] - 0.5, abs=1e-12)
    assert c["H_c_0.01"] == pytest.approx(b["H_c_0.01"] + 0.5, abs=1e-12)
    assert c["u_max"] == b["u_max"]
    p = plug_scalars(V, 12.0, 1.0, (0.01,), H_plug=11.2)
    assert p["H_c_0.01"] == pytest.approx(11.2 - b["Y_c_0.01"], abs=1e-12)
    assert p["Y_c_0.01"] == b["Y_c_0.01"] and p["u_max"] == b["u_max"]
    assert plug_scalars(V, 12.0, 1.0, (0.01,), H_plug=5.0)["H_c_0.01"] == 0.0  # below Y_c
    V2 = np.linspace(1, 2, 13)  # no plug: H_c = 0 whatever the definitions
    for kw in (dict(difference_at="lower_centre"), dict(H_plug=11.0)):
        assert plug_scalars(V2, 12.0, 1.0, (0.01,), **kw)["H_c_0.01"] == 0.0
    with pytest.raises(ValueError, match="difference_at"):
        plug_scalars(V, 12.0, 1.0, (0.01,), difference_at="top")


def test_run_analysis_takes_the_plug_and_coordination_conventions_by_name():
    fr, u, H, K1, K2 = _plug_case(Hc_over_H=0.3, F=30)
    base = RunAnalysis(surface=False, contacts=False, n_boot=20).compute(fr).scalars
    low = RunAnalysis(surface=False, contacts=False, n_boot=20,
                      plug={"difference_at": "lower_centre"}).compute(fr)
    assert low.scalars["Hc_star_0.01"] == pytest.approx(base["Hc_star_0.01"] + 0.5, abs=1e-9)
    assert low.meta["conventions"]["plug_difference_at"] == "lower_centre"
    fr.attrs["height"] = (H / D - 1.5) * D  # a packing 1.5 d below the flow height
    pk = RunAnalysis(surface=False, contacts=False, n_boot=20,
                     plug={"height": "packing"}).compute(fr).scalars
    shift = base["H_star"] - (H / D - 1.5)
    assert pk["Hc_star_0.01"] == pytest.approx(base["Hc_star_0.01"] - shift, abs=1e-9)
    assert pk["u_max_star"] == base["u_max_star"]
    del fr.attrs["height"]
    with pytest.raises(ValueError, match="height"):
        RunAnalysis(surface=False, contacts=False, plug={"height": "packing"}).compute(fr)
    for bad in (dict(plug={"height": "surface"}), dict(plug={"cutoff": 1}),
                dict(plug={"difference_at": "top"}), dict(coordination={"glued": "twice"})):
        with pytest.raises(ValueError):
            RunAnalysis(**bad)


def test_run_analysis_plug_with_noise_and_errors():
    fr, u, H, K1, K2 = _plug_case(Hc_over_H=0.3, noise_rel=0.003, F=60, seed=4)
    ra = RunAnalysis(surface=False, n_boot=200, seed=1).compute(fr)
    s = ra.scalars
    assert s["H_star"] == pytest.approx(40.0, abs=1e-6)
    umax = u(H) / math.sqrt(G * D)
    # u_max within 4 bootstrap errors, and the error is of the expected size
    # AR(1) rho = 0.5 in time (2 tau_int = 3), 50 independent grains per layer
    exp_err = 0.003 * umax / math.sqrt(50 * 60 / 3.0)
    assert abs(s["u_max_star"] - umax) < 4 * s["u_max_star_err"]
    assert 0.5 * exp_err < s["u_max_star_err"] < 1.6 * exp_err
    Yc = expected_Yc(u, 0.01, H) / D
    assert s["Yc_star_0.01"] == pytest.approx(Yc, abs=0.5)
    assert s["u_slip_star"] == pytest.approx(u(0.5 * D) / math.sqrt(G * D), rel=0.01)
    assert np.isfinite(s["Hc_star_0.01_err"])
    # I at mid-height: d gdot / sqrt(g cos(theta) * integral phi)
    gmid = math.sqrt(G / H) * (K1 * 0.5 ** 0.5 - K2 * 0.5 ** -0.5)
    I_exp = D * gmid / math.sqrt(G * math.cos(fr.theta) * (math.pi / 4) * H / 2)
    assert s["I_mid"] == pytest.approx(I_exp, rel=0.05)


def test_love_weber_static_column_equals_overburden():
    n_cols, n_rows, F = 10, 15, 3
    fk = square_lattice(n_cols, n_rows, F=F, theta_deg=22.0)
    fk.update(static_column_contacts(n_cols, n_rows, F, theta_deg=22.0))
    fr = Frames(**fk)
    p = LayerProfiles().compute(fr)
    l = slice(0, n_rows)
    assert np.allclose(p.P_lw_star[l], p.P_star[l], rtol=1e-9)
    assert np.allclose(p.tau_lw_star[l], p.tau_star[l], rtol=1e-9)
    # and both equal the analytic weight (n_rows - l - 1/2) cos(theta) in units of m g / d
    ana = (n_rows - np.arange(n_rows) - 0.5)
    assert np.allclose(p.P_star[l], ana * math.cos(fr.theta), rtol=1e-12)
    assert np.allclose(p.tau_star[l], ana * math.sin(fr.theta), rtol=1e-12)
    # a wrong sign convention or a missing fraction would fail: the total force sum
    assert p.P_lw_star[n_rows:].max() == pytest.approx(0.0, abs=1e-12)


def test_kinetic_stress_part():
    """Random velocity fluctuations give sigma_kin_yy = rho_grain-area * <dvy^2>."""
    fk = square_lattice(40, 10, F=200, seed=2)
    rng = np.random.default_rng(5)
    fk["vy"] = rng.standard_normal(fk["x"].shape) * 0.1
    fr = Frames(**fk)
    prof = LayerProfiles().compute(fr).profile
    exp = fr.rho * (math.pi / 4) * 0.01  # phi * rho * <vy^2>
    assert np.allclose(prof["sigma_kin_yy"][:10], exp, rtol=0.05)
    assert np.allclose(prof["sigma_kin_xx"][:10], 0.0)  # vx is exactly uniform
    assert "P_lw" not in prof  # no contact arrays: no Love-Weber stress is claimed


def test_flow_height_rule():
    phi = np.r_[np.full(30, 0.8), 0.6, 0.2, 0.0, 0.0]
    H, pb = flow_height(phi, 1.0)
    assert pb == pytest.approx(0.8)
    # crossing of 0.4 between centres 30.5 (0.6) and 31.5 (0.2)
    assert H == pytest.approx(30.5 + 0.5)


def test_pooled_mean_and_grains_below_origin():
    """V is the pooled mean over (grain, frame) samples; centres below y0 count in layer 0."""
    x = np.array([[0.5, 1.5, 2.5], [0.5, 1.5, 2.5]]) * D
    y = np.array([[0.8, 1.2, 1.6], [1.4, 2.6, 1.3]]) * D   # y0 = D
    vx = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    fr = Frames(x=x, y=y, vx=vx, vy=0 * vx, radius=np.full(3, 0.3 * D),
                x_fixed=[0.0, D], y_fixed=[D / 2, D / 2], r_fixed=[D / 2, D / 2], L=3 * D,
                time=[0.0, 1.0], g=G, d_mean=D, theta=0.3)
    p = LayerProfiles().compute(fr)
    # layer 0 samples: (f0: 1, 2, 3), (f1: 4, 6) -> 5 samples, mean 16/5; layer 1: 5
    assert p.n_samples[0] == 5 and p.n_samples[1] == 1
    assert p.V_star[0] * fr.units.velocity == pytest.approx(16 / 5)
    assert p.V_star[1] * fr.units.velocity == pytest.approx(5.0)


def test_whole_bed_plug_and_short_profile():
    from chuteflow.analysis.plug import plug_scalars
    V = np.full(12, 2.0)
    s = plug_scalars(V, 12.0, 1.0, (0.01,))
    assert s["Y_c_0.01"] == 1.0 and s["H_c_0.01"] == 11.0  # clamped to the first difference
    s2 = plug_scalars(np.array([1.0, 2.0]), 2.0, 1.0, (0.01,))
    assert math.isnan(s2["Y_c_0.01"])  # too few layers: NaN, never a made-up number
