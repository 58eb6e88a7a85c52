"""Layer profiles of a steady window: V(y), φ(y), γ̇(y), P(y), τ(y), I(y), the flow height H.

Layers
------
The bed is cut into layers of thickness ``dl`` (default d = ``d_mean``). **Origin**: y is
measured from y₀ = mean over the glued grains of (y_j + r_j), the mean height of the tops of
the bottom-roughness grains (y₀ ≈ d for glued grains sitting on the base line). Layer l spans
y₀ + l·dl ≤ y < y₀ + (l+1)·dl and its centre is y_l = (l + 1/2)·dl (reported relative to y₀).
A free grain whose centre lies below y₀ (in a pocket of the roughness) is counted in layer 0,
so layer 0 is "y/d ≤ 1" of Sec. V E.

Profiles (time averages over the frames passed in)
--------------------------------------------------
* ``n_samples[l]``: number of (grain, frame) samples with the grain centre in layer l.
* ``V[l]``: pooled mean of vx over those samples (m/s).
* ``phi[l]``: area fraction, Σ over free grains of the exact area of the disk inside the layer
  strip (circular-segment formula), divided by L·dl and averaged over frames. Glued grains are
  not counted (φ is the flowing material's area fraction).
* ``gdot[l]``: ∂V/∂y by central differences (one-sided at the ends), 1/s.
* ``P_over[l]``, ``tau_over[l]``: overburden, eq. (2) with the measured φ,
  P(y) = ρ g cos θ ∫_y^∞ φ dy′, τ(y) = ρ g sin θ ∫_y^∞ φ dy′, evaluated at layer centres with φ
  constant within a layer: ∫_{y_l}^∞ φ = dl (φ_l/2 + Σ_{k>l} φ_k).
* Love–Weber stress per layer (compression positive), σ_αβ = (1/(L dl)) [Σ_c f_α ℓ_β s_{c,l} +
  Σ_p m_p δv_α δv_β], where f is the force on grain i from grain j (fn n + ft t, n from j to i,
  t = (−n_y, n_x)), ℓ = x_i − x_j the branch vector (minimum image in x), and s_{c,l} the
  fraction of the branch vector's y-extent lying in layer l (**branch vectors are split over the
  layers they cross**; a horizontal branch goes wholly to its layer). The kinetic part sums over
  grains with centre in the layer, with δv the velocity relative to the layer's mass-weighted
  window-mean velocity and m_p = ρ π r_p². ``P_lw = σ_yy`` and ``tau_lw = −σ_xy`` are the normal and
  shear tractions on planes parallel to the incline (the P and τ of eq. 2, sign chosen so that
  τ > 0 for a downhill flow); σ is not symmetrised.
* ``I[l] = d γ̇ / √(P_over/ρ)`` (eq. 4) with the overburden pressure.

Flow height H
-------------
H (relative to y₀) is where φ(y), linearly interpolated between layer centres, last falls below
φ_bulk/2 going upward. φ_bulk is the mean of φ over the layers whose centres lie in
[0.25 H, 0.75 H]; H and φ_bulk are found by fixed-point iteration started from the top of the
layers with φ > max(φ)/2.

Normalised (``*_star``) outputs use the units of :class:`chuteflow.analysis.frames.Units`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..engine.space import minimum_image_array
from .frames import Frames

__all__ = ["LayerProfiles", "layer_origin", "disk_strip_area", "LayerAccumulators",
           "accumulate_layers", "profile_from_accumulators", "flow_height", "shear_rate",
           "packed_depth", "inertial_number"]


def layer_origin(frames: Frames) -> float:
    """y₀ (m): mean of y_j + r_j over the glued grains (0 if there are none)."""
    if frames.n_fixed == 0:
        return 0.0
    return float(np.mean(frames.y_fixed + frames.r_fixed))


def _below(s, r):
    """Area of a disk of radius r below the line at signed offset s from its centre."""
    u = np.clip(s / r, -1.0, 1.0)
    return r * r * (u * np.sqrt(1.0 - u * u) + np.arcsin(u) + 0.5 * np.pi)


def disk_strip_area(yc, r, a, b):
    """Exact area of the disk (centre height yc, radius r) inside the strip a ≤ y < b."""
    return _below(b - yc, r) - _below(a - yc, r)


@dataclasses.dataclass
class LayerAccumulators:
    """Per-frame per-layer sums, all (F, nl) unless stated. Units SI."""

    origin: float
    dl: float
    count: np.ndarray
    svx: np.ndarray
    svy: np.ndarray
    area: np.ndarray
    m: np.ndarray
    mvx: np.ndarray
    mvy: np.ndarray
    mvxx: np.ndarray
    mvxy: np.ndarray
    mvyy: np.ndarray
    sc: np.ndarray | None  # (F, nl, 4): Σ f_x ℓ_x, f_x ℓ_y, f_y ℓ_x, f_y ℓ_y (N·m/m)

    @property
    def n_layers(self) -> int:
        return self.count.shape[1]

    @property
    def n_frames(self) -> int:
        return self.count.shape[0]


def accumulate_layers(frames: Frames, dl: float | None = None, origin: float | None = None,
                      n_layers: int | None = None, contacts: bool = True,
                      chunk: int = 64) -> LayerAccumulators:
    """Per-frame layer sums (vectorised; frames processed in chunks of ``chunk``)."""
    dl = float(frames.d_mean if dl is None else dl)
    y0 = layer_origin(frames) if origin is None else float(origin)
    F, n = frames.n_frames, frames.n_free
    r = frames.radius
    rmax = float(r.max()) if n else 0.0
    if n_layers is None:
        top = float(np.max(frames.y + r[None, :])) if n else y0
        n_layers = int(math.ceil(max(top - y0, 0.0) / dl)) + 2
    nl = int(n_layers)
    K = int(math.ceil(2 * rmax / dl)) + 1
    shape = (F, nl)
    out = {k: np.zeros(shape) for k in ("count", "svx", "svy", "area", "m", "mvx", "mvy",
                                        "mvxx", "mvxy", "mvyy")}
    mass = frames.rho * np.pi * r * r
    for f0 in range(0, F, chunk):
        f1 = min(F, f0 + chunk)
        nf = f1 - f0
        y = frames.y[f0:f1]
        vx, vy = frames.vx[f0:f1], frames.vy[f0:f1]
        base = (np.arange(nf) * nl)[:, None]
        lay = np.clip(np.floor((y - y0) / dl).astype(np.int64), 0, None)
        ok = lay < nl
        idx = (base + np.minimum(lay, nl - 1))[ok]
        size = nf * nl
        mm = np.broadcast_to(mass, y.shape)[ok]
        vxo, vyo = vx[ok], vy[ok]
        for key, wts in (("count", None), ("svx", vxo), ("svy", vyo), ("m", mm),
                         ("mvx", mm * vxo), ("mvy", mm * vyo), ("mvxx", mm * vxo * vxo),
                         ("mvxy", mm * vxo * vyo), ("mvyy", mm * vyo * vyo)):
            out[key][f0:f1] = np.bincount(idx, wts, size).reshape(nf, nl)
        # exact disk-strip areas over the (at most K) layers each disk touches
        k0 = np.floor((y - r[None, :] - y0) / dl).astype(np.int64)
        acc = np.zeros(size)
        rr = np.broadcast_to(r, y.shape)
        for m in range(K):
            k = k0 + m
            a = y0 + k * dl
            ar = disk_strip_area(y, rr, a, a + dl)
            good = (k >= 0) & (k < nl) & (ar > 0)
            acc += np.bincount((base + np.clip(k, 0, nl - 1))[good], ar[good], size)
        out["area"][f0:f1] = acc.reshape(nf, nl)
    sc = None
    if contacts and frames.has_contacts:
        sc = _contact_sums(frames, y0, dl, nl, chunk)
    return LayerAccumulators(origin=y0, dl=dl, sc=sc, **out)


def contact_geometry(frames: Frames, rows: slice | None = None):
    """Force on i (fx, fy) and branch vector ℓ = x_i − x_j (minimum image) with the y of both
    centres, for the contact rows ``rows`` (default all). Returns (cf, fx, fy, lx, ly, yi, yj)."""
    rows = slice(0, int(frames.offset[-1])) if rows is None else rows
    cf = frames.contact_frame[rows]
    i, j = frames.i[rows], frames.j[rows]
    n = frames.n_free
    fn, ft, nx, ny = frames.fn[rows], frames.ft[rows], frames.nx[rows], frames.ny[rows]
    fx = fn * nx - ft * ny
    fy = fn * ny + ft * nx
    xi, yi = frames.x[cf, i], frames.y[cf, i]
    glued = j >= n
    jf = np.where(glued, 0, j)
    jg = np.where(glued, j - n, 0)
    if frames.n_fixed:
        xj = np.where(glued, frames.x_fixed[jg], frames.x[cf, jf])
        yj = np.where(glued, frames.y_fixed[jg], frames.y[cf, jf])
    else:
        xj, yj = frames.x[cf, jf], frames.y[cf, jf]
    lx = minimum_image_array(xi - xj, frames.L)
    ly = yi - yj
    return cf, fx, fy, lx, ly, yi, yj


def _contact_sums(frames, y0, dl, nl, chunk):
    F = frames.n_frames
    sc = np.zeros((F, nl, 4))
    off = frames.offset
    rmax = max(float(frames.radius.max()), float(frames.r_fixed.max()) if frames.n_fixed else 0.0)
    K = int(math.ceil(2 * rmax / dl)) + 2
    for f0 in range(0, F, chunk):
        f1 = min(F, f0 + chunk)
        rows = slice(int(off[f0]), int(off[f1]))
        if rows.stop == rows.start:
            continue
        cf, fx, fy, lx, ly, yi, yj = contact_geometry(frames, rows)
        lo = np.minimum(yi, yj) - y0
        hi = np.maximum(yi, yj) - y0
        span = hi - lo
        flat = span <= 1e-12 * dl
        k0 = np.floor(lo / dl).astype(np.int64)
        prods = (fx * lx, fx * ly, fy * lx, fy * ly)
        size = (f1 - f0) * nl
        base = (cf - f0) * nl
        for m in range(K):
            k = k0 + m
            ov = np.minimum(hi, (k + 1) * dl) - np.maximum(lo, k * dl)
            frac = np.where(flat, 1.0 if m == 0 else 0.0,
                            np.clip(ov, 0.0, None) / np.where(flat, 1.0, span))
            good = (k >= 0) & (k < nl) & (frac > 0)
            idx = (base + np.clip(k, 0, nl - 1))[good]
            for c in range(4):
                sc[f0:f1, :, c] += np.bincount(idx, prods[c][good] * frac[good],
                                               size).reshape(f1 - f0, nl)
    return sc


def flow_height(phi, dl, n_iter: int = 5):
    """(H, φ_bulk) from a layer φ profile (H relative to the origin, same unit as dl).
    See the module docstring for the rule."""
    phi = np.nan_to_num(np.asarray(phi, float))
    nl = phi.size
    yc = (np.arange(nl) + 0.5) * dl
    if nl == 0 or phi.max() <= 0:
        return float("nan"), float("nan")
    filled = np.flatnonzero(phi > 0.5 * phi.max())
    H = (filled[-1] + 1) * dl
    phib = float("nan")
    for _ in range(n_iter):
        mid = (yc >= 0.25 * H) & (yc <= 0.75 * H)
        if not mid.any():
            mid = yc <= H
        phib = float(phi[mid].mean())
        half = 0.5 * phib
        above = np.flatnonzero(phi >= half)
        if above.size == 0:
            break
        k = above[-1]
        if k >= nl - 1:
            Hn = nl * dl
        else:
            Hn = yc[k] + (phi[k] - half) / (phi[k] - phi[k + 1]) * dl
        if abs(Hn - H) < 1e-9 * dl:
            H = Hn
            break
        H = Hn
    return float(H), phib


def shear_rate(V, dl: float) -> np.ndarray:
    """γ̇ = ∂V/∂y (1/s) of a layer profile V (m/s, layers of thickness dl m): central
    differences, one-sided at the ends; NaN for fewer than two layers."""
    V = np.asarray(V, float)
    return np.gradient(V, dl) if V.size >= 2 else np.full(V.size, np.nan)


def packed_depth(phi, dl: float) -> np.ndarray:
    """∫_y^∞ φ dy' (m) at each layer centre, the depth of grains above it: the overburden
    pressure is P = ρ g cos θ × this and τ = ρ g sin θ × this (eq. 2)."""
    phi = np.asarray(phi, float)
    return dl * (phi[::-1].cumsum()[::-1] - 0.5 * phi)


def inertial_number(gdot, depth, frames: Frames) -> np.ndarray:
    """I = d γ̇ / √(P/ρ) (eq. 4) with the overburden P = ρ g cos θ ``depth`` (packed_depth):
    I = d γ̇ / √(g cos θ depth), so ρ cancels. γ̇ in 1/s, depth in m."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return frames.d_mean * np.asarray(gdot, float) / np.sqrt(
            frames.g * math.cos(frames.theta) * np.asarray(depth, float))


