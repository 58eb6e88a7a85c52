"""A run: tilt a packing, integrate, record to HDF5 (docs/run-format.md), checkpoint, resume.

Crash safety and resume
-----------------------
While running, everything lives in ``<out>.parts/``: a checkpoint (``checkpoint.h5``: the full
state the next step depends on — positions, velocities, contact impulses and bonds — and the
number of steps done) and one segment file per checkpoint interval holding the frames, contacts
and per-step diagnostics recorded since the previous checkpoint. Each is written to a ``.tmp``
file and renamed, so a kill at any instant leaves either the previous or the new one. A run started
again with the same configuration and packing resumes from the last checkpoint, and — the engine
being deterministic and its contacts independent of when neighbour lists were built — produces
the same output bit for bit as an uninterrupted run. At the end the segments are assembled into
``<out>.tmp``, which is renamed to ``<out>``: a file named ``<out>`` is always complete.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass

import h5py
import numpy as np

from .. import __version__
from ..config import (ConfigError, GeometryConfig, RunConfig, check_time_step, config_hash,
                      drop_inert_solver_keys)
from .packing import Packing, read_packing
from .regime import classify, stop_reached
from .scene import ContactDynamics, set_threads
from .solver import DIAGNOSTIC_UNITS, DIAGNOSTICS

RUN_FORMAT = "chuteflow-run"
FRAME_FIELDS = ("x", "y", "angle", "vx", "vy", "omega")
CONTACT_FIELDS = ("i", "j", "fn", "ft", "nx", "ny", "gap", "bonded")
UNITS = {
    "x": "m", "y": "m", "angle": "rad", "vx": "m/s", "vy": "m/s", "omega": "rad/s",
    "time": "s", "radius": "m", "mass": "kg/m", "fn": "N/m", "ft": "N/m", "gap": "m",
    "L": "m", "dt": "s", "g": "m/s^2", "rho": "kg/m^3", "d_mean": "m", "theta_deg": "deg",
    "diagnostics": DIAGNOSTIC_UNITS,
}
# every dataset of a run file carries a Fletcher32 checksum: a corrupted chunk fails to read
_COMPRESS = {"compression": "gzip", "compression_opts": 4, "shuffle": True, "fletcher32": True}


def _diagnostics_columns(diag):
    """A segment's diagnostics (n_steps, n_columns) with the columns of today's DIAGNOSTICS: a
    segment written before a column existed (a run resumed across versions) gets NaN in it."""
    diag = np.asarray(diag, dtype=float)
    missing = len(DIAGNOSTICS) - diag.shape[1]
    if missing > 0:
        diag = np.hstack([diag, np.full((diag.shape[0], missing), np.nan)])
    return diag


@dataclass
class RunSummary:
    path: str
    steps_done: int
    time_star: float
    regime: str
    regime_reason: str
    stopped_early: bool
    mean_iterations: float
    max_quad: float
    max_violation: float
    unconverged_steps: int
    wall_seconds: float

    def line(self) -> str:
        return (f"{self.path}: {self.steps_done} steps (t = {self.time_star:.1f} √(H/g)), "
                f"regime {self.regime}{' (stopped early)' if self.stopped_early else ''}; "
                f"mean sweeps {self.mean_iterations:.1f}, max Quad {self.max_quad:.2e}, "
                f"max violation {self.max_violation:.2e} m, {self.unconverged_steps} steps at "
                f"the iteration limit; {self.wall_seconds:.1f} s")


@contextlib.contextmanager
def _atomic_h5(path: str):
    """An HDF5 file built in memory and written to ``<path>.tmp`` with plain file I/O when the
    block ends (then :func:`_commit` renames it). A full disk or any other write error is an
    OSError naming the path, raised before anything is renamed, with the partial ``.tmp``
    removed (HDF5's own failing writes end in a crash, not an error)."""
    f = h5py.File(io.BytesIO(), "w")
    try:
        yield f
        f.flush()
        image = f.id.get_file_image()
    finally:
        f.close()
    tmp = path + ".tmp"
    try:
        with open(tmp, "wb") as fh:
            fh.write(image)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise OSError(exc.errno, f"{exc.strerror}: cannot write {path}") from None


def _commit(path: str):
    os.replace(path + ".tmp", path)


def _full_config(cfg: RunConfig, packing: Packing, start: dict | None = None) -> dict:
    out = {"run": cfg.to_dict(), "geometry": packing.geometry.to_dict(),
           "packing_hash": packing.geometry.hash()}
    if start is not None:
        out["start_from"] = start
    return out


def run_hashes(full_config: dict) -> tuple[str, str]:
    """(config hash, trajectory hash) of a run's full configuration (``run``, ``geometry``,
    ``packing_hash`` and, for a run started from another, ``start_from``).

    The config hash identifies the physics: the thread count does not change the results, and the
    keys of removed solver options, off in every run written while they existed, leave it
    (config.drop_inert_solver_keys), so every run keeps its hash. The
    trajectory's hash leaves out what does not change the steps a run is made of — its length
    (n_steps, end_star), the checkpoint interval, the precision stop (its target and where its
    average starts) — so a checkpoint of the same trajectory can be resumed by a longer (or more
    precise) run, or one that checkpoints at another interval. tests/data/run_hashes.json pins
    the config hash of every run of every preset."""
    hashed = json.loads(json.dumps(full_config))
    drop_inert_solver_keys(hashed["run"]["solver"])
    if not hashed["run"]["regime"].get("end_star", 0.0):  # no end: runs keep their hash
        hashed["run"]["regime"].pop("end_star", None)
    config = config_hash(hashed)
    hashed["run"].pop("n_steps", None)
    hashed["run"].pop("checkpoint_every", None)
    hashed["run"]["regime"].pop("target_rel_error", None)
    hashed["run"]["regime"].pop("average_from_star", None)
    hashed["run"]["regime"].pop("end_star", None)
    return config, config_hash(hashed)


def _read_whole(name, obj):
    """h5py visititems callback: read a dataset whole (an unreadable one raises OSError)."""
    if isinstance(obj, h5py.Dataset):
        obj[()]
    return None


def _process_start(pid: int):
    """The start time of process ``pid`` (clock ticks since boot, /proc/<pid>/stat field 22),
    or None where /proc does not tell: with the pid it names one process, so that a pid reused
    by another process is not taken for a lock's owner."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            text = fh.read()
        return int(text.rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_start_state(run_path, packing: Packing, frame: int = -1) -> tuple[dict, dict]:
    """A recorded frame of the run file ``run_path`` (``frame``: its index among the run's
    frames, negative from the end; default the last), as the initial state of a new run.

    Returns (arrays, info): ``arrays`` maps x, y (m), angle (rad), vx, vy (m/s), omega (rad/s)
    to (n_free,) arrays; ``info`` identifies the source (its config_hash, step and time in s)
    and enters the new run's configuration, so that its hash, and hence its checkpoints, depend
    on where it started. The source must be a complete run on the same packing (the same
    geometry, hence the same grains); anything else is a ValueError, raised before any write.
    """
    run_path = os.fspath(run_path)
    if not os.path.exists(run_path):
        raise ValueError(f"start_from: {run_path} does not exist")
    with h5py.File(run_path, "r") as f:
        a = f.attrs
        if a.get("format") != RUN_FORMAT:
            raise ValueError(f"start_from: {run_path} is not a chuteflow run file")
        src_cfg = json.loads(a["config_json"])
        if src_cfg.get("packing_hash") != packing.geometry.hash():
            raise ValueError(f"start_from: {run_path} was run on another packing "
                             f"(geometry hash {src_cfg.get('packing_hash')}, this packing "
                             f"{packing.geometry.hash()})")
        radius = f["grains/radius"][()]
        if radius.shape != packing.radius.shape or not np.array_equal(radius, packing.radius):
            raise ValueError(f"start_from: the grains of {run_path} are not those of the packing")
        n = f["frames/time"].shape[0]
        if n == 0:
            raise ValueError(f"start_from: {run_path} holds no frame")
        if not -n <= int(frame) < n:
            raise ValueError(f"start_from: {run_path} holds {n} frames, no frame {frame}")
        k = int(frame) % n
        arrays = {q: np.asarray(f[f"frames/{q}"][k], dtype=np.float64) for q in FRAME_FIELDS}
        # the step identifies the frame, so a start from the last frame keeps the hash it had
        # before frames could be chosen
        info = {"config_hash": str(a["config_hash"]), "step": int(f["frames/step"][k]),
                "time_s": float(f["frames/time"][k]), "regime": str(a["regime"])}
    return arrays, info


class Simulation:
    """One run of ``cfg`` on the packing file ``packing_path``, written to ``out_path``.

    ``expect_geometry``: refuse a packing of another geometry (ValueError, before any write).
    ``start_from``: a run file on the same packing; the run starts from its frame ``start_frame``
    (an index among its frames, negative from the end; default the last: :func:`read_start_state`)
    — positions and velocities of the free grains; the contacts start without memory: no impulse
    to warm the solver, no bond until a contact closes — instead of the packing at rest. The run's own time
    starts at 0. The source is recorded in the configuration (``start_from``) and its hash.
    """

    def __init__(self, packing_path, cfg: RunConfig, out_path,
                 expect_geometry: GeometryConfig | None = None, start_from=None,
                 start_frame: int = -1):
        cfg.validate()
        self.cfg = cfg
        self.packing = read_packing(packing_path, expect=expect_geometry)
        self.out_path = os.fspath(out_path)
        self.parts = self.out_path + ".parts"
        self._start, start_info = None, None
        if start_from is not None:
            self._start, start_info = read_start_state(start_from, self.packing, start_frame)
        self.full_config = _full_config(cfg, self.packing, start_info)
        self.hash, self.trajectory_hash = run_hashes(self.full_config)
        # a time step unsafe for the grains' sizes and speeds: a warning before the run starts
        # (the CLI and the workflow refuse it first, with the configuration's health limits)
        try:
            warning = check_time_step(cfg.dt, self.packing.geometry.d_mean,
                                      self.packing.geometry.g, self.packing.height)
        except ConfigError as exc:
            warning = f"warning: {exc}"
        if warning:
            print(f"{self.out_path}: {warning}", file=sys.stderr)
        self.lock_path = self.out_path + ".lock"
        geom = self.packing.geometry
        th = math.radians(cfg.theta_deg)
        self.g = geom.g
        self.scene = self.packing.scene()
        self.t_unit = math.sqrt(self.packing.height / geom.g)   # √(H/g), s
        self.v_unit = math.sqrt(geom.g * geom.d_mean)            # √(g d), m/s
        self.engine = ContactDynamics(
            self.scene, (geom.g * math.sin(th), -geom.g * math.cos(th)), cfg.dt,
            cfg.contact, cfg.solver, d_ref=geom.d_mean, g_abs=geom.g)

    # ---------------------------------------------------------------- recording buffers
    def _new_buffers(self):
        self._frames = {k: [] for k in FRAME_FIELDS + ("time", "step")}
        self._contacts = {k: [] for k in CONTACT_FIELDS}
        self._counts = []
        self._diag = []

    def _record(self, step: int):
        s, nf = self.scene, self.scene.n_free
        for k in FRAME_FIELDS:
            self._frames[k].append(getattr(s, k)[:nf].copy())
        self._frames["time"].append(step * self.cfg.dt)
        self._frames["step"].append(step)
        ct = self.engine.contact_table(active_only=True)
        for k in CONTACT_FIELDS:
            self._contacts[k].append(ct[k])
        self._counts.append(len(ct["i"]))
        self._n_contacts.append(len(ct["i"]))
        self._mean_v.append(float(np.mean(s.vx[:nf])) if nf else 0.0)
        self._t_rec.append(step * self.cfg.dt)

    def _write_segment(self, index: int, wall_s: float):
        """Segment ``index``: the frames, contacts and diagnostics since the last one, and
        ``wall_s``, the wall time (s) its steps took in this process (its stepping cost; a
        segment redone after a kill costs what its redoing took)."""
        path = os.path.join(self.parts, f"segment_{index:05d}.h5")
        with _atomic_h5(path) as f:
            f.attrs["wall_s"] = float(wall_s)
            f.attrs["threads"] = int(self.cfg.solver.threads)
            for k, v in self._frames.items():
                f[f"frames/{k}"] = np.asarray(v)
            for k, v in self._contacts.items():
                f[f"contacts/{k}"] = np.concatenate(v) if v else np.zeros(0)
            f["contacts/count"] = np.asarray(self._counts, dtype=np.int64)
            f["diagnostics"] = (np.concatenate(self._diag) if self._diag
                                else np.zeros((0, len(DIAGNOSTICS))))
        _commit(path)

    def _write_checkpoint(self, step: int, n_segments: int, early=None):
        path = os.path.join(self.parts, "checkpoint.h5")
        with _atomic_h5(path) as f:
            f.attrs["config_hash"] = self.hash
            f.attrs["trajectory_hash"] = self.trajectory_hash
            f.attrs["step"] = step
            f.attrs["n_segments"] = n_segments
            # an early stop is part of the state: a run killed while it assembles its file
            # resumes straight into the assembly, ending where the uninterrupted run ends
            f.attrs["early_regime"] = "" if early is None else early[0]
            f.attrs["early_reason"] = "" if early is None else early[1]
            f.attrs["precision_target"] = self.cfg.regime.target_rel_error
            for k, v in self.engine.get_state().items():
                f[k] = v
        _commit(path)

    def _try_resume(self, foreign: str):
        """(step, n_segments, early) of the checkpoint in ``<out>.parts`` if this run can go
        on from it, else None. A checkpoint of another trajectory (another configuration), or
        one this run cannot extend, is refused (``foreign="refuse"``, a ValueError naming it
        and what to do) or discarded with a message (``"discard"``)."""
        path = os.path.join(self.parts, "checkpoint.h5")
        if not os.path.exists(path):
            return None
        try:
            return self._resume_from(path, foreign)
        except (OSError, KeyError) as exc:  # a truncated or damaged checkpoint or segment
            why = f"it cannot be read: {exc}"
            if foreign == "refuse":
                raise ValueError(f"{path}: the checkpoint of this run is damaged ({why}); run "
                                 f"again with --no-resume (or delete {self.parts}) to start "
                                 f"afresh") from None
            print(f"discarding the checkpoint in {self.parts} ({why}); starting afresh",
                  file=sys.stderr)
            self._t_rec, self._mean_v, self._n_contacts = [], [], []
            return None

    def _resume_from(self, path, foreign):
        """:meth:`_try_resume` of an existing checkpoint; an unreadable checkpoint or segment
        is an OSError or KeyError (h5py's), which that method turns into a message."""
        with h5py.File(path, "r") as f:
            a = f.attrs
            same = a["config_hash"] == self.hash
            step, nseg = int(a["step"]), int(a["n_segments"])
            early = (str(a["early_regime"]), str(a["early_reason"])) if a.get(
                "early_regime", "") else None
            why = None
            if not same:
                if a.get("trajectory_hash", "") != self.trajectory_hash:
                    why = "it is a checkpoint of another configuration"
                elif early is not None and not (
                        early[0] == "steady"
                        and 0 < self.cfg.regime.target_rel_error < a.get("precision_target", 0)):
                    why = f"that run stopped early at step {step}"
                elif step > self.cfg.n_steps:
                    why = f"it is at step {step}, beyond this run's n_steps {self.cfg.n_steps}"
                elif (self.cfg.regime.end_star > 0 and step * self.cfg.dt / self.t_unit
                      >= self.cfg.regime.end_star + self.cfg.record_every * self.cfg.dt
                      / self.t_unit):
                    why = (f"it is at t* = {step * self.cfg.dt / self.t_unit:.4g}, beyond this "
                           f"run's end_star {self.cfg.regime.end_star:g}")
                elif step % self.cfg.record_every != 0:
                    why = (f"its last frame (step {step}) is not on this run's record_every "
                           f"{self.cfg.record_every} grid")
            if why is None and not same and early is not None:
                early = None  # a precision stop, and this run asks for more precision: go on
            if why is not None:
                msg = (f"{self.parts}: cannot resume from its checkpoint ({why}); "
                       f"delete {self.parts} or run without resuming to start afresh")
                if foreign == "refuse":
                    raise ValueError(msg)
                print(f"discarding the checkpoint in {self.parts} ({why}); starting afresh",
                      file=sys.stderr)
                return None
            state = {k: f[k][()] for k in f.keys()}
        for k in range(nseg):
            if not os.path.exists(os.path.join(self.parts, f"segment_{k:05d}.h5")):
                return None
        for k in range(nseg):  # every segment is read whole: a damaged one is found now
            with h5py.File(os.path.join(self.parts, f"segment_{k:05d}.h5"), "r") as f:
                f.visititems(_read_whole)
        self.engine.set_state(state)
        for k in range(nseg):  # the regime detector needs the recorded mean velocities
            with h5py.File(os.path.join(self.parts, f"segment_{k:05d}.h5"), "r") as f:
                vx = f["frames/vx"][()]
                self._t_rec.extend(f["frames/time"][()].tolist())
                self._mean_v.extend(vx.mean(axis=1).tolist() if vx.size else [0.0] * len(vx))
                self._n_contacts.extend(f["contacts/count"][()].tolist())
        return step, nseg, early

    def _apply_start(self):
        state = self.engine.get_state()
        nf = self.scene.n_free
        for k in FRAME_FIELDS:
            state[k][:nf] = self._start[k]
        for k in ("c_key", "c_pn", "c_pt", "c_bonded"):
            state[k] = state[k][:0]
        self.engine.set_state(state)

    # ---------------------------------------------------------------- main loop
    def run(self, progress: bool = False, resume: bool = True, stop_after_steps=None,
            stop_requested=None, foreign_checkpoint: str = "refuse",
            log=None) -> RunSummary | None:
        """See :meth:`_run`. The run owns ``<out>.lock`` (its pid and host) while it runs: a
        second run on the same output is refused while the owner lives (a ValueError naming
        it), and takes the lock over when the owner is gone (a killed run).

        ``log``: a text stream (the workflow passes the rule's log) that gets one line where the
        run starts or resumes and one at every checkpoint: the step, t* = t / √(H/g), the mean
        velocity V / √(g d), the mean sweeps per step and the wall time per step since the
        previous line, so that a long run shows its progress and its cost while it runs."""
        self._acquire_lock()
        try:
            return self._run(progress, resume, stop_after_steps, stop_requested,
                             foreign_checkpoint, log)
        finally:
            self._release_lock()

    def _acquire_lock(self):
        """Take ``<out>.lock``, which records "pid host start" (start: the owner's start time,
        :func:`_process_start`). A lock is live while a process of that pid runs on this host
        with that start time; a lock of a gone owner, or of a pid now reused by another process
        (another start time), is taken over. A lock of another host is refused."""
        me_start = _process_start(os.getpid())
        me = f"{os.getpid()} {socket.gethostname()} {'' if me_start is None else me_start}"
        for _ in range(2):
            try:
                fd = os.open(self.lock_path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    with open(self.lock_path) as f:
                        parts = f.read().split()
                    pid, host = int(parts[0]), parts[1] if len(parts) > 1 else ""
                    start = int(parts[2]) if len(parts) > 2 else None
                except (OSError, ValueError, IndexError):
                    pid, host, start = -1, "", None
                if host and host != socket.gethostname():
                    raise ValueError(f"{self.out_path} is locked by a run on host {host} "
                                     f"(pid {pid}); delete {self.lock_path} if it is gone")
                owner = pid > 0 and _alive(pid) and (start is None
                                                     or _process_start(pid) in (start, None))
                if host == socket.gethostname() and owner:
                    raise ValueError(f"{self.out_path} is being written by another run "
                                     f"(pid {pid}, lock {self.lock_path}); refused")
                os.remove(self.lock_path)  # the owner is gone: take the lock over
                continue
            with os.fdopen(fd, "w") as f:
                f.write(me.strip() + "\n")
            return
        raise ValueError(f"could not take the lock {self.lock_path}")

    def _release_lock(self):
        try:
            os.remove(self.lock_path)
        except FileNotFoundError:
            pass

    def _run(self, progress, resume, stop_after_steps, stop_requested,
             foreign_checkpoint, log=None) -> RunSummary | None:
        """Integrate ``cfg.n_steps`` steps (or until the regime is certain).

        ``foreign_checkpoint``: what to do with a checkpoint in ``<out>.parts`` that this run
        cannot go on from (another configuration; see :meth:`_try_resume`): "refuse" (a
        ValueError) or "discard" (start afresh, with a line on stderr). A checkpoint of the
        same trajectory is resumed even when n_steps grew or checkpoint_every changed; after
        the run, ``resumed_from_step`` says where it started.
        ``stop_after_steps`` (tests only): return None after that many steps, leaving the
        checkpoint and segments in place as a killed run would. ``stop_requested``: a callable
        polled between chunks of ``record_every`` steps; when it returns True the run returns
        None at once, leaving its last checkpoint in place (a Ctrl-C in the CLI).
        """
        cfg = self.cfg
        set_threads(cfg.solver.threads)
        t0 = time.time()
        self._t_rec, self._mean_v, self._n_contacts = [], [], []
        self._new_buffers()
        resumed = self._try_resume(foreign_checkpoint) if resume else None
        early = None
        if resumed is None:
            shutil.rmtree(self.parts, ignore_errors=True)
            os.makedirs(self.parts)
            step, nseg = 0, 0
            if self._start is not None:
                self._apply_start()
            self._record(0)
        else:
            step, nseg, early = resumed
        self.resumed_from_step = step  # 0 for a fresh start
        stop_reason = "completed n_steps" if early is None else early[1]
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=cfg.n_steps, initial=step, unit="step", mininterval=2.0,
                       desc=os.path.basename(self.out_path))
        steps_this_call = 0
        if log is not None:
            print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {os.path.basename(self.out_path)}: "
                  + (f"resumed at step {step}" if step else "started")
                  + f" of {cfg.n_steps} ({self.scene.n_free} free grains)", file=log, flush=True)
        log_wall, log_step = time.time(), step
        segment_wall = time.time()
        while step < cfg.n_steps and early is None:
            n = min(cfg.record_every - step % cfg.record_every, cfg.n_steps - step)
            self._diag.append(self.engine.step(n))
            step += n
            steps_this_call += n
            if bar is not None:
                bar.update(n)
            if step % cfg.record_every == 0 or step == cfg.n_steps:
                self._record(step)
                t_star = np.asarray(self._t_rec) / self.t_unit
                v_star = np.asarray(self._mean_v) / self.v_unit
                early = stop_reached(t_star, v_star, self._n_contacts, cfg.regime)
            last = step == cfg.n_steps or early is not None
            if step % cfg.checkpoint_every == 0 or last:
                if log is not None:
                    log_wall, log_step = self._log_progress(log, step, log_wall, log_step)
                self._write_segment(nseg, time.time() - segment_wall)
                segment_wall = time.time()
                nseg += 1
                self._new_buffers()
                self._write_checkpoint(step, nseg, early)
            if early is not None:
                stop_reason = early[1]
                break
            if ((stop_after_steps is not None and steps_this_call >= stop_after_steps)
                    or (stop_requested is not None and stop_requested())):
                if bar is not None:
                    bar.close()
                return None
        if bar is not None:
            bar.close()
        regime, reason = early if early is not None else classify(
            np.asarray(self._t_rec) / self.t_unit, np.asarray(self._mean_v) / self.v_unit,
            cfg.regime)
        summary = self._assemble(step, nseg, regime, reason, early is not None, stop_reason,
                                 time.time() - t0)
        shutil.rmtree(self.parts, ignore_errors=True)
        return summary

    def _log_progress(self, log, step, since_wall, since_step):
        """One progress line (see :meth:`run`); returns the new (wall time, step) mark."""
        now = time.time()
        sweeps = np.concatenate(self._diag)[:, 0] if self._diag else np.zeros(0)
        done = max(step - since_step, 1)
        t_star = self._t_rec[-1] / self.t_unit if self._t_rec else 0.0
        v_star = self._mean_v[-1] / self.v_unit if self._mean_v else 0.0
        print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} step {step}/{self.cfg.n_steps}: "
              f"t* = {t_star:.1f}, V = {v_star:.4g} sqrt(g d), "
              f"{float(sweeps.mean()) if len(sweeps) else 0.0:.0f} sweeps and "
              f"{1e3 * (now - since_wall) / done:.3g} ms per step over the last {done} steps",
              file=log, flush=True)
        return now, step

    def _assemble(self, step, nseg, regime, reason, early, stop_reason, wall) -> RunSummary:
        frames = {k: [] for k in FRAME_FIELDS + ("time", "step")}
        contacts = {k: [] for k in CONTACT_FIELDS}
        counts, diag, seg_wall, seg_threads = [], [], [], []
        for k in range(nseg):
            with h5py.File(os.path.join(self.parts, f"segment_{k:05d}.h5"), "r") as f:
                seg_wall.append(float(f.attrs.get("wall_s", np.nan)))
                seg_threads.append(int(f.attrs.get("threads", 0)))
                for name in frames:
                    frames[name].append(f[f"frames/{name}"][()])
                for name in contacts:
                    contacts[name].append(f[f"contacts/{name}"][()])
                counts.append(f["contacts/count"][()])
                diag.append(_diagnostics_columns(f["diagnostics"][()]))
        frames = {k: np.concatenate(v) for k, v in frames.items()}
        contacts = {k: np.concatenate(v) for k, v in contacts.items()}
        counts = np.concatenate(counts)
        diag = np.concatenate(diag)
        p, cfg, geom = self.packing, self.cfg, self.packing.geometry
        with _atomic_h5(self.out_path) as f:
            a = f.attrs
            a["format"] = RUN_FORMAT
            a["format_version"] = 1
            a["chuteflow_version"] = __version__
            a["config_json"] = json.dumps(self.full_config, sort_keys=True)
            a["config_hash"] = self.hash
            a["units_json"] = json.dumps(UNITS, sort_keys=True)
            a["n_free"] = p.n_free
            a["n_fixed"] = p.n_fixed
            a["L"] = p.box_length
            a["height"] = p.height
            a["theta_deg"] = cfg.theta_deg
            a["bog"] = cfg.contact.bog
            a["e_n"] = cfg.contact.e_n
            a["d_mean"] = geom.d_mean
            a["g"] = geom.g
            a["rho"] = geom.rho
            a["dt"] = cfg.dt
            a["record_every"] = cfg.record_every
            a["regime"] = regime
            a["regime_reason"] = reason
            a["stopped_early"] = bool(early)
            a["stop_reason"] = stop_reason
            a["n_steps_done"] = step
            # the stepping cost of the steps kept, over every job that made them: each segment's
            # wall time (s) and thread count as the process that made it measured them (NaN / 0
            # for a segment written before segments carried them)
            a["stepping_wall_s"] = float(np.sum(seg_wall)) if seg_wall else 0.0
            a["stepping_core_s"] = float(np.sum(np.asarray(seg_wall) * np.asarray(seg_threads)))
            a["unconverged_steps"] = int(np.sum(diag[:, 0] >= cfg.solver.max_iterations))
            # the numerical health (chuteflow.analysis.health, from the diagnostics below; the
            # analysis computes the same from them for files made before these attributes)
            from ..analysis.health import health_measures
            col = {name: c for c, name in enumerate(DIAGNOSTICS)}
            health = health_measures(diag[:, col["largest_overlap"]], diag[:, col["iterations"]],
                                     diag[:, col["residual"]], geom.d_mean,
                                     cfg.solver.max_iterations)
            a["health_largest_overlap_d"] = health["largest_overlap_d"]
            a["health_capped_fraction"] = health["capped_fraction"]
            a["health_largest_residual"] = health["largest_residual"]
            start = self.full_config.get("start_from")
            a["start"] = "rest" if start is None else "run"
            a["start_from_hash"] = "" if start is None else start["config_hash"]
            # every dataset of the file carries a Fletcher32 checksum (a damaged chunk fails to
            # read), the grains' too
            for k, data in (("radius", p.radius), ("mass", self.scene.mass),
                            ("fixed", np.arange(len(p.x)) >= p.n_free), ("x0", p.x),
                            ("y0", p.y)):
                f.create_dataset(f"grains/{k}", data=data, chunks=True, **_COMPRESS)
            nf = p.n_free
            for k in FRAME_FIELDS:
                f.create_dataset(f"frames/{k}", data=frames[k],
                                 chunks=(1, max(nf, 1)) if frames[k].size else None, **_COMPRESS)
            f.create_dataset("frames/time", data=frames["time"], chunks=True, **_COMPRESS)
            f.create_dataset("frames/step", data=frames["step"].astype(np.int64), chunks=True,
                             **_COMPRESS)
            f.create_dataset("contacts/offset", chunks=True, **_COMPRESS,
                             data=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64))
            for k in CONTACT_FIELDS:
                data = contacts[k]
                if k == "bonded":
                    data = data.astype(bool)
                elif k in ("i", "j"):
                    data = data.astype(np.int32)
                f.create_dataset(f"contacts/{k}", data=data,
                                 chunks=True if data.size else None, **_COMPRESS)
            for c, name in enumerate(DIAGNOSTICS):
                f.create_dataset(f"diagnostics/{name}", data=diag[:, c],
                                 chunks=True if len(diag) else None, **_COMPRESS)
        _commit(self.out_path)
        return RunSummary(self.out_path, step, step * cfg.dt / self.t_unit, regime, reason,
                          bool(early), float(diag[:, 0].mean()) if len(diag) else 0.0,
                          float(diag[:, 2].max()) if len(diag) else 0.0,
                          float(diag[:, 3].max()) if len(diag) else 0.0,
                          int(np.sum(diag[:, 0] >= cfg.solver.max_iterations)), wall)


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def simulate(packing_path, cfg: RunConfig, out_path, expect_geometry=None, progress=False,
             resume=True, start_from=None, stop_requested=None,
             foreign_checkpoint="refuse", log="stderr",
             stop_on_signal=True) -> RunSummary | None:
    """Run ``cfg`` on a packing and write ``out_path`` (see :class:`Simulation`); None when
    ``stop_requested`` stopped it. ``log``: a text stream for progress lines
    (:meth:`Simulation.run`), "stderr" (the default: sys.stderr at the time of the call, which
    the workflow's simulate rule redirects to its log) or None for none.

    ``stop_on_signal`` (with no ``stop_requested``, in the main thread: the workflow's rule):
    SIGINT and SIGTERM stop the run at its next chunk boundary (``record_every`` steps, never
    inside a write), its last checkpoint kept, no lock or ``.tmp`` left; then one line on
    stderr and SystemExit(128 + the signal's number: 130, 143), without a traceback."""
    if isinstance(log, str):
        if log != "stderr":
            raise ValueError(f"log must be a text stream, 'stderr' or None, got {log!r}")
        log = sys.stderr
    got = []
    previous = {}
    if (stop_requested is None and stop_on_signal
            and threading.current_thread() is threading.main_thread()):
        for sig in STOP_SIGNALS:
            previous[sig] = signal.signal(sig, lambda signum, frame: got.append(signum))
        stop_requested = lambda: bool(got)  # noqa: E731
    try:
        sim = Simulation(packing_path, cfg, out_path, expect_geometry, start_from=start_from)
        summary = sim.run(progress=progress, resume=resume, stop_requested=stop_requested,
                          foreign_checkpoint=foreign_checkpoint, log=log)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if got and summary is None:
        step = checkpoint_step(out_path)
        where = (f"the last checkpoint is at step {step}" if step is not None
                 else "no checkpoint was written yet")
        print(f"{out_path}: stopped by {signal.Signals(got[0]).name}; {where}; run again to "
              f"resume", file=sys.stderr, flush=True)
        raise SystemExit(128 + int(got[0]))
    return summary


def checkpoint_step(out_path):
    """The step of the run's last checkpoint (``<out>.parts/checkpoint.h5``), or None."""
    path = os.path.join(os.fspath(out_path) + ".parts", "checkpoint.h5")
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs["step"])
    except (OSError, KeyError):
        return None

