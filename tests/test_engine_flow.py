"""Physics invariants of a dense flow, the packing, and the neighbour search."""
import math

import numpy as np
import pytest

from chuteflow.config import SOLVER_METHODS, ContactLawConfig, SolverConfig
from chuteflow.engine import ContactDynamics
from chuteflow.engine.solver import DIAGNOSTICS
from chuteflow.engine.partition import (brute_force_pairs, build_neighbor_list,
                                       largest_relative_speed, list_margin, profile_at,
                                       streaming_profile)
from chuteflow.engine.space import minimum_image, minimum_image_array


def test_neighbor_list_equals_brute_force():
    rng = np.random.default_rng(0)
    n, box = 400, 0.2
    x = rng.uniform(0, box, n)
    y = rng.uniform(0, 0.1, n)
    r = rng.uniform(2e-3, 3e-3, n)
    for extra in (0.0, 1e-3, 4e-3):
        got = build_neighbor_list(x, y, r, 350, box, extra)
        ref = brute_force_pairs(x, y, r, 350, box, extra)
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
        assert np.any(np.abs(x[got[0]] - x[got[1]]) > box / 2)  # some pairs cross x = L


def test_packing_is_a_valid_deposit(tiny_packing, tiny_geometry):
    p, g = tiny_packing, tiny_geometry
    d = 2 * p.radius
    assert np.all((d >= g.d_min * (1 - 1e-12)) & (d <= g.d_max * (1 + 1e-12)))
    # the box is exactly the glued grains side by side
    assert p.box_length == pytest.approx(d[p.n_free:].sum(), rel=1e-12)
    assert abs(p.box_length / g.d_mean - g.length_d) <= 1.0
    assert np.all(p.x >= 0) and np.all(p.x < p.box_length)
    pairs = brute_force_pairs(p.x, p.y, p.radius, p.n_free, p.box_length, 0.0)
    dx = (p.x[pairs[0]] - p.x[pairs[1]] + p.box_length / 2) % p.box_length - p.box_length / 2
    gap = np.hypot(dx, p.y[pairs[0]] - p.y[pairs[1]]) - p.radius[pairs[0]] - p.radius[pairs[1]]
    assert gap.min(initial=0.0) > -1e-3 * g.d_mean  # overlaps below 0.1 % of d
    assert np.all(p.y[:p.n_free] > p.radius[:p.n_free])  # every free grain above the base line
    # area fraction of the deposit, φ = free area / (L H)
    phi = np.sum(np.pi * p.radius[:p.n_free] ** 2) / (p.box_length * p.height)
    assert 0.7 < phi < 0.9


def test_packing_is_reproducible(tiny_geometry, tiny_packing):
    from chuteflow.engine.packing import make_packing
    again = make_packing(tiny_geometry)
    np.testing.assert_array_equal(again.x, tiny_packing.x)
    np.testing.assert_array_equal(again.y, tiny_packing.y)


def _digest(*arrays):
    import hashlib
    return hashlib.sha256(b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                                   for a in arrays)).hexdigest()


#: SHA-256 of the test packing's grains (x, y, radius) and of the free grains' state (x, y,
#: angle, vx, vy, omega) after 300 steps of a flow on it at (24°, Bo_g = 20), recorded with the
#: engine before its sweep flags became run-time booleans (a change of what numba compiles, not
#: of the arithmetic): the default deposition and every solver must step bit for bit as then.
#: Recorded on x86-64 (AMD EPYC), numba 0.68.1, numpy as in environment-lock.txt.
RECORDED_DIGESTS = {
    "packing": "c77ec54571857bc2b0ea86b345a8033e1396230dbffe5ca451458cf751714036",
    "nncg": "0702cd727208080dcfd8352ba4da328916c0ff4b0d813f7d35be6e5bc649d32f",
    "nlgs": "1cd45ecd171c223839a16e642340478a32ea117b4e05a69625f720cbfb0809d6",
    "nesterov": "a4447a0127608914165af5acaaa938ea0d2167edbe2f631f69b14a19564c90d8",
}


def test_the_default_deposition_gives_the_recorded_packing_bit_for_bit(tiny_packing):
    p = tiny_packing
    assert _digest(p.x, p.y, p.radius) == RECORDED_DIGESTS["packing"]


