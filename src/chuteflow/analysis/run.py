"""All per-run measurements of a steady window, every scalar with a block-bootstrap error.

:class:`RunAnalysis` combines :mod:`.profiles`, :mod:`.plug`, :mod:`.surface` and
:mod:`.contacts`. Every scalar is a function of frame-averaged per-frame sums (layer counts, Σvx,
disk–strip areas, contact and surface sums), so a bootstrap replicate re-evaluates it with
frame multiplicities from a circular moving-block resample (:mod:`chuteflow.stats`).

Block length: one block length per run, b = ceil(block_factor · τ_max), where τ_max is the largest
integrated autocorrelation time among the per-frame series that the scalars are built from:
V_l(t) of every layer below the surface layer, the per-frame flow height H(t), Z(t), Z_c(t) and the
per-frame mean square of η. Since each scalar is a smooth function of these inputs its own
correlation time does not exceed τ_max, so the blocks are longer than the autocorrelation time of
every scalar's time series. Fewer than ``min_frames`` frames, or fewer than ``min_blocks`` blocks,
raises ValueError.

Scalar names (paper units, see :class:`.frames.Units`): ``H_star``, ``phi_bulk``,
``u_max_star``, ``Yc_star_<c>``, ``Hc_star_<c>``, ``Hc_over_H_<c>`` (c = 0.01, 0.007, 0.005),
``u_slip_star``, ``gdot_b_star``, ``lambda_slip_star``, ``I_mid`` (I at y/H = 0.5, linear
interpolation between layer centres), ``sigma_eta_star``, ``l_x_star``, ``Z``, ``Zc``,
``Z_bonded``, with ``<name>_err`` the bootstrap standard error; ``Z_std``, ``Zc_std`` are the
time standard deviations (the paper's error bars).
"""
from __future__ import annotations


import numpy as np

from .. import stats as bs
from .contacts import Coordination
from .frames import Frames
from .plug import (DEFAULT_CUTOFFS, difference_offset, plug_scalars, relative_velocity_step,
                   surface_layer)
from .profiles import (accumulate_layers, flow_height, inertial_number, normalise_profile,
                       packed_depth, profile_from_accumulators, shear_rate)
from .surface import SurfaceRoughness

__all__ = ["RunAnalysis"]


def _interp_at(x, y, x0):
    ok = np.isfinite(y)
    if ok.sum() < 2 or not np.isfinite(x0):
        return float("nan")
    return float(np.interp(x0, x[ok], y[ok], left=np.nan, right=np.nan))


