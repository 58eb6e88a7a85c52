"""Provenance of a run: state digests that tell two trajectories apart to the bit, and the
machine a run was made on.

A *state digest* is the SHA-256 of the free grains' state at one recorded frame: the float64
bytes (native little-endian, C order) of ``x, y, angle, vx, vy, omega`` (each shape
``(n_free,)``; SI: m, m, rad, m/s, m/s, rad/s), concatenated in that order. Two engines that make
the same trajectory bit for bit give the same digest at every frame; a difference in the last bit
of one coordinate changes it. A rerun of a published run is checked by comparing its digests at
the checkpoint steps (multiples of ``checkpoint_every``) and at its last frame.
"""
from __future__ import annotations

import hashlib
import os
import re
import platform
from pathlib import Path

import numpy as np

__all__ = ["STATE_FIELDS", "state_digest", "frame_digests", "machine", "read_progress"]

#: the per-grain fields a state digest covers, in order (frames/<name> in the run file)
STATE_FIELDS = ("x", "y", "angle", "vx", "vy", "omega")


def state_digest(x, y, angle, vx, vy, omega) -> str:
    """SHA-256 hex digest of one state (free grains only; see the module docstring).

    Each argument is an array of shape ``(n_free,)``, converted to C-ordered float64 (a no-op for
    the engine's and the run file's arrays, which are float64)."""
    h = hashlib.sha256()
    for a in (x, y, angle, vx, vy, omega):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def frame_digests(run_path, every_steps: int | None = None) -> list[tuple[int, float, str]]:
    """``(step, time_s, digest)`` for the frames of a run file whose step is a multiple of
    ``every_steps`` (the checkpoint interval), plus its last frame. ``every_steps=None`` digests
    every frame. Reads ``frames/<field>`` one frame at a time (a paper run's frames are ~100 MB)."""
    import h5py

    out = []
    with h5py.File(Path(run_path), "r") as f:
        steps = np.asarray(f["frames/step"][:], dtype=np.int64)
        times = np.asarray(f["frames/time"][:], dtype=np.float64)
        n = len(steps)
        for k in range(n):
            s = int(steps[k])
            if not (k == n - 1 or every_steps is None or (s > 0 and s % int(every_steps) == 0)):
                continue
            out.append((s, float(times[k]),
                        state_digest(*(f[f"frames/{name}"][k] for name in STATE_FIELDS))))
    return out


def machine() -> dict:
    """What a bit-for-bit rerun depends on: CPU model, platform, Python, numpy and numba."""
    import numba

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__}


# --- the simulate log: one progress line per checkpoint (chuteflow.engine.run.Simulation) -----
#   2026-12-17 11:24:26 step 287000/500000: t* = 318.7, V = 38.97 sqrt(g d), 95 sweeps and
#   46.8 ms per step over the last 37000 steps
# A resumed run appends to the same log ("<file>: resumed at step N of M").
_START = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d) \S+: (?:resumed at step (\d+)|started)"
                    r" of (\d+)")
_PROGRESS = re.compile(
    r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d) step (\d+)/(\d+): t\* = ([-0-9.e+]+), "
    r"V = ([-0-9.e+a-z]+) sqrt\(g d\), (\d+) sweeps and ([0-9.e+]+) ms per step over the last "
    r"(\d+) steps$")


def _log_lines(paths):
    for path in paths:
        with open(path) as f:
            yield from f


def read_progress(log_path) -> list[dict]:
    """The progress lines of a simulate log (a path, or several read in turn as one: a run's
    log history, then its last log), one dict per logged interval: ``log_time_from``,
    ``log_time`` (the clock at the interval's start and end, 'YYYY-mm-dd HH:MM:SS'),
    ``step_from``, ``step_to``, ``steps``, ``ms_per_step`` (wall ms per step over the interval),
    ``sweeps_per_step``, ``t_star`` (√(H/g)) and ``v_star`` (√(g d)) at its end. A line that
    does not continue from the previous mark (the run's start or a resume) is a ValueError
    naming the log. Other lines (the summary, a discarded checkpoint) are skipped."""
    paths = [log_path] if isinstance(log_path, (str, os.PathLike)) else list(log_path)
    name = ", ".join(str(p) for p in paths)
    out, last, last_time = [], None, None
    for line in _log_lines(paths):
        line = line.rstrip("\n")
        m = _START.match(line)
        if m:
            last, last_time = int(m.group(2) or 0), m.group(1)
            continue
        m = _PROGRESS.match(line)
        if not m:
            continue
        step, done = int(m.group(2)), int(m.group(8))
        start = step - done
        if last is not None and last != start:
            raise ValueError(f"{name}: the line at step {step} covers {done} steps, "
                             f"but the previous mark is step {last}")
        out.append(dict(log_time_from=last_time, log_time=m.group(1), step_from=start,
                        step_to=step, steps=done, ms_per_step=float(m.group(7)),
                        sweeps_per_step=float(m.group(6)), t_star=float(m.group(4)),
                        v_star=float(m.group(5))))
        last, last_time = step, m.group(1)
    return out