@pytest.mark.parametrize("method", SOLVER_METHODS)
def test_every_solver_steps_a_flow_bit_for_bit_as_recorded(tiny_packing, method):
    sc = tiny_packing.scene()
    th = math.radians(24.0)
    eng = ContactDynamics(sc, (9.8 * math.sin(th), -9.8 * math.cos(th)), 2e-4,
                          ContactLawConfig(mu=0.2, bog=20.0, k_r=5e-4), SolverConfig(method=method),
                          d_ref=tiny_packing.geometry.d_mean, g_abs=9.8)
    eng.step(300)
    assert _digest(sc.x, sc.y, sc.angle, sc.vx, sc.vy, sc.omega) == RECORDED_DIGESTS[method]


@pytest.mark.parametrize("method", SOLVER_METHODS)
@pytest.mark.parametrize("bog", [0.0, 20.0])
def test_dense_flow_invariants(tiny_packing, bog, method):
    sc = tiny_packing.scene()
    th = math.radians(24.0)
    g = 9.8
    dt = 2e-4
    d = tiny_packing.geometry.d_mean
    eng = ContactDynamics(sc, (g * math.sin(th), -g * math.cos(th)), dt,
                          ContactLawConfig(bog=bog), SolverConfig(method=method), d_ref=d, g_abs=g)
    nf = sc.n_free
    m = sc.mass[:nf]
    pairs = brute_force_pairs(sc.x, sc.y, sc.radius, nf, sc.box_length, 0.0)
    dx = (sc.x[pairs[0]] - sc.x[pairs[1]] + sc.box_length / 2) % sc.box_length - sc.box_length / 2
    initial_overlap = -min(0.0, float(np.min(np.hypot(dx, sc.y[pairs[0]] - sc.y[pairs[1]])
                                             - sc.radius[pairs[0]] - sc.radius[pairs[1]])))
    guard = SolverConfig().overlap_tol_d * d
    total_bonded = 0
    for _ in range(300):
        p0 = np.array([m @ sc.vx[:nf], m @ sc.vy[:nf]])
        diag = eng.step(1)[0]
        p1 = np.array([m @ sc.vx[:nf], m @ sc.vy[:nf]])
        # momentum balance: Δp = (M g + force of the glued bottom) Δt, to rounding
        expected = np.array([m.sum() * g * math.sin(th) + diag[9],
                             -m.sum() * g * math.cos(th) + diag[10]]) * dt
        scale = m.sum() * g * dt
        np.testing.assert_allclose(p1 - p0, expected, rtol=0, atol=1e-9 * scale)
        assert np.all(np.isfinite(sc.x)) and np.all(np.isfinite(sc.vx))
        # overlaps never grow by more than the guard: the deposit's largest overlap (a resting
        # contact keeps its overlap, b_n = 0) plus at most overlap_tol_d·d
        assert diag[4] <= initial_overlap + guard
        total_bonded += diag[8]
    assert (total_bonded > 0) == (bog > 0)
    ct = eng.contact_table()
    if bog == 0:
        assert np.all(ct["fn"] >= 0)  # no tension without adhesion
    # adhesion: N ≥ −F_c with F_c = Bo_g m_ij g on bonded contacts, N ≥ 0 on the others
    mass = sc.mass
    fc = bog * 2 / (1 / mass[ct["i"]] + 1 / mass[ct["j"]]) * g * ct["bonded"]
    assert np.all(ct["fn"] >= -fc * (1 + 1e-9) - 1e-15)
    # Coulomb with the shifted cone (the default): |T| ≤ μ (N + F_c)
    assert np.all(np.abs(ct["ft"]) <= 0.2 * (ct["fn"] + fc) * (1 + 1e-9) + 1e-15)
    if bog > 0:
        assert np.any(np.abs(ct["ft"]) > 0.2 * np.maximum(ct["fn"], 0) * (1 + 1e-6))


def _flowing(tiny_packing, bog, n_steps=200):
    """The tiny packing tilted to 24° after ``n_steps`` steps of the reference solver."""
    th = math.radians(24.0)
    g = 9.8
    d = tiny_packing.geometry.d_mean
    sc = tiny_packing.scene()
    eng = ContactDynamics(sc, (g * math.sin(th), -g * math.cos(th)), 2e-4,
                          ContactLawConfig(bog=bog), SolverConfig(), d_ref=d, g_abs=g)
    eng.step(n_steps)
    return eng.get_state(), sc, (g * math.sin(th), -g * math.cos(th)), d


