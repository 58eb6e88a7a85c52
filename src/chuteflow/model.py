"""The continuum model of Ma et al. (2026), Sec. III: dimensionless, vectorised.

Every function takes and returns dimensionless numpy arrays (eqs. 7–11 are consistent in 2D,
with ρ a mass per unit area and τ_c a force per unit length),
broadcasting over its arguments. Normalisations:

* lengths by the mean diameter d, or by the layer thickness H where the paper does
  (``y/H``, ``H_c/H``); angles ``theta`` in radians;
* stresses by ρ g d, with ρ a mass per unit area (2D) so that a stress is a force
  per unit length;
* the cohesive stress by the 2D grain weight over d:
  ``tau_c_star = τ_c d / (m g)`` with ``m = ρ π d²/4`` (erratum 5), hence
  ``τ_c/(ρ g d) = (π/4) tau_c_star``; with τ_c = k F_c/d and F_c = Bo_g m g,
  ``tau_c_star = k Bo_g``;
* velocities by √(g H) and shear rates by √(g/H) in eqs. (7)–(13), as in the paper.
  (The per-run measurements use √(g d); multiply by √(H/d) to convert.)

No-flow convention (decision). If tan θ ≤ μ0, or if the cohesion plugs the whole layer
(K2 ≥ K1, i.e. τ_c ≥ (tan θ − μ0) φ cos θ ρ g H), there is no shear: the forward
functions return a zero shear rate, H_c/H = 1 (H_c/d = inf when H is not an input),
u(y) = u_slip everywhere and u_max = u_slip, and the slip velocity of eq. (13) is 0.
The inverse problems have no solution there and raise ``ValueError``. A negative
τ_c is unphysical and raises ``ValueError``.
"""
import numpy as np
from scipy.optimize import brentq

_TAU_STAR_TO_RHOGD = np.pi / 4.0  # τ_c/(ρ g d) = (π/4) tau_c_star (2D grain mass)


def grain_mass_2d(rho, d):
    """2D grain mass m = ρ π d²/4 (kg/m, per unit depth, with ρ in kg/m³, the unit of the
    engine and the run file) (erratum 5)."""
    return rho * np.pi * np.asarray(d) ** 2 / 4.0


def tau_c_star_from_dimensional(tau_c, rho, g, d):
    """Dimensional wrapper: tau_c_star = τ_c d/(m g) = 4 τ_c/(π ρ g d).

    tau_c [N/m², a stress in the plane of the flow, per unit depth], rho [kg/m³], g [m/s²],
    d [m]; m = ρπd²/4 is then in kg/m and m g/d in N/m², so the ratio is dimensionless.
    """
    return np.asarray(tau_c) * d / (grain_mass_2d(rho, d) * g)


def overburden(phi, theta, depth_over_d):
    """Eq. (2): P/(ρ g d) = φ (H−y)/d cos θ and τ/(ρ g d) = φ (H−y)/d sin θ.

    phi: volume (area) fraction; theta [rad]; depth_over_d = (H − y)/d.
    Returns the tuple (P/(ρ g d), τ/(ρ g d)), broadcast arrays.
    """
    depth = phi * np.asarray(depth_over_d, dtype=float)
    return depth * np.cos(theta), depth * np.sin(theta)


def mu_of_I(I, mu0, dmu_over_I0):
    """Eq. (5): μ(I) = μ0 + (Δμ/I0) I (dimensionless)."""
    return mu0 + dmu_over_I0 * np.asarray(I, dtype=float)


def I_of_mu(mu, mu0, dmu_over_I0):
    """Inverse of eq. (5): I = (μ − μ0)/(Δμ/I0) (dimensionless)."""
    return (np.asarray(mu, dtype=float) - mu0) / dmu_over_I0


