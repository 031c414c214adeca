"""The OMPL layer: every planner name works, yaw at +-pi is accepted, bad names are refused."""

import json
import math

import numpy as np
import pytest

from nhplan.collision import CollisionChecker
from nhplan.errors import NhplanError
from nhplan.planning import _ompl, holonomic
from nhplan.vehicles import Vehicle


def free(x, y, th):
    return (x - 10) ** 2 + (y - 5) ** 2 > 4.0


@pytest.mark.parametrize("planner", ["rrtconnect", "rrt", "rrtstar", "informedrrtstar", "bitstar", "prmstar",
                                     "kpiece", "prm", "fmt", "sorrtstar"])
def test_planners_solve_in_se2(planner):
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 5, 0], [18, 5, math.pi], free, planner=planner,
                      time_limit=3.0, iterations=300)
    assert out.status == "solved", out.message
    S = out.states
    assert np.allclose(S[0, :2], [2, 5]) and np.allclose(S[-1, :2], [18, 5])
    assert all(free(*s) for s in S)


def test_yaw_of_exactly_pi_is_a_valid_start():
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 5, math.pi], [18, 5, -math.pi], free, time_limit=2.0)
    assert out.status == "solved"


def test_motion_check_is_used():
    calls = []

    def mc(a, b):
        calls.append(1)
        return True
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 2, 0], [18, 8, 0], lambda x, y, t: True, motion_check=mc)
    assert out.status == "solved" and calls


@pytest.mark.parametrize("name,space,needle", [("nope", "se2", "unknown planner"),
                                               ("aorrtc", "dubins", "not safe"),
                                               ("prmstar", "dubins", "not safe")])
def test_bad_planner_names(name, space, needle):
    with pytest.raises(NhplanError, match=needle):
        _ompl.check_planner(name, space)


def test_planner_aliases():
    assert _ompl.check_planner("RRT*") == "rrtstar" and _ompl.check_planner("RRT-Connect") == "rrtconnect"


def test_cli_offers_exactly_the_planners():
    from nhplan.cli.plan import plan
    (opt,) = [p for p in plan.params if p.name == "planner"]
    assert set(opt.type.choices) == set(_ompl.PLANNERS) | {"auto"}


def wall_with_gap(x, y, th):
    """A wall across x = 10 with a 1.2 m gap at y = 5: a narrow passage for a point."""
    return abs(x - 10) > 0.5 or abs(y - 5) < 0.6


def slit(x, y, th):
    """A wall across x = 10 with a 4 cm slit: no planner gets through it in a few iterations."""
    return abs(x - 10) > 0.5 or abs(y - 5) < 0.02


def test_max_iterations_stops_any_planner_by_count():
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], slit, planner="rrtconnect",
                      time_limit=5.0, max_iterations=3)
    assert out.status == "no-path" and out.iterations <= 4 and out.time < 1.0


def test_the_auto_portfolio_hands_over_to_the_next_planner(monkeypatch):
    """Planner "auto" in SE(2) runs the portfolio's planners in turn: with a first phase too short
    to find anything (none), the second planner's path comes back, free and on the ends."""
    import shapely
    import nhplan
    from nhplan.collision import CollisionChecker
    from nhplan.planning import holonomic
    world = nhplan.World((0, 0, 30, 14), [shapely.box(14.5, 0, 15.5, 7.0), shapely.box(14.5, 10.5, 15.5, 14)])
    car = nhplan.Vehicle.preset("car")
    cc = CollisionChecker(world, car)
    start, goal = np.array([4.0, 8.5, 0.0]), np.array([26.0, 8.5, 0.0])
    monkeypatch.setattr(holonomic, "PORTFOLIO", (("rrtconnect", 0), ("bkpiece", None)))
    hp = holonomic.holonomic_path(cc, start, goal, margin=0.1, planner="auto", time_limit=10.0, direct=False)
    assert hp.status == "solved" and hp.planner == "bkpiece" and hp.iterations > 1
    assert np.allclose(hp.states[0], start) and np.allclose(hp.states[-1], goal)
    assert all(hp.motion(a, b) for a, b in zip(hp.states[:-1], hp.states[1:]))
    monkeypatch.setattr(holonomic, "PORTFOLIO", (("rrtconnect", None),))
    assert holonomic.holonomic_path(cc, start, goal, margin=0.1, planner="auto", time_limit=10.0,
                                    direct=False).planner == "rrtconnect"