@pytest.mark.parametrize("bog", [0.0, 3.0])
def test_every_solver_reaches_nlgs_step_solution(tiny_packing, bog):
    """From one flowing state, one step solved to Quad < 1e-12 by NNCG, by the Nesterov
    momentum and by NLGS gives the same velocities (to 1e-8 √(gd)) and the same impulses (to
    1e-7 of the largest), the two accelerated ones in fewer sweeps.

    Both scenes flow (at Bo_g = 20 this pile is static, and a static hyperstatic frictional
    pile has no unique impulses: neither solver converges to 1e-12 there, both give v ≈ 0)."""
    state, _, gravity, d = _flowing(tiny_packing, bog)
    out = {}
    for method in SOLVER_METHODS:
        sc = tiny_packing.scene()
        eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(bog=bog),
                              SolverConfig(method=method, tol=1e-12, max_iterations=100000,
                                           overlap_tol_d=1e-12), d_ref=d, g_abs=9.8)
        eng.set_state(state)
        diag = eng.step(1)[0]
        assert diag[0] < 100000 and diag[2] < 1e-12  # converged, not capped
        out[method] = (np.c_[sc.vx, sc.vy, sc.omega * sc.radius], eng.contacts.pn, diag[0])
    v_ref, pn_ref, sweeps_ref = out["nlgs"]
    for method in ("nncg", "nesterov"):
        v, pn, sweeps = out[method]
        np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-8 * math.sqrt(9.8 * d))
        np.testing.assert_allclose(pn, pn_ref, rtol=0, atol=1e-7 * np.abs(pn_ref).max())
        assert sweeps < sweeps_ref  # and it gets there in fewer sweeps


@pytest.mark.parametrize("method", ["nncg", "nesterov"])
def test_a_sweep_pair_solver_never_exceeds_the_sweep_cap(tiny_packing, method):
    """An NNCG (or Nesterov) iteration is two sweeps; an odd cap is still a cap."""
    state, sc, gravity, d = _flowing(tiny_packing, 0.0)
    eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(),
                          SolverConfig(method=method, tol=1e-14, max_iterations=7), d_ref=d,
                          g_abs=9.8)
    eng.set_state(state)
    diag = eng.step(20)
    assert diag[:, 0].max() == 7
    # a step stopped at the cap ends on a sweep's impulses, which are admissible
    ct = eng.contact_table()
    assert np.all(ct["fn"] >= -1e-15)
    assert np.all(np.abs(ct["ft"]) <= 0.2 * np.maximum(ct["fn"], 0) * (1 + 1e-12) + 1e-15)
    for cap in (6, 8):  # an even cap: the last sweep completes a pair
        eng.set_state(state)
        eng.solver = SolverConfig(method=method, tol=1e-14, max_iterations=cap)
        ct = (eng.step(3), eng.contact_table())[1]
        assert np.all(ct["fn"] >= -1e-15)
        assert np.all(np.abs(ct["ft"]) <= 0.2 * np.maximum(ct["fn"], 0) * (1 + 1e-12) + 1e-15)


def test_split_strips_groups_contacts_by_strip_and_keeps_the_sweep_order():
    """Known input: 6 grains on a box of 1 m, 2 strips [0, ½), [½, 1)."""
    from chuteflow.engine.solver import _split_strips
    x = np.array([0.1, 0.2, 0.6, 0.7, 0.95, 0.05])
    ci = np.array([0, 2, 0, 3, 4, 1, 2])
    cj = np.array([1, 3, 2, 4, 5, 5, 3])
    order = np.array([6, 5, 4, 3, 2, 1, 0])  # the sweep order
    out, bounds = _split_strips(order, ci, cj, x, 2, 1.0)
    # strip 0: contacts (1, 5) and (0, 1), in that (sweep) order; strip 1: (2, 3), (3, 4),
    # (2, 3); across: (4, 5) over the periodic boundary and (0, 2) over x = ½
    np.testing.assert_array_equal(bounds, [0, 2, 5, 7])
    np.testing.assert_array_equal(out, [5, 0, 6, 3, 1, 4, 2])
    one, b1 = _split_strips(order, ci, cj, x, 1, 1.0)
    np.testing.assert_array_equal(one, order)
    np.testing.assert_array_equal(b1, [0, 7, 7])


