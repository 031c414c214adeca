"""Batch scenario evaluation: studies over benchmark sets, resumable, parallel, on a Dask cluster.

A :class:`Study` is scenarios (map files of any format nhplan reads) x vehicles x planner
configurations (``nhplan`` with options, ``ompl:PLANNER`` peers in the Reeds-Shepp/Dubins space)
x seeds; :func:`run_study` runs what the :class:`ResultsDB` (SQLite, OMPL's benchmark schema) has
not recorded, each run in a process forked from a warmed-up worker; :mod:`nhplan.batch.report`
turns the database into tables and figures.

Examples
--------
>>> from nhplan.batch import make_study, ResultsDB, run_study     # doctest: +SKIP
>>> study = make_study(["maps/"], planners=["nhplan", "ompl:rrtconnect"], seeds=[0, 1, 2])
>>> with ResultsDB("study.db") as db:
...     summary = run_study(study, db, workers=2)
>>> print(summary.table())
"""

from nhplan.batch.db import ResultsDB, DatabaseError, STATUSES
from nhplan.batch.runner import BatchSummary, run_study
from nhplan.batch.study import (PlannerConfig, RunSpec, Scenario, Study, StudyError, load_study, make_study,
                                parse_planner)

__all__ = ["ResultsDB", "DatabaseError", "STATUSES", "BatchSummary", "run_study", "PlannerConfig", "RunSpec",
           "Scenario", "Study", "StudyError", "load_study", "make_study", "parse_planner"]
