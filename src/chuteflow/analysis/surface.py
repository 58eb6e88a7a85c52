"""Free-surface roughness (Sec. IV B): surface grains, η (eq. 15), its PDF and σ, K(r) (eq. 16), l_x.

Surface rule ("visible from above")
-----------------------------------
In each frame a free grain i is a surface grain when the vertical half-line above its centre
meets no other grain whose centre is higher: there is no j with y_j > y_i and
|x_j − x_i|_periodic < r_j. This picks the grains seen from above, is insensitive to
polydispersity and to bin placement, and handles overhangs. It is evaluated on an x grid of
spacing d/16: E(x) = max{y_j : |x − x_j| < r_j} and i is a surface grain when E at the grid
point nearest x_i equals y_i. Only grains within ``depth`` (default 4 d) of the highest grain of
their d-wide column take part (a speed-up: a surface grain at the bottom of a hole narrower
than a grain and deeper than 4 d is missed).

Detached grains (in flight): a free grain whose surface is farther than ``detach_gap``
(default 0.25 d) from every other free grain in the frame neither counts as a surface grain nor
hides the grains below it. The rule uses positions, not the contact list: in contact dynamics a
grain of a fast collisional layer often carries no force at the instant of a frame (Z ≈ 1.2 at
Bo_g = 0, θ = 24° on the quick preset), and a contact-based rule then let grains deep in the
layer pass for surface grains. ``detach_gap=None`` keeps every grain.

Measurements
------------
* h(x_i, t) = y_i of the surface grains (centres); h̄(t) their mean in frame t;
  η_i(t) = h(x_i, t) − h̄(t) (eq. 15), pooled over the window.
* σ: the maximum-likelihood Gaussian of the pooled η (:func:`gaussian_fit`, scipy.stats.norm.fit's
  arithmetic; the fitted mean is η̄ ≈ 0).
* K(r) (eq. 16) at r = k·d, k = 0 … floor(L/(2d)): Σ_t Σ_{i<j} η_i η_j Π / Σ_t Σ_{i<j} Π with
  Π = 1 when |r − r_ij| < d/2 and r_ij = |x_i − x_j| the periodic (minimum-image) horizontal
  distance of the two surface grains in the same frame.
* l_x: the first r ≥ 1d at which K(r)/K(1d) falls below 0.1, linearly interpolated between
  the bracketing grid points; NaN if it never does.

All outputs in units of d.
"""
from __future__ import annotations

import math

import numpy as np

from ..engine.space import minimum_image_array
from .frames import Frames

__all__ = ["surface_grains", "SurfaceRoughness", "correlation_length"]


def attached_grains(frames: Frames, gap: float) -> np.ndarray:
    """(F, n_free) bool: the grain has another free grain within a surface gap ``gap`` (m)."""
    from scipy.spatial import cKDTree

    F, n = frames.n_frames, frames.n_free
    out = np.zeros((F, n), bool)
    if n < 2:
        return out
    L, r = frames.L, frames.radius
    reach = 2.0 * r.max() + gap
    for f in range(F):
        x = np.mod(frames.x[f], L)
        y = frames.y[f] - frames.y[f].min()
        tree = cKDTree(np.c_[x, y], boxsize=[L, 4.0 * (y.max() + L + reach)])
        p = tree.query_pairs(reach, output_type="ndarray")
        if len(p) == 0:
            continue
        i, j = p[:, 0], p[:, 1]
        dx = minimum_image_array(x[i] - x[j], L)
        close = np.hypot(dx, y[i] - y[j]) - r[i] - r[j] < gap
        out[f, i[close]] = True
        out[f, j[close]] = True
    return out


