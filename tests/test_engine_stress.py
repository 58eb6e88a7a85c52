"""Stress scenes, the fast cases of benchmarks/stress.py on the tiny packing:
no NaN, overlaps below stated bounds, nothing moving that should rest."""
import math

import numpy as np
import pytest

from chuteflow.config import ContactLawConfig, SolverConfig
from chuteflow.engine import ContactDynamics
from chuteflow.engine.solver import DIAGNOSTICS

COL = {name: k for k, name in enumerate(DIAGNOSTICS)}
G = 9.8


def _run(packing, theta, bog=0.0, e=0.0, dt=2e-4, steps=2000, perturb=None, engine=False):
    sc = packing.scene()
    d = packing.geometry.d_mean
    if perturb is not None:
        perturb(sc, d)
    th = math.radians(theta)
    eng = ContactDynamics(sc, (G * math.sin(th), -G * math.cos(th)), dt,
                          ContactLawConfig(bog=bog, e_n=e, e_t=e), SolverConfig(), d_ref=d,
                          g_abs=G)
    diag = eng.step(steps)
    finite = all(np.all(np.isfinite(getattr(sc, k))) for k in ("x", "y", "vx", "vy", "omega"))
    if engine:
        return eng, sc, diag, d, finite
    return sc, diag, d, finite


def _overlap(diag, d):
    return diag[:, COL["largest_overlap"]].max() / d


@pytest.mark.parametrize("bog", [50.0, 100.0])
def test_a_whole_plug_stays_at_rest(tiny_packing, bog):
    sc, diag, d, finite = _run(tiny_packing, 26.0, bog=bog)
    assert finite
    assert _overlap(diag, d) < 1e-3
    assert np.abs(sc.vx[:sc.n_free]).max() < 1e-3 * math.sqrt(G * d)


@pytest.mark.parametrize("theta,e,dt", [(32.0, 0.0, 2e-4), (24.0, 0.8, 2e-4),
                                        (24.0, 0.0, 1e-3)])
def test_accelerating_bouncy_and_coarse_steps_stay_finite_and_overlap_little(tiny_packing,
                                                                             theta, e, dt):
    """θ = 32° (accelerating), e = 0.8, Δt × 5: finite, overlaps below 1e-3 d."""
    sc, diag, d, finite = _run(tiny_packing, theta, e=e, dt=dt)
    assert finite
    assert _overlap(diag, d) < 1e-3
    assert np.mean(sc.vx[:sc.n_free]) > 0.1 * math.sqrt(G * d)  # it does flow


def test_a_grain_thrown_far_above_the_surface_lands(tiny_packing):
    def throw(sc, d):
        top = int(np.argmax(sc.y[:sc.n_free]))
        sc.y[top] += 20 * d
        sc.vy[top] = 10 * math.sqrt(G * d)
    sc, diag, d, finite = _run(tiny_packing, 22.0, bog=5.0, steps=4000, perturb=throw)
    assert finite and _overlap(diag, d) < 1e-3
    assert sc.y[:sc.n_free].max() < tiny_packing.height + 3 * d  # back on the pile


def test_grains_crossing_the_periodic_boundary_at_high_speed(tiny_packing):
    """Five grains near x = L thrown at 50 √(gd) (0.44 d per step) into the pile: finite, and
    the overlap of collisions passed on within one step stays below 0.05 d."""
    def fast(sc, d):
        near = np.argsort(np.abs(sc.x[:sc.n_free] - sc.box_length))[:5]
        sc.vx[near] = 50 * math.sqrt(G * d)
    sc, diag, d, finite = _run(tiny_packing, 22.0, perturb=fast)
    assert finite and _overlap(diag, d) < 0.05


def test_a_packing_at_rest_does_not_creep(tiny_packing):
    """θ = 10°, below the angle of repose, 10⁴ steps: after settling (the first half, in which
    the tilted pile rearranges by about half a diameter), no grain moves by more than 1e-9 d
    and the mean velocity is zero to 1e-9 √(gd)."""
    eng, sc, diag, d, finite = _run(tiny_packing, 10.0, steps=5000, engine=True)
    x0, y0 = sc.x.copy(), sc.y.copy()
    eng.step(5000)
    nf = sc.n_free
    dx = (sc.x[:nf] - x0[:nf] + 0.5 * sc.box_length) % sc.box_length - 0.5 * sc.box_length
    assert finite
    assert np.hypot(dx, sc.y[:nf] - y0[:nf]).max() < 1e-9 * d
    assert abs(np.mean(sc.vx[:nf])) < 1e-9 * math.sqrt(G * d)