def K1_K2(theta, mu0, dmu_over_I0, phi, H_over_d, tau_c_star):
    """Eq. (8): the dimensionless coefficients (K1, K2) of the shear rate (7).

    K1 = (tan θ − μ0) (I0/Δμ) √(φ cos θ) H/d,
    K2 = (I0/Δμ) τ_c/(ρ g d) / √(φ cos θ),  with τ_c/(ρ g d) = (π/4) tau_c_star.
    K1 ≤ 0 when tan θ ≤ μ0 (kept as is; see the module's no-flow convention).
    """
    tau_c_star = np.asarray(tau_c_star, dtype=float)
    if np.any(tau_c_star < 0):
        raise ValueError("tau_c_star must be >= 0")
    s = np.sqrt(phi * np.cos(theta))
    k1 = (np.tan(theta) - mu0) * s * np.asarray(H_over_d, dtype=float) / dmu_over_I0
    k2 = _TAU_STAR_TO_RHOGD * tau_c_star / (dmu_over_I0 * s)
    return k1, k2


def plug_fraction(K1, K2):
    """Eq. (9): H_c/H = K2/K1, set to 1 where K2 ≥ K1 (whole layer plugged, incl. K1 ≤ 0)."""
    K1, K2 = np.broadcast_arrays(np.asarray(K1, float), np.asarray(K2, float))
    plugged = K2 >= K1
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(plugged, 1.0, K2 / np.where(plugged, 1.0, K1))


def shear_rate(y_over_H, K1, K2):
    """Eq. (7): γ̇ √(H/g) = K1 (1 − y/H)^½ − K2 (1 − y/H)^−½, clipped at 0 in the plug.

    y_over_H in [0, 1]; zero for y ≥ H − H_c (and everywhere if the layer is plugged).
    """
    z = 1.0 - np.asarray(y_over_H, dtype=float)
    K1, K2 = np.asarray(K1, float), np.asarray(K2, float)
    flowing = z > plug_fraction(K1, K2)
    zs = np.where(flowing, z, 1.0)
    return np.where(flowing, np.maximum(K1 * np.sqrt(zs) - K2 / np.sqrt(zs), 0.0), 0.0)


def velocity_profile(y_over_H, K1, K2, u_slip):
    """Eq. (10): u(y)/√(gH) for y/H in [0, 1], constant (= u_max) above y = H − H_c.

    u/√(gH) = (2/3) K1 [1 − (1 − y/H)^{3/2}] − 2 K2 [1 − (1 − y/H)^{1/2}] + u_slip/√(gH),
    evaluated at min(y/H, 1 − H_c/H); u_slip is given as u_slip/√(gH).
    """
    K1, K2 = np.asarray(K1, float), np.asarray(K2, float)
    s = np.minimum(np.asarray(y_over_H, dtype=float), 1.0 - plug_fraction(K1, K2))
    z = 1.0 - s
    return (2.0 / 3.0) * K1 * (1.0 - z**1.5) - 2.0 * K2 * (1.0 - np.sqrt(z)) + u_slip


def u_max(K1, K2, u_slip):
    """Eq. (11): u_max/√(gH) = (2/3) K1 − 2 K2 + (4/3) K1^{−½} K2^{3/2} + u_slip/√(gH).

    Equal to u_slip/√(gH) where the layer is plugged (K2 ≥ K1).
    """
    K1, K2 = np.broadcast_arrays(np.asarray(K1, float), np.asarray(K2, float))
    flowing = K2 < K1
    k1 = np.where(flowing, K1, 1.0)
    shear = (2.0 / 3.0) * k1 - 2.0 * K2 + (4.0 / 3.0) * K2**1.5 / np.sqrt(k1)
    return np.where(flowing, shear, 0.0) + u_slip


def u_slip_from_lambda(K1, K2, lambda_over_H):
    """Eq. (13): u_slip/√(gH) = (K1 − K2) λ_slip/H (0 where the layer is plugged)."""
    return np.maximum(np.asarray(K1, float) - K2, 0.0) * lambda_over_H


