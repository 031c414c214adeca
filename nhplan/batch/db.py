"""The results database: SQLite in OMPL's benchmark schema, one row per run, never lost.

OMPL's tables (``experiments``, ``plannerConfigs``, ``enums``, ``runs``, ``progress``) with OMPL's
column names where the metric exists there (``time``, ``solved``, ``solution_length``, ``status``,
``seed``, ``memory``, ``solution_clearance``, ``solution_segments``, ``approximate_solution``,
``correct_solution``), so tools written for OMPL benchmark databases (its
``ompl_benchmark_statistics.py`` views, Planner Arena) read it; nhplan's own columns beside them.

* An experiment is one problem: a scenario file (by content hash), a query, a vehicle and a time
  limit; a planner configuration is a ``plannerConfigs`` row; a run is (experiment, planner, seed).
* Each run is inserted and committed in one transaction (WAL journal): a batch killed at any moment
  leaves whole rows only, and ``runs.run_key`` is UNIQUE, so no run is recorded twice.
* One batch writes a database at a time: an advisory lock (``flock``) on the file, released by the
  kernel when the process dies, however it dies.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import socket
import sqlite3
import time

from nhplan.errors import NhplanError

#: OMPL's status enum (ompl::base::PlannerStatus), which Planner Arena shows; nhplan's statuses map onto it
OMPL_STATUS = ["Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
               "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible"]
STATUS_CODE = {"solved": 6, "no-path": 9, "timeout": 4, "invalid-start": 1, "invalid-goal": 2, "error": 8,
               "crashed": 7}
#: every status a run can end with
STATUSES = tuple(STATUS_CODE)

#: the run columns: OMPL's names first, then nhplan's (name, SQL type)
RUN_COLUMNS = [
    ("time", "REAL"), ("solved", "BOOLEAN"), ("solution_length", "REAL"), ("status", "ENUM"), ("seed", "INTEGER"),
    ("memory", "REAL"), ("solution_clearance", "REAL"), ("solution_segments", "INTEGER"),
    ("approximate_solution", "BOOLEAN"), ("correct_solution", "BOOLEAN"),
    ("run_key", "TEXT"), ("scenario", "TEXT"), ("scenario_hash", "TEXT"), ("query", "TEXT"), ("vehicle", "TEXT"),
    ("planner", "TEXT"), ("planner_options", "TEXT"), ("time_limit", "REAL"), ("nhplan_version", "TEXT"),
    ("nhplan_status", "TEXT"), ("goal_error", "REAL"),
    ("time_global", "REAL"), ("time_approximate", "REAL"), ("time_optimize", "REAL"), ("time_certify", "REAL"),
    ("time_first_path", "REAL"), ("time_total", "REAL"),
    ("cusps", "INTEGER"), ("max_curvature", "REAL"), ("mean_curvature", "REAL"), ("aol", "REAL"),
    ("min_clearance", "REAL"), ("mean_clearance", "REAL"), ("pieces", "INTEGER"), ("steering_calls", "INTEGER"),
    ("peak_memory_mb", "REAL"), ("run_overhead", "REAL"), ("message", "TEXT"), ("path", "BLOB"), ("worker", "TEXT"),
    ("finished", "DATETIME"),
]
RUN_NAMES = [c for c, _ in RUN_COLUMNS]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS experiments
  (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL, timelimit REAL,
   memorylimit REAL, runcount INTEGER, version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT,
   date DATETIME, seed VARCHAR(24), setup TEXT, experiment_key TEXT UNIQUE);
CREATE TABLE IF NOT EXISTS plannerConfigs
  (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL UNIQUE, settings TEXT);
CREATE TABLE IF NOT EXISTS enums
  (name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE IF NOT EXISTS runs
  (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER, {columns},
   FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
   FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE UNIQUE INDEX IF NOT EXISTS runs_run_key ON runs (run_key);
CREATE TABLE IF NOT EXISTS progress
  (runid INTEGER, time REAL, best_cost REAL, PRIMARY KEY (runid, time),
   FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS nhplan_batch (key TEXT PRIMARY KEY, value TEXT);
"""


class DatabaseError(NhplanError):
    """A results database that cannot be used (not one, locked, unreadable)."""