def test_a_portfolio_counts_every_slice_and_names_who_solved():
    out = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], wall_with_gap,
                                schedule=(("rrtconnect", 2), ("bkpiece", 2), ("rrtconnect", None)), time_limit=5.0)
    assert out.status == "solved" and out.message in ("rrtconnect", "bkpiece") and out.iterations >= 1
    walled_in = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], lambda x, y, t: x < 10,
                                      schedule=(("rrtconnect", 3), ("bkpiece", 4), ("rrtconnect", None)),
                                      time_limit=0.3)
    assert walled_in.status == "timeout" and walled_in.states is None
    assert walled_in.iterations > 7                 # both capped slices counted, then the open one
    S = out.states
    assert np.allclose(S[0, :2], [2, 8]) and np.allclose(S[-1, :2], [18, 8]) and all(wall_with_gap(*s) for s in S)
    with pytest.raises(ValueError, match="anytime"):
        _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], wall_with_gap,
                              schedule=(("rrtstar", 10),), time_limit=1.0)


def _gap_world(extra):
    """A thin wall across a hall with a gap ``extra`` m wider than the car (the exact clearance in
    the gap is extra / 2; the fast check's disks stick out ~0.09 m beyond the body)."""
    import shapely

    from nhplan.world import World
    car = Vehicle.preset("car")
    g = car.body.width + extra
    return World((0, 0, 30, 20), [shapely.box(14.9, 0, 15.1, 10 - g / 2), shapely.box(14.9, 10 + g / 2, 15.1, 20)]), car


def test_the_portfolio_shrinks_the_margin_where_a_passage_is_narrower(monkeypatch):
    """Where the early slices find nothing, the later ones check at a smaller margin
    (``PORTFOLIO_MARGINS``): a gap the fast check passes only below 0.11 m is found at 0.05 m,
    every motion of the path free at that margin, and the path says which margin it has. With the
    margin kept, nothing is found."""
    world, car = _gap_world(0.4)
    cc = CollisionChecker(world, car)
    a, b = np.array([5.0, 8.0, 0.3]), np.array([25.0, 12.0, -0.3])
    monkeypatch.setattr(holonomic, "PORTFOLIO", (("rrtconnect", 3000), ("rrtconnect", None)))
    monkeypatch.setattr(holonomic, "PORTFOLIO_MARGINS", (1.0, 1 / 3))
    hp = holonomic.holonomic_path(cc, a, b, margin=0.15, planner="auto", time_limit=20.0, seed=0, direct=False)
    assert hp.status == "solved" and hp.margin == pytest.approx(0.05) and hp.iterations > 3000
    strict = holonomic.holonomic_path(cc, a, b, margin=0.05, planner="rrtconnect", time_limit=5.0, direct=False)
    assert all(strict.motion(p, q) for p, q in zip(hp.states[:-1], hp.states[1:]))
    monkeypatch.setattr(holonomic, "PORTFOLIO_MARGINS", (1.0, 1.0))
    kept = holonomic.holonomic_path(cc, a, b, margin=0.15, planner="auto", time_limit=1.5, seed=0, direct=False)
    assert kept.status == "timeout" and kept.margin == 0.15


def test_a_plan_through_a_passage_narrower_than_the_margin_is_certified(monkeypatch):
    from nhplan.planning import plan
    world, car = _gap_world(0.4)
    monkeypatch.setattr(holonomic, "PORTFOLIO", (("rrtconnect", 3000), ("rrtconnect", None)))
    monkeypatch.setattr(holonomic, "PORTFOLIO_MARGINS", (1.0, 1 / 3))
    r = plan(world, car, [5.0, 8.0, 0.3], [25.0, 12.0, -0.3], seed=0, time_limit=20.0, restarts=0)
    assert r.solved and r.stats["margin"] == pytest.approx(0.15)
    assert r.stats["holonomic_margin"] == pytest.approx(0.05) and r.stats["certificate"]["ok"]


