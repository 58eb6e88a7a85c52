"""Publish a campaign's ended runs into the repository, and read them back.

A published campaign is a folder (``published/<preset>/``) that holds, for every ended run, the
per-run tables exactly as the workflow's ``analyse`` rule writes them (gzip-compressed, with their
JSON sidecars) and the run's provenance; and a one-row-per-run ``campaign.csv`` with every run of
the preset (done, failed, in progress or not made). No ``run.h5`` is published: its size and
SHA-256 are.

Layout::

    published/<preset>/
        campaign.csv                   one row per run of the preset: status, regime, cost
        runs/<run id>/provenance.json  identity, commit, machine, stop, cost, state digests
        runs/<run id>/run_<table>.csv.gz, run_<table>.csv.json.gz   the analyse rule's tables
        packings/packing_<geometry>.csv.gz                           the packing table (Fig. 2)

``provenance.json`` of a run (all times in s, costs of one job thread):

* ``run_id``, ``preset``, ``config_hash`` (the run file's), ``config`` (its ``config_json``),
  ``chuteflow_version``, ``chuteflow_commit`` (of the checkout that made it);
* ``machine`` (:func:`chuteflow.provenance.machine`, read where the run was published, which is
  where it was made);
* ``regime``, ``regime_reason``, ``stop_reason``, ``n_steps_done``, ``unconverged_steps``;
* ``health``: :func:`chuteflow.analysis.health.run_health` of the run file at the default
  thresholds (largest overlap / d, fraction of steps at the sweep cap, largest residual, fit);
* ``cost``: ``stepping_wall_s`` (the run file's own, summed over the segments of every job
  that made its steps; for a file made before segments carried it, the simulate log's
  intervals over every resume: the log history and the last log, :func:`progress_logs`),
  ``steps_logged`` (the steps that cost covers; below ``n_steps_done`` when an earlier job's
  log was not kept, which ``cost_note`` then says),
  ``core_hours`` (stepping wall × threads), ``sweeps_per_step`` (mean of
  ``diagnostics/iterations``), ``contact_sweeps`` (Σ ``diagnostics/contact_visits``),
  ``ns_per_contact_sweep``, ``job_wall_s`` and ``job_cpu_s`` (the Snakemake benchmark of the
  job's last attempt), ``threads``;
* ``digests``: :func:`chuteflow.provenance.frame_digests` at every checkpoint step and the last
  frame, and ``packing_digest`` (SHA-256 of the grains' radius, x0, y0 in the run file);
* ``run_h5``: its bytes and SHA-256.

A rerun is checked bit for bit against ``digests`` (``chuteflow verify-run``).
"""
from __future__ import annotations

import gzip
import hashlib
import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .analysis.health import run_health
from .provenance import frame_digests, machine, read_progress

__all__ = ["RUN_TABLES", "run_status", "publish_run", "publish_campaign", "published_runs",
           "campaign_summary", "publish_results", "rerun_check", "results_summary",
           "readme_results", "unpack_table", "verify_digests"]

#: the per-run tables of the workflow's analyse rule (workflow/rules/common.smk, RUN_TABLES)
RUN_TABLES = ("scalars", "profiles", "correlation", "eta_pdf", "timeseries", "snapshot")
DEFAULT_CHECKPOINT_EVERY = 50_000


def _sha256(path) -> str:
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _gzip_to(src: Path, dest: Path) -> None:
    """``src`` gzip-compressed to ``dest`` with no name or time in the header (the same bytes
    give the same file), written to ``dest.tmp`` and renamed."""
    tmp = dest.with_name(dest.name + ".tmp")
    with open(src, "rb") as fin, open(tmp, "wb") as raw:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as gz:
            shutil.copyfileobj(fin, gz)
    os.replace(tmp, dest)


