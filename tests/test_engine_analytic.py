"""Analytic scenes, each against its closed-form answer."""
import dataclasses
import math

import numpy as np
import pytest

from chuteflow.config import SOLVER_METHODS, ContactLawConfig, SolverConfig
from chuteflow.engine import ContactDynamics, Scene

G = 9.8
R = 2.5e-3
DT = 2e-4
TIGHT = SolverConfig(tol=1e-13, max_iterations=20000, overlap_tol_d=1e-12)


_METHOD = {"name": "nlgs"}


@pytest.fixture(autouse=True, params=list(SOLVER_METHODS))
def solver_method(request):
    """Every analytic scene is solved by each contact solver: nncg and nesterov pass every
    analytic test as the reference NLGS does."""
    _METHOD["name"] = request.param
    yield request.param
    _METHOD["name"] = "nlgs"


def engine(scene, gravity=(0.0, -G), contact=None, solver=TIGHT, dt=DT):
    contact = contact or ContactLawConfig()
    solver = dataclasses.replace(solver, method=_METHOD["name"])
    return ContactDynamics(scene, gravity, dt, contact, solver, d_ref=2 * R, g_abs=G)


def free_fall_y(y0, v0, n, theta):
    """Height after n steps of free fall: exact for the midpoint rule (θ = 1/2); for θ = 1
    (symplectic Euler) y_n = y0 + v0 t − g Δt² n(n+1)/2."""
    t = n * DT
    if theta == 0.5:
        return y0 + v0 * t - 0.5 * G * t**2
    assert theta == 1.0
    return y0 + v0 * t - G * DT**2 * n * (n + 1) / 2


@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_free_fall(theta):
    sc = Scene([0.01], [0.2], [R], n_free=1, box_length=0.05, vx=[0.3], vy=[0.5])
    eng = engine(sc, solver=SolverConfig(theta_mj=theta))
    n = 400
    eng.step(n)
    t = n * DT
    y_exact = free_fall_y(0.2, 0.5, n, theta)
    assert sc.y[0] == pytest.approx(y_exact, rel=1e-12, abs=1e-14)
    assert sc.vy[0] == pytest.approx(0.5 - G * t, rel=1e-12)
    assert sc.x[0] == pytest.approx((0.01 + 0.3 * t) % 0.05, rel=1e-12)  # crossed x = L


@pytest.mark.parametrize("r_free", [R, 0.7 * R])
def test_disk_resting_on_glued_disk_carries_its_weight(r_free):
    sc = Scene([0.02, 0.02], [R + R + r_free, R], [r_free, R], n_free=1, box_length=0.05)
    eng = engine(sc)
    eng.step(20)
    ct = eng.contact_table()
    assert len(ct["fn"]) == 1
    assert ct["fn"][0] == pytest.approx(sc.mass[0] * G, rel=1e-10)
    assert ct["ft"][0] == pytest.approx(0.0, abs=1e-12)
    assert abs(sc.vy[0]) < 1e-12


@pytest.mark.parametrize("order", ["top_down", "bottom_up", "key"])
def test_vertical_column_contact_k_carries_k_weights(order):
    rng = np.random.default_rng(3)
    n = 7
    radii = rng.uniform(0.8 * R, 1.2 * R, size=n)
    ys, top = [], 2 * R  # glued disk of radius R centred at y = R
    for r in radii:
        ys.append(top + r)
        top += 2 * r
    sc = Scene([0.02] * (n + 1), ys + [R], list(radii) + [R], n_free=n, box_length=0.05)
    eng = engine(sc, solver=SolverConfig(tol=1e-13, max_iterations=20000, overlap_tol_d=1e-12,
                                         sweep_order=order))
    eng.step(50)
    ct = eng.contact_table()
    m = sc.mass[:n]
    # the contact below grain k carries the weight of grains k … n−1; the contact (k−1, k) is
    # below grain k, and (0, n) (with the glued grain n) below grain 0
    below = {int(j if j == i + 1 else 0): f for i, j, f in zip(ct["i"], ct["j"], ct["fn"])}
    assert len(ct["fn"]) == n
    for k in range(n):
        assert below[k] == pytest.approx(m[k:].sum() * G, rel=1e-9), k


def _hanging(bog, r_free):
    """A free disk touching a glued disk from below; returns its displacement after 0.2 s."""
    y_glued = 0.1
    y0 = y_glued - R - r_free + 1e-12  # in actual contact (overlap 1e-12 m): the bond forms
    sc = Scene([0.02, 0.02], [y0, y_glued], [r_free, R], n_free=1, box_length=0.05)
    eng = engine(sc, contact=ContactLawConfig(bog=bog))
    eng.step(1000)
    return y0 - sc.y[0], eng, sc


