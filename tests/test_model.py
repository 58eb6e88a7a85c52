"""Tests of the continuum model (chuteflow.model) against direct numerics of eq. (6)."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from chuteflow import model

MU0, DMU, PHI, H = 0.253, 1.027, 0.82, 60.0  # H in units of d
THETA = np.radians(22.0)


def shear_rate_from_eq6(y, H_, d, rho, g, theta, mu0, dmu, phi, tau_c):
    """Dimensional eq. (6) solved for γ̇ at height y [1/s] (independent of model.py):
    tan θ = μ0 + (Δμ/I0) d γ̇ / √(P/ρ) + τ_c/P, with P from eq. (2); γ̇ = 0 where negative."""
    P = phi * rho * g * (H_ - y) * np.cos(theta)
    gdot = (np.tan(theta) - mu0 - tau_c / P) * np.sqrt(P / rho) / (d * dmu)
    return max(gdot, 0.0)


def numerical_u(y, H_, d, rho, g, theta, tau_c, u_slip):
    """u(y) [m/s] by quadrature of the shear rate of eq. (6) from the bottom."""
    f = lambda s: shear_rate_from_eq6(s, H_, d, rho, g, theta, MU0, DMU, PHI, tau_c)
    tau_plug = tau_c / ((np.tan(theta) - MU0) * PHI * np.cos(theta) * rho * g)  # = H_c
    pts = [H_ - tau_plug] if 0 < H_ - tau_plug < y else None
    return u_slip + quad(f, 0.0, y, points=pts, epsabs=1e-13, epsrel=1e-12, limit=200)[0]


@pytest.mark.parametrize("rho,g,d", [(1.0, 1.0, 1.0), (2650.0 * 0.005, 9.81, 0.005), (7.3, 0.37, 41.0)])
@pytest.mark.parametrize("tau_c_star", [0.0, 1.7, 4.0])
def test_closed_form_profile_matches_integration_of_eq6(rho, g, d, tau_c_star):
    """Eq. (10) (dimensionless) = ∫ γ̇ from eq. (6) (dimensional, any ρ, g, d), u_slip included.

    Also the dimensional check: tau_c is built from tau_c_star with arbitrary ρ, g, d."""
    Hd = H * d
    m = model.grain_mass_2d(rho, d)
    tau_c = tau_c_star * m * g / d
    assert model.tau_c_star_from_dimensional(tau_c, rho, g, d) == pytest.approx(tau_c_star, rel=1e-14)
    u_slip = 0.3 * np.sqrt(g * Hd)
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, tau_c_star)
    y_over_H = np.linspace(0.0, 1.0, 23)
    closed = model.velocity_profile(y_over_H, K1, K2, 0.3)
    numeric = [numerical_u(s * Hd, Hd, d, rho, g, THETA, tau_c, u_slip) / np.sqrt(g * Hd) for s in y_over_H]
    np.testing.assert_allclose(closed, numeric, rtol=1e-9, atol=1e-10)
    # the shear rate (7) is eq. (6) solved for γ̇, in units of √(g/H)
    interior = y_over_H[:-1]
    gd = [shear_rate_from_eq6(s * Hd, Hd, d, rho, g, THETA, MU0, DMU, PHI, tau_c) * np.sqrt(Hd / g) for s in interior]
    np.testing.assert_allclose(model.shear_rate(interior, K1, K2), gd, rtol=1e-12, atol=1e-12)


def test_overburden_and_K_coefficients_are_eq2_eq8():
    P, tau = model.overburden(PHI, THETA, np.array([0.0, 10.0, 60.0]))
    np.testing.assert_allclose(P, PHI * np.cos(THETA) * np.array([0, 10, 60]), rtol=1e-15)
    np.testing.assert_allclose(tau[1:] / P[1:], np.tan(THETA), rtol=1e-15)
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, 2.0)
    s = np.sqrt(PHI * np.cos(THETA))
    assert K1 == pytest.approx((np.tan(THETA) - MU0) / DMU * s * H, rel=1e-15)
    assert K2 == pytest.approx(np.pi / 4 * 2.0 / (DMU * s), rel=1e-15)


def test_mu_of_I_inverse_round_trip():
    I = np.array([0.0, 0.05, 0.31])
    mu = model.mu_of_I(I, MU0, DMU)
    np.testing.assert_allclose(mu, MU0 + DMU * I, rtol=1e-15)
    np.testing.assert_allclose(model.I_of_mu(mu, MU0, DMU), I, atol=1e-15)


@pytest.mark.parametrize("tau_c_star", [0.3, 2.0, 6.0])
def test_u_max_eq11_equals_profile_at_plug_base(tau_c_star):
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, tau_c_star)
    hc = model.plug_fraction(K1, K2)
    assert 0 < hc < 1
    assert model.u_max(K1, K2, 0.2) == pytest.approx(model.velocity_profile(1 - hc, K1, K2, 0.2), rel=1e-13)
    # constant above H - H_c, strictly smaller just below
    np.testing.assert_allclose(model.velocity_profile(np.linspace(1 - hc, 1, 5), K1, K2, 0.2), model.u_max(K1, K2, 0.2), rtol=1e-13)
    assert model.velocity_profile(1 - 1.01 * hc, K1, K2, 0.2) < model.u_max(K1, K2, 0.2)


@pytest.mark.parametrize("theta_deg", [17.0, 21.0, 26.0])
def test_plug_fraction_eq9_is_zero_of_shear_rate_eq7(theta_deg):
    th = np.radians(theta_deg)
    K1, K2 = model.K1_K2(th, MU0, DMU, PHI, H, 1.5)
    unclipped = lambda s: K1 * np.sqrt(1 - s) - K2 / np.sqrt(1 - s)
    y0 = brentq(unclipped, 0.0, 1.0 - 1e-12, xtol=1e-15)
    hc = model.plug_fraction(K1, K2)
    assert hc == pytest.approx(1 - y0, rel=1e-10)
    # the closed forms of eq. (9) in H and in d agree
    assert model.plug_thickness(th, MU0, PHI, 1.5) == pytest.approx(hc * H, rel=1e-13)
    assert model.shear_rate(1 - hc / 2, K1, K2) == 0.0 and model.shear_rate(0.99 * (1 - hc), K1, K2) > 0


def test_no_cohesion_limit_is_bagnold_profile():
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, 0.0)
    assert K2 == 0.0 and model.plug_fraction(K1, K2) == 0.0
    y = np.linspace(0, 1, 41)
    u = model.velocity_profile(y, K1, K2, 0.0)
    np.testing.assert_allclose(u / u[-1], 1 - (1 - y) ** 1.5, rtol=1e-13, atol=1e-15)
    # small tau_c converges to it
    K1e, K2e = model.K1_K2(THETA, MU0, DMU, PHI, H, 1e-8)
    np.testing.assert_allclose(model.velocity_profile(y, K1e, K2e, 0.0), u, rtol=1e-3)


def test_full_plug_value_gives_Hc_equal_H_and_slip_velocity():
    t_plug = model.tau_c_star_full_plug(THETA, MU0, PHI, H)
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, t_plug)
    assert K2 == pytest.approx(K1, rel=1e-14)
    assert model.plug_fraction(K1, K2 * (1 + 1e-15)) == 1.0
    assert model.plug_fraction(K1, K2) == pytest.approx(1.0, rel=1e-13)
    y = np.linspace(0, 1, 11)
    np.testing.assert_allclose(model.velocity_profile(y, K1, K2, 0.37), 0.37, atol=1e-12)
    assert model.u_max(K1, K2, 0.37) == pytest.approx(0.37, abs=1e-12)
    assert model.plug_thickness(THETA, MU0, PHI, t_plug) == pytest.approx(H, rel=1e-14)


def test_no_flow_convention_when_tan_theta_below_mu0():
    th = np.arctan(0.9 * MU0)
    K1, K2 = model.K1_K2(th, MU0, DMU, PHI, H, np.array([0.0, 1.0]))
    assert np.all(K1 < 0)
    np.testing.assert_array_equal(model.plug_fraction(K1, K2), 1.0)
    np.testing.assert_array_equal(model.shear_rate(0.3, K1, K2), 0.0)
    np.testing.assert_array_equal(model.velocity_profile(0.7, K1, K2, 0.0), 0.0)
    np.testing.assert_array_equal(model.u_max(K1, K2, 0.0), 0.0)
    np.testing.assert_array_equal(model.u_slip_from_lambda(K1, K2, 2 / H), 0.0)
    assert model.plug_thickness(th, MU0, PHI, 1.0) == np.inf
    with pytest.raises(ValueError, match="no flow"):
        model.tau_c_star_from_u_max(0.1, 0.0, th, MU0, DMU, PHI, H)
    with pytest.raises(ValueError, match="no flow"):
        model.tau_c_star_from_Hc(10.0, th, MU0, PHI)
    with pytest.raises(ValueError):
        model.K1_K2(THETA, MU0, DMU, PHI, H, -1.0)


@pytest.mark.parametrize("theta_deg,tau_c_star", [(18.0, 0.5), (22.0, 3.0), (26.0, 9.0), (24.0, 0.0)])
def test_round_trips_tau_c_to_u_max_and_Hc(theta_deg, tau_c_star):
    th = np.radians(theta_deg)
    K1, K2 = model.K1_K2(th, MU0, DMU, PHI, H, tau_c_star)
    um = float(model.u_max(K1, K2, 0.15))
    back = model.tau_c_star_from_u_max(um, 0.15, th, MU0, DMU, PHI, H)
    assert back == pytest.approx(tau_c_star, rel=1e-10, abs=1e-12)
    hc_d = model.plug_thickness(th, MU0, PHI, tau_c_star)
    assert model.tau_c_star_from_Hc(hc_d, th, MU0, PHI) == pytest.approx(tau_c_star, rel=1e-13, abs=1e-15)


def test_u_max_inverse_rejects_values_outside_the_physical_range():
    K1, _ = model.K1_K2(THETA, MU0, DMU, PHI, H, 0.0)
    with pytest.raises(ValueError, match="no tau_c"):  # faster than the cohesionless flow
        model.tau_c_star_from_u_max(2 / 3 * K1 + 0.1 + 1e-6, 0.1, THETA, MU0, DMU, PHI, H)
    with pytest.raises(ValueError, match="no tau_c"):  # slower than the slip velocity
        model.tau_c_star_from_u_max(0.09, 0.1, THETA, MU0, DMU, PHI, H)


def test_slip_velocity_eq13_is_lambda_times_bottom_shear_rate():
    K1, K2 = model.K1_K2(THETA, MU0, DMU, PHI, H, 2.0)
    lam = 2.0 / H
    assert model.u_slip_from_lambda(K1, K2, lam) == pytest.approx(lam * model.shear_rate(0.0, K1, K2), rel=1e-14)


def test_erratum1_appendix_plug_thickness():
    """k = 0.12 (not 0.012), μ0 = 0.25, φ = 0.82, Bo_g = 30, θ = 24.5° give H_c/d ≈ 18.4."""
    hc = model.plug_thickness_eq17(0.12, 30.0, np.radians(24.5), 0.25, 0.82)
    assert round(float(hc), 1) == 18.4
    assert model.plug_thickness_eq17(0.012, 30.0, np.radians(24.5), 0.25, 0.82) == pytest.approx(hc / 10, rel=1e-14)


def test_rumpf_richefeu_2d_values():
    """Eq. (19) with the 2D mass: μ_s φ Z/π = 0.21 (Z = 3.2) and 0.067 (Z_c = 1.03)."""
    k = model.rumpf_richefeu(0.25, 0.82, np.array([3.2, 1.03]))
    assert round(float(k[0]), 2) == 0.21
    assert round(float(k[1]), 3) == 0.067
    # consistency with the dimensional form τ_c/(ρ g) = (d/4) μ_s φ Z Bo_g
    rho, g, d, bog = 3.1, 9.8, 0.005, 30.0
    tau_c = rho * g * d / 4 * 0.25 * 0.82 * 3.2 * bog
    assert model.tau_c_star_from_dimensional(tau_c, rho, g, d) / bog == pytest.approx(k[0], rel=1e-14)