def unpack_table(src, dest) -> None:
    """A published ``*.gz`` table decompressed to ``dest`` (via ``dest.tmp``, then renamed)."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".tmp")
    with gzip.open(src, "rb") as fin, open(tmp, "wb") as fout:
        shutil.copyfileobj(fin, fout)
    os.replace(tmp, dest)


def _git_commit(where: Path) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def run_status(results: Path, rid: str) -> tuple[str, str]:
    """``(status, reason)`` of run ``rid`` under a results tree ``results`` (results/<preset>):
    ``done`` (run.h5 and every table newer than it), ``failed`` (the simulate or analyse log ends
    in an error and its output is missing), ``in progress`` (a checkpoint or lock exists: a
    rerun resumes it), ``not made``."""
    run_dir = results / "runs" / rid
    h5 = run_dir / "run.h5"
    tables = [run_dir / f"run_{t}.csv" for t in RUN_TABLES]
    if h5.exists():
        if all(t.exists() and t.stat().st_mtime >= h5.stat().st_mtime for t in tables):
            return "done", ""
        err = _log_error(results / "logs" / "analyse" / f"{rid}.log")
        return ("failed", f"analysis: {err}") if err else ("in progress", "simulated, not analysed")
    if (run_dir / "run.h5.parts").exists() or (run_dir / "run.h5.lock").exists():
        return "in progress", "checkpointed; a rerun resumes it"
    err = _log_error(results / "logs" / "simulate" / f"{rid}.log")
    if err:
        return "failed", f"simulation: {err}"
    return "not made", ""


def _log_error(log: Path) -> str:
    """The last error line of a rule's log ('' when it holds none)."""
    if not log.exists():
        return ""
    lines = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    for ln in reversed(lines):
        if "Error" in ln or "error:" in ln or ln.startswith("Traceback"):
            return ln[:300]
    return ""


def progress_logs(results: Path, rid: str) -> list[Path]:
    """The logs that record a run's progress, in order: its history (``<log>.history``, the
    logs of its earlier jobs, kept by whoever restarts them: Snakemake removes a job's log
    when the job runs again), then its last log unless the history already holds it. The cost
    of a run file made before its segments carried their wall time rests on these."""
    log = Path(results) / "logs" / "simulate" / f"{rid}.log"
    hist = log.with_name(log.name + ".history")
    paths = [hist] if hist.exists() else []
    if log.exists():
        first = next((ln for ln in log.read_text().splitlines() if ln.strip()), None)
        if not paths or first is None or first not in hist.read_text().splitlines():
            paths.append(log)
    return paths


def _cost(run_dir: Path, results: Path, rid: str, attrs: dict, diag_iter, diag_visits) -> dict:
    intervals = read_progress(progress_logs(results, rid))
    steps_done = int(attrs.get("n_steps_done", 0))
    recorded = float(attrs.get("stepping_wall_s", math.nan))
    if math.isfinite(recorded):
        # the run file's own record: each segment's wall time, over every job that made it
        stepping_s, covered = recorded, steps_done
    else:  # a file made before segments carried their wall time: the logs
        stepping_s = sum(iv["ms_per_step"] * iv["steps"] / 1e3 for iv in intervals)
        covered, reach = 0, 0  # the steps with a logged cost: the union of the intervals' steps
        for a, b in sorted((iv["step_from"], iv["step_to"]) for iv in intervals):
            covered += max(0, b - max(a, reach))
            reach = max(reach, b)
    cfg = json.loads(attrs.get("config_json", "{}"))
    job = {}
    bench = results / "benchmarks" / "simulate" / f"{rid}.tsv"
    if bench.exists():
        row = pd.read_csv(bench, sep="\t").iloc[-1]
        job = dict(job_wall_s=float(row["s"]), job_cpu_s=float(row["cpu_time"]),
                   job_max_rss_mb=float(row["max_rss"]))
    # the job's thread count (the workflow writes it into the run's solver section)
    threads = max(int(cfg.get("run", {}).get("solver", {}).get("threads") or 1), 1)
    visits = float(np.nansum(diag_visits)) if diag_visits is not None else float("nan")
    spans = [(iv["log_time_from"], iv["log_time"]) for iv in intervals if iv["log_time_from"]]
    return dict(stepping_wall_s=round(stepping_s, 1), threads=threads, log_spans=spans,
                core_hours=round(stepping_s * threads / 3600.0, 4),
                sweeps_per_step=float(np.mean(diag_iter)) if len(diag_iter) else float("nan"),
                contact_sweeps=visits,
                ns_per_contact_sweep=(1e9 * stepping_s / visits
                                      if visits and math.isfinite(visits) else float("nan")),
                logged_intervals=len(intervals), steps_logged=int(covered),
                cost_note=("" if covered >= steps_done else
                           f"cost of {covered} of the {steps_done} steps: the logs of the "
                           f"run's earlier jobs were not kept"), **job)