def profile_from_accumulators(acc: LayerAccumulators, frames: Frames, w=None) -> dict:
    """Time-averaged profiles (SI) with frame weights w (F,), Σ w = 1 (default uniform)."""
    F, nl, dl = acc.n_frames, acc.n_layers, acc.dl
    w = np.full(F, 1.0 / F) if w is None else np.asarray(w, float)
    A = frames.L * dl
    cnt = w @ acc.count
    with np.errstate(invalid="ignore", divide="ignore"):
        V = np.where(cnt > 0, (w @ acc.svx) / cnt, np.nan)
        Vy = np.where(cnt > 0, (w @ acc.svy) / cnt, np.nan)
    phi = (w @ acc.area) / A
    yc = (np.arange(nl) + 0.5) * dl
    gdot = shear_rate(V, dl)
    cum = packed_depth(phi, dl)
    rg = frames.rho * frames.g
    P_over = rg * math.cos(frames.theta) * cum
    tau_over = rg * math.sin(frames.theta) * cum
    I = inertial_number(gdot, cum, frames)
    M = w @ acc.m
    with np.errstate(invalid="ignore", divide="ignore"):
        Mx, My = w @ acc.mvx, w @ acc.mvy
        Ms = np.where(M > 0, M, 1.0)
        kxx = (w @ acc.mvxx - Mx * Mx / Ms) / A
        kxy = (w @ acc.mvxy - Mx * My / Ms) / A
        kyy = (w @ acc.mvyy - My * My / Ms) / A
    out = dict(y=yc, n_samples=cnt * F, V=V, Vy=Vy, phi=phi, gdot=gdot, P_over=P_over,
               tau_over=tau_over, I=I, sigma_kin_xx=kxx, sigma_kin_xy=kxy, sigma_kin_yy=kyy)
    if acc.sc is not None:
        s = np.einsum("f,flc->lc", w, acc.sc) / A
        out.update(sigma_c_xx=s[:, 0], sigma_c_xy=s[:, 1], sigma_c_yx=s[:, 2],
                   sigma_c_yy=s[:, 3])
        out["P_lw"] = s[:, 3] + kyy
        out["tau_lw"] = -(s[:, 1] + kxy)
        out["sigma_xx_lw"] = s[:, 0] + kxx
    H, phib = flow_height(phi, dl)
    out["H"], out["phi_bulk"] = H, phib
    out["n_samples"] = out["n_samples"]
    return out