def surface_grains(frames: Frames, detach_gap: float | None = 0.25, depth: float = 4.0,
                   grid: float = 1.0 / 16, chunk: int = 64) -> np.ndarray:
    """(F, n_free) bool mask of the surface grains (module docstring for the rule).
    ``detach_gap``, ``depth`` and ``grid`` are in units of d."""
    F, n = frames.n_frames, frames.n_free
    d, L = frames.d_mean, frames.L
    r = frames.radius
    attached = np.ones((F, n), bool)
    if detach_gap is not None:
        attached = attached_grains(frames, detach_gap * d)
    nb = max(1, int(round(L / d)))
    dx = L / max(1, int(math.ceil(L / (grid * d))))
    ng = int(round(L / dx))
    kmax = int(math.ceil(2 * r.max() / dx)) + 2 if n else 1
    mask = np.zeros((F, n), bool)
    for f0 in range(0, F, chunk):
        f1 = min(F, f0 + chunk)
        nf = f1 - f0
        x = np.mod(frames.x[f0:f1], L)
        y = frames.y[f0:f1]
        att = attached[f0:f1]
        ya = np.where(att, y, -np.inf)
        b = np.minimum((x / L * nb).astype(np.int64), nb - 1)
        col = np.full(nf * nb, -np.inf)
        fb = (np.arange(nf)[:, None] * nb + b)
        np.maximum.at(col, fb.ravel(), ya.ravel())
        cand = att & (y >= col[fb] - depth * d)
        fi, gi = np.nonzero(cand)
        xc, yc, rc = x[fi, gi], y[fi, gi], r[gi]
        g0 = np.ceil((xc - rc) / dx).astype(np.int64)
        pts = g0[:, None] + np.arange(kmax)[None, :]
        cover = np.abs(pts * dx - xc[:, None]) < rc[:, None]
        env = np.full(nf * ng, -np.inf)
        flat = (fi[:, None] * ng + np.mod(pts, ng))
        np.maximum.at(env, flat[cover], np.broadcast_to(yc[:, None], pts.shape)[cover])
        gself = np.mod(np.rint(xc / dx).astype(np.int64), ng)
        vis = env[fi * ng + gself] <= yc
        mask[f0 + fi[vis], gi[vis]] = True
    return mask


def correlation_length(r, K, threshold: float = 0.1, ref_index: int = 1) -> float:
    """First r > r[ref_index] where K/K[ref_index] drops below ``threshold`` (linear
    interpolation); NaN if it never does or K[ref_index] is not positive."""
    r, K = np.asarray(r, float), np.asarray(K, float)
    if K.size <= ref_index + 1 or not (K[ref_index] > 0):
        return float("nan")
    q = K / K[ref_index]
    below = np.flatnonzero(q[ref_index + 1:] < threshold)
    if below.size == 0:
        return float("nan")
    k = ref_index + 1 + below[0]
    if not np.isfinite(q[k - 1]) or not np.isfinite(q[k]):
        return float("nan")
    return float(r[k - 1] + (q[k - 1] - threshold) / (q[k - 1] - q[k]) * (r[k] - r[k - 1]))


def gaussian_fit(values) -> tuple[float, float]:
    """The maximum-likelihood Gaussian of a sample: (mean, σ) with σ² = mean((x − mean)²), i.e.
    the population standard deviation (ddof = 0). The same arithmetic, operation for
    operation, as scipy.stats.norm.fit (scipy 1.17), which it replaces so that the per-run
    analysis does not import scipy.stats (~1.2 s of one core per job). Values in d."""
    data = np.asarray(values)
    if not np.isfinite(data).all():
        raise ValueError("The data contains non-finite values.")
    loc = data.mean()
    return float(loc), float(np.sqrt(((data - loc) ** 2).mean()))


def gaussian_density(x, mean: float, sigma: float) -> np.ndarray:
    """The Gaussian probability density of mean ``mean`` and standard deviation ``sigma`` > 0
    at x (the arithmetic of scipy.stats.norm.pdf: exp(−z²/2)/√(2π)/σ with z = (x − mean)/σ)."""
    z = (np.asarray(x, dtype=float) - mean) / sigma
    return np.exp(-z ** 2 / 2.0) / np.sqrt(2 * np.pi) / sigma