def publish_run(results, rid: str, dest, *, preset: str, commit: str | None) -> dict:
    """Publish one ended run ``rid`` of the results tree ``results`` (results/<preset>) into
    ``dest`` (published/<preset>): its tables (gzip) and ``provenance.json``, each written to a
    temporary name and renamed, ``provenance.json`` last (a run folder without it is not
    published). Returns the provenance."""
    import h5py

    results, dest = Path(results), Path(dest)
    run_dir = results / "runs" / rid
    h5 = run_dir / "run.h5"
    with h5py.File(h5, "r") as f:
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in attrs.items()}
        diag_iter = np.asarray(f["diagnostics/iterations"][:], dtype=float)
        diag_visits = (np.asarray(f["diagnostics/contact_visits"][:], dtype=float)
                       if "diagnostics/contact_visits" in f else None)
        h = hashlib.sha256()
        for k in ("radius", "x0", "y0"):
            h.update(np.ascontiguousarray(f[f"grains/{k}"][:], dtype=np.float64).tobytes())
        packing_digest = h.hexdigest()
    cfg = json.loads(attrs.get("config_json", "{}"))
    every = int(cfg.get("run", {}).get("checkpoint_every") or DEFAULT_CHECKPOINT_EVERY)
    digests = frame_digests(h5, every)
    unit_time = math.sqrt(float(attrs["height"]) / float(attrs["g"]))  # √(H/g), s
    out = dest / "runs" / rid
    out.mkdir(parents=True, exist_ok=True)
    (out / "provenance.json").unlink(missing_ok=True)  # unpublished until it is written again
    for t in RUN_TABLES:
        for suffix in (".csv", ".csv.json"):
            src = run_dir / f"run_{t}{suffix}"
            if src.exists():
                _gzip_to(src, out / f"run_{t}{suffix}.gz")
    prov = dict(
        run_id=rid, preset=preset, config_hash=attrs.get("config_hash"), config=cfg,
        chuteflow_version=attrs.get("chuteflow_version"), chuteflow_commit=commit,
        machine=machine(),
        regime=attrs.get("regime"), regime_reason=attrs.get("regime_reason"),
        stop_reason=attrs.get("stop_reason"), stopped_early=bool(attrs.get("stopped_early")),
        n_steps_done=int(attrs.get("n_steps_done", 0)),
        unconverged_steps=int(attrs.get("unconverged_steps", 0)),
        cost=_cost(run_dir, results, rid, attrs, diag_iter, diag_visits),
        health=run_health(h5),
        checkpoint_every=every,
        t_star_end=round(digests[-1][1] / unit_time, 3) if digests else float("nan"),
        digests=[dict(step=s, time_s=t, sha256=d) for s, t, d in digests],
        packing_digest=packing_digest,
        run_h5=dict(bytes=h5.stat().st_size, sha256=_sha256(h5),
                    mtime_ns=h5.stat().st_mtime_ns),
        published_at=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    )
    tmp = out / "provenance.json.tmp"
    tmp.write_text(json.dumps(prov, indent=1, sort_keys=True, allow_nan=True) + "\n")
    os.replace(tmp, out / "provenance.json")
    return prov


def _already_published(dest: Path, results: Path, rid: str) -> bool:
    p = dest / "runs" / rid / "provenance.json"
    if not p.exists():
        return False
    prov = json.loads(p.read_text())
    h5 = results / "runs" / rid / "run.h5"
    st = h5.stat()
    return (prov["run_h5"]["bytes"] == st.st_size and prov["run_h5"].get("mtime_ns") == st.st_mtime_ns
            and all((results / "runs" / rid / f"run_{t}.csv").stat().st_mtime_ns
                    <= (dest / "runs" / rid / f"run_{t}.csv.gz").stat().st_mtime_ns
                    for t in RUN_TABLES))


def published_runs(dest) -> dict[str, dict]:
    """``{run id: provenance}`` of the runs published in ``dest`` (a folder with
    ``runs/<id>/provenance.json``)."""
    dest = Path(dest)
    out = {}
    for p in sorted((dest / "runs").glob("*/provenance.json")):
        out[p.parent.name] = json.loads(p.read_text())
    return out


