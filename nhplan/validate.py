"""Validation of a map with a vehicle: every query's start and goal inside the bounds,
collision-free (exact check) and within the vehicle's limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nhplan.collision import CollisionChecker
from nhplan.errors import QueryError, NhplanError


@dataclass
class QueryReport:
    name: str
    start: np.ndarray
    goal: np.ndarray
    start_clearance: float
    goal_clearance: float
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


@dataclass
class CheckReport:
    """What ``nhplan check`` found: the queries' states and clearances, and any problems."""

    queries: list[QueryReport]
    problems: list[NhplanError]

    @property
    def ok(self) -> bool:
        return not self.problems


def check_state(checker: CollisionChecker, state, entry: str, file: str | None = None) -> float:
    """Exact clearance of ``state``; raises :class:`QueryError` saying why when it is not free."""
    s = np.asarray(state, dtype=float)
    if not bool(checker.exact_valid(s[None])[0]):
        raise QueryError(checker.describe_collision(s), file=file, entry=entry)
    return float(checker.clearance(s))


def check_map(spec, vehicle, checker: CollisionChecker | None = None) -> CheckReport:
    """Check every query of ``spec`` for ``vehicle``; collects all problems instead of stopping at one."""
    cc = checker or CollisionChecker(spec.world, vehicle)
    reports, problems = [], []
    for q in spec.queries:
        try:
            start, goal = q.states(vehicle)
        except NhplanError as e:
            problems.append(e.within(file=spec.path))
            continue
        rep = QueryReport(q.name, start, goal, math.nan, math.nan)
        for which in ("start", "goal"):
            try:
                c = check_state(cc, getattr(rep, which), f"{q.entry or q.name}.{which}", spec.path)
                setattr(rep, f"{which}_clearance", c)
            except QueryError as e:
                rep.problems.append(e.message)
                problems.append(e)
        reports.append(rep)
    return CheckReport(reports, problems)
