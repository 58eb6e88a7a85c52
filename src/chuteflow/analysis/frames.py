"""The recorded frames of one run, as plain numpy arrays, and the paper's normalisations.

A :class:`Frames` holds the steady window of one run (``docs/run-format.md``, format version 1):

================  ===============  =====  ==================================================
field             shape            unit   meaning
================  ===============  =====  ==================================================
``x``, ``y``      (F, n_free)      m      free-grain centres; x wrapped into [0, L)
``vx``, ``vy``    (F, n_free)      m/s    free-grain velocities
``radius``        (n_free,)        m      free-grain radii
``x_fixed``...    (n_fixed,)       m      glued grains: ``x_fixed``, ``y_fixed``, ``r_fixed``
``time``          (F,)             s      frame times
``offset``        (F+1,)           –      contacts of frame f are rows offset[f]..offset[f+1]-1
``i``, ``j``      (M,)             –      grain indices, i < j; j >= n_free is a glued grain
``fn``, ``ft``    (M,)             N/m    normal / tangential force on i from j (fn > 0 compressive)
``nx``, ``ny``    (M,)             –      unit normal from j to i
``bonded``        (M,)             bool   adhesive bond active
================  ===============  =====  ==================================================

plus the scalars ``L`` (m), ``g`` (m/s²), ``d_mean`` (m), ``theta`` (rad) and ``rho`` (kg/m³, the
grains' density, as in the engine and the run file: a disk's mass per unit depth is ρπr², kg/m;
without it the stresses, which need it, are NaN).

Geometry (from the run format): x along the incline (downhill positive, periodic with period L),
y normal to it, y = 0 the base line on which the glued grains sit. Gravity g(sin θ, −cos θ).

Normalisations used by every analysis (the paper's):

* lengths / d, with d = ``d_mean`` the mean grain diameter;
* velocities / √(g d); shear rates / √(g/d);
* stresses / (m g / d) with the 2D mean grain mass m = ρ π d² / 4 (per unit depth), i.e. the
  stress unit is ρ g π d / 4 (the paper gives no ρ; every quantity it reports is normalised, so
  chuteflow uses the 2D mass and any consistent density);
* times / √(H/g) with H the measured flow height (see :mod:`chuteflow.analysis.profiles`).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["Frames", "Units", "file_sha256", "check_run_identity"]


_FRAME_DATASETS = ("x", "y", "vx", "vy")
_CONTACT_DATASETS = ("i", "j", "fn", "ft", "nx", "ny", "bonded")
_REQUIRED_ATTRS = ("n_free", "L", "g", "d_mean", "theta_deg", "rho")


def _validate_structure(f, path, contacts: bool = True) -> None:
    """Check an open run file against docs/run-format.md (what :class:`Frames` reads): the
    attributes, the datasets and their shapes. A ValueError names the file, the dataset or
    attribute, and what is wrong."""
    fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode()
    if fmt is not None and fmt != "chuteflow-run":
        raise ValueError(f"{path}: format attribute is {fmt!r}, not 'chuteflow-run'")
    ver = int(f.attrs.get("format_version", 1))
    if ver != 1:
        raise ValueError(f"{path}: run format version {ver} is not supported (need 1)")
    for k in _REQUIRED_ATTRS:
        if k not in f.attrs:
            raise ValueError(f"{path}: attribute '{k}' is missing (run format v1)")
    n_free = int(f.attrs["n_free"])

    def need(name):
        if name not in f:
            raise ValueError(f"{path}: dataset '{name}' is missing (run format v1)")
        return f[name]

    n_frames = need("frames/time").shape[0]
    for k in _FRAME_DATASETS:
        shape = need(f"frames/{k}").shape
        if shape != (n_frames, n_free):
            raise ValueError(f"{path}: dataset 'frames/{k}' has shape {shape}, expected "
                             f"({n_frames}, {n_free}) (frames × free grains)")
    n_grains = need("grains/radius").shape[0]
    for k in ("fixed", "x0", "y0"):
        if need(f"grains/{k}").shape != (n_grains,):
            raise ValueError(f"{path}: dataset 'grains/{k}' has shape {f['grains/' + k].shape}, "
                             f"expected ({n_grains},) like grains/radius")
    if contacts:
        off = need("contacts/offset")
        if off.shape != (n_frames + 1,):
            raise ValueError(f"{path}: dataset 'contacts/offset' has shape {off.shape}, "
                             f"expected ({n_frames + 1},) (frames + 1)")
        n_rows = int(off[-1])
        for k in _CONTACT_DATASETS:
            shape = need(f"contacts/{k}").shape
            if shape != (n_rows,):
                raise ValueError(f"{path}: dataset 'contacts/{k}' has shape {shape}, expected "
                                 f"({n_rows},) (contacts/offset[-1])")


def check_run_identity(path, theta_deg: float, bog: float, e: float | None = None,
                       rel: float = 1e-9) -> dict:
    """Refuse a run file that is not the run it stands for (a file copied into another run's
    slot): its attributes ``theta_deg`` (deg), ``bog`` and, when given, ``e_n`` must match.

    Returns the file's attributes (str values decoded). Raises ValueError naming the file, the
    attribute, the file's value and the expected one.
    """
    import h5py

    with h5py.File(path, "r") as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    expected = {"theta_deg": theta_deg, "bog": bog}
    if e is not None:
        expected["e_n"] = e
    for key, want in expected.items():
        if key not in attrs:
            raise ValueError(f"{path}: the run file has no attribute '{key}'")
        have = float(attrs[key])
        if not math.isclose(have, float(want), rel_tol=rel, abs_tol=rel):
            raise ValueError(f"{path}: this run file has {key} = {have:g}, but the run it "
                             f"stands for has {key} = {float(want):g} (a file of another run?)")
    return attrs


def file_sha256(path) -> str:
    """sha256 hex digest of a file's bytes (provenance of a measurement)."""
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


