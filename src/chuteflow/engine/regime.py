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

Precision stop (only if ``target_rel_error`` > 0): a run stops as ``steady`` once (a) t* is past
``min_time_star`` and the run is steady by rule 3, (b) the time average, over the frames from
``average_from_star`` on, spans at least two windows, and for both the mean velocity V and the
number of contacts n_c (each frame's active contacts): (c) the relative standard error of the
time mean is ≤ ``target_rel_error``, and (d) the means of the first and the second half of the
average differ by less than twice their combined standard error (no drift: a flow that still
speeds up slowly is not stopped as steady). The standard error of the mean of F frames of a
series x is s_x √(2 τ_int / F) (s_x its standard deviation, τ_int Sokal's integrated
autocorrelation time in frames, :func:`chuteflow.stats.mean_and_error`; the drift test is
:func:`chuteflow.stats.half_drift`), the large-F
limit of the block bootstrap the analysis uses; it is trusted from F ≥ 20 τ_int (ten
independent samples) on, and the run goes on until then. V and n_c stand for the profiles, the
plug and the coordination the figures need: the engine records no analysis.

End of the run (only if ``end_star`` > 0): a run ends at its first frame with t* ≥ ``end_star``,
classified by rule 3 over its last windows (the paper's appendix averages "the last moments of
the flow", t* ∈ [100, 120], so its runs end at 120).
"""
from __future__ import annotations

import numpy as np

from ..config import RegimeConfig
from ..stats import half_drift, mean_and_error

REGIMES = ("no_flow", "steady", "accelerating", "undetermined")

#: the precision stop trusts a standard error from this many integrated autocorrelation times of
#: data on (module docstring, "Precision stop"); the workflow checks that a preset's analysis
#: blocks fit into what the stop leaves (workflow/rules/common.smk)
PRECISION_MIN_TAU = 20.0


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


def precision_reached(t_star, v_star, n_contacts, cfg: RegimeConfig) -> tuple[str, str] | None:
    """("steady", reason) once the run's time averages are precise enough (module docstring,
    "Precision stop"), else None. t_star (√(H/g)), v_star (√(g d)), n_contacts: per frame."""
    if cfg.target_rel_error <= 0.0:
        return None
    t = np.asarray(t_star, dtype=float)
    if (t.size < 2 or t[-1] < cfg.min_time_star
            or t[-1] - cfg.average_from_star < 2.0 * cfg.window_star):
        return None
    if classify(t, v_star, cfg)[0] != "steady":
        return None
    sel = t >= cfg.average_from_star
    parts = []
    for name, x in (("V", np.asarray(v_star, float)[sel]),
                    ("n_c", np.asarray(n_contacts, float)[sel])):
        mean, err, tau = mean_and_error(x)
        if x.size < PRECISION_MIN_TAU * tau or mean == 0.0 or err > cfg.target_rel_error * abs(mean):
            return None
        if not abs(half_drift(x)[1]) <= 2.0:
            return None
        parts.append(f"{name} {mean:.4g} ± {100 * err / abs(mean):.2g} %")
    return "steady", (f"precision stop: {', '.join(parts)} (target "
                      f"{100 * cfg.target_rel_error:g} %) over t* = {cfg.average_from_star:g}–"
                      f"{t[-1]:.4g}")


def end_reached(t_star, v_star, cfg: RegimeConfig) -> tuple[str, str] | None:
    """(regime by :func:`classify`, reason) once the last frame is at t* ≥ ``cfg.end_star``
    (module docstring, "End of the run"), else None; never with ``end_star`` = 0.
    t_star (√(H/g)), v_star (√(g d)): per frame."""
    if cfg.end_star <= 0.0:
        return None
    t = np.asarray(t_star, dtype=float)
    if t.size == 0 or t[-1] < cfg.end_star:
        return None
    regime, reason = classify(t, v_star, cfg)
    return regime, f"end of the run at t* = {t[-1]:.4g} (end_star {cfg.end_star:g}): {reason}"


def stop_reached(t_star, v_star, n_contacts, cfg: RegimeConfig) -> tuple[str, str] | None:
    """(regime, reason) once a run may end before its n_steps — its regime is certain
    (:func:`certain_regime`), its averages are precise (:func:`precision_reached`) or its end is
    reached (:func:`end_reached`), checked in that order — else None. t_star (√(H/g)), v_star
    (√(g d)), n_contacts: per recorded frame."""
    return (certain_regime(t_star, v_star, cfg)
            or precision_reached(t_star, v_star, n_contacts, cfg)
            or end_reached(t_star, v_star, cfg))