class RunAnalysis:
    """Per-run scalars with errors and the profiles table.

    Parameters
    ----------
    cutoffs : ΔV/V cutoffs for Y_c, H_c.
    min_frames, min_blocks : too-short-window guards (ValueError).
    n_boot, seed, block_factor : bootstrap settings (numpy Generator seeded with ``seed``).
    block_length : force a block length (frames) instead of choosing it.
    surface, contacts : switch off the surface / contact measurements.
    coordination : keyword arguments for :class:`.contacts.Coordination` (``glued``: how a
        contact with the glued bottom counts in Z; ``adhesive``: which contacts Z_c counts).
    plug : the definitions of Y_c and H_c the paper leaves open (:mod:`.plug`):
        ``difference_at`` ("boundary", default, or "lower_centre": where a layer difference
        ΔV/V is placed) and ``height`` ("flow", default: H_c = H − Y_c with H the flow height of
        the φ profile; "packing": with the packing's height, the run file's ``height``).

    After :meth:`compute`: ``scalars`` (dict), ``profiles`` (dict of (n_layers,) arrays, paper
    units), ``meta`` (window, block length, τ_int, conventions), ``surface`` (the
    :class:`.surface.SurfaceRoughness`), ``coordination``.
    """

    #: scalars without an error: the spread of Z and Z_c over frames, and the window's drift
    #: (chuteflow.stats.half_drift of the mean velocity, and of the surface grains' rms η per
    #: frame: relative change between the halves, and the same in units of its standard
    #: error). A roughness that drifts across the window (|sigma_drift_sigma| > 2) has not
    #: forgotten the window's start, and the bootstrap error of sigma_eta_star, which assumes a
    #: stationary window, understates its uncertainty (docs/results.md, "The free surface",
    #: on sigma's error bar in short windows)
    DIAGNOSTIC_SCALARS = ("Z_std", "Zc_std", "V_half_change", "V_drift_sigma",
                          "sigma_half_change", "sigma_drift_sigma")

    @staticmethod
    def scalar_names(cutoffs=DEFAULT_CUTOFFS) -> list:
        """Names of the scalars that :meth:`compute` gives with an error (``<name>_err``)."""
        names = ["H_star", "phi_bulk", "u_max_star", "u_slip_star", "gdot_b_star",
                 "lambda_slip_star", "I_mid", "sigma_eta_star", "l_x_star", "Z", "Zc",
                 "Z_bonded"]
        for c in cutoffs:
            names += [f"Yc_star_{c:g}", f"Hc_star_{c:g}", f"Hc_over_H_{c:g}"]
        return names

    def __init__(self, cutoffs=DEFAULT_CUTOFFS, min_frames=20, min_blocks=3, n_boot=400,
                 seed=12345, block_factor=5.0, block_length=None, surface=True, contacts=True,
                 coordination=None, plug=None, dl=None, origin=None):
        self.cutoffs = tuple(cutoffs)
        self.min_frames, self.min_blocks = int(min_frames), int(min_blocks)
        self.n_boot, self.seed, self.block_factor = int(n_boot), int(seed), float(block_factor)
        self.block_length = block_length
        self.do_surface, self.do_contacts = surface, contacts
        self.coordination_kw = dict(coordination or {})
        Coordination(**self.coordination_kw)  # a bad convention is refused here, by name
        plug = dict(plug or {})
        unknown = set(plug) - {"difference_at", "height"}
        if unknown:
            raise ValueError(f"plug: unknown keys {sorted(unknown)} (difference_at, height)")
        self.difference_at = plug.get("difference_at", "boundary")
        difference_offset(self.difference_at)  # a bad position is refused here, by name
        self.plug_height = plug.get("height", "flow")
        if self.plug_height not in ("flow", "packing"):
            raise ValueError(f"plug height must be 'flow' or 'packing', got {self.plug_height!r}")
        self.dl, self.origin = dl, origin

    # --------------------------------------------------------------------------------------
    def _profile_scalars(self, cnt, svx, area, frames, dl):
        """Scalars (paper units) from frame-averaged count, Σvx, area (nl,)."""
        u = frames.units
        with np.errstate(invalid="ignore", divide="ignore"):
            V = np.where(cnt > 0, svx / cnt, np.nan)
        phi = area / (frames.L * dl)
        H, phib = flow_height(phi, dl)
        H_plug = None
        if self.plug_height == "packing":
            if "height" not in frames.attrs:
                raise ValueError("plug height 'packing' needs the run file's attribute 'height'")
            H_plug = float(frames.attrs["height"])
        s = plug_scalars(V, H, dl, self.cutoffs, self.difference_at, H_plug)
        out = {"H_star": H / u.length, "phi_bulk": phib, "u_max_star": s["u_max"] / u.velocity,
               "u_slip_star": s["u_slip"] / u.velocity, "gdot_b_star": s["gdot_b"] / u.shear_rate,
               "lambda_slip_star": s["lambda_slip"] / u.length}
        for c in self.cutoffs:
            out[f"Yc_star_{c:g}"] = s[f"Y_c_{c:g}"] / u.length
            out[f"Hc_star_{c:g}"] = s[f"H_c_{c:g}"] / u.length
            out[f"Hc_over_H_{c:g}"] = s[f"H_c_{c:g}"] / H
        yc = (np.arange(V.size) + 0.5) * dl
        I = inertial_number(shear_rate(V, dl), packed_depth(phi, dl), frames)
        out["I_mid"] = _interp_at(yc, I, 0.5 * H)
        return out

    def compute(self, frames: Frames):
        F = frames.n_frames
        if F < self.min_frames:
            raise ValueError(f"steady window too short: {F} frames < min_frames={self.min_frames}")
        u = frames.units
        acc = accumulate_layers(frames, self.dl, self.origin,
                                contacts=self.do_contacts and frames.has_contacts)
        dl = acc.dl
        self.accumulators = acc
        prof = profile_from_accumulators(acc, frames)
        H = prof["H"]
        # --- per-frame driver series for the block length
        drivers = []
        ls = surface_layer(H, dl) if np.isfinite(H) else acc.n_layers
        with np.errstate(invalid="ignore", divide="ignore"):
            Vt = np.where(acc.count > 0, acc.svx / acc.count, np.nan)
        for l in range(max(0, min(ls, acc.n_layers))):
            if np.mean(acc.count[:, l] > 0) >= 0.9:
                drivers.append(Vt[:, l])
        phit = acc.area / (frames.L * dl)
        Ht = np.array([flow_height(p, dl)[0] for p in phit])
        drivers.append(Ht)
        surf = coord = None
        if self.do_contacts and frames.has_contacts:
            coord = Coordination(**self.coordination_kw).compute(frames)
            drivers += [coord.Z_t, coord.Zc_t]
        if self.do_surface:
            surf = SurfaceRoughness().compute(frames)
            drivers.append(surf.roughness_t)
        if self.block_length is None:
            b, tau = bs.choose_block_length(drivers, self.block_factor)
        else:
            b = int(self.block_length)
            tau = max(bs.integrated_autocorr_time(s) for s in drivers)
        bs.check_window(F, b, self.min_frames, self.min_blocks, tau)
        self.surface, self.coordination = surf, coord

        # --- point estimates
        w0 = np.full(F, 1.0 / F)
        sc = self._profile_scalars(w0 @ acc.count, w0 @ acc.svx, w0 @ acc.area, frames, dl)
        if surf is not None:
            sc["sigma_eta_star"] = surf.sigma_star
            sc["l_x_star"] = surf.l_x_star
        if coord is not None:
            sc.update(Z=coord.Z, Zc=coord.Zc, Z_bonded=float(coord.Z_bonded_t.mean()))

        # --- bootstrap replicates
        W = bs.block_weights(F, b, self.n_boot, np.random.default_rng(self.seed)) / F
        C, S, A = W @ acc.count, W @ acc.svx, W @ acc.area
        reps = {k: np.empty(self.n_boot) for k in sc}
        for k in range(self.n_boot):
            r = self._profile_scalars(C[k], S[k], A[k], frames, dl)
            if surf is not None:
                r.update(surf.weighted_scalars(W[k]))
            for n in reps:
                if n in r:
                    reps[n][k] = r[n]
        if coord is not None:
            reps["Z"], reps["Zc"] = W @ coord.Z_t, W @ coord.Zc_t
            reps["Z_bonded"] = W @ coord.Z_bonded_t
        out = {}
        for n, v in sc.items():
            out[n] = float(v)
            rv = reps[n][np.isfinite(reps[n])]
            out[f"{n}_err"] = float(np.std(rv, ddof=1)) if rv.size > 1 else float("nan")
        if coord is not None:
            out["Z_std"], out["Zc_std"] = coord.Z_std, coord.Zc_std
        # stationarity of the window: the drift of the mean velocity V(t) between its halves
        with np.errstate(invalid="ignore", divide="ignore"):
            V_t = acc.svx.sum(axis=1) / acc.count.sum(axis=1) / u.velocity
        out["V_half_change"], out["V_drift_sigma"] = bs.half_drift(V_t)
        if surf is not None:
            with np.errstate(invalid="ignore"):
                out["sigma_half_change"], out["sigma_drift_sigma"] = bs.half_drift(
                    np.sqrt(surf.roughness_t))
        else:
            out["sigma_half_change"] = out["sigma_drift_sigma"] = float("nan")
        self.scalars = out

        # --- profiles (paper units) with per-layer bootstrap errors of V and phi
        p = normalise_profile({k: v for k, v in prof.items() if np.ndim(v) == 1}, u)
        with np.errstate(invalid="ignore", divide="ignore"):
            Vrep = np.where(C > 0, S / C, np.nan) / u.velocity
        nfin = np.isfinite(Vrep).sum(0)
        p["V_star_err"] = np.full(Vrep.shape[1], np.nan)
        okc = nfin > 1
        p["V_star_err"][okc] = np.nanstd(Vrep[:, okc], axis=0, ddof=1)
        p["phi_err"] = np.std(A / (frames.L * dl), axis=0, ddof=1)
        dvv = relative_velocity_step(prof["V"])
        p["dV_over_V"] = np.append(dvv, np.nan)
        p["y_over_H"] = prof["y"] / H
        self.profiles = p

        Ht_unit = u.time(H) if np.isfinite(H) and H > 0 else float("nan")
        self.meta = dict(
            n_frames=F, t_start_s=float(frames.time[0]), t_end_s=float(frames.time[-1]),
            t_start_star=float(frames.time[0] / Ht_unit), t_end_star=float(frames.time[-1] / Ht_unit),
            duration_star=float((frames.time[-1] - frames.time[0]) / Ht_unit),
            block_length_frames=int(b), tau_int_frames=float(tau),
            tau_int_star=float(tau * np.median(np.diff(frames.time)) / Ht_unit) if F > 1 else None,
            n_blocks=int(F // b), n_boot=self.n_boot, seed=self.seed,
            block_factor=self.block_factor, layer_origin_m=acc.origin, layer_thickness_m=dl,
            cutoffs=list(self.cutoffs),
            conventions=dict(plug_difference_at=self.difference_at, plug_height=self.plug_height,
                             z_glued=self.coordination_kw.get("glued", "per_grain"),
                             zc_adhesive=self.coordination_kw.get("adhesive", "tensile")),
            units=dict(length_m=u.length, velocity_m_s=u.velocity, shear_rate_1_s=u.shear_rate,
                       stress_N_m2=u.stress, mass_kg_m=u.mass, time_s=Ht_unit),
        )
        return self