class SurfaceRoughness:
    """Surface grains, η, σ, K(r), l_x of a steady window (module docstring for conventions).

    Parameters: ``detach_gap`` (d; grains farther from every other are in flight), ``depth``
    (d), ``pdf_bins``.

    Properties after :meth:`compute` (units of d): ``mask`` (F, n_free) bool; ``eta_star``
    (pooled η of all surface grains); ``eta_mean_star``, ``sigma_star`` (Gaussian fit);
    ``pdf`` -> (bin centres, density, fitted Gaussian density); ``r_star`` (n_r,);
    ``K_star2`` (K / d², n_r), ``K_norm`` (K/K(1d)); ``l_x_star``; ``n_surface`` (F,) surface
    grains per frame. Per-frame sums for resampling: ``frame_sums`` dict with ``N``, ``S1``,
    ``S2`` (F,) and ``KS``, ``KN`` (F, n_r).
    """

    def __init__(self, detach_gap=0.25, depth=4.0, pdf_bins=41, chunk=64):
        self.detach_gap, self.depth, self.pdf_bins, self.chunk = (detach_gap, depth,
                                                                       pdf_bins, chunk)

    def compute(self, frames: Frames):
        d, L = frames.d_mean, frames.L
        F = frames.n_frames
        m = surface_grains(frames, self.detach_gap, self.depth, chunk=self.chunk)
        self.mask = m
        ns = m.sum(axis=1)
        self.n_surface = ns
        h = np.where(m, frames.y / d, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            hbar = h.sum(axis=1) / ns
        eta = np.where(m, frames.y / d - hbar[:, None], 0.0)
        self.eta_star = eta[m]
        if self.eta_star.size < 2:
            raise ValueError("fewer than two surface grains in the window: no roughness")
        self.eta_mean_star, self.sigma_star = gaussian_fit(self.eta_star)
        nr = int(math.floor(L / (2 * d))) + 1
        self.r_star = np.arange(nr, dtype=float)
        KS = np.zeros((F, nr))
        KN = np.zeros((F, nr))
        nmax = int(ns.max())
        # compact each frame's surface grains into the first ns[f] slots
        order = np.argsort(~m, axis=1, kind="stable")[:, :nmax]
        valid = np.arange(nmax)[None, :] < ns[:, None]
        xs = np.take_along_axis(np.mod(frames.x, L) / d, order, 1)
        es = np.take_along_axis(eta, order, 1)
        Ld = L / d
        iu, ju = np.triu_indices(nmax, 1)
        step = max(1, int(4e6 // max(1, iu.size)))
        for f0 in range(0, F, step):
            f1 = min(F, f0 + step)
            nf = f1 - f0
            dxp = np.abs(minimum_image_array(xs[f0:f1, iu] - xs[f0:f1, ju], Ld))
            ok = valid[f0:f1, iu] & valid[f0:f1, ju]
            k = np.rint(dxp).astype(np.int64)
            ok &= (np.abs(dxp - k) < 0.5) & (k < nr)
            prod = es[f0:f1, iu] * es[f0:f1, ju]
            fidx = (np.arange(nf)[:, None] * nr + k)[ok]
            KS[f0:f1] = np.bincount(fidx, prod[ok], nf * nr).reshape(nf, nr)
            KN[f0:f1] = np.bincount(fidx, None, nf * nr).reshape(nf, nr)
        self.frame_sums = dict(N=ns.astype(float), S1=eta.sum(axis=1), S2=(eta * eta).sum(axis=1),
                               KS=KS, KN=KN)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.K_star2 = KS.sum(0) / KN.sum(0)
            self.K_norm = self.K_star2 / self.K_star2[1] if nr > 1 else self.K_star2
        self.l_x_star = correlation_length(self.r_star, self.K_star2)
        return self

    @property
    def pdf(self):
        """(bin centres, histogram density, Gaussian density of the fit) of η/d."""
        e = self.eta_star
        lim = max(4 * self.sigma_star, float(np.abs(e).max())) or 1.0  # flat surface: η ≡ 0
        dens, edges = np.histogram(e, bins=self.pdf_bins, range=(-lim, lim), density=True)
        c = 0.5 * (edges[1:] + edges[:-1])
        if not self.sigma_star > 0:  # a delta distribution has no Gaussian density
            return c, dens, np.full_like(c, np.nan)
        return c, dens, gaussian_density(c, self.eta_mean_star, self.sigma_star)

    #: names of the scalars :meth:`weighted_scalars` gives, as in RunAnalysis.scalars (units d)
    SCALARS = ("sigma_eta_star", "l_x_star")

    def weighted_scalars(self, w) -> dict:
        """σ/d and l_x/d (keys SCALARS) of the window with frame weights w (F,), Σ w = 1
        (a bootstrap replicate; uniform weights give ``sigma_star`` of the pooled moments)."""
        S = self.frame_sums
        N, S1, S2 = w @ S["N"], w @ S["S1"], w @ S["S2"]
        mu = S1 / N
        sig = math.sqrt(max(S2 / N - mu * mu, 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            K = (w @ S["KS"]) / (w @ S["KN"])
        return dict(zip(self.SCALARS, (sig, correlation_length(np.arange(K.size), K))))

    @property
    def roughness_t(self) -> np.ndarray:
        """(F,) mean square η/d² of each frame's surface grains (the driver series of the
        bootstrap block length)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.frame_sums["S2"] / self.frame_sums["N"]

    @property
    def pairs_per_distance(self) -> np.ndarray:
        """(n_r,) number of surface-grain pairs behind each K(r) value, over the window."""
        return self.frame_sums["KN"].sum(0)