def _se2_steps(S, w=0.5):
    """OMPL's SE(2) distance between consecutive states: plane distance + w x the yaw change."""
    dyaw = np.abs((np.diff(S[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
    return np.hypot(*np.diff(S[:, :2], axis=0).T) + w * dyaw


def test_a_portfolio_planner_extends_no_further_than_its_range():
    # OMPL's default range is a fifth of the space's extent (~4 m here): some step is longer
    kw = dict(schedule=(("rrtconnect", None),), time_limit=10.0, seed=0)
    wide = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], wall_with_gap, **kw)
    short = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], wall_with_gap,
                                  ranges={"rrtconnect": 0.7}, **kw)
    assert wide.status == short.status == "solved"
    assert _se2_steps(wide.states).max() > 1.0
    assert _se2_steps(short.states).max() <= 0.7 + 1e-9 and len(short.states) > len(wide.states)


def test_the_auto_portfolio_extends_by_a_share_of_the_vehicle_length():
    car = Vehicle.preset("car")
    world, _ = _gap_world(1.5)
    cc = CollisionChecker(world, car)
    from nhplan.planning.space import configuration_space
    w = configuration_space(car, world.bounds).rotation_weight
    hp = holonomic.holonomic_path(cc, [5.0, 8.0, 0.3], [25.0, 12.0, -0.3], margin=0.15, planner="auto",
                                  time_limit=20.0, seed=0, direct=False, shortcut_rounds=0)
    assert hp.status == "solved" and hp.planner == "rrtconnect"
    assert _se2_steps(hp.states, w).max() <= holonomic.RRTCONNECT_RANGE * car.body.length + 1e-9


def test_a_portfolio_stops_at_its_iteration_budget():
    """``iterations`` caps all the slices together (counted, so the seed decides): walled in, it
    ends ``no-path`` at the cap, long before its time limit."""
    walled_in = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], lambda x, y, t: x < 10,
                                      schedule=(("rrtconnect", 300), ("bkpiece", 200), ("rrtconnect", None)),
                                      time_limit=60.0, iterations=700)
    assert walled_in.status == "no-path" and walled_in.states is None
    # each slice's last termination check is counted too: at most one more per slice
    assert 700 <= walled_in.iterations <= 703 and walled_in.time < 30.0
    out = _ompl.solve_portfolio("se2", (0, 0, 20, 10), [2, 8, 0], [18, 8, 0], wall_with_gap,
                                schedule=(("rrtconnect", None),), time_limit=60.0, iterations=10**7)
    assert out.status == "solved"


def test_the_portfolio_is_the_same_across_processes():
    """TPCAP case 9 (a narrow passage), with a first RRTConnect slice too short for it (500
    iterations; with seed 0 RRTConnect alone needs ~2,400): the search hands over between the
    planners, and the slices are counted, so a fresh process gives the same path."""
    import subprocess
    import sys
    from tests.conftest import ROOT
    code = ("import json, nhplan; from nhplan.collision import CollisionChecker; "
            "from nhplan.planning import holonomic; from nhplan.planning.holonomic import holonomic_path; "
            "holonomic.PORTFOLIO = (('rrtconnect', 500), ('bkpiece', 1500), ('rrtconnect', 10000), ('bkpiece', 3000), "
            "('rrtconnect', None)); "
            "s = nhplan.load_map('tests/data/tpcap/Case9.csv'); v = s.default_vehicle(); a, b = s.queries[0].states(v); "
            "hp = holonomic_path(CollisionChecker(s.world, v), a, b, margin=0.05, planner='auto', seed=0, "
            "time_limit=30.0, direct=False); print(json.dumps([hp.planner, hp.iterations, hp.states.round(12).tolist()]))")
    outs = [subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1]
    planner, iterations, _ = json.loads(outs[0])
    assert planner == "bkpiece" and iterations > 500         # past RRTConnect's first slice
