"""The solver's inner kernels on known synthetic inputs (engine.solver): the sweep with and
without its norms, the NNCG momentum step against its formulas, and the convergence norms."""
import numpy as np
import pytest

from chuteflow.engine import solver as S

def _contacts(seed, n_grains=12, n_contacts=30, pairs=None):
    """Random but admissible packed contacts: unit normals, positive masses and Delassus
    diagonals, warm-start impulses in the shifted Coulomb cone (SI-like magnitudes); ``pairs``
    (a list of (i, j)) fixes the grains of each contact."""
    rng = np.random.default_rng(seed)
    s_i = rng.integers(0, n_grains, n_contacts)
    s_j = (s_i + rng.integers(1, n_grains, n_contacts)) % n_grains
    if pairs is not None:
        s_i, s_j = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
        n_contacts = len(pairs)
    s_f = np.zeros((n_contacts, S.N_F))
    ang = rng.uniform(0, 2 * np.pi, n_contacts)
    s_f[:, S.F_NX], s_f[:, S.F_NY] = np.cos(ang), np.sin(ang)
    inv_m = rng.uniform(0.5, 2.0, n_grains)
    radius = rng.uniform(0.4, 0.6, n_grains)
    inv_i = inv_m / (0.5 * radius ** 2)
    wnn = inv_m[s_i] + inv_m[s_j]
    wtt = wnn + radius[s_i] ** 2 * inv_i[s_i] + radius[s_j] ** 2 * inv_i[s_j]
    s_f[:, S.F_BN] = rng.normal(0, 0.1, n_contacts)
    s_f[:, S.F_BT] = rng.normal(0, 0.05, n_contacts)
    s_f[:, S.F_WNN], s_f[:, S.F_WTT] = wnn, wtt
    s_f[:, S.F_INV_WNN], s_f[:, S.F_INV_WTT] = 1 / wnn, 1 / wtt
    s_f[:, S.F_A] = rng.uniform(0, 0.05, n_contacts) * (rng.random(n_contacts) < 0.5)
    s_f[:, S.F_RI], s_f[:, S.F_RJ] = radius[s_i], radius[s_j]
    s_f[:, S.F_MI], s_f[:, S.F_MJ] = inv_m[s_i], inv_m[s_j]
    s_f[:, S.F_KI], s_f[:, S.F_KJ] = radius[s_i] * inv_i[s_i], radius[s_j] * inv_i[s_j]
    pn = rng.uniform(0, 0.2, n_contacts)
    pt = 0.3 * (pn + s_f[:, S.F_A]) * rng.uniform(-1, 1, n_contacts)
    s_p = np.stack([pn, pt], axis=1)
    vel = rng.normal(0, 1, (n_grains, 3))
    return vel, s_i.astype(np.int64), s_j.astype(np.int64), s_f, s_p


@pytest.mark.parametrize("forward", [True, False])
@pytest.mark.parametrize("accumulate", [False, True])
@pytest.mark.parametrize("shifted, relaxation", [(True, 1.0), (False, 1.0), (True, 1.3)])
def test_a_sweep_without_norms_moves_the_same_and_sums_nothing(forward, accumulate, shifted,
                                                               relaxation):
    vel, s_i, s_j, s_f, s_p = _contacts(1)
    nc = s_i.shape[0]
    out = {}
    for norms in (True, False):
        v, p = vel.copy(), s_p.copy()
        dp = np.full((nc, 2), 0.25)  # accumulate adds to what is there
        sums = S._sweep(v, (s_i, s_j, s_f, p), dp, (0.3, shifted, relaxation), forward,
                        accumulate, norms, 0, nc)
        out[norms] = (v, p, dp, sums)
    for a, b in zip(out[True][:3], out[False][:3]):
        np.testing.assert_array_equal(a, b)  # the same iterate, to the bit
    assert out[False][3] == (0.0, 0.0, 0.0, 0.0)
    assert out[True][3][1] > 0.0 and out[True][3][0] > 0.0


def test_the_sweep_norms_are_the_sums_of_the_local_changes():
    """Σ|W ΔP|², Σ|W P|², max |W ΔP|² against the changes the sweep made (dp, s_p)."""
    vel, s_i, s_j, s_f, s_p = _contacts(2)
    nc = s_i.shape[0]
    dp = np.zeros((nc, 2))
    sum_dv2, sum_wr2, max_dv, _ = S._sweep(vel, (s_i, s_j, s_f, s_p), dp, (0.3, True, 1.0),
                                           True, False, True, 0, nc)
    w = s_f[:, [S.F_WNN, S.F_WTT]]
    dv2 = ((w * dp) ** 2).sum(axis=1)
    assert sum_dv2 == pytest.approx(dv2.sum(), rel=1e-12)
    assert max_dv == pytest.approx(dv2.max(), rel=1e-12)
    assert sum_wr2 == pytest.approx(((w * s_p) ** 2).sum(), rel=1e-12)


def test_the_momentum_step_follows_its_formulas_and_restarts_the_pair_at_vel():
    rng = np.random.default_rng(3)
    nc, n = 20, 9
    vel, vel_start = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    s_p, dp, dir_p = rng.normal(size=(nc, 2)), rng.normal(size=(nc, 2)), rng.normal(size=(nc, 2))
    dir_v = rng.normal(size=(n, 3))
    beta = 0.37
    want_p = s_p + beta * dir_p
    want_dir_p = beta * dir_p + dp
    want_vel = vel + beta * dir_v
    want_dir_v = beta * dir_v + (vel - vel_start)
    S._momentum(vel, vel_start, s_p, dp, dir_p, dir_v, beta)
    np.testing.assert_allclose(s_p, want_p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dir_p, want_dir_p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(vel, want_vel, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dir_v, want_dir_v, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(vel_start, vel)  # the next pair starts here


def test_the_convergence_norms_of_a_sweep_follow_their_definitions():
    """Quad = √(Σ|W ΔP|² / Σ|W P|²) and the max norm √(max |W ΔP|²) / √(Σ|W P|² / nc) on known
    sums; no impulse and no change is converged (0, 0), a change without impulse is not."""
    quad, residual = S._quad_and_residual(4.0, 16.0, 1.0, 4)
    assert quad == 0.5 and residual == 0.5
    assert S._quad_and_residual(0.0, 0.0, 0.0, 3) == (0.0, 0.0)
    assert S._quad_and_residual(1.0, 0.0, 1.0, 3) == (np.inf, np.inf)


def test_the_kernels_method_numbers_are_the_configs_method_order():
    """advance reads solver.method as its index in config.SOLVER_METHODS."""
    from chuteflow.config import SOLVER_METHODS
    assert (S.NLGS, S.NNCG, S.NESTEROV) == tuple(SOLVER_METHODS.index(m)
                                                 for m in ("nlgs", "nncg", "nesterov"))