def _strip_engine(tiny_packing, state, gravity, d, **solver):
    sc = tiny_packing.scene()
    eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(bog=3.0), SolverConfig(**solver),
                          d_ref=d, g_abs=9.8)
    eng.parallel_min_contacts = 0  # the parallel path even on this small scene
    eng.set_state(state)
    return sc, eng


def test_strips_in_parallel_give_the_serial_result_bit_for_bit(tiny_packing):
    state, _, gravity, d = _flowing(tiny_packing, 3.0)
    runs = []
    for threads in (1, 2):
        sc, eng = _strip_engine(tiny_packing, state, gravity, d, strips=2, threads=threads)
        diag = eng.step(30)
        runs.append((np.c_[sc.x, sc.y, sc.vx, sc.vy, sc.omega], eng.contacts.pn, diag))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


@pytest.mark.parametrize("method", SOLVER_METHODS)
def test_strips_solve_the_same_step_problem(tiny_packing, method):
    """Only the sweep order changes with the strips: one step solved to Quad < 1e-12 with 1, 2
    and 3 strips gives the same velocities to 1e-8 √(gd)."""
    state, _, gravity, d = _flowing(tiny_packing, 3.0)
    out = []
    for strips in (1, 2, 3):
        sc, eng = _strip_engine(tiny_packing, state, gravity, d, strips=strips, threads=2,
                                method=method, tol=1e-12, max_iterations=100000,
                                overlap_tol_d=1e-12)
        diag = eng.step(1)[0]
        assert diag[0] < 100000 and diag[2] < 1e-12
        out.append(np.c_[sc.vx, sc.vy, sc.omega * sc.radius])
    for v in out[1:]:
        np.testing.assert_allclose(v, out[0], rtol=0, atol=1e-8 * math.sqrt(9.8 * d))
    # and the order did change: at a loose tolerance the two differ
    loose = []
    for strips in (1, 2):
        sc, eng = _strip_engine(tiny_packing, state, gravity, d, strips=strips, method=method,
                                tol=1e-2)
        eng.step(1)
        loose.append(sc.vx.copy())
    assert np.any(loose[0] != loose[1])


def test_minimum_image_has_one_convention_for_kernels_and_arrays():
    """The array form used by the analysis equals the numba kernel element by element, and
    both reduce any separation to [−L/2, L/2), shifted by a whole number of periods."""
    from chuteflow.engine.space import minimum_image, minimum_image_array
    L = 0.37
    rng = np.random.default_rng(5)
    dx = np.r_[rng.uniform(-5 * L, 5 * L, 1000), [-L / 2, L / 2, 0.0, L, -L, 3 * L / 2]]
    got = minimum_image_array(dx, L)
    np.testing.assert_array_equal(got, [minimum_image(v, L) for v in dx])
    assert np.all(got >= -L / 2) and np.all(got < L / 2)
    np.testing.assert_allclose((dx - got) / L, np.rint((dx - got) / L), atol=1e-9)


def test_the_overlap_guard_keeps_iterating_after_the_mean_norm_has_converged(tiny_packing):
    """With a loose Quad tolerance (3e-2) the mean norm is met after the minimum 2 sweeps while
    one contact is still violated by 4e-6 d: without the guard the step stops there; with a
    guard of 1e-6 d it iterates on until every contact is within it."""
    state, _, gravity, d = _flowing(tiny_packing, 0.0)
    out = {}
    for guard in (1e9, 1e-6):
        sc = tiny_packing.scene()
        eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(),
                              SolverConfig(tol=3e-2, overlap_tol_d=guard), d_ref=d, g_abs=9.8)
        eng.set_state(state)
        out[guard] = eng.step(1)[0]
    off, on = out[1e9], out[1e-6]
    assert off[2] < 3e-2 and off[0] == 2 and off[3] > 1e-6 * d  # converged by Quad, violated
    assert on[0] > off[0] and on[3] < 1e-6 * d and on[2] < 3e-2