@pytest.mark.parametrize("r_free", [R, 0.8 * R])
def test_hanging_disk_pull_off_threshold(r_free):
    # F_c = Bo_g m_ij g holds the weight m_f g iff Bo_g ≥ m_f / m_ij = (m_f + m_g) / (2 m_g)
    m_f, m_g = math.pi * r_free**2, math.pi * R**2
    threshold = (m_f + m_g) / (2 * m_g)
    drop, eng, sc = _hanging(1.01 * threshold, r_free)
    assert drop < 1e-9
    ct = eng.contact_table()
    assert ct["bonded"][0] and ct["fn"][0] == pytest.approx(-sc.mass[0] * G, rel=1e-9)
    drop, eng, sc = _hanging(0.99 * threshold, r_free)
    assert drop > 0.5 * G * 0.1**2  # fell freely for most of the 0.2 s
    assert len(eng.contact_table()["i"]) == 0  # the bond broke beyond ℓ_r


def test_no_attraction_before_touching():
    # a disk released 0.1 d below a strongly adhesive glued disk falls freely
    y_glued = 0.1
    y0 = y_glued - 2 * R - 0.1 * 2 * R
    sc = Scene([0.02, 0.02], [y0, y_glued], [R, R], n_free=1, box_length=0.05)
    eng = engine(sc, contact=ContactLawConfig(bog=100.0))
    eng.step(100)
    assert sc.y[0] == pytest.approx(free_fall_y(y0, 0.0, 100, eng.solver.theta_mj), rel=1e-12)


K_R = 5e-4
L_R = K_R * 2 * R  # ℓ_r = k_r (r_i + r_j), the default basis


def _pair_at_gap(gap, vy=0.0):
    """A free disk of radius R above a glued one at surface gap ``gap`` (m), moving by vy."""
    return Scene([0.02, 0.02], [0.1 + 2 * R + gap, 0.1], [R, R], n_free=1, box_length=0.05,
                 vy=[vy])


def test_approaching_within_the_rupture_length_no_attraction_until_touching_then_rupture():
    """Default onset (``contact``): a disk approaching at 0 < gap < ℓ_r feels no adhesion until
    it touches; once bonded it is held up to ℓ_r, and released beyond it (no gravity)."""
    v = -0.1 * L_R / DT          # closes 0.1 ℓ_r per step
    gap0 = 0.35 * L_R            # touches during the 4th step
    sc = _pair_at_gap(gap0, v)
    eng = engine(sc, gravity=(0.0, 0.0), contact=ContactLawConfig(bog=50.0, k_r=K_R))
    for k in range(3):           # open steps: the disk keeps its velocity exactly
        eng.step(1)
        assert sc.vy[0] == v
        assert sc.y[0] - 0.1 - 2 * R == pytest.approx(gap0 + (k + 1) * DT * v, abs=1e-15)
        assert not np.any(eng.contacts.bonded)
    eng.step(1)                  # closes exactly at the end of the step (gap anticipation)
    assert sc.vy[0] == pytest.approx(-(gap0 + 3 * DT * v) / DT, rel=1e-9)
    assert not np.any(eng.contacts.bonded)
    eng.step(1)                  # now touching (e = 0): at rest, and bonded
    assert abs(sc.vy[0]) < 1e-12
    assert eng.contacts.bonded.tolist() == [1]
    # pull it away: a bond survives an opening gap ≤ ℓ_r and breaks beyond
    a_imp = 50.0 * sc.mass[0] * G * DT          # m_ij = m for a glued partner (1/m_j = 0)
    sc.vy[0] = 0.5 * a_imp / sc.mass[0]         # less than the adhesion can stop: held
    eng.step(1)
    assert abs(sc.vy[0]) < 1e-12 and eng.contacts.bonded.tolist() == [1]
    sc.y[0] += 0.5 * L_R                        # opened to ℓ_r / 2: still bonded, pulled back
    eng.step(1)
    assert eng.contacts.bonded.tolist() == [1] and sc.vy[0] < 0
    sc.vy[0] = 0.0
    sc.y[0] = 0.1 + 2 * R + 1.5 * L_R           # beyond ℓ_r: the bond is gone, no force
    eng.step(1)
    assert not np.any(eng.contacts.bonded) and sc.vy[0] == 0.0