def _union_hours(spans) -> float:
    """Hours covered by the union of clock intervals ('YYYY-mm-dd HH:MM:SS' pairs)."""
    iv = sorted((pd.Timestamp(a), pd.Timestamp(b)) for a, b in spans)
    total, cur = 0.0, None
    for a, b in iv:
        if cur is None or a > cur[1]:
            if cur is not None:
                total += (cur[1] - cur[0]).total_seconds()
            cur = [a, b]
        else:
            cur[1] = max(cur[1], b)
    if cur is not None:
        total += (cur[1] - cur[0]).total_seconds()
    return total / 3600.0


def campaign_summary(dest, table: pd.DataFrame, projected_hours: float | None = None) -> str:
    """``campaign.md``: runs by status, the core-hours of the runs made, and the campaign's wall
    time so far (the union of the published runs' logged stepping intervals, so that the hours
    the machine ran no campaign are not counted)."""
    dest = Path(dest)
    prov = published_runs(dest)
    spans = [tuple(sp) for p in prov.values() for sp in p["cost"].get("log_spans", [])]
    counts = table["status"].value_counts()
    done = table[table["status"] == "done"]
    lines = [f"# The campaign so far ({len(done)} of {len(table)} runs ended)", "",
             "| status | runs |", "|---|---:|"]
    lines += [f"| {k} | {int(v)} |" for k, v in counts.items()]
    logged = pd.to_numeric(done["steps_logged"], errors="coerce")
    steps = pd.to_numeric(done["n_steps_done"], errors="coerce")
    partial = done[~(logged >= steps)]
    lines += ["", f"- core-hours of the ended runs (stepping, one thread each): "
              f"{done['core_hours'].sum():.2f}, over {int(np.nansum(logged))} of their "
              f"{int(np.nansum(steps))} steps"
              + (f" (the logs of earlier jobs of {', '.join(partial['run_id'])} were not kept: "
                 f"their cost is that of their last job)" if len(partial) else ""),
              f"- wall time in which they stepped (union of their logged intervals): "
              f"{_union_hours(spans):.2f} h",
              "- regimes: " + ", ".join(f"{k} {int(v)}" for k, v in
                                        done["regime"].value_counts().items())]
    if projected_hours:
        lines.append(f"- projected for the whole campaign on 2 cores: {projected_hours:g} h")
    text = "\n".join(lines) + "\n"
    (dest / "campaign.md").write_text(text)
    return text


CAMPAIGN_COLUMNS = ["run_id", "status", "status_reason", "regime", "stop_reason", "n_steps_done",
                    "t_star_end", "unconverged_steps", "fit", "largest_overlap_d",
                    "capped_fraction", "largest_residual", "stepping_wall_s", "steps_logged",
                    "core_hours",
                    "sweeps_per_step", "ns_per_contact_sweep", "run_h5_bytes", "config_hash",
                    "chuteflow_commit"]