@pytest.mark.parametrize("relaxation", [0.7, 1.3])
def test_relaxation_changes_the_path_not_the_solution(tiny_packing, relaxation):
    """Over- or under-relaxed sweeps converge to the step solution of the plain sweep: one
    step from a flowing state solved to Quad < 1e-12 gives the same velocities to 1e-8 √(gd)."""
    state, _, gravity, d = _flowing(tiny_packing, 3.0)
    out = []
    for relax in (1.0, relaxation):
        sc = tiny_packing.scene()
        eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(bog=3.0),
                              SolverConfig(method="nlgs", tol=1e-12, max_iterations=100000,
                                           overlap_tol_d=1e-12, relaxation=relax),
                              d_ref=d, g_abs=9.8)
        eng.set_state(state)
        diag = eng.step(1)[0]
        assert diag[0] < 100000 and diag[2] < 1e-12
        out.append((np.c_[sc.vx, sc.vy, sc.omega * sc.radius], diag[0]))
    np.testing.assert_allclose(out[1][0], out[0][0], rtol=0, atol=1e-8 * math.sqrt(9.8 * d))
    assert out[1][1] != out[0][1]  # a different path (sweep count) to it


def test_results_do_not_depend_on_the_verlet_skin(tiny_packing):
    """The skin sets how often the neighbour list is rebuilt, not which pairs are contacts:
    200 steps of a cohesive flow are bit-identical with skins of 0.2, 0.5 and 1.5 d, with
    different numbers of rebuilds."""
    th = math.radians(24.0)
    d = tiny_packing.geometry.d_mean
    runs = []
    for skin in (0.2, 0.5, 1.5):
        sc = tiny_packing.scene()
        eng = ContactDynamics(sc, (9.8 * math.sin(th), -9.8 * math.cos(th)), 2e-4,
                              ContactLawConfig(bog=3.0), SolverConfig(verlet_skin_d=skin),
                              d_ref=d, g_abs=9.8)
        eng.step(200)
        runs.append((np.c_[sc.x, sc.y, sc.vx, sc.vy, sc.omega], eng.contacts.pn, eng.n_rebuilds))
    for state, pn, _ in runs[1:]:
        np.testing.assert_array_equal(state, runs[0][0])
        np.testing.assert_array_equal(pn, runs[0][1])
    assert runs[0][2] > runs[1][2] > runs[2][2]


def test_streaming_profile_of_a_linear_shear_and_its_interpolation():
    """Known answer: grains streaming at vx = G (y − y_b) give nodes U_k = G k b (bins whose
    grains are placed symmetrically about the node), Λ = G, U linear between the nodes, 0 below
    y_b and the last node's value above; an empty bin repeats the node below it."""
    y_b, b, G = 0.01, 0.004, 30.0
    ks = np.array([1, 2, 3, 5])  # bin 4 left empty
    y = np.concatenate([y_b + k * b + np.array([-0.3, 0.3]) * b for k in ks])
    vx = G * (y - y_b)
    u, lip = streaming_profile(y, vx, y.size, y_b, b)
    np.testing.assert_allclose(u[ks], G * ks * b, rtol=1e-12)
    assert u[0] == 0.0 and u[4] == u[3]
    assert lip == pytest.approx(G * 2 * b / b)  # the steepest step: node 4 -> 5, G 2b over b
    assert profile_at(u, y_b, b, y_b - 0.002) == 0.0
    assert profile_at(u, y_b, b, y_b + 2.5 * b) == pytest.approx(G * 2.5 * b)
    assert profile_at(u, y_b, b, y_b + 99 * b) == u[-1]


def test_largest_relative_speed_is_measured_from_the_profile_for_free_grains_only():
    """Known answer: on the linear profile U = G (y − y_b), free grains streaming with it plus
    (δu, δv) have relative speed |(δu, δv)|; a glued grain (index ≥ n_free) counts its own speed
    in the lab, however fast the profile is at its height."""
    y_b, b, G = 0.0, 0.004, 30.0
    u = G * b * np.arange(6.0)                   # nodes of U = G (y − y_b)
    y = np.array([0.5, 1.5, 2.5, 3.2, 2.0]) * b
    vx = G * (y - y_b) + np.array([0.1, -0.3, 0.0, 0.2, 0.0])
    vy = np.array([0.0, 0.4, 0.05, 0.0, 0.0])
    assert largest_relative_speed(vx, vy, y, 4, u, y_b, b) == pytest.approx(0.5, rel=1e-12)
    vx[4] = 0.6                                  # the glued grain moving at 0.6 m/s
    assert largest_relative_speed(vx, vy, y, 4, u, y_b, b) == pytest.approx(0.6, rel=1e-12)
    # without a profile (one node at 0) it is the largest speed in the lab
    assert largest_relative_speed(vx, vy, y, 4, np.zeros(1), y_b, b) == pytest.approx(
        np.hypot(vx, vy).max(), rel=1e-12)


