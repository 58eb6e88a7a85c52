"""Synthetic inputs with known answers for the analysis tests (helpers; a few self-checks)."""
from __future__ import annotations

import json
import math

import numpy as np

from chuteflow.analysis.frames import Frames

D = 5e-3  # grain diameter (m)
G = 9.8


def ar1(n, rho, rng, sigma=1.0, shape=()):
    """AR(1) series along axis 0 with stationary std ``sigma``."""
    e = rng.standard_normal((n,) + tuple(shape)) * sigma * math.sqrt(1 - rho * rho)
    x = np.empty_like(e)
    x[0] = rng.standard_normal(tuple(shape)) * sigma
    for t in range(1, n):
        x[t] = rho * x[t - 1] + e[t]
    return x


def eq10_profile(y_over_H, K1, K2, uslip_over_sqrt_gH):
    """Eq. (10): u/√(gH) below the plug, constant (u_max) above y = H (1 − K2/K1)."""
    s = 1.0 - np.minimum(y_over_H, 1.0 - K2 / K1)
    return (2.0 / 3.0) * K1 * (1 - s ** 1.5) - 2 * K2 * (1 - s ** 0.5) + uslip_over_sqrt_gH


def square_lattice(n_cols, n_rows, F=30, d=D, theta_deg=20.0, rho=2000.0, vx_of_y=None,
                   noise=0.0, rho_t=0.0, seed=0, with_bottom=True):
    """Square lattice of equal disks (diameter d) on a row of glued disks sitting on y = 0.

    Glued centres at y = d/2 (so the layer origin, mean of y+r, is y0 = d); free rows at
    y0 + (l + 1/2) d, l = 0..n_rows-1, so row l fills layer l exactly. vx = vx_of_y(y - y0)
    plus AR(1)-in-time Gaussian noise of std ``noise`` (m/s)."""
    rng = np.random.default_rng(seed)
    L = n_cols * d
    xc = (np.arange(n_cols) + 0.5) * d
    y0 = d
    X, Y = np.meshgrid(xc, y0 + (np.arange(n_rows) + 0.5) * d)  # (rows, cols)
    x = np.broadcast_to(X.ravel(), (F, X.size)).copy()
    y = np.broadcast_to(Y.ravel(), (F, X.size)).copy()
    vx = np.zeros_like(x)
    if vx_of_y is not None:
        vx += vx_of_y(y - y0)
    if noise:
        vx += ar1(F, rho_t, rng, noise, (X.size,))
    vy = np.zeros_like(x)
    n = X.size
    fr = dict(x=x, y=y, vx=vx, vy=vy, radius=np.full(n, d / 2),
              x_fixed=xc if with_bottom else np.zeros(0),
              y_fixed=np.full(n_cols, d / 2) if with_bottom else np.zeros(0),
              r_fixed=np.full(n_cols, d / 2) if with_bottom else np.zeros(0),
              L=L, time=np.arange(F) * 0.1, g=G, d_mean=d, theta=math.radians(theta_deg),
              rho=rho)
    return fr


def static_column_contacts(n_cols, n_rows, F, d=D, theta_deg=20.0, rho=2000.0):
    """Contacts of the square lattice of :func:`square_lattice` in static equilibrium under
    gravity g (sin θ, −cos θ): each vertical contact carries the weight of the column above it
    (normal) and its downhill pull (tangential). Grain index = row * n_cols + col; glued grain
    of column c has index n_free + c. Returns contact arrays in the run-file convention."""
    th = math.radians(theta_deg)
    m = rho * math.pi * (d / 2) ** 2
    n = n_cols * n_rows
    ii, jj, fn, ft, nx, ny = [], [], [], [], [], []
    for row in range(n_rows):
        above = n_rows - row  # grains at rows >= row in the column
        for c in range(n_cols):
            up = row * n_cols + c
            low = (row - 1) * n_cols + c if row > 0 else n + c
            # force on the upper grain from the lower one
            Fx, Fy = -m * G * math.sin(th) * above, m * G * math.cos(th) * above
            a, b, Fa = (up, low, (Fx, Fy)) if up < low else (low, up, (-Fx, -Fy))
            # n from b to a
            nvec = (0.0, 1.0) if a == up else (0.0, -1.0)
            t = (-nvec[1], nvec[0])
            ii.append(a); jj.append(b); nx.append(nvec[0]); ny.append(nvec[1])
            fn.append(Fa[0] * nvec[0] + Fa[1] * nvec[1])
            ft.append(Fa[0] * t[0] + Fa[1] * t[1])
    M = len(ii)
    rep = lambda a, dt=float: np.tile(np.asarray(a, dt), F)
    return dict(offset=np.arange(F + 1) * M, i=rep(ii, np.int64), j=rep(jj, np.int64),
                fn=rep(fn), ft=rep(ft), nx=rep(nx), ny=rep(ny), bonded=np.zeros(F * M, bool))