def plug_thickness(theta, mu0, phi, tau_c_star):
    """Eq. (9) in grain units: H_c/d = (π/4) tau_c_star / ((tan θ − μ0) φ cos θ).

    Not bounded by H (H is not an input): compare with H/d, or use ``plug_fraction``.
    inf where tan θ ≤ μ0 (no flow).
    """
    excess = (np.tan(theta) - mu0) * phi * np.cos(theta)
    tau = _TAU_STAR_TO_RHOGD * np.asarray(tau_c_star, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(excess > 0, tau / np.where(excess > 0, excess, 1.0), np.inf)


def plug_thickness_eq17(k, bog, theta, mu0, phi):
    """Eq. (17): H_c/d = k (m/(ρ φ d²)) Bo_g / ((tan θ − μ0) cos θ), m = ρ π d²/4.

    i.e. eq. (9) with τ_c = k F_c/d, F_c = Bo_g m g (tau_c_star = k Bo_g). The paper's
    appendix prints k = 0.012, a typo for 0.12 (erratum 1): k = 0.12, μ0 = 0.25, φ = 0.82,
    Bo_g = 30, θ = 24.5° give H_c/d = 18.4 as quoted.
    """
    return plug_thickness(theta, mu0, phi, np.asarray(k, float) * bog)


def tau_c_star_full_plug(theta, mu0, phi, H_over_d):
    """tau_c_star at which the plug fills the layer (K2 = K1, H_c = H):
    (4/π) (tan θ − μ0) φ cos θ H/d."""
    return (np.tan(theta) - mu0) * phi * np.cos(theta) * H_over_d / _TAU_STAR_TO_RHOGD


def tau_c_star_from_Hc(Hc_over_d, theta, mu0, phi):
    """Inverse of eq. (9): tau_c_star = (4/π) (tan θ − μ0) φ cos θ H_c/d (vectorised).

    Raises ValueError if tan θ ≤ μ0 anywhere or H_c < 0.
    """
    if np.any(np.tan(theta) <= mu0):
        raise ValueError("tan(theta) <= mu0: no flow, tau_c cannot be inferred from H_c")
    if np.any(np.asarray(Hc_over_d) < 0):
        raise ValueError("H_c must be >= 0")
    return tau_c_star_full_plug(theta, mu0, phi, Hc_over_d)


def tau_c_star_from_u_max(u_max_gH, u_slip_gH, theta, mu0, dmu_over_I0, phi, H_over_d):
    """Inverse of eq. (11) for one run (scalars): tau_c_star with u_max(tau_c_star) = u_max_gH.

    u_max_gH, u_slip_gH: measured u_max/√(gH), u_slip/√(gH); theta [rad]; H_over_d = H/d.
    u_max decreases monotonically from (2/3) K1 + u_slip (τ_c = 0) to u_slip (plugged
    layer), so the root is searched with scipy.optimize.brentq on
    [0, tau_c_star_full_plug]. Raises ValueError if tan θ ≤ μ0 or if u_max − u_slip lies
    outside [0, (2/3) K1] (no root in the physical range).
    """
    if np.tan(theta) <= mu0:
        raise ValueError("tan(theta) <= mu0: no flow, tau_c cannot be inferred from u_max")
    upper = float(tau_c_star_full_plug(theta, mu0, phi, H_over_d))

    def residual(t):
        k1, k2 = K1_K2(theta, mu0, dmu_over_I0, phi, H_over_d, t)
        return float(u_max(k1, k2, u_slip_gH)) - u_max_gH

    r0, r1 = residual(0.0), residual(upper)
    if r0 < 0 or r1 > 0:
        raise ValueError(
            f"no tau_c in [0, {upper:.6g}] reproduces u_max/sqrt(gH) = {u_max_gH:.6g}: "
            f"the model gives {r0 + u_max_gH:.6g} (no cohesion) to {r1 + u_max_gH:.6g} (plugged)")
    return brentq(residual, 0.0, upper, xtol=1e-14, rtol=4 * np.finfo(float).eps)


def rumpf_richefeu(mu_s, phi, Z):
    """Eq. (19) in 2D: τ_c/(F_c/d) = μ_s φ Z/π.

    From τ_c/(ρ g) = (d/4) μ_s φ Z Bo_g with F_c = Bo_g m g and m = ρ π d²/4.
    μ_s = 0.25, φ = 0.82: Z = 3.2 gives 0.21, Z_c = 1.03 gives 0.067 (the paper's values).
    """
    return mu_s * phi * np.asarray(Z, dtype=float) / np.pi
