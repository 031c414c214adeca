"""Running a study: the runs not yet in the database, on a local pool or a Dask cluster; the
client alone writes the database, one committed row per finished run."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from nhplan.errors import NhplanError


@dataclass
class BatchSummary:
    """What a batch did: runs planned, skipped (already recorded), finished, and per status."""

    planned: int = 0
    skipped: int = 0
    finished: int = 0
    statuses: dict = field(default_factory=dict)
    interrupted: bool = False
    wall_s: float = 0.0
    rows: list = field(default_factory=list)      # (RunSpec, row) of this batch
    record_s: list = field(default_factory=list)  # seconds each row took to commit

    @property
    def solved(self) -> int:
        return self.statuses.get("solved", 0)

    def table(self) -> str:
        """Per planner: runs, solved, median time to the first certified path, median length."""
        from nhplan.batch.report import median as _median
        by = {}
        for run, row in self.rows:
            by.setdefault(run.planner.label, []).append(row)
        lines = ["| planner | runs | solved | median first path (s) | median time (s) | median length (m) |",
                 "|---|---|---|---|---|---|"]
        for label, rows in by.items():
            ok = [r for r in rows if r.get("solved")]
            lines.append(f"| {label} | {len(rows)} | {len(ok)} ({100 * len(ok) / len(rows):.0f} %) | "
                         f"{_median([r.get('time_first_path') for r in ok]):.3f} | "
                         f"{_median([r.get('time') for r in rows]):.3f} | "
                         f"{_median([r.get('solution_length') for r in ok]):.2f} |")
        return "\n".join(lines)


class Progress:
    """A one-line progress bar on a terminal (ETA, solved, failures); off a terminal one line every
    10 %; nothing when ``quiet``."""

    def __init__(self, total: int, quiet: bool = False, stream=None):
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.done = self.solved = 0
        self._last_decile = 0

    def update(self, status: str):
        self.done += 1
        self.solved += status == "solved"
        if self.quiet or self.total == 0:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done)
        text = (f"{self.done}/{self.total} runs, {self.solved} solved, {self.done - self.solved} not, "
                f"{_clock(el)} elapsed, ETA {_clock(eta)}")
        if self.tty:
            w = 24
            k = int(w * self.done / self.total)
            self.stream.write(f"\r[{'#' * k}{'.' * (w - k)}] {text} ")
            self.stream.flush()
        elif 10 * self.done // self.total > self._last_decile or self.done == self.total:
            self._last_decile = 10 * self.done // self.total
            self.stream.write(text + "\n")

    def close(self):
        if self.tty and not self.quiet and self.done:
            self.stream.write("\n")


def _clock(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def run_study(study, db=None, *, workers: int | None = None, dask: str | None = None, quiet: bool = True,
              progress_stream=None, on_row=None) -> BatchSummary:
    """Run every run of ``study`` that ``db`` has not recorded; record each as it finishes.

    Parameters
    ----------
    study : Study
    db : ResultsDB, optional
        Where the rows go; default a temporary database, removed afterwards (the rows are in the
        summary).
    workers : int, optional
        Local worker processes (default: the number of cores). Ignored with ``dask``.
    dask : str or distributed.Client, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``), or a client; the maps go to
        its workers with the tasks, so they need nhplan installed but no shared file system.
    quiet : bool
        No progress bar.
    on_row : callable, optional
        ``on_row(run, row)`` after each run is recorded.

    Returns
    -------
    BatchSummary
        ``interrupted`` when Ctrl-C stopped it (the runs in flight are not recorded).

    Examples
    --------
    >>> from nhplan.batch import make_study, ResultsDB, run_study      # doctest: +SKIP
    >>> study = make_study(["maps/parking.yaml"], seeds=[0, 1])          # doctest: +SKIP
    >>> with ResultsDB("parking.db") as db:                              # doctest: +SKIP
    ...     print(run_study(study, db).table())
    >>> rows = [row for run, row in run_study(study).rows]                # doctest: +SKIP
    """
    if db is None:
        import tempfile
        from nhplan.batch.db import ResultsDB
        with tempfile.TemporaryDirectory(prefix="nhplan-batch-") as d, ResultsDB(os.path.join(d, "batch.db")) as tmp:
            return run_study(study, tmp, workers=workers, dask=dask, quiet=quiet, progress_stream=progress_stream,
                             on_row=on_row)
    runs = study.runs()
    done = db.done_keys()
    todo = [r for r in runs if r.key not in done]
    summary = BatchSummary(planned=len(runs), skipped=len(runs) - len(todo))
    bar = Progress(len(todo), quiet, progress_stream)
    t0 = time.perf_counter()
    by_path = {sc.path: sc for sc in study.scenarios}

    def record(run, row):
        tr = time.perf_counter()
        added = db.add(run, row)
        summary.record_s.append(time.perf_counter() - tr)
        if added:
            summary.finished += 1
            st = row["nhplan_status"]
            summary.statuses[st] = summary.statuses.get(st, 0) + 1
            summary.rows.append((run, row))
            if on_row is not None:
                on_row(run, row)
        bar.update(row["nhplan_status"])

    try:
        if not todo:
            pass
        elif dask:
            _run_dask(study, todo, by_path, dask, record)
        else:
            _run_local(study, todo, by_path, workers or os.cpu_count() or 1, record)
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        bar.close()
        summary.wall_s = time.perf_counter() - t0
    return summary


def _vehicle(study, run, by_path):
    return study.vehicle(run.vehicle, by_path[run.scenario])


def _run_local(study, todo, by_path, workers, record):
    if workers < 1:
        raise NhplanError(f"expected at least 1 worker, got {workers}", entry="--workers")
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from nhplan.batch.execute import error_row, execute, host_initializer
    ex = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=mp.get_context("spawn"),
                             initializer=host_initializer)
    pending = {}
    queue = list(reversed(todo))
    ahead = 2 * workers             # a few tasks queued per worker, so Ctrl-C has little to cancel
    try:
        while queue or pending:
            while queue and len(pending) < ahead:
                run = queue.pop()
                pending[ex.submit(execute, run, run.scenario, _vehicle(study, run, by_path))] = run
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                run = pending.pop(f)
                try:
                    row = f.result()
                except Exception as e:  # noqa: BLE001 - a worker process that died
                    row = error_row(run, "crashed", f"the worker process died: {type(e).__name__}")
                record(run, row)
    except BaseException:
        for p in list(getattr(ex, "_processes", {}).values()):
            p.kill()
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown(wait=True)


def connect_dask(address: str):
    """A ``distributed.Client`` for the scheduler at ``address`` (one clear error if unreachable)."""
    try:
        from distributed import Client
    except ImportError:
        raise NhplanError("needs Dask distributed: pip install 'nhplan[cluster]'", entry="--dask") from None
    try:
        return Client(address, timeout=10, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise NhplanError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(e).split())[:120]}",
                          entry="--dask") from None


def _run_dask(study, todo, by_path, dask, record):
    from distributed import as_completed
    from nhplan.batch.execute import error_row, execute
    own = isinstance(dask, str)
    client = connect_dask(dask) if own else dask
    try:
        specs = {}
        for path in {r.scenario for r in todo}:
            specs[path] = client.scatter(by_path[path].spec, broadcast=False, hash=False)
        futs = {}
        for run in todo:
            f = client.submit(execute, run, specs[run.scenario], _vehicle(study, run, by_path), pure=False,
                              retries=0)
            futs[f] = run
        try:
            for f in as_completed(list(futs), loop=client.loop):
                run = futs[f]
                try:
                    row = f.result()
                except Exception as e:  # noqa: BLE001 - a worker lost or a task failed
                    row = error_row(run, "crashed", f"the Dask task failed: {type(e).__name__}: "
                                                    f"{' '.join(str(e).split())[:200]}")
                record(run, row)
        except BaseException:
            client.cancel(list(futs))
            raise
    finally:
        if own:
            client.close()