def publish_campaign(results, dest, run_ids, *, preset: str, commit: str | None = None,
                     packings=(), log=print) -> pd.DataFrame:
    """Publish every ended run of ``run_ids`` under ``results`` that is not yet published (or
    whose run file or tables changed), the packing tables ``packings`` (paths of
    tables/packing_<geometry>.csv), and rewrite ``dest/campaign.csv`` with one row per run of
    ``run_ids``. ``commit`` defaults to the HEAD of the git checkout holding ``results``."""
    results, dest = Path(results), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    commit = commit or _git_commit(results)
    for p in packings:
        p = Path(p)
        if p.exists():
            (dest / "packings").mkdir(exist_ok=True)
            for src in (p, p.with_name(p.name + ".json")):
                target = dest / "packings" / (src.name + ".gz")
                if src.exists() and (not target.exists()
                                     or target.stat().st_mtime_ns < src.stat().st_mtime_ns):
                    _gzip_to(src, target)
    rows = []
    for rid in run_ids:
        status, reason = run_status(results, rid)
        if status == "done" and not _already_published(dest, results, rid):
            publish_run(results, rid, dest, preset=preset, commit=commit)
            log(f"published {rid}")
        prov_path = dest / "runs" / rid / "provenance.json"
        if status != "done" and prov_path.exists():
            status, reason = "done", "published (its run file is not in this results tree)"
        row = dict(run_id=rid, status=status, status_reason=reason)
        if prov_path.exists():
            prov = json.loads(prov_path.read_text())
            c = prov["cost"]
            row.update(regime=prov["regime"], stop_reason=prov["stop_reason"],
                       n_steps_done=prov["n_steps_done"],
                       t_star_end=prov.get("t_star_end"),
                       unconverged_steps=prov["unconverged_steps"],
                       **{k: prov.get("health", {}).get(k) for k in
                          ("fit", "largest_overlap_d", "capped_fraction", "largest_residual")},
                       stepping_wall_s=c["stepping_wall_s"], core_hours=c["core_hours"],
                       steps_logged=c.get("steps_logged"),
                       sweeps_per_step=round(c["sweeps_per_step"], 2),
                       ns_per_contact_sweep=round(c["ns_per_contact_sweep"], 2),
                       run_h5_bytes=prov["run_h5"]["bytes"], config_hash=prov["config_hash"],
                       chuteflow_commit=prov["chuteflow_commit"])
        rows.append(row)
    table = pd.DataFrame(rows, columns=CAMPAIGN_COLUMNS)
    tmp = dest / "campaign.csv.tmp"
    table.to_csv(tmp, index=False)
    os.replace(tmp, dest / "campaign.csv")
    campaign_summary(dest, table)
    return table


def verify_digests(run_path, published: dict) -> list[str]:
    """Compare a run file's state digests with a published provenance's; returns the
    disagreements (empty: the run is the published one, bit for bit, at every checkpoint)."""
    every = int(published.get("checkpoint_every") or DEFAULT_CHECKPOINT_EVERY)
    mine = {s: d for s, _, d in frame_digests(run_path, every)}
    out = []
    for rec in published["digests"]:
        got = mine.get(rec["step"])
        if got is None:
            out.append(f"step {rec['step']}: no frame in {run_path}")
        elif got != rec["sha256"]:
            out.append(f"step {rec['step']}: {got[:16]}… against the published {rec['sha256'][:16]}…")
    return out


def rerun_check(provenance, packing_path, work_dir, steps: int | None = None,
                threads: int = 1, log=None) -> dict:
    """Make a published run again from its packing with the engine importable here, up to a
    published checkpoint, and compare the state digests there.

    ``provenance``: a run's ``provenance.json`` (path or dict); ``packing_path``: the packing
    of its geometry (checked against the provenance's packing digest by the run, through its
    geometry); ``work_dir``: where the rerun's checkpoint is written (``rerun.h5.parts``);
    ``steps``: the checkpoint to stop at (a published digest's step; default: the first).
    The rerun uses the published run configuration (the removed solver options' keys at their
    off values dropped, threads set to ``threads``: neither changes a step). Returns a dict:
    run_id, step, digest (the rerun's), published (the published digest at that step), equal,
    wall_s, published_commit. A paper run's first checkpoint (50 000 steps) takes ~5 min of one
    core."""
    import time

    import h5py

    from .config import drop_removed_solver_keys, geometry_from_dict, run_from_dict
    from .engine.run import Simulation
    from .provenance import state_digest

    prov = provenance if isinstance(provenance, dict) else json.loads(Path(provenance).read_text())
    published = {int(r["step"]): r["sha256"] for r in prov["digests"]}
    if steps is None:
        steps = min(published)
    if steps not in published:
        raise ValueError(f"no published digest at step {steps} for {prov['run_id']} "
                         f"(published: {', '.join(str(s) for s in sorted(published))})")
    every = int(prov.get("checkpoint_every") or DEFAULT_CHECKPOINT_EVERY)
    if steps % every:
        raise ValueError(f"step {steps} is not a checkpoint of {prov['run_id']} (every {every}); "
                         "the published digest at the run's end is checked by a whole rerun "
                         "(verify_digests)")
    run = json.loads(json.dumps(prov["config"]["run"]))
    drop_removed_solver_keys(run["solver"])
    run["solver"]["threads"] = int(threads)
    out = Path(work_dir) / "rerun.h5"
    os.makedirs(work_dir, exist_ok=True)
    t0 = time.time()
    sim = Simulation(packing_path, run_from_dict(run), out,
                     expect_geometry=geometry_from_dict(prov["config"]["geometry"]))
    sim.run(progress=False, resume=False, stop_after_steps=steps, log=log)
    with h5py.File(str(out) + ".parts/checkpoint.h5", "r") as f:
        step = int(f.attrs["step"])
        nf = sim.scene.n_free
        digest = state_digest(*(f[k][()][:nf] for k in ("x", "y", "angle", "vx", "vy", "omega")))
    return {"run_id": prov["run_id"], "step": step, "digest": digest,
            "published": published.get(step), "equal": digest == published.get(step),
            "wall_s": round(time.time() - t0, 1), "published_commit": prov["chuteflow_commit"]}