def gp_surface_frames(n_cols=200, F=400, sigma=0.5, ell=3.0, depth_rows=3, d=D, seed=1,
                      kernel="exp"):
    """Columns of touching grains whose top grain sits at h(x_k) drawn from a periodic
    stationary Gaussian process (std ``sigma`` d, correlation length ``ell`` d), independent
    frames. Returns (frames kwargs, covariance matrix of h in d²)."""
    rng = np.random.default_rng(seed)
    L = n_cols * d
    xk = (np.arange(n_cols) + 0.5)
    r = np.abs(xk[:, None] - xk[None, :])
    r = np.minimum(r, n_cols - r)
    C = sigma ** 2 * (np.exp(-r / ell) if kernel == "exp" else np.exp(-0.5 * (r / ell) ** 2))
    w, U = np.linalg.eigh(C)
    A = U * np.sqrt(np.clip(w, 0, None))
    h = (rng.standard_normal((F, n_cols)) @ A.T) + 20.0  # d units
    ys = [h - k for k in range(depth_rows + 1)]
    y = np.concatenate(ys, axis=1) * d
    x = np.tile(xk * d, (F, depth_rows + 1))
    n = x.shape[1]
    fr = dict(x=x, y=y, vx=np.zeros_like(x), vy=np.zeros_like(x), radius=np.full(n, d / 2),
              x_fixed=np.zeros(0), y_fixed=np.zeros(0), r_fixed=np.zeros(0), L=L,
              time=np.arange(F) * 0.1, g=G, d_mean=d, theta=math.radians(20), rho=2000.0)
    return fr, C


def write_run_h5(path, frames_kwargs, contacts=None, regime="steady", bog=0.0,
                 n_steps_per_frame=500, dt=2e-4):
    """Tiny writer of docs/run-format.md (version 1) for reader tests."""
    import h5py

    fk = frames_kwargs
    F, n = fk["x"].shape
    nfix = len(fk["r_fixed"])
    rho = fk.get("rho", 2000.0)
    radius = np.concatenate([fk["radius"], fk["r_fixed"]])
    cfg = {"theta_deg": math.degrees(fk["theta"]), "bog": bog}
    with h5py.File(path, "w") as f:
        a = f.attrs
        a["format"] = "chuteflow-run"
        a["format_version"] = 1
        a["chuteflow_version"] = "0.1.0"
        a["config_json"] = json.dumps(cfg, sort_keys=True)
        a["config_hash"] = "0" * 64
        a["units_json"] = json.dumps({"time": "s"})
        a["n_free"], a["n_fixed"], a["L"] = n, nfix, fk["L"]
        a["theta_deg"], a["bog"], a["d_mean"], a["g"], a["rho"] = (
            math.degrees(fk["theta"]), bog, fk["d_mean"], fk["g"], rho)
        a["dt"], a["record_every"] = dt, n_steps_per_frame
        a["regime"], a["regime_reason"] = regime, "synthetic"
        # the free-surface height of the first frame (docs/run-format.md: H of √(H/g))
        a["height"] = float(np.max(fk["y"][0] + fk["radius"]))
        a["stopped_early"], a["stop_reason"], a["n_steps_done"] = False, "", F * n_steps_per_frame
        g = f.create_group("grains")
        g["radius"] = radius
        g["mass"] = rho * np.pi * radius ** 2
        g["fixed"] = np.arange(n + nfix) >= n
        g["x0"] = np.concatenate([fk["x"][0], fk["x_fixed"]])
        g["y0"] = np.concatenate([fk["y"][0], fk["y_fixed"]])
        fr = f.create_group("frames")
        fr["time"] = fk["time"]
        fr["step"] = np.arange(F) * n_steps_per_frame
        for k in ("x", "y", "vx", "vy"):
            fr.create_dataset(k, data=fk[k], chunks=True, compression="gzip")
        fr["angle"] = np.zeros((F, n))
        fr["omega"] = np.zeros((F, n))
        c = f.create_group("contacts")
        if contacts is None:
            contacts = dict(offset=np.zeros(F + 1, np.int64), i=np.zeros(0, np.int64),
                            j=np.zeros(0, np.int64), fn=np.zeros(0), ft=np.zeros(0),
                            nx=np.zeros(0), ny=np.zeros(0), bonded=np.zeros(0, bool))
        for k in ("offset", "i", "j", "fn", "ft", "nx", "ny", "bonded"):
            c[k] = contacts[k]
        c["gap"] = np.zeros(len(contacts["i"]))
        dg = f.create_group("diagnostics")
        dg["kinetic_energy"] = np.zeros(F * n_steps_per_frame)


def make_frames(**kw) -> Frames:
    return Frames(**kw)


def test_helpers_static_column_equilibrium():
    """The analytic static-column forces balance gravity on every free grain."""
    n_cols, n_rows, F = 3, 5, 1
    c = static_column_contacts(n_cols, n_rows, F)
    n = n_cols * n_rows
    m = 2000.0 * math.pi * (D / 2) ** 2
    th = math.radians(20.0)
    fx = c["fn"] * c["nx"] - c["ft"] * c["ny"]
    fy = c["fn"] * c["ny"] + c["ft"] * c["nx"]
    tot = np.zeros((n, 2))
    np.add.at(tot, c["i"], np.c_[fx, fy])
    free = c["j"] < n
    np.add.at(tot, c["j"][free], -np.c_[fx, fy][free])
    tot += m * G * np.array([math.sin(th), -math.cos(th)])
    assert np.allclose(tot, 0.0, atol=1e-12 * m * G * n_rows)