@pytest.mark.parametrize("basis, holds", [("diameter", True), ("radius", False)])
def test_rupture_length_basis(basis, holds):
    """ℓ_r = k_r (r_i + r_j) (``diameter``, the default) or half of it (``radius``): a bonded
    pair opened to 0.75 k_r (r_i + r_j) stays bonded (and is pulled back) with the first and
    breaks with the second (no force, velocity unchanged)."""
    sc = _pair_at_gap(-1e-12)  # touching
    eng = engine(sc, gravity=(0.0, 0.0),
                 contact=ContactLawConfig(bog=50.0, k_r=K_R, rupture_length_basis=basis))
    eng.step(1)
    assert eng.contacts.bonded.tolist() == [1]
    sc.y[0] = 0.1 + 2 * R + 0.75 * L_R
    sc.vy[0] = 0.0
    eng.step(1)
    if holds:
        assert eng.contacts.bonded.tolist() == [1] and sc.vy[0] < 0
    else:
        assert not np.any(eng.contacts.bonded) and sc.vy[0] == 0.0


@pytest.mark.parametrize("onset", ["contact", "wet_thickness"])
def test_adhesion_onset_within_the_wet_thickness(onset):
    """Two grains at rest at a gap ℓ_r / 2, no gravity. ``wet_thickness`` (LMGC90): adhesive
    at once, P_n = −A = −Bo_g m_ij g Δt, so u_n = −A W_nn = −2 Bo_g g Δt for two equal free
    disks; ``contact``: no force until they touch."""
    bog = 1.0
    sc = Scene([0.02, 0.02], [0.1 + 2 * R + 0.5 * L_R, 0.1], [R, R], n_free=2, box_length=0.05)
    eng = engine(sc, gravity=(0.0, 0.0),
                 contact=ContactLawConfig(bog=bog, k_r=K_R, adhesion_onset=onset))
    eng.step(1)
    un = sc.vy[0] - sc.vy[1]
    if onset == "contact":
        assert un == 0.0
    else:
        assert un == pytest.approx(-2 * bog * G * DT, rel=1e-12)
        assert eng.contacts.bonded.tolist() == [1]
        assert eng.contacts.pn[0] == pytest.approx(-bog * sc.mass[0] * G * DT, rel=1e-12)


def test_wet_thickness_bond_breaks_beyond_it_without_memory():
    """``wet_thickness``: a pair at rest at a gap 1.5 ℓ_r is not adhesive (no memory either)."""
    sc = Scene([0.02, 0.02], [0.1 + 2 * R + 1.5 * L_R, 0.1], [R, R], n_free=2, box_length=0.05)
    eng = engine(sc, gravity=(0.0, 0.0),
                 contact=ContactLawConfig(bog=5.0, k_r=K_R, adhesion_onset="wet_thickness"))
    eng.step(3)
    assert sc.vy[0] == 0.0 and sc.vy[1] == 0.0 and not np.any(eng.contacts.bonded)


@pytest.mark.parametrize("bound", ["end_of_step", "next_prediction"])
@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_open_contact_bound(bound, theta):
    """A disk approaching a glued one, open at the predicted configuration (gap g_m > 0) but
    closing within the step: u_n⁺ = −g_m/(θ Δt) (``end_of_step``: the gap is 0 at the end of
    the step) or −g_m/Δt (``next_prediction``, LMGC90's: the next predicted gap is 0)."""
    v = -0.02
    gap0 = 0.6 * abs(v) * DT
    sc = _pair_at_gap(gap0, v)
    eng = engine(sc, gravity=(0.0, 0.0),
                 solver=dataclasses.replace(TIGHT, theta_mj=theta, open_contact_bound=bound))
    eng.step(1)
    g_m = gap0 + (1 - theta) * DT * v
    assert g_m > 0
    expected = -g_m / (DT if bound == "next_prediction" else theta * DT)
    assert sc.vy[0] == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_a_pair_closing_within_one_step_from_beyond_the_alert_distance_is_not_missed(theta):
    """A disk at 50 √(gd) (≈ 0.44 d per step), 0.3 d from a glued one: the pair is beyond the
    alert distance (0.05 d) at the start of the step but closes within it, so it must be a
    contact of that step: the disk stops at contact (e = 0), no overlap."""
    v = -50 * math.sqrt(G * 2 * R)
    gap0 = 0.3 * 2 * R
    sc = _pair_at_gap(gap0, v)
    eng = engine(sc, gravity=(0.0, 0.0), solver=dataclasses.replace(TIGHT, theta_mj=theta))
    eng.step(1)
    assert sc.y[0] - 0.1 - 2 * R == pytest.approx(0.0, abs=1e-12 * R)  # closed exactly
    if theta == 1.0:  # (θ = ½ leaves its documented overlap (1 − θ) Δt |u_n| at the next step)
        diag = eng.step(2)
        assert diag[:, 4].max() < 1e-12 * R  # largest overlap
        assert abs(sc.vy[0]) < 1e-9 * abs(v)  # stopped by the glued disk