#: what publish_results copies, relative to results/<preset>/: the campaign's tables and fits
#: (text) and each figure's source data and the figure index; the images are rebuilt from these
#: (from_published) and not kept, so that the repository does not carry binary churn
RESULT_FILES = ("tables/runs.csv", "tables/phase_diagram.csv", "tables/paper_comparison.csv",
                "tables/paper_comparison.md", "tables/trends.csv", "tables/trends.md",
                "fits/global_fits.csv", "fits/tau_c_per_run.csv", "fits/local_coulomb.csv",
                "fits/local_coulomb_points.csv", "figures/README.md")


def publish_results(results, dest, *, preset: str, selection_note: str = "",
                    commit: str | None = None) -> list[Path]:
    """Copy the preset's fits, tables and figure source data (gzip'd) from ``results``
    (results/<preset>/, as the workflow made them: from the published runs with
    ``from_published``) into ``dest``/{tables,fits,figures}/, with a README.md saying which
    commit made them, when, and from which runs (``selection_note``: the workflow's note on a
    partial campaign). Every file is written to a temporary name and moved into place, the
    README last, so that an interrupted copy never leaves a README over stale tables. Returns
    the files written. A file missing from ``results`` is a FileNotFoundError naming it, before
    anything is written."""
    results, dest = Path(results), Path(dest)
    files = list(RESULT_FILES) + sorted(
        str(p.relative_to(results)) for p in (results / "figures").glob("*.data.csv"))
    missing = [f for f in files if not (results / f).is_file()]
    if missing:
        raise FileNotFoundError(f"not in {results}: {', '.join(missing)} (make them first: "
                                f"snakemake --config preset={preset} from_published={dest})")
    written = []
    for f in files:
        out = dest / f
        out.parent.mkdir(parents=True, exist_ok=True)
        if f.endswith(".data.csv"):  # gzip'd, with no time in the header: same data, same file
            out = out.with_name(out.name + ".gz")
            _gzip_to(results / f, out)
        else:
            tmp = out.with_name(out.name + ".tmp")
            shutil.copyfile(results / f, tmp)
            os.replace(tmp, out)
        written.append(out)
    # the commit of the workflow that made them (the working directory), else of the results
    commit = commit or _git_commit(Path.cwd()) or _git_commit(results) or "unknown"
    n_runs = len(pd.read_csv(results / "tables" / "runs.csv"))
    readme = dest / "RESULTS.md"
    tmp = readme.with_name("RESULTS.md.tmp")
    tmp.write_text(
        f"# The {preset} preset's results, from its published runs\n\n"
        f"`tables/`, `fits/` and the figures' source data (`figures/*.data.csv.gz`, "
        f"`figures/README.md`) as `snakemake --config preset={preset} "
        f"from_published=<this folder>` makes them, copied by `snakemake publish_results` "
        f"(chuteflow.publish.publish_results). The figures themselves are rebuilt from the "
        f"published runs by that command and are not kept here.\n\n"
        f"- made by commit {commit} on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n"
        f"- from {n_runs} runs (tables/runs.csv; their status: campaign.csv)\n"
        + (f"- {selection_note}\n" if selection_note else ""))
    os.replace(tmp, readme)
    written.append(readme)
    return written


# --- the README's paper-scale table -----------------------------------------------------------
#: the markers of the README block that :func:`readme_results` writes (nothing between them is
#: edited by hand: tests/test_readme_results.py checks the block against the published tables)
README_BEGIN = ("<!-- begin paper-scale results: written by `chuteflow readme-results` from "
                "published/paper; do not edit -->")