def test_list_margin_without_a_profile_is_the_absolute_displacement_test():
    """With Λ = 0 the margin is e − alert − 2 D − 2 (2 − θ) Δt V, the classic Verlet test."""
    e, alert, D, V, dt = 3e-3, 2.5e-4, 4e-4, 0.7, 2e-4
    for theta in (0.5, 1.0):
        got = list_margin(e, 3e-3, 0.0, 5e-3, D, V, alert, theta, dt)
        assert got == pytest.approx(e - alert - 2 * D - 2 * (2 - theta) * dt * V, rel=1e-12)
    assert list_margin(e, 3e-3, 300.0, 4e-3, 0.0, 0.0, alert, 1.0, dt) < 0  # Λτ ≥ 1


def test_a_list_with_a_positive_margin_holds_every_pair_the_solver_needs():
    """Invariant, brute force: grains in a strong shear (up to 40 √(gd) at the top) displaced
    by the profile U(y_ref) τ plus random deviations, with velocities U(y) plus random ones.
    Whenever list_margin > 0, every pair whose predicted gap is below alert + Δt |v_i − v_j|
    (what the solver detects) is in the list built at τ = 0; the margin is positive in many
    draws, at τ of several steps, where the absolute-displacement test fails; and dropping the
    shear term Λ τ from the margin (keeping a list for as long as the deviations allow) would
    miss pairs in these draws, so the term is needed."""
    rng = np.random.default_rng(3)
    box, dt, theta, alert, skin = 0.1, 2e-4, 1.0, 2.5e-4, 2.5e-3
    n_free, n_glued = 500, 20
    r = np.r_[rng.uniform(2e-3, 3e-3, n_free), np.full(n_glued, 2.5e-3)]
    x0 = np.r_[rng.uniform(0, box, n_free), (np.arange(n_glued) + 0.5) * box / n_glued]
    y0 = np.r_[rng.uniform(0.004, 0.1, n_free), np.zeros(n_glued)]
    shear = 150.0  # 1/s: 68 √(g d) over the 0.1 m layer, d = 5 mm
    vx0 = np.r_[shear * y0[:n_free], np.zeros(n_glued)]
    u, lip = streaming_profile(y0, vx0, n_free, 0.0, 4 * r.max())
    dev_v = 0.5
    e = (2 * r.max() + alert + skin + 2 * (2 - theta) * dt * dev_v) / (
        1 - (2 - theta) * dt * lip) - 2 * r.max()
    listed = set(zip(*build_neighbor_list(x0, y0, r, n_free, box, e)))
    ref_u = np.array([profile_at(u, 0.0, 4 * r.max(), yy) for yy in y0[:n_free]])
    used = longest = missed_without_shear_term = 0
    for _ in range(200):
        steps = rng.integers(1, 60)
        tau = steps * dt
        dev = rng.uniform(0, 1, (n_free, 2)) * rng.uniform(0, 4e-4)
        x = np.r_[(x0[:n_free] + ref_u * tau + dev[:, 0]) % box, x0[n_free:]]
        y = np.r_[y0[:n_free] + dev[:, 1], y0[n_free:]]
        vrand = rng.uniform(-1, 1, (n_free, 2)) * dev_v / np.sqrt(2)
        vx = np.r_[[profile_at(u, 0.0, 4 * r.max(), yy) for yy in y[:n_free]] + vrand[:, 0],
                   np.zeros(n_glued)]
        vy = np.r_[vrand[:, 1], np.zeros(n_glued)]
        ddx = minimum_image_array(x[:n_free] - x0[:n_free] - ref_u * tau, box)
        D = np.hypot(ddx, y[:n_free] - y0[:n_free]).max()
        V = np.hypot(vx[:n_free] - [profile_at(u, 0.0, 4 * r.max(), yy) for yy in y[:n_free]],
                     vy[:n_free]).max()
        valid = list_margin(e, r.max(), lip, tau, D, V, alert, theta, dt) > 0
        valid_without = list_margin(e, r.max(), 0.0, 0.0, D, V, alert, theta, dt) > 0
        if not valid_without:
            continue
        used += valid
        longest = max(longest, steps if valid else 0)
        cand = brute_force_pairs(x, y, r, n_free, box, 4 * r.max())
        for i, j in zip(*cand):
            h1 = (1 - theta) * dt
            dx = minimum_image(x[i] - x[j] + h1 * (vx[i] - vx[j]), box)
            dy = y[i] - y[j] + h1 * (vy[i] - vy[j])
            gm = math.hypot(dx, dy) - r[i] - r[j]
            reach = alert + dt * math.hypot(vx[i] - vx[j], vy[i] - vy[j])
            if gm < reach and (i, j) not in listed:
                assert not valid, (i, j, steps)
                missed_without_shear_term += 1
    assert used >= 20 and longest >= 3 and missed_without_shear_term > 0
    # the classic test on absolute displacements would have rebuilt at every step here
    assert 2 * shear * y0.max() * dt * 2 > e - alert


