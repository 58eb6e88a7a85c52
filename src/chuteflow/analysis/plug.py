"""Plug (Sec. IV A), u_max (Sec. V B) and bottom slip (Sec. V E) from a layer velocity profile.

All positions are relative to the layer origin y₀ (see :mod:`.profiles`), layers of thickness
dl with centres y_l = (l + 1/2) dl.

* Surface layer: l_s = ceil(H/dl) − 1, the highest layer that lies partly below H. It is sparse
  (occasionally jumping grains) and is not used.
* u_max = V_{l_s − 1}, the mean velocity of the second-to-last layer below the surface.
* (ΔV/V)_l = (V_{l+1} − V_l)/V_l (eq. 14), l = 0 … l_s − 2 (so the sparse surface layer never
  enters). It is a difference between layers l and l+1 and is placed at their common boundary
  y = (l + 1)·dl (``difference_at="boundary"``, the default), or at the centre of the lower
  layer, y = (l + ½)·dl (``"lower_centre"``): the paper does not say which; the
  second moves Y_c down by dl/2 wherever there is a plug.
* **Y_c rule**: a difference is "plug-like" when |ΔV/V| < cutoff. Y_c is where ΔV/V *reaches*
  the cutoff for the last time going upward, i.e. the start of the uppermost run of plug-like
  differences that extends up to l_s − 2 ("falls below and stays below"). Y_c is linearly
  interpolated between the last non-plug difference (l* − 1) and the first plug-like one
  (l*) so that it varies continuously: Y_c = y_{l*−1} + (|ΔV/V|_{l*−1} − c) /
  (|ΔV/V|_{l*−1} − |ΔV/V|_{l*}) · dl. If every difference is plug-like Y_c = dl (the position
  of the first difference); if the topmost difference is not plug-like there is no plug:
  Y_c = H and H_c = 0. H_c = H − Y_c, with H the flow height of the φ profile (the default),
  or, with ``H_plug``, another height (the packing's, say: the flow is dilated, so H_c shrinks);
  H_c is then H_plug − Y_c, and 0 where that is negative or there is no plug. H itself still
  decides the surface layer and u_max.
* u_slip = V_0 (bottom layer, y/d ≤ 1); γ̇_b = (V_1 − V_0)/dl; λ_slip = u_slip / γ̇_b.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["relative_velocity_step", "plug_position", "plug_scalars", "PlugAnalysis",
           "BottomSlip", "DEFAULT_CUTOFFS"]

#: the cutoffs of ΔV/V that define the plug (the paper's three, Sec. V C, eq. 18): the one
#: place they are written; the analysis, the fits, the figures and the workflow default to them
DEFAULT_CUTOFFS = (0.01, 0.007, 0.005)

#: where a layer difference (ΔV/V)_l is placed, in units of dl above the bottom of layer l
DIFFERENCE_POSITIONS = {"boundary": 1.0, "lower_centre": 0.5}


def difference_offset(difference_at: str) -> float:
    """The offset (in dl above the bottom of layer l) of ``difference_at``; ValueError names a
    bad one."""
    if difference_at not in DIFFERENCE_POSITIONS:
        raise ValueError(f"difference_at must be one of {sorted(DIFFERENCE_POSITIONS)}, "
                         f"got {difference_at!r}")
    return DIFFERENCE_POSITIONS[difference_at]


def surface_layer(H, dl) -> int:
    return int(math.ceil(H / dl - 1e-9)) - 1


def relative_velocity_step(V):
    """(ΔV/V)_l = (V_{l+1} − V_l)/V_l for l = 0 … len(V) − 2 (NaN where V_l = 0)."""
    V = np.asarray(V, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(V[:-1] != 0, (V[1:] - V[:-1]) / V[:-1], np.nan)


def plug_position(dvv, dl, cutoff, H, difference_at="boundary") -> float:
    """Y_c (same unit as dl) from the usable differences dvv[0 … l_s − 2] (module rule); H when
    there is no plug. ``difference_at``: where a difference is placed (module docstring)."""
    off = difference_offset(difference_at)
    a = np.abs(np.asarray(dvv, float))
    if a.size == 0:
        return float("nan")
    plug = a < cutoff  # NaN -> False
    if not plug[-1]:
        return float(H)
    notplug = np.flatnonzero(~plug)
    if notplug.size == 0:
        return float(off * dl)
    ls = notplug[-1] + 1  # first of the final run of plug-like differences
    y_prev, y_here = (ls - 1 + off) * dl, (ls + off) * dl
    hi, lo = a[ls - 1], a[ls]
    if not np.isfinite(hi) or hi == lo:
        return float(y_here)
    return float(y_prev + (hi - cutoff) / (hi - lo) * (y_here - y_prev))


def plug_scalars(V, H, dl, cutoffs=DEFAULT_CUTOFFS, difference_at="boundary",
                 H_plug=None) -> dict:
    """Scalars (SI) from a layer velocity profile V (n_layers,) and flow height H (m).

    ``difference_at`` and ``H_plug`` (m; None: H): the definitions of Y_c and H_c the paper
    leaves open (module docstring)."""
    difference_offset(difference_at)
    V = np.asarray(V, float)
    top = float(H) if H_plug is None else float(H_plug)
    out = {}
    if not np.isfinite(H):
        ls = -1
    else:
        ls = min(surface_layer(H, dl), V.size - 1)
    out["u_max"] = float(V[ls - 1]) if ls >= 1 else float("nan")
    dvv = relative_velocity_step(V)[:max(ls - 1, 0)]
    for c in cutoffs:
        if ls >= 3:
            yc = plug_position(dvv, dl, c, H, difference_at)
        else:
            yc = float("nan")
        out[f"Y_c_{c:g}"] = yc
        if not np.isfinite(yc):
            out[f"H_c_{c:g}"] = float("nan")
        elif yc == H:  # no plug
            out[f"H_c_{c:g}"] = 0.0
        else:
            out[f"H_c_{c:g}"] = max(top - yc, 0.0)
    out["u_slip"] = float(V[0]) if V.size else float("nan")
    out["gdot_b"] = float((V[1] - V[0]) / dl) if V.size >= 2 else float("nan")
    with np.errstate(invalid="ignore", divide="ignore"):
        out["lambda_slip"] = float(out["u_slip"] / out["gdot_b"]) if out["gdot_b"] else float("nan")
    return out


class PlugAnalysis:
    """ΔV/V profile, Y_c and H_c for several cutoffs, u_max (module docstring for the rules).

    ``compute(V, H, dl)`` takes SI arrays (e.g. from :class:`.profiles.LayerProfiles`) and the
    length unit d; ``compute_frames(frames)`` runs the layer profiles first. Properties (paper
    units): ``dV_over_V`` (n_layers − 1,), ``y_dV_star`` (positions of the differences / d),
    ``Y_c_star`` and ``H_c_star`` (dicts cutoff → value), ``u_max_star``.
    """

    def __init__(self, cutoffs=DEFAULT_CUTOFFS, difference_at="boundary"):
        self.cutoffs = tuple(cutoffs)
        self.difference_at = difference_at
        self._offset = difference_offset(difference_at)
        self._s = None

    def compute(self, V, H, dl, d=None, velocity_unit=1.0):
        d = dl if d is None else d
        self._dvv = relative_velocity_step(V)
        self._y = (np.arange(self._dvv.size) + self._offset) * dl / d
        self._s = plug_scalars(V, H, dl, self.cutoffs, self.difference_at)
        self._d, self._vu = d, velocity_unit
        return self

    def compute_frames(self, frames):
        from .profiles import LayerProfiles
        p = LayerProfiles(contacts=False).compute(frames).profile
        return self.compute(p["V"], p["H"], frames.d_mean, frames.d_mean,
                            frames.units.velocity)

    dV_over_V = property(lambda self: self._dvv)
    y_dV_star = property(lambda self: self._y)
    Y_c_star = property(lambda self: {c: self._s[f"Y_c_{c:g}"] / self._d for c in self.cutoffs})
    H_c_star = property(lambda self: {c: self._s[f"H_c_{c:g}"] / self._d for c in self.cutoffs})
    u_max_star = property(lambda self: self._s["u_max"] / self._vu)


class BottomSlip:
    """u_slip = V_0 (bottom layer), γ̇_b = (V_1 − V_0)/dl, λ_slip = u_slip/γ̇_b.

    ``compute(frames)``; properties ``u_slip_star`` (/√(gd)), ``gdot_b_star`` (/√(g/d)),
    ``lambda_slip_star`` (/d)."""

    def compute(self, frames):
        from .profiles import LayerProfiles
        p = LayerProfiles(contacts=False).compute(frames).profile
        s = plug_scalars(p["V"], p["H"], frames.d_mean, ())
        u = frames.units
        self.u_slip_star = s["u_slip"] / u.velocity
        self.gdot_b_star = s["gdot_b"] / u.shear_rate
        self.lambda_slip_star = s["lambda_slip"] / u.length
        return self