README_END = "<!-- end paper-scale results -->"

#: the comparison table's quantities, as the README names them (chuteflow.fits' keys)
_QUANTITY_LABEL = {
    "mu0": "μ0 of μ(I) (Fig. 9b)", "dmu_over_I0": "Δμ/I0 of μ(I) (Fig. 9b)",
    "k_umax": "k = τ_c/(F_c/d) from u_max (Sec. V B)",
    "k_Hc_0.01": "k from H_c, cutoff 0.01 (eq. 18)",
    "k_Hc_0.007": "k from H_c, cutoff 0.007 (eq. 18)",
    "k_Hc_0.005": "k from H_c, cutoff 0.005 (eq. 18)",
    "k_rumpf_Z": "Rumpf's k with Z (eq. 19)", "k_rumpf_Zc": "Rumpf's k with Z_c (eq. 19)",
    "lambda_slip": "λ_slip/d (Sec. V E)",
}


def _sig(x: float, err: float) -> str:
    """x ± err with err to 2 significant digits and x to the same decimal."""
    if not (np.isfinite(x) and np.isfinite(err)) or err <= 0:
        return f"{x:.4g}"
    dec = max(0, 1 - int(np.floor(np.log10(err))))
    return f"{x:.{dec}f} ± {err:.{dec}f}"


def results_summary(published) -> str:
    """The paper-scale results as markdown, from a published campaign's tables
    (``published``/tables/paper_comparison.csv and trends.csv, campaign.csv): one table of the
    paper's numbers against chuteflow's (± 1σ, runs used, within 2σ), one of the trends' signs.
    What cannot be fitted yet says why (the fit's own note)."""
    published = Path(published)
    comp = pd.read_csv(published / "tables" / "paper_comparison.csv")
    trends = pd.read_csv(published / "tables" / "trends.csv")
    for df, cols in ((comp, ("measured", "uncertainty")), (trends, ("slope", "slope_err"))):
        for c in cols:  # "–" or empty where not fitted
            df[c] = pd.to_numeric(df[c], errors="coerce")
    campaign = pd.read_csv(published / "campaign.csv")
    n_done = int((campaign["status"] == "done").sum())
    n_runs = len(pd.read_csv(published / "tables" / "runs.csv"))
    where = f"{published.resolve().parent.name}/{published.resolve().name}"  # published/<preset>
    lines = [f"chuteflow on the paper's own box (80 d, H ≈ 64 d, 5280 grains): "
             f"**{n_done} of the campaign's {len(campaign)} runs ended** and published, "
             f"{n_runs} in the tables below ({where}/RESULTS.md). A fit that "
             f"its runs cannot support yet says why.", "",
             "| quantity | the paper | chuteflow, paper campaign (± 1σ) | runs | within 2σ |",
             "|---|---:|---:|---:|---|"]
    for r in comp.itertuples():
        label = _QUANTITY_LABEL.get(r.quantity, r.quantity)
        if np.isfinite(r.measured):
            value, agree = _sig(r.measured, r.uncertainty), str(r.agree)
        else:
            value, agree = str(r.note).replace("|", "/"), "–"
        lines.append(f"| {label} | {r.paper_reported:g} | {value} | {int(r.n)} | {agree} |")
    lines += ["", "| trend (Secs. IV–V) | the paper's sign | slope ± 1σ | runs | verdict |",
              "|---|---:|---:|---:|---|"]
    for r in trends.itertuples():
        value = _sig(r.slope, r.slope_err) if np.isfinite(r.slope) else "–"
        sign = "+" if r.paper_sign > 0 else "−"
        lines.append(f"| {r.description} | {sign} | {value} | {int(r.n)} | "
                     f"{str(r.verdict).replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def readme_results(readme_text: str, published) -> str:
    """``readme_text`` with the block between README_BEGIN and README_END replaced by
    :func:`results_summary` of ``published``. ValueError if the markers are missing."""
    i, j = readme_text.find(README_BEGIN), readme_text.find(README_END)
    if i < 0 or j < i:
        raise ValueError(f"the README has no block {README_BEGIN!r} ... {README_END!r}")
    return (readme_text[:i + len(README_BEGIN)] + "\n" + results_summary(published)
            + readme_text[j:])