def test_a_list_kept_in_the_streaming_frame_gives_the_trajectory_of_a_list_built_every_step(
        tiny_packing):
    """A cohesive flow given a shear of 30 √(g d) across its 7.5 d on top of its own motion:
    120 steps with the list kept while its margin allows are bit-identical to 120 steps with
    the list rebuilt at every step (set_state forces a rebuild), and it was rebuilt at 46 of
    them (the absolute-displacement test of 2026-12-16: at 62)."""
    th = math.radians(24.0)
    d = tiny_packing.geometry.d_mean
    law = ContactLawConfig(bog=3.0)

    def fresh():
        sc = tiny_packing.scene()
        nf = sc.n_free
        y_base, top = sc.y[nf:].max(), sc.y[:nf].max()
        sc.vx[:nf] += 30.0 * math.sqrt(9.8 * d) * (sc.y[:nf] - y_base) / (top - y_base)
        return sc, ContactDynamics(sc, (9.8 * math.sin(th), -9.8 * math.cos(th)), 2e-4, law,
                                   SolverConfig(), d_ref=d, g_abs=9.8)

    sc_a, kept = fresh()
    kept.step(120)
    sc_b, rebuilt = fresh()
    for _ in range(120):
        rebuilt.set_state(rebuilt.get_state())
        rebuilt.step(1)
    assert rebuilt.n_rebuilds == 120 and kept.n_rebuilds <= 50
    np.testing.assert_array_equal(np.c_[sc_a.x, sc_a.y, sc_a.vx, sc_a.vy, sc_a.omega],
                                  np.c_[sc_b.x, sc_b.y, sc_b.vx, sc_b.vy, sc_b.omega])
    np.testing.assert_array_equal(kept.contacts.pn, rebuilt.contacts.pn)
    np.testing.assert_array_equal(kept.contacts.key, rebuilt.contacts.key)


def test_a_monodisperse_bottom_is_grains_of_diameter_d_touching_on_one_line():
    """bottom: monodisperse (the paper's "grains with the same diameter d"): round(L/d) glued
    grains of diameter d, centres d apart at height d/2, so L = n d exactly and the row closes
    periodically without a gap."""
    from chuteflow.config import GeometryConfig
    from chuteflow.engine.packing import bottom_grains
    geom = GeometryConfig(n_free=10, length_d=20.3, d_mean=4e-3, bottom="monodisperse")
    x, y, r, L = bottom_grains(geom, np.random.default_rng(0))
    assert len(r) == 20 and np.all(r == 2e-3) and np.all(y == 2e-3)
    assert L == pytest.approx(20 * 4e-3, rel=1e-15)
    np.testing.assert_allclose(np.diff(np.sort(x)), 4e-3, rtol=1e-12)
    poly = bottom_grains(GeometryConfig(n_free=10, length_d=20.3, d_mean=4e-3),
                         np.random.default_rng(0))[2]
    assert np.ptp(poly) > 0  # the default draws the free grains' distribution


