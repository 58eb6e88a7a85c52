"""State digests, the simulate log's progress lines and a published run's digests (chuteflow.provenance,
chuteflow.publish) on synthetic inputs whose answers are known."""
import hashlib
import json

import h5py
import numpy as np
import pytest

from chuteflow.provenance import STATE_FIELDS, frame_digests, read_progress, state_digest
from chuteflow.publish import verify_digests


def _arrays(n=5, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=n) for _ in STATE_FIELDS]


def test_state_digest_is_sha256_of_the_fields_bytes_in_order():
    a = _arrays()
    expected = hashlib.sha256(b"".join(x.astype(np.float64).tobytes() for x in a)).hexdigest()
    assert state_digest(*a) == expected
    # the order of the fields matters: x and y swapped is another state
    assert state_digest(a[1], a[0], *a[2:]) != expected


def test_one_last_bit_changes_the_digest():
    a = _arrays()
    b = [x.copy() for x in a]
    b[4][3] = np.nextafter(b[4][3], np.inf)  # vy of one grain, one ulp
    assert state_digest(*a) != state_digest(*b)
    assert state_digest(*a) == state_digest(*[x.copy() for x in a])


def _run_file(path, steps, n=4):
    """A run file holding only what the digests read: frames/step, time and the state fields."""
    rng = np.random.default_rng(1)
    with h5py.File(path, "w") as f:
        f["frames/step"] = np.asarray(steps)
        f["frames/time"] = np.asarray(steps) * 2e-4
        for k in STATE_FIELDS:
            f[f"frames/{k}"] = rng.normal(size=(len(steps), n))
    return path


def test_frame_digests_at_the_checkpoints_and_the_last_frame(tmp_path):
    path = _run_file(tmp_path / "run.h5", [0, 500, 1000, 1500, 2000, 2300])
    got = frame_digests(path, 1000)
    assert [s for s, _, _ in got] == [1000, 2000, 2300]
    with h5py.File(path) as f:
        k = 4  # step 2000
        want = state_digest(*(f[f"frames/{n}"][k] for n in STATE_FIELDS))
    assert got[1][2] == want
    assert got[1][1] == pytest.approx(0.4)
    assert len(frame_digests(path)) == 6


def test_verify_digests_names_the_steps_that_differ(tmp_path):
    path = _run_file(tmp_path / "run.h5", [0, 1000, 2000])
    published = dict(checkpoint_every=1000,
                     digests=[dict(step=s, time_s=t, sha256=d) for s, t, d in frame_digests(path, 1000)])
    assert verify_digests(path, published) == []
    published["digests"][0]["sha256"] = "0" * 64
    published["digests"].append(dict(step=3000, time_s=0.6, sha256="1" * 64))
    problems = verify_digests(path, published)
    assert len(problems) == 2
    assert problems[0].startswith("step 1000:") and "no frame" in problems[1]


LOG = """\
2026-12-21 10:00:00 run.h5: started of 500000 (5280 free grains)
2026-12-21 10:15:00 step 50000/500000: t* = 55.5, V = 17.9 sqrt(g d), 173 sweeps and 31.9 ms per step over the last 50000 steps
2026-12-21 10:20:00 step 60000/500000: t* = 66.6, V = 18.1 sqrt(g d), 120 sweeps and 20.5 ms per step over the last 10000 steps
2026-12-21 12:00:00 run.h5: resumed at step 50000 of 500000 (5280 free grains)
2026-12-21 12:16:00 step 100000/500000: t* = 111.0, V = 20.7 sqrt(g d), 108 sweeps and 18.7 ms per step over the last 50000 steps
results/paper/runs/x/run.h5: 100000 steps (t = 111.0 √(H/g)), regime steady; ...
"""


def test_read_progress_follows_a_resume(tmp_path):
    log = tmp_path / "x.log"
    log.write_text(LOG)
    iv = read_progress(log)
    assert [(i["step_from"], i["step_to"]) for i in iv] == [(0, 50000), (50000, 60000), (50000, 100000)]
    assert iv[2]["log_time_from"] == "2026-12-21 12:00:00"
    assert iv[0]["ms_per_step"] == 31.9 and iv[0]["sweeps_per_step"] == 173.0
    assert sum(i["ms_per_step"] * i["steps"] for i in iv) / 1e3 == pytest.approx(
        50000 * 31.9e-3 + 10000 * 20.5e-3 + 50000 * 18.7e-3)


def test_read_progress_refuses_a_gap(tmp_path):
    """A line whose interval does not start at the previous mark (a lost line) is refused."""
    lines = LOG.splitlines()
    log = tmp_path / "x.log"
    log.write_text("\n".join([lines[0], lines[2]]) + "\n")  # 50000-60000 right after the start
    with pytest.raises(ValueError, match="previous mark is step 0"):
        read_progress(log)


def test_read_progress_reads_a_history_then_the_last_log_as_one(tmp_path):
    """A run's jobs: the first job's log (kept in the history), the resumed job's log; read in
    turn they give the intervals of the whole log, and a lost line between them is refused."""
    lines = LOG.splitlines()
    whole, first, second = tmp_path / "whole.log", tmp_path / "x.log.history", tmp_path / "x.log"
    whole.write_text(LOG)
    first.write_text("\n".join(lines[:3]) + "\n")
    second.write_text("\n".join(lines[3:]) + "\n")
    assert read_progress([first, second]) == read_progress(whole)
    first.write_text(lines[0] + "\n")
    second.write_text(lines[2] + "\n")  # the 50000 line lost: 50000-60000 right after the start
    with pytest.raises(ValueError, match="previous mark is step 0"):
        read_progress([first, second])


def test_the_cost_reads_the_history_and_says_what_it_covers(tmp_path):
    from chuteflow.publish import progress_logs
    logs = tmp_path / "logs" / "simulate"
    logs.mkdir(parents=True)
    lines = LOG.splitlines()
    log = logs / "x.log"
    # a job that wrote no history: the log alone
    log.write_text("\n".join(lines[3:]) + "\n")
    assert progress_logs(tmp_path, "x") == [log]
    # a history of the earlier job, the last job not in it: both, history first
    hist = logs / "x.log.history"
    hist.write_text("\n".join(lines[:3]) + "\n")
    assert progress_logs(tmp_path, "x") == [hist, log]
    # the last job teed into the history too: the history alone
    hist.write_text(LOG)
    assert progress_logs(tmp_path, "x") == [hist]
    assert progress_logs(tmp_path, "missing") == []
