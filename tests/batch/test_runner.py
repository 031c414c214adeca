"""Running studies: the database (OMPL's schema, resume, fresh, refusals), the same rows with 1 or 2
local workers and on a Dask cluster, a batch killed (SIGKILL) or interrupted (Ctrl-C) in the middle."""

from __future__ import annotations

import fcntl
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from conftest import DATA, MAPS, ROOT
from nhplan.batch import DatabaseError, ResultsDB, make_study, run_study

QUICK = "nhplan:optimize=false,restarts=0"


def _study(seeds=(0, 1), planners=(QUICK, "ompl:rrtconnect")):
    return make_study([str(MAPS / "perpendicular.yaml"), str(MAPS / "deadend.yaml")], planners=list(planners),
                      seeds=list(seeds), time_limit=5)


def _outcomes(db):
    return {(r["scenario_hash"], r["query"], r["planner"], r["seed"]):
            (r["nhplan_status"], None if r["solution_length"] is None else round(r["solution_length"], 9), r["cusps"])
            for r in db.rows()}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    p = str(tmp_path_factory.mktemp("db") / "one.db")
    with ResultsDB(p) as db:
        s = run_study(_study(), db, workers=1)
        return p, s, _outcomes(db)


def test_every_run_is_one_row_in_ompls_schema(one_worker):
    p, summary, rows = one_worker
    assert summary.finished == summary.planned == len(_study().runs()) and not summary.interrupted
    c = sqlite3.connect(p)
    tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"experiments", "plannerConfigs", "runs", "progress", "enums"} <= tables
    cols = {r[1] for r in c.execute("PRAGMA table_info(runs)")}
    assert {"time", "solved", "solution_length", "status", "seed", "experimentid", "plannerid", "goal_error",
            "time_first_path", "mean_clearance", "peak_memory_mb", "scenario_hash", "nhplan_version"} <= cols
    assert c.execute("SELECT COUNT(*) FROM plannerConfigs").fetchone()[0] == 2
    assert c.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == 4             # 4 queries, 1 vehicle
    assert c.execute("SELECT SUM(runcount) FROM experiments").fetchone()[0] == summary.planned
    # OMPL's status enum: solved runs are "Exact solution"
    assert c.execute("SELECT COUNT(*) FROM runs r JOIN enums e ON e.name='status' AND e.value=r.status "
                     "WHERE r.solved=1 AND e.description='Exact solution'").fetchone()[0] == summary.solved
    assert c.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    from nhplan import __version__
    assert {v for (v,) in c.execute("SELECT DISTINCT nhplan_version FROM runs")} == {__version__}
    assert c.execute("SELECT COUNT(*) FROM runs WHERE time_limit != 5 OR scenario_hash IS NULL").fetchone()[0] == 0


def test_a_notebook_gets_the_rows_without_a_database_file():
    st = make_study([str(MAPS / "perpendicular.yaml")], planners=[QUICK], seeds=[0])
    seen = []
    s = run_study(st, workers=1, on_row=lambda run, row: seen.append(run.key))
    assert [r.key for r, _ in s.rows] == seen and len(seen) == 2
    assert all(row["nhplan_status"] == "solved" for _, row in s.rows)


def test_ompls_own_view_computation_runs_on_the_database(one_worker, tmp_path):
    import shutil
    from ompl.tools import computeViews
    p = str(tmp_path / "copy.db")
    shutil.copy(one_worker[0], p)
    computeViews(p, False)
    c = sqlite3.connect(p)
    best = c.execute("SELECT * FROM bestPlannerConfigs").fetchall()
    assert len(best) == 2 and all(0 <= b[1] <= 1 for b in best)
    assert len(c.execute("SELECT * FROM bestPlannerConfigsPerExperiment").fetchall()) == 8


def test_the_same_study_resumes_and_fresh_starts_over(one_worker, tmp_path):
    import shutil
    p = str(tmp_path / "r.db")
    shutil.copy(one_worker[0], p)
    with ResultsDB(p) as db:
        s = run_study(_study(), db, workers=1)
        assert s.finished == 0 and s.skipped == s.planned
        more = run_study(_study(seeds=(0, 1, 2)), db, workers=1)
        assert more.finished == more.planned // 3 and more.skipped == s.planned
        assert len(db.rows()) == more.planned
    with ResultsDB(p, fresh=True) as db:
        assert db.rows() == []