class ResultsDB:
    """The batch's results database (see the module docstring).

    Parameters
    ----------
    path : str
    fresh : bool
        Remove the runs recorded before (an nhplan database only; anything else is refused).
    lock : bool
        Take the writer's lock (a reader, e.g. the report, does not).
    """

    def __init__(self, path: str, fresh: bool = False, lock: bool = True):
        self.path = os.fspath(path)
        self._lock_fd = None
        existed = os.path.exists(self.path) and os.path.getsize(self.path) > 0
        if lock:
            self._take_lock()
        try:
            self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self.conn.execute("PRAGMA foreign_keys = ON")
            if existed:
                self._check_existing()
            if lock:
                self.conn.execute("PRAGMA journal_mode = WAL")
                self.conn.execute("PRAGMA synchronous = NORMAL")
                cols = ", ".join(f"{c} {t}" for c, t in RUN_COLUMNS)
                self.conn.executescript(_SCHEMA.format(columns=cols))
                if fresh:
                    with self.transaction():
                        for t in ("progress", "runs", "experiments", "plannerConfigs"):
                            self.conn.execute(f"DELETE FROM {t}")
                self._enums()
        except sqlite3.DatabaseError as e:
            self.close()
            raise DatabaseError(f"not usable as a results database: {e}", file=self.path) from None

    # -- opening ---------------------------------------------------------------------------
    def _take_lock(self):
        d = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(d):
            raise DatabaseError("its folder does not exist", file=self.path)
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise DatabaseError(f"cannot open: {e.strerror}", file=self.path) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise DatabaseError("another batch is writing to this database (it is locked); wait for it "
                                "or give another --db", file=self.path) from None
        self._lock_fd = fd

    def _check_existing(self):
        tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if not tables:
            return
        if "runs" not in tables or "experiments" not in tables:
            raise DatabaseError("not an nhplan or OMPL benchmark database (tables: "
                                + ", ".join(sorted(tables)[:6]) + "); give another --db", file=self.path)
        cols = {r[1] for r in self.conn.execute("PRAGMA table_info(runs)")}
        if "run_key" not in cols:
            raise DatabaseError("an OMPL benchmark database without nhplan's columns; nhplan does not add "
                                "runs to it (give another --db)", file=self.path)

    def _enums(self):
        with self.transaction():
            self.conn.executemany("INSERT OR IGNORE INTO enums VALUES ('status', ?, ?)", list(enumerate(OMPL_STATUS)))

    def transaction(self):
        return _Transaction(self.conn)

    def close(self):
        conn = getattr(self, "conn", None)
        if conn is not None:
            conn.close()
            self.conn = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- reading ---------------------------------------------------------------------------
    def done_keys(self) -> set:
        return {r[0] for r in self.conn.execute("SELECT run_key FROM runs")}

    def rows(self) -> list[dict]:
        """Every run as a dict of :data:`RUN_NAMES` (without the stored path)."""
        names = [c for c in RUN_NAMES if c != "path"]
        cur = self.conn.execute(f"SELECT {', '.join(names)} FROM runs ORDER BY id")
        return [dict(zip(names, r)) for r in cur]

    # -- writing ---------------------------------------------------------------------------
    def _experiment(self, run) -> int:
        from nhplan import __version__
        key = "|".join((run.digest, run.query, run.vehicle, f"{run.time_limit:g}"))
        r = self.conn.execute("SELECT id FROM experiments WHERE experiment_key = ?", (key,)).fetchone()
        if r:
            return r[0]
        setup = json.dumps({"scenario": run.scenario, "scenario_hash": run.digest, "query": run.query,
                            "vehicle": run.vehicle, "start": list(run.start), "goal": list(run.goal)})
        cur = self.conn.execute(
            "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, version, hostname, "
            "cpuinfo, date, seed, setup, experiment_key) VALUES (?, 0, ?, 0, 0, ?, ?, ?, ?, ?, ?, ?)",
            (f"{os.path.basename(run.scenario)} / {run.query} / {run.vehicle}", run.time_limit,
             f"nhplan {__version__}", socket.gethostname(), f"{platform.machine()}, {os.cpu_count()} cores",
             time.strftime("%Y-%m-%d %H:%M:%S"), str(run.seed), setup, key))
        return cur.lastrowid

    def _planner(self, pc) -> int:
        r = self.conn.execute("SELECT id FROM plannerConfigs WHERE name = ?", (pc.label,)).fetchone()
        if r:
            return r[0]
        settings = json.dumps({"kind": pc.kind, "planner": pc.planner, **{k: v for k, v in pc.options}})
        return self.conn.execute("INSERT INTO plannerConfigs (name, settings) VALUES (?, ?)",
                                 (pc.label, settings)).lastrowid

    def add(self, run, row: dict) -> bool:
        """Record one run (one transaction); False when its key was recorded already."""
        with self.transaction():
            if self.conn.execute("SELECT 1 FROM runs WHERE run_key = ?", (run.key,)).fetchone():
                return False
            eid, pid = self._experiment(run), self._planner(run.planner)
            vals = dict(row)
            from nhplan import __version__
            vals.update(run_key=run.key, nhplan_version=__version__, scenario=run.scenario, scenario_hash=run.digest, query=run.query,
                        vehicle=run.vehicle, planner=run.planner.label,
                        planner_options=json.dumps(dict(run.planner.options)), time_limit=run.time_limit,
                        seed=run.seed, finished=time.strftime("%Y-%m-%d %H:%M:%S"))
            vals["status"] = STATUS_CODE[vals["nhplan_status"]]
            names = [c for c in RUN_NAMES if c in vals]
            cur = self.conn.execute(
                f"INSERT INTO runs (experimentid, plannerid, {', '.join(names)}) VALUES "
                f"(?, ?, {', '.join('?' * len(names))})", [eid, pid] + [_sql(vals[c]) for c in names])
            for t, c in row.get("progress", ()):
                self.conn.execute("INSERT OR IGNORE INTO progress VALUES (?, ?, ?)", (cur.lastrowid, t, c))
            self.conn.execute("UPDATE experiments SET runcount = runcount + 1, totaltime = totaltime + ? "
                              "WHERE id = ?", (float(vals.get("time") or 0.0), eid))
        return True


def _sql(v):
    if isinstance(v, float) and v != v:
        return None
    if isinstance(v, bool):
        return int(v)
    return v


class _Transaction:
    def __init__(self, conn):
        self.conn = conn

    def __enter__(self):
        self.conn.execute("BEGIN IMMEDIATE")
        return self.conn

    def __exit__(self, typ, *rest):
        self.conn.execute("COMMIT" if typ is None else "ROLLBACK")
        return False
