"""Packings: free grains deposited under reduced gravity onto a rough bottom of glued grains.

One packing per geometry (:class:`~chuteflow.config.GeometryConfig`), stored in an HDF5 file and
reused by every run on that geometry. SI units throughout.

Construction
------------
1. Bottom: glued grains with diameters uniform in [d_min, d_max] (or all d: ``bottom:
   monodisperse``), laid side by side on the line
   y = 0 (centre of grain j at y = r_j) until their diameters add up to ≈ length_d · d; the box
   length L is exactly the sum of their diameters, so the bottom is periodic without a gap.
2. Free grains, diameters uniform in [d_min, d_max], on a regular hexagonal mesh of spacing
   lattice_spacing_factor · d_max above the bottom (no initial overlap).
3. Deposition with the contact-dynamics engine (μ of the run's default contact law, no adhesion,
   no restitution), gravity g · deposit_gravity_factor normal to the bottom, until the largest grain
   speed is below deposit_rest_velocity_star · √(g d) (checked every 100 steps).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass

import h5py
import numpy as np

from .. import __version__
from ..config import ContactLawConfig, GeometryConfig, SolverConfig, geometry_from_dict
from .scene import ContactDynamics, Scene

PACKING_FORMAT = "chuteflow-packing"
GRAIN_FIELDS = ("x", "y", "radius", "fixed")


def grains_sha256(arrays) -> str:
    """sha256 over the bytes of the packing's grain arrays (x, y, radius, fixed, in that
    order, each as written: float64, bool): stored as the attribute ``grains_sha256``."""
    h = hashlib.sha256()
    for name in GRAIN_FIELDS:
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(a.tobytes())
    return h.hexdigest()


@dataclass
class Packing:
    """A deposited packing. Arrays (N,) in m; grains 0 … n_free−1 free, then the glued bottom."""

    geometry: GeometryConfig
    x: np.ndarray
    y: np.ndarray
    radius: np.ndarray
    n_free: int
    box_length: float
    height: float  # flow height H (m) of the deposit, see surface_height

    @property
    def n_fixed(self) -> int:
        return len(self.x) - self.n_free

    def scene(self) -> Scene:
        return Scene(self.x.copy(), self.y.copy(), self.radius.copy(), self.n_free,
                     self.box_length, rho=self.geometry.rho)


def bottom_grains(geom: GeometryConfig, rng: np.random.Generator):
    """Glued bottom grains: (x, y, radius, L). L (m) is the sum of their diameters."""
    target = geom.length_d * geom.d_mean
    if geom.bottom == "monodisperse":  # the paper's: all of diameter d
        diam = np.full(max(3, int(round(geom.length_d))), geom.d_mean)
    else:
        diam = []
        total = 0.0
        while total < target - 0.5 * geom.d_mean or len(diam) < 3:
            dd = rng.uniform(geom.d_min, geom.d_max)
            diam.append(dd)
            total += dd
        diam = np.array(diam)
    box_length = float(diam.sum())
    x = np.cumsum(diam) - 0.5 * diam
    r = 0.5 * diam
    return x % box_length, r.copy(), r, box_length


def hexagonal_lattice(n: int, box_length: float, spacing: float, y0: float):
    """n sites of a hexagonal mesh of the given spacing (m), rows from y0 (m) upwards."""
    ncol = int(box_length // spacing)
    if ncol < 1:
        raise ValueError("the box is narrower than one lattice spacing")
    dx = box_length / ncol
    dy = spacing * math.sqrt(3.0) / 2.0
    k = np.arange(n)
    row, col = k // ncol, k % ncol
    x = (col + 0.5 * (row % 2) + 0.25) * dx
    y = y0 + row * dy
    return x % box_length, y


def surface_height(x, y, radius, n_free, box_length, d_mean):
    """Flow height H (m): the mean over x-bins of width d of the highest free-grain top, minus
    the mean top of the glued grains."""
    nb = max(int(box_length // d_mean), 1)
    b = np.minimum((x[:n_free] / box_length * nb).astype(int), nb - 1)
    top = np.full(nb, -np.inf)
    np.maximum.at(top, b, y[:n_free] + radius[:n_free])
    top = top[np.isfinite(top)]
    base = np.mean(y[n_free:] + radius[n_free:]) if n_free < len(x) else 0.0
    return float(np.mean(top) - base)


def make_packing(geom: GeometryConfig, progress: bool = False) -> Packing:
    """Build and deposit the packing of a geometry (see the module docstring)."""
    rng = np.random.default_rng(geom.seed)
    bx, by, br, box_length = bottom_grains(geom, rng)
    rf = 0.5 * rng.uniform(geom.d_min, geom.d_max, size=geom.n_free)
    spacing = geom.lattice_spacing_factor * geom.d_max
    fx, fy = hexagonal_lattice(geom.n_free, box_length, spacing, 2.0 * geom.d_max + 0.5 * spacing)
    scene = Scene(np.concatenate([fx, bx]), np.concatenate([fy, by]), np.concatenate([rf, br]),
                  geom.n_free, box_length, rho=geom.rho)
    engine = ContactDynamics(
        scene, (0.0, -geom.g * geom.deposit_gravity_factor), geom.deposit_dt,
        # the deposition keeps the reference solver, so that a geometry (and its hash) names
        # one packing whatever the run's solver
        ContactLawConfig(), SolverConfig(tol=geom.deposit_solver_tol, method="nlgs"),
        d_ref=geom.d_mean,
        g_abs=geom.g)
    v_rest = geom.deposit_rest_velocity_star * math.sqrt(geom.g * geom.d_mean)
    chunk = 100
    steps = 0
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=geom.deposit_max_steps, desc="deposit", unit="step")
    while steps < geom.deposit_max_steps:
        n = min(chunk, geom.deposit_max_steps - steps)
        engine.step(n)
        steps += n
        if bar is not None:
            bar.update(n)
        vmax = float(np.max(np.hypot(scene.vx[:geom.n_free], scene.vy[:geom.n_free])))
        if steps >= 2 * chunk and vmax < v_rest:
            break
    if bar is not None:
        bar.close()
    h = surface_height(scene.x, scene.y, scene.radius, geom.n_free, box_length, geom.d_mean)
    return Packing(geom, scene.x.copy(), scene.y.copy(), scene.radius.copy(), geom.n_free,
                   box_length, h)


def write_packing(packing: Packing, path: str | os.PathLike) -> None:
    """Write atomically (``path.tmp`` then rename; an interrupted write leaves no ``.tmp``).
    Every grain dataset carries a Fletcher32 checksum, and the attribute ``grains_sha256``
    (:func:`grains_sha256`) the sha256 of them all, which :func:`read_packing` checks."""
    path = os.fspath(path)
    tmp = path + ".tmp"
    try:
        _write_packing(packing, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def _write_packing(packing: Packing, tmp: str) -> None:
    arrays = {"x": np.asarray(packing.x, dtype=np.float64),
              "y": np.asarray(packing.y, dtype=np.float64),
              "radius": np.asarray(packing.radius, dtype=np.float64),
              "fixed": np.arange(len(packing.x)) >= packing.n_free}
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = PACKING_FORMAT
        f.attrs["format_version"] = 1
        f.attrs["chuteflow_version"] = __version__
        f.attrs["geometry_json"] = json.dumps(packing.geometry.to_dict(), sort_keys=True)
        f.attrs["geometry_hash"] = packing.geometry.hash()
        f.attrs["n_free"] = packing.n_free
        f.attrs["n_fixed"] = packing.n_fixed
        f.attrs["L"] = packing.box_length
        f.attrs["height"] = packing.height
        f.attrs["units_json"] = json.dumps({"x": "m", "y": "m", "radius": "m", "L": "m",
                                            "height": "m"})
        f.attrs["grains_sha256"] = grains_sha256(arrays)
        g = f.create_group("grains")
        for name in GRAIN_FIELDS:
            g.create_dataset(name, data=arrays[name], chunks=True, fletcher32=True)


def read_packing(path: str | os.PathLike, expect: GeometryConfig | None = None) -> Packing:
    """Read a packing; if ``expect`` is given, refuse one of another geometry (ValueError).

    A file that cannot be opened or read (truncated, a chunk failing its Fletcher32 checksum),
    or whose grains do not match its ``grains_sha256``, is a ValueError naming the file (and the
    dataset) and what to do. Packings written before the checksum existed have no
    ``grains_sha256`` and are read as they are."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"packing {path} cannot be opened ({exc}): it is damaged or "
                         f"truncated; rebuild it (delete it and rerun `chuteflow pack` or the "
                         f"workflow's packing rule)") from None
    with f:
        if f.attrs.get("format") != PACKING_FORMAT:
            raise ValueError(f"{path} is not a chuteflow packing file")
        geom = geometry_from_dict(json.loads(f.attrs["geometry_json"]))
        if expect is not None and geom.hash() != expect.hash():
            diff = {k: (v, expect.to_dict()[k]) for k, v in geom.to_dict().items()
                    if expect.to_dict()[k] != v}
            raise ValueError(
                f"packing {path} was built for another geometry; differing parameters "
                f"(file, expected): {diff}")
        arrays = {}
        for name in GRAIN_FIELDS:
            try:
                arrays[name] = f[f"grains/{name}"][()]
            except (OSError, KeyError) as exc:
                raise ValueError(f"packing {path}: dataset 'grains/{name}' cannot be read "
                                 f"({exc}); rebuild the packing (delete it and rerun)") from None
        stored = f.attrs.get("grains_sha256")
        if stored is not None and grains_sha256(arrays) != stored:
            raise ValueError(f"packing {path}: its grains (grains/x, y, radius, fixed) do not "
                             f"match their checksum (attribute grains_sha256): the file was "
                             f"changed after it was written; rebuild the packing (delete it "
                             f"and rerun)")
        return Packing(geom, arrays["x"], arrays["y"], arrays["radius"],
                       int(f.attrs["n_free"]), float(f.attrs["L"]), float(f.attrs["height"]))