def test_two_workers_give_the_same_rows(one_worker, tmp_path):
    with ResultsDB(str(tmp_path / "two.db")) as db:
        run_study(_study(), db, workers=2)
        assert _outcomes(db) == one_worker[2]


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_rows(one_worker, tmp_path):
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster:
        with ResultsDB(str(tmp_path / "dask.db")) as db:
            s = run_study(_study(), db, dask=cluster.scheduler_address)
            assert s.finished == s.planned
            assert _outcomes(db) == one_worker[2]
            assert len({r["worker"].split(":")[1] for r in db.rows()}) >= 1


def test_published_queries_inside_obstacles_are_rows_not_crashes(tmp_path):
    st = make_study([str(DATA / "benchmr" / "parking1.svg")], planners=[QUICK, "ompl:rrtconnect"], vehicles=["car"])
    with ResultsDB(str(tmp_path / "b.db")) as db:
        s = run_study(st, db, workers=1)
        rows = db.rows()
    assert s.finished == len(rows) == 10
    assert {r["nhplan_status"] for r in rows} <= {"invalid-start", "invalid-goal"}
    assert all("collision" in r["message"] for r in rows)


def test_databases_that_cannot_be_used_are_one_line_errors(tmp_path):
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(DatabaseError, match="not usable"):
        ResultsDB(str(junk))
    other = tmp_path / "other.db"
    c = sqlite3.connect(other)
    c.execute("CREATE TABLE people (name TEXT)")
    c.commit()
    c.close()
    with pytest.raises(DatabaseError, match="not an nhplan or OMPL benchmark database"):
        ResultsDB(str(other))
    ompl_db = tmp_path / "ompl.db"
    c = sqlite3.connect(ompl_db)
    c.executescript("CREATE TABLE experiments (id INTEGER); CREATE TABLE runs (id INTEGER, time REAL);")
    c.close()
    with pytest.raises(DatabaseError, match="without nhplan's columns"):
        ResultsDB(str(ompl_db))
    held = tmp_path / "held.db"
    with ResultsDB(str(held)):
        with pytest.raises(DatabaseError, match="locked"):
            ResultsDB(str(held))
    with ResultsDB(str(held)):          # released on close
        pass
    fd = os.open(held, os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)       # another process's lock looks the same
    try:
        with pytest.raises(DatabaseError, match="locked"):
            ResultsDB(str(held))
    finally:
        os.close(fd)


# ---------------------------------------------------------------- a real batch process, a real signal
#: runs in the batch below (2 queries x 300 seeds): long enough that the signal comes mid-batch
BATCH_RUNS = 600
BATCH = [sys.executable, "-m", "nhplan", "batch", str(MAPS / "perpendicular.yaml"), "--planner", QUICK,
         "--seeds", "300", "--workers", "2", "--time", "5"]


def _rows_when(path, n, proc, timeout=120):
    t = time.time()
    while time.time() - t < timeout:
        assert proc.poll() is None, proc.communicate()
        if os.path.exists(path):
            try:
                c = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1)
                k = c.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
                c.close()
                if k >= n:
                    return k
            except sqlite3.OperationalError:
                pass
        time.sleep(0.05)
    raise AssertionError("the batch recorded nothing")


def _check_whole(path):
    c = sqlite3.connect(path)
    assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    keys = [r[0] for r in c.execute("SELECT run_key FROM runs")]
    assert len(keys) == len(set(keys))
    assert c.execute("SELECT COUNT(*) FROM runs WHERE nhplan_status IS NULL OR finished IS NULL OR time IS NULL "
                     "OR experimentid IS NULL").fetchone()[0] == 0
    rows = c.execute("SELECT id, run_key, nhplan_status, solution_length FROM runs ORDER BY id").fetchall()
    c.close()
    return rows


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_batch_stopped_in_the_middle_keeps_whole_rows_and_resumes(tmp_path, sig):
    db = str(tmp_path / "k.db")
    # Ctrl-C's default in the batch, whatever this test was started with (a shell's background job
    # inherits SIGINT ignored, and Python then leaves it ignored)
    proc = subprocess.Popen(BATCH + ["--db", db], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _rows_when(db, 5, proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err
        assert "interrupted:" in err and "Traceback" not in err and "Traceback" not in out
    else:
        assert proc.returncode == -signal.SIGKILL
    before = _check_whole(db)
    assert 5 <= len(before) < BATCH_RUNS
    t = time.time()
    while time.time() - t < 10:          # the workers go with the batch (and release the lock)
        ps = subprocess.run(["pgrep", "-f", f"--db {db}"], capture_output=True, text=True).stdout.split()
        if not ps:
            break
        time.sleep(0.1)
    again = subprocess.run(BATCH + ["--db", db], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    after = _check_whole(db)
    assert len(after) == BATCH_RUNS
    assert after[:len(before)] == before                  # nothing recorded before was touched
    assert f"{len(before)} were recorded before" in again.stdout