def _grain_impulse_balance(sc, eng, v_before, gravity, dt):
    """Per free grain: m Δv − m g Δt − Σ its contact impulses (N·s/m), and I Δω − Σ torques."""
    ct = eng.contact_table(active_only=False)
    pn, pt = ct["fn"] * dt, ct["ft"] * dt
    px = pn * ct["nx"] - pt * ct["ny"]
    py = pn * ct["ny"] + pt * ct["nx"]
    n = sc.n
    fx = np.bincount(ct["i"], px, n) - np.bincount(ct["j"], px, n)
    fy = np.bincount(ct["i"], py, n) - np.bincount(ct["j"], py, n)
    tq = -(np.bincount(ct["i"], sc.radius[ct["i"]] * pt, n)
           + np.bincount(ct["j"], sc.radius[ct["j"]] * pt, n))
    nf = sc.n_free
    m = sc.mass[:nf]
    inertia = 0.5 * m * sc.radius[:nf] ** 2
    rx = m * (sc.vx[:nf] - v_before[0][:nf] - gravity[0] * dt) - fx[:nf]
    ry = m * (sc.vy[:nf] - v_before[1][:nf] - gravity[1] * dt) - fy[:nf]
    rw = inertia * (sc.omega[:nf] - v_before[2][:nf]) - tq[:nf]
    return rx, ry, rw, ct


def _assert_in_balance_and_admissible(sc, eng, v_before, gravity, d, bog, dt=2e-4, mu=0.2):
    """Every free grain satisfies m Δv = m g Δt + Σ H P (to rounding, N·s/m) and every impulse
    lies in the shifted Coulomb cone with P_n ≥ −A (forces, N/m)."""
    rx, ry, rw, ct = _grain_impulse_balance(sc, eng, v_before, gravity, dt)
    scale = sc.mass.max() * 9.8 * dt
    assert np.abs(rx).max() < 1e-9 * scale and np.abs(ry).max() < 1e-9 * scale
    assert np.abs(rw).max() < 1e-9 * scale * d
    fc = bog * 2 / (1 / sc.mass[ct["i"]] + 1 / sc.mass[ct["j"]]) * 9.8 * ct["bonded"]
    assert np.all(ct["fn"] >= -fc * (1 + 1e-9) - 1e-15)
    assert np.all(np.abs(ct["ft"]) <= mu * (ct["fn"] + fc) * (1 + 1e-9) + 1e-15)


VISITS = DIAGNOSTICS.index("contact_visits")
SWEEPS = DIAGNOSTICS.index("iterations")
PAIRS = DIAGNOSTICS.index("n_solver_contacts")


@pytest.mark.parametrize("method", SOLVER_METHODS)
@pytest.mark.parametrize("bog", [0.0, 3.0])
def test_a_step_stopped_at_the_cap_keeps_every_grain_in_balance_and_every_impulse_admissible(
        tiny_packing, method, bog):
    """Five steps from the flowing state, each stopped at a cap of 9 sweeps (mid-iteration for
    nncg and nesterov, whose momentum moves impulses and velocities together): after each,
    every grain satisfies m Δv = m g Δt + Σ H P (to rounding), every impulse lies in the
    shifted Coulomb cone with P_n ≥ −A, and the sweeps visited every pair of the solver's list
    (contact_visits = sweeps × pairs)."""
    state, _, gravity, d = _flowing(tiny_packing, bog)
    sc = tiny_packing.scene()
    eng = ContactDynamics(sc, gravity, 2e-4, ContactLawConfig(bog=bog),
                          SolverConfig(method=method, max_iterations=9, min_iterations=9,
                                       tol=1e-30), d_ref=d, g_abs=9.8)
    eng.set_state(state)
    for _ in range(5):
        v_before = (sc.vx.copy(), sc.vy.copy(), sc.omega.copy())
        diag = eng.step(1)[0]
        assert diag[SWEEPS] == 9 and diag[PAIRS] > 0
        assert diag[VISITS] == diag[SWEEPS] * diag[PAIRS]
        _assert_in_balance_and_admissible(sc, eng, v_before, gravity, d, bog)


def test_order_by_height_sorts_as_a_stable_argsort():
    """The sweep order's bucket sort is a stable argsort: ascending with ties in index order,
    descending its reverse, on spread heights, on heights with ties and on equal heights."""
    from chuteflow.engine.solver import _order_by_height
    rng = np.random.default_rng(3)
    for h in (rng.uniform(0.0, 0.3, 997), np.round(rng.uniform(0.0, 1.0, 500), 2),
              np.full(7, 0.1), np.array([0.2]), np.zeros(0), rng.exponential(1.0, 300)):
        up = _order_by_height(h, False)
        np.testing.assert_array_equal(up, np.argsort(h, kind="stable"))
        np.testing.assert_array_equal(_order_by_height(h, True), up[::-1])