# names, SI -> paper unit attribute of Units
PROFILE_UNITS = {
    "y": "length", "V": "velocity", "Vy": "velocity", "gdot": "shear_rate",
    "P_over": "stress", "tau_over": "stress", "P_lw": "stress", "tau_lw": "stress",
    "sigma_xx_lw": "stress", "sigma_c_xx": "stress", "sigma_c_xy": "stress",
    "sigma_c_yx": "stress", "sigma_c_yy": "stress", "sigma_kin_xx": "stress",
    "sigma_kin_xy": "stress", "sigma_kin_yy": "stress", "H": "length",
}


def normalise_profile(prof: dict, units) -> dict:
    """Copy of a profile dict with every dimensional entry divided by its paper unit
    (keys get a ``_star`` suffix); dimensionless entries (phi, I, n_samples) are kept."""
    out = {}
    for k, v in prof.items():
        u = PROFILE_UNITS.get(k)
        if u is None:
            out[k] = v
        else:
            out[k + "_star"] = np.asarray(v) / getattr(units, u) if np.ndim(v) else v / getattr(units, u)
    return out


class LayerProfiles:
    """Time-averaged layer profiles (see the module docstring for every convention).

    Parameters
    ----------
    dl : layer thickness (m); default d = ``frames.d_mean``.
    origin : y₀ (m); default mean top of the glued grains.
    contacts : compute the Love–Weber stress when contact arrays are present.

    After :meth:`compute`, properties (arrays of shape (n_layers,), paper units):
    ``y_star`` (layer centres / d above y₀), ``V_star``, ``phi``, ``gdot_star``, ``P_star``,
    ``tau_star`` (overburden), ``P_lw_star``, ``tau_lw_star`` (Love–Weber), ``I``, ``n_samples``;
    scalars ``H_star`` and ``phi_bulk``; ``origin`` (m). ``profile`` is the SI dict.
    """

    def __init__(self, dl=None, origin=None, contacts=True):
        self._dl, self._origin, self._contacts = dl, origin, contacts
        self._p = None

    def compute(self, frames: Frames, acc: LayerAccumulators | None = None):
        if acc is None:
            acc = accumulate_layers(frames, self._dl, self._origin, contacts=self._contacts)
        self._acc, self._units = acc, frames.units
        self._p = profile_from_accumulators(acc, frames)
        self._ps = normalise_profile(self._p, self._units)
        return self

    def _get(self, k):
        if self._p is None:
            raise AttributeError("call compute(frames) first")
        return self._ps[k]

    profile = property(lambda self: dict(self._p))
    origin = property(lambda self: self._acc.origin)
    y_star = property(lambda self: self._get("y_star"))
    V_star = property(lambda self: self._get("V_star"))
    phi = property(lambda self: self._get("phi"))
    gdot_star = property(lambda self: self._get("gdot_star"))
    P_star = property(lambda self: self._get("P_over_star"))
    tau_star = property(lambda self: self._get("tau_over_star"))
    P_lw_star = property(lambda self: self._get("P_lw_star"))
    tau_lw_star = property(lambda self: self._get("tau_lw_star"))
    I = property(lambda self: self._get("I"))
    n_samples = property(lambda self: self._get("n_samples"))
    H_star = property(lambda self: self._get("H_star"))
    phi_bulk = property(lambda self: self._get("phi_bulk"))