@dataclasses.dataclass(frozen=True)
class Units:
    """The paper's units for one run (SI values of the unit of each dimension)."""

    d: float
    g: float
    rho: float

    @property
    def length(self) -> float:
        """d (m)."""
        return self.d

    @property
    def velocity(self) -> float:
        """√(g d) (m/s)."""
        return math.sqrt(self.g * self.d)

    @property
    def shear_rate(self) -> float:
        """√(g/d) (1/s)."""
        return math.sqrt(self.g / self.d)

    @property
    def mass(self) -> float:
        """m = ρ π d²/4 (kg/m, per unit depth; ρ in kg/m³)."""
        return self.rho * math.pi * self.d ** 2 / 4.0

    @property
    def stress(self) -> float:
        """m g / d (N/m², i.e. force per unit length per unit depth)."""
        return self.mass * self.g / self.d

    def time(self, H: float) -> float:
        """√(H/g) (s) for a flow height H (m)."""
        return math.sqrt(H / self.g)


def _as(a, dtype=float):
    return np.ascontiguousarray(np.asarray(a, dtype=dtype))


@dataclasses.dataclass
class Frames:
    """Frames of the steady window of one run (all SI). See the module docstring."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    radius: np.ndarray
    x_fixed: np.ndarray
    y_fixed: np.ndarray
    r_fixed: np.ndarray
    L: float
    time: np.ndarray
    g: float
    d_mean: float
    theta: float
    rho: float = float("nan")
    offset: np.ndarray | None = None
    i: np.ndarray | None = None
    j: np.ndarray | None = None
    fn: np.ndarray | None = None
    ft: np.ndarray | None = None
    nx: np.ndarray | None = None
    ny: np.ndarray | None = None
    bonded: np.ndarray | None = None
    source: str | None = None
    attrs: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        for name in ("x", "y", "vx", "vy"):
            setattr(self, name, np.atleast_2d(_as(getattr(self, name))))
        self.radius = _as(self.radius)
        self.x_fixed, self.y_fixed, self.r_fixed = (_as(self.x_fixed), _as(self.y_fixed),
                                                    _as(self.r_fixed))
        self.time = _as(self.time)
        self.L, self.g, self.d_mean = float(self.L), float(self.g), float(self.d_mean)
        self.theta, self.rho = float(self.theta), float(self.rho)
        F, n = self.x.shape
        for name in ("y", "vx", "vy"):
            if getattr(self, name).shape != (F, n):
                raise ValueError(f"Frames.{name} has shape {getattr(self, name).shape}, "
                                 f"expected {(F, n)} like Frames.x")
        if self.radius.shape != (n,):
            raise ValueError(f"Frames.radius has shape {self.radius.shape}, expected {(n,)}")
        if not (self.x_fixed.shape == self.y_fixed.shape == self.r_fixed.shape):
            raise ValueError("glued-grain arrays x_fixed, y_fixed, r_fixed differ in shape")
        if self.time.shape != (F,):
            raise ValueError(f"Frames.time has shape {self.time.shape}, expected {(F,)}")
        if self.offset is not None:
            self.offset = _as(self.offset, np.int64)
            if self.offset.shape != (F + 1,):
                raise ValueError(f"contacts offset has shape {self.offset.shape}, "
                                 f"expected {(F + 1,)}")
            M = int(self.offset[-1] - self.offset[0])
            self.offset = self.offset - self.offset[0]
            self.i = _as(self.i, np.int64)
            self.j = _as(self.j, np.int64)
            for name in ("fn", "ft", "nx", "ny"):
                setattr(self, name, _as(getattr(self, name)))
            self.bonded = (np.zeros(M, bool) if self.bonded is None
                           else _as(self.bonded, bool))
            for name in ("i", "j", "fn", "ft", "nx", "ny", "bonded"):
                if getattr(self, name).shape != (M,):
                    raise ValueError(f"contacts {name} has shape {getattr(self, name).shape}, "
                                     f"expected {(M,)} (offset[-1] - offset[0])")
            if M and (self.i.min() < 0 or self.i.max() >= n):
                raise ValueError("contact index i must be a free grain (0 <= i < n_free)")
            if M and (self.j.min() < 0 or self.j.max() >= n + self.n_fixed):
                raise ValueError("contact index j out of range")

    # ----------------------------------------------------------------- sizes and units
    @property
    def n_frames(self) -> int:
        return self.x.shape[0]

    @property
    def n_free(self) -> int:
        return self.x.shape[1]

    @property
    def n_fixed(self) -> int:
        return self.r_fixed.shape[0]

    @property
    def has_contacts(self) -> bool:
        return self.offset is not None

    @property
    def units(self) -> Units:
        return Units(d=self.d_mean, g=self.g, rho=self.rho)

    @property
    def contact_frame(self) -> np.ndarray:
        """(M,) frame index of every contact row."""
        if not self.has_contacts:
            raise ValueError("these frames carry no contact arrays")
        return np.repeat(np.arange(self.n_frames), np.diff(self.offset))

    def window(self, t_min=None, t_max=None) -> "Frames":
        """A copy restricted to frames with t_min <= time <= t_max (a contiguous window)."""
        sel = np.ones(self.n_frames, bool)
        if t_min is not None:
            sel &= self.time >= t_min
        if t_max is not None:
            sel &= self.time <= t_max
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            raise ValueError(f"no frame in the window [{t_min}, {t_max}] "
                             f"(times {self.time[0]:.6g} .. {self.time[-1]:.6g} s)")
        f0, f1 = int(idx[0]), int(idx[-1]) + 1
        kw = {k.name: getattr(self, k.name) for k in dataclasses.fields(self)}
        for name in ("x", "y", "vx", "vy"):
            kw[name] = kw[name][f0:f1]
        kw["time"] = self.time[f0:f1]
        if self.has_contacts:
            r0, r1 = int(self.offset[f0]), int(self.offset[f1])
            kw["offset"] = self.offset[f0:f1 + 1] - r0
            for name in ("i", "j", "fn", "ft", "nx", "ny", "bonded"):
                kw[name] = kw[name][r0:r1]
        kw["attrs"] = dict(self.attrs, window_t_min=float(self.time[f0]),
                           window_t_max=float(self.time[f1 - 1]))
        return Frames(**kw)

    # ----------------------------------------------------------------- reader
    @classmethod
    def from_h5(cls, path, t_min=None, t_max=None, contacts=True) -> "Frames":
        """Read a run file (docs/run-format.md, version 1) read-only, keeping the frames with
        ``t_min <= time <= t_max`` (seconds; None = unbounded). Only the selected frames and
        their contact rows are read from disk."""
        import h5py

        from .health import RunFileError

        path = Path(path)
        try:
            with h5py.File(path, "r") as f:
                _validate_structure(f, path, contacts)
                return cls._read(f, path, t_min, t_max, contacts)
        except OSError as exc:  # an unreadable file, or an HDF5 checksum that fails
            raise RunFileError(f"{path}: cannot read the run file: {exc}") from exc

    @classmethod
    def _read(cls, f, path, t_min, t_max, contacts) -> "Frames":
        a = f.attrs
        n_free = int(a["n_free"])
        time = f["frames/time"][()]
        sel = np.ones(time.shape, bool)
        if t_min is not None:
            sel &= time >= t_min
        if t_max is not None:
            sel &= time <= t_max
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            raise ValueError(f"{path}: no frame in the window [{t_min}, {t_max}] "
                             f"(times {time.min() if time.size else 'none'} .. "
                             f"{time.max() if time.size else 'none'} s)")
        f0, f1 = int(idx[0]), int(idx[-1]) + 1
        radius = f["grains/radius"][()]
        fixed = f["grains/fixed"][()].astype(bool)
        x0, y0 = f["grains/x0"][()], f["grains/y0"][()]
        if fixed[:n_free].any() or not fixed[n_free:].all():
            raise ValueError(f"{path}: grains/fixed must be False for the first n_free={n_free} "
                             "grains and True for the rest (run format v1)")
        kw = dict(
            x=f["frames/x"][f0:f1], y=f["frames/y"][f0:f1],
            vx=f["frames/vx"][f0:f1], vy=f["frames/vy"][f0:f1],
            radius=radius[:n_free], x_fixed=x0[n_free:], y_fixed=y0[n_free:],
            r_fixed=radius[n_free:],
            L=float(a["L"]), time=time[f0:f1], g=float(a["g"]), d_mean=float(a["d_mean"]),
            theta=math.radians(float(a["theta_deg"])), rho=float(a["rho"]),
            source=str(path),
        )
        if contacts:
            off = f["contacts/offset"][f0:f1 + 1].astype(np.int64)
            r0, r1 = int(off[0]), int(off[-1])
            kw["offset"] = off - r0
            for name in ("i", "j", "fn", "ft", "nx", "ny", "bonded"):
                kw[name] = f[f"contacts/{name}"][r0:r1]
        attrs = {}
        for k, v in a.items():
            if isinstance(v, bytes):
                v = v.decode()
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, (str, int, float, bool)):
                attrs[k] = v
        attrs["window_t_min"] = float(time[f0])
        attrs["window_t_max"] = float(time[f1 - 1])
        attrs["n_frames_in_file"] = int(time.size)
        kw["attrs"] = attrs
        return cls(**kw)

    def config(self) -> dict:
        """The run's configuration (``config_json`` attribute), or {} if absent."""
        s = self.attrs.get("config_json")
        return json.loads(s) if s else {}
