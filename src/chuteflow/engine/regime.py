r"""Flow regime of a run from its recorded mean velocity V(t).

The rule (parameters in :class:`~chuteflow.config.RegimeConfig`), with t* = t/√(H/g) and
V* = V/√(g d) (V the mean x-velocity of the free grains at each recorded frame):

1. Windows of length W = ``window_star`` are taken back from the last frame: w₀ the last,
   w₁ the one before, w₂ the one before that. Fewer than two full windows: ``undetermined``.
2. ``no_flow`` if the mean of V* over w₀ is below ``no_flow_velocity_star``.
3. Otherwise, with the relative change c = (⟨V⟩_w₀ − ⟨V⟩_w₁)/⟨V⟩_w₀:
   ``steady`` if |c| ≤ ``steady_rel_change``, ``accelerating`` if c > ``steady_rel_change``,
   ``undetermined`` if c < −``steady_rel_change`` (still slowing down).

Early stop (the regime is certain; only if ``early_stop``), checked after ``min_time_star``:
``no_flow`` over both w₀ and w₁; or ``accelerating``: the relative rise exceeds
``steady_rel_change`` between w₁ and w₀ and between w₂ and w₁, AND the rise is not slowing down
(⟨V⟩_w₀ − ⟨V⟩_w₁ ≥ 0.9 (⟨V⟩_w₁ − ⟨V⟩_w₂), as under a constant acceleration; a flow starting up towards
a steady state rises by less and less); or V* above ``accelerating_velocity_star`` while rising.
"""
from __future__ import annotations

import numpy as np

from ..config import RegimeConfig

REGIMES = ("no_flow", "steady", "accelerating", "undetermined")


def _window_means(t: np.ndarray, v: np.ndarray, width: float, count: int):
    t_end = t[-1]
    means = []
    for k in range(count):
        hi = t_end - k * width
        lo = hi - width
        if lo < t[0] - 1e-12:
            break
        sel = (t > lo) & (t <= hi) if k else (t >= lo) & (t <= hi)
        if not np.any(sel):
            break
        means.append(float(np.mean(v[sel])))
    return means


def classify(t_star, v_star, cfg: RegimeConfig) -> tuple[str, str]:
    """Regime and a one-line reason, from times t* (√(H/g)) and mean velocities V* (√(g d))."""
    t = np.asarray(t_star, dtype=float)
    v = np.asarray(v_star, dtype=float)
    if t.size < 2:
        return "undetermined", "fewer than two recorded frames"
    m = _window_means(t, v, cfg.window_star, 2)
    if len(m) < 2:
        return "undetermined", f"run shorter than two windows of {cfg.window_star:g} √(H/g)"
    if m[0] < cfg.no_flow_velocity_star:
        return "no_flow", (f"mean V over the last {cfg.window_star:g} √(H/g) is {m[0]:.3g} √(gd) "
                           f"< {cfg.no_flow_velocity_star:g}")
    c = (m[0] - m[1]) / m[0]
    if abs(c) <= cfg.steady_rel_change:
        return "steady", f"V = {m[0]:.3g} √(gd), relative change {c:+.3f} over one window"
    if c > 0:
        return "accelerating", f"V = {m[0]:.3g} √(gd) rose by {c:+.3f} over one window"
    return "undetermined", f"V = {m[0]:.3g} √(gd) still falling ({c:+.3f} over one window)"


def certain_regime(t_star, v_star, cfg: RegimeConfig) -> tuple[str, str] | None:
    """The regime if it is already certain (early stop), else None."""
    t = np.asarray(t_star, dtype=float)
    v = np.asarray(v_star, dtype=float)
    if not cfg.early_stop or t.size < 2 or t[-1] < cfg.min_time_star:
        return None
    m = _window_means(t, v, cfg.window_star, 3)
    if len(m) >= 2 and max(m[0], m[1]) < cfg.no_flow_velocity_star:
        return "no_flow", (f"early stop: mean V < {cfg.no_flow_velocity_star:g} √(gd) over two "
                           f"windows of {cfg.window_star:g} √(H/g)")
    if len(m) >= 2 and m[0] > cfg.accelerating_velocity_star and m[0] > m[1]:
        return "accelerating", (f"early stop: V = {m[0]:.3g} √(gd) above "
                                f"{cfg.accelerating_velocity_star:g} and rising")
    if len(m) == 3 and m[0] > 0 and m[1] > 0:
        c0 = (m[0] - m[1]) / m[0]
        c1 = (m[1] - m[2]) / m[1]
        not_slowing = (m[0] - m[1]) >= 0.9 * (m[1] - m[2])
        if c0 > cfg.steady_rel_change and c1 > cfg.steady_rel_change and not_slowing:
            return "accelerating", (f"early stop: V rose by {c1:+.3f} then {c0:+.3f} over "
                                    f"successive windows of {cfg.window_star:g} √(H/g)")
    return None