@pytest.mark.parametrize("e", [0.0, 0.3, 0.8, 1.0])
@pytest.mark.parametrize("ratio", [1.0, 0.6])
def test_binary_collision_restitution(e, ratio):
    ang = 0.4  # line of centres tilted, so that the normal is not along an axis
    n = np.array([math.cos(ang), math.sin(ang)])
    r1, r2 = R, ratio * R
    p1 = np.array([0.02, 0.02])
    p2 = p1 + (r1 + r2) * n  # touching
    v1, v2 = 0.4 * n, -0.2 * n  # head-on (a tangential slip would rotate n within the step)
    sc = Scene([p1[0], p2[0]], [p1[1], p2[1]], [r1, r2], n_free=2, box_length=0.1,
               vx=[v1[0], v2[0]], vy=[v1[1], v2[1]])
    m = sc.mass.copy()
    p_before = m[0] * v1 + m[1] * v2
    before = (v2 - v1) @ n  # velocity of 2 relative to 1 along n (< 0: approaching)
    engine(sc, gravity=(0.0, 0.0), contact=ContactLawConfig(e_n=e, mu=0.0)).step(1)
    w1 = np.array([sc.vx[0], sc.vy[0]])
    w2 = np.array([sc.vx[1], sc.vy[1]])
    assert (w2 - w1) @ n == pytest.approx(-e * before, rel=1e-12, abs=1e-14)
    np.testing.assert_allclose(m[0] * w1 + m[1] * w2, p_before, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("e_t", [0.0, 0.4, 1.0])
def test_oblique_collision_tangential_restitution(e_t):
    """An oblique impact with sticking friction (μ = 10): the normal relative velocity ends at
    −e_n of its value before, and the tangential relative velocity of the contact points at
    −e_t of its value before (spins included); momentum and angular momentum about the contact
    point are conserved."""
    ang = 0.4
    n = np.array([math.cos(ang), math.sin(ang)])
    t = np.array([-n[1], n[0]])
    r1, r2 = R, 0.7 * R
    p1 = np.array([0.02, 0.02])
    p2 = p1 + (r1 + r2 - 1e-12) * n  # touching (closed: the restitution law applies)
    v1, v2 = 0.4 * n + 0.1 * t, -0.2 * n - 0.1 * t
    sc = Scene([p1[0], p2[0]], [p1[1], p2[1]], [r1, r2], n_free=2, box_length=0.1,
               vx=[v1[0], v2[0]], vy=[v1[1], v2[1]])
    m = sc.mass.copy()
    e_n = 0.5

    def rel(w1, w2, om):  # velocity of 2's contact point relative to 1's, along n and t
        du = w2 - w1
        return du @ n, du @ t - (r1 * om[0] + r2 * om[1])

    un0, ut0 = rel(v1, v2, [0.0, 0.0])
    engine(sc, gravity=(0.0, 0.0), contact=ContactLawConfig(e_n=e_n, e_t=e_t, mu=10.0)).step(1)
    w1, w2 = np.array([sc.vx[0], sc.vy[0]]), np.array([sc.vx[1], sc.vy[1]])
    un1, ut1 = rel(w1, w2, sc.omega)
    assert un1 == pytest.approx(-e_n * un0, rel=1e-10)
    assert ut1 == pytest.approx(-e_t * ut0, rel=1e-10, abs=1e-14)
    np.testing.assert_allclose(m[0] * w1 + m[1] * w2, m[0] * v1 + m[1] * v2, rtol=1e-12,
                               atol=1e-18)


def _on_flat_surface(theta_deg, mu):
    big = 1e5 * R  # a glued disk so large that its top is locally flat
    box = 10 * big
    sc = Scene([box / 2, box / 2], [R, -big], [R, big], n_free=1, box_length=box)
    th = math.radians(theta_deg)
    eng = engine(sc, gravity=(G * math.sin(th), -G * math.cos(th)),
                 contact=ContactLawConfig(mu=mu))
    n = 250
    eng.step(n)
    t = n * DT
    return sc.vx[0] / t, sc.omega[0], sc.vx[0], th


@pytest.mark.parametrize("theta_deg", [10.0, 20.0, 30.0])
def test_disk_rolls_without_slipping_below_tan_3mu(theta_deg):
    a, omega, v, th = _on_flat_surface(theta_deg, mu=0.2)
    assert math.tan(th) < 3 * 0.2
    assert a == pytest.approx(2.0 / 3.0 * G * math.sin(th), rel=1e-4)
    assert omega * R == pytest.approx(-v, rel=1e-6)  # no slip: v + ω r = 0


@pytest.mark.parametrize("threshold", ["shifted", "normal"])
def test_friction_threshold_of_a_bonded_contact_without_normal_load(threshold):
    """A disk bonded to a flat surface (Bo_g = 50) and pulled along it by a body force g_t,
    with no normal load: N = 0, so the Coulomb threshold is μ(N + F_c) = μ F_c with ``shifted``
    (the default) and μ max(N, 0) = 0 with ``normal``. Closed forms: with ``shifted`` the
    adhesive friction makes it roll without slipping, a = ⅔ g_t and v + ω r = 0; with
    ``normal`` it slides without friction, a = g_t and ω = 0."""
    big = 1e5 * R
    box = 10 * big
    sc = Scene([box / 2, box / 2], [R - 1e-12, -big], [R, big], n_free=1, box_length=box)
    g_t = 1.0
    eng = engine(sc, gravity=(g_t, 0.0),
                 contact=ContactLawConfig(mu=0.5, bog=50.0, friction_threshold=threshold))
    n = 200
    eng.step(n)
    assert eng.contacts.bonded.tolist() == [1]  # held by the bond throughout
    a = sc.vx[0] / (n * DT)
    if threshold == "shifted":
        assert a == pytest.approx(2.0 / 3.0 * g_t, rel=1e-6)
        assert sc.omega[0] * R == pytest.approx(-sc.vx[0], rel=1e-6)
    else:
        # (the big disk's top tilts by x/R_big ≈ 3e-6 rad over the path: a = g_t cos, 1 − 5e-12)
        assert a == pytest.approx(g_t, rel=1e-10)
        assert sc.omega[0] == 0.0


@pytest.mark.parametrize("theta_deg", [35.0, 45.0])
def test_disk_slides_above_tan_3mu(theta_deg):
    a, omega, v, th = _on_flat_surface(theta_deg, mu=0.2)
    assert math.tan(th) > 3 * 0.2
    assert a == pytest.approx(G * (math.sin(th) - 0.2 * math.cos(th)), rel=1e-4)
    assert abs(omega * R) < 0.99 * v  # slipping


def test_contact_across_the_periodic_boundary():
    box = 0.05
    # glued disk just left of x = L, free disk on top of it just right of x = 0: they touch only
    # through the periodic image
    sc = Scene([1e-9, box - 1e-9], [3 * R, R], [R, R], n_free=1, box_length=box)
    eng = engine(sc)
    eng.step(20)
    ct = eng.contact_table()
    assert len(ct["i"]) == 1
    assert ct["fn"][0] == pytest.approx(sc.mass[0] * G, rel=1e-9)
    assert abs(ct["nx"][0]) < 1e-6 and ct["ny"][0] == pytest.approx(1.0)


def test_bonded_pair_keeps_its_contact_while_crossing_the_boundary():
    box = 0.05
    sc = Scene([box - 3 * R, box - R], [0.02, 0.02], [R, R], n_free=2, box_length=box,
               vx=[1.0, 1.0])
    sc.x[1] -= 1e-12  # actually touching
    eng = engine(sc, gravity=(0.0, 0.0), contact=ContactLawConfig(bog=5.0))
    keys = set()
    for _ in range(60):  # 60 steps × 2e-4 s × 1 m/s = 2.4 d: both grains cross x = L
        eng.step(1)
        ct = eng.contact_table()
        assert len(ct["i"]) == 1 and ct["bonded"][0]
        keys.add((int(ct["i"][0]), int(ct["j"][0])))
        dx = (sc.x[1] - sc.x[0] + box / 2) % box - box / 2
        assert dx == pytest.approx(2 * R, abs=1e-10)
    assert keys == {(0, 1)}
    assert sc.x[0] < 0.01  # it did cross
