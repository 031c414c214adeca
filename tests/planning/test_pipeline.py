"""The planner end to end: every bundled query solved and certified; statuses for the failures."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import shapely

import nhplan
from nhplan.collision import CollisionChecker
from nhplan.planning import plan
from nhplan.planning.holonomic import holonomic_path
from nhplan.planning.space import SE2Space, segment_states
from nhplan.planning.subdivide import approximate
from nhplan.result import PlanStatus
from nhplan.steering import ReedsShepp
from nhplan.vehicles import Vehicle
from nhplan.world import World

from tests.conftest import BUNDLED_MAPS, MAPS

# the Reeds-Shepp car's maps (car-steer and trailers: tests/planning/test_sinusoidal.py)
CASES = [(m, q.name) for m in BUNDLED_MAPS for q in nhplan.load_map(MAPS / m).queries
         if nhplan.load_map(MAPS / m).default_vehicle().model in ("car", "dubins")]


def ompl_rs_distance(r, a, b):
    """OMPL's own Reeds-Shepp distance: a lower bound on any feasible path's length."""
    from ompl import base as ob
    sp = ob.ReedsSheppStateSpace(r)
    s, g = sp.allocState(), sp.allocState()
    s.setXY(a[0], a[1]); s.setYaw(a[2]); g.setXY(b[0], b[1]); g.setYaw(b[2])
    return sp.distance(s, g)


@pytest.mark.parametrize("map_name,query", CASES)
def test_bundled_queries_are_solved_and_certified(map_name, query):
    spec = nhplan.load_map(MAPS / map_name)
    veh = spec.default_vehicle()
    q = spec.query(query)
    r = plan(spec.world, veh, q.start, q.goal, seed=0, query=query)
    assert r.status is PlanStatus.SOLVED, r.message
    S = r.samples
    # re-check independently of the certificate
    cc = CollisionChecker(spec.world, veh)
    assert cc.exact_valid(S).all()
    assert np.allclose(S[0], q.start, atol=1e-9) and np.allclose(S[-1][:2], q.goal[:2], atol=1e-6)
    assert abs(math.remainder(S[-1][2] - q.goal[2], 2 * math.pi)) < 1e-6
    assert np.hypot(*np.diff(S[:, :2], axis=0).T).max() <= 0.05 + 1e-9
    assert r.metrics["max_curvature"] <= 1 / veh.min_turning_radius + 1e-6
    assert r.metrics["length"] >= ompl_rs_distance(veh.min_turning_radius, q.start, q.goal) - 1e-6
    assert r.metrics["cusps"] == int(np.sum(r.gear[1:-1] != r.gear[:-2]))
    assert r.metrics["cusps"] <= r.stats["cusps_before"]
    assert r.stats["certificate"]["continuous"] is True
    assert r.metrics["min_clearance"] > 0
    t = r.metrics["time_s"]
    assert set(t) >= {"global", "approximate", "optimize", "total"}
    assert t["total"] >= t["global"] + t["approximate"] + t["optimize"] - 1e-9


def test_invalid_start_and_goal_are_statuses():
    w = World((0, 0, 20, 10), circles=[(10, 5, 1.0)])
    car = Vehicle.preset("car")
    r = plan(w, car, [10, 5, 0], [3, 3, 0])
    assert r.status is PlanStatus.INVALID_START and "circle 0" in r.message and r.samples is None
    r = plan(w, car, [3, 3, 0], [19.5, 5, 0])
    assert r.status is PlanStatus.INVALID_GOAL and "bounds" in r.message


def test_enclosed_goal_is_no_path_not_an_exception():
    ring = shapely.Point(14, 5).buffer(4.5).difference(shapely.Point(14, 5).buffer(4.0))
    w = World((0, 0, 30, 12), [shapely.Polygon(ring.exterior.coords, [ring.interiors[0].coords])])
    r = plan(w, Vehicle.preset("car"), [3, 5, 0], [14, 5, 0], time_limit=0.5)
    assert r.status in (PlanStatus.NO_PATH, PlanStatus.TIMEOUT)
    assert not r.solved and r.samples is None and "holonomic" in r.message
    d = r.to_json()
    assert d["status"] == str(r.status) and d["samples"] == []


def test_dubins_is_planned_directly_and_says_so():
    w = World((0, 0, 40, 30), circles=[(20, 15, 3.0)])
    veh = Vehicle.preset("dubins")
    r = plan(w, veh, [5, 15, 0], [35, 15, 0], seed=1)
    assert r.solved, r.message
    assert (r.gear > 0).all()
    assert "not locally controllable" in r.message and r.stats["method"] == "direct"
    assert r.holonomic is None
    from nhplan.steering import Dubins
    assert r.metrics["length"] >= Dubins(veh.min_turning_radius).distance([5, 15, 0], [35, 15, 0]) - 1e-9


def test_holonomic_path_keeps_the_margin():
    from tests.conftest import random_world
    car = Vehicle.preset("car")
    cc = CollisionChecker(random_world(3, n_rect=12, n_circ=6), car)
    grid = np.array([[x, y, 0.5] for x in np.arange(2, 38, 0.5) for y in np.arange(2, 38, 0.5)])
    free = grid[cc.valid(grid, 0.3)]
    a, b = free[0], free[-1]                 # near opposite corners
    h = holonomic_path(cc, a, b, margin=0.1, seed=0)
    assert h.status == "solved"
    reach = car.reach
    dense = np.concatenate([segment_states(p, q, reach, 0.05) for p, q in zip(h.states[:-1], h.states[1:])])
    # checked at 0.1 m every 0.05 m of body-point travel: in between, the exact clearance
    # can be lower by at most half a step
    assert cc.clearance(dense).min() > 0.1 - 0.025
    assert np.allclose(h.states[0], a) and np.allclose(h.states[-1][:2], b[:2])
    assert abs(math.remainder(h.states[-1][2] - b[2], 2 * math.pi)) < 1e-9     # yaw is unwrapped


def test_subdivision_reports_where_it_gets_stuck():
    # a holonomic path straight through an obstacle cannot be followed: say where
    w = World((0, 0, 30, 10), circles=[(15, 5, 1.0)])
    cc = CollisionChecker(w, Vehicle.preset("car"))
    H = np.array([[3.0, 5, 0], [27.0, 5, 0]])
    ap = approximate([H], SE2Space(cc.vehicle, w.bounds), ReedsShepp(4.0), cc, H[0], H[-1], max_depth=6)
    assert not ap.ok and ap.pieces == []
    assert "stuck near" in ap.message and "depth 6" in ap.message
    assert 9 < ap.stuck[0] < 21


def test_subdivision_terminates_on_a_sideways_step():
    # thesis Lemma 5.7: a holonomic path in the open free space is approximated at finite depth
    w = World((0, 0, 30, 10))
    cc = CollisionChecker(w, Vehicle.preset("car"))
    H = np.array([[10.0, 4.0, 0], [10.0, 6.0, 0]])          # pure sideways motion
    ap = approximate([H], SE2Space(cc.vehicle, w.bounds), ReedsShepp(4.0), cc, H[0], H[-1])
    assert ap.ok and ap.depth >= 0
    assert np.allclose(ap.pieces[0].q0, H[0]) and np.allclose(ap.pieces[-1].q1, H[-1])


def test_same_seed_same_path_across_processes():
    # no time cap binds here (restarts off, a long optimisation budget): the seed alone decides
    code = ("import nhplan, json; from nhplan.planning import plan; s = nhplan.load_map('maps/parking.yaml'); "
            "q = s.query('park'); r = plan(s.world, s.default_vehicle(), q.start, q.goal, seed=5, restarts=0, "
            "time_limit=30, optimize_time=30); "
            "print(json.dumps([r.metrics['length'], r.samples[::50].round(12).tolist()]))")
    from tests.conftest import ROOT
    outs = [subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1] and len(outs[0]) > 100


def test_the_seed_decides_not_the_clock():
    """Every stage stops on counted work (rounds, OMPL iterations, checked curves, steering calls),
    so a machine that slows down once the first path is found (here: a clock that runs 6x as fast
    after its first second) gives the same path with the defaults, restarts and all, while the
    clock's safety nets (``time_limit``, ``optimize_time``) do not bind. TPCAP case 7 (a slot
    with 0.2-0.3 m to spare; a first path of thousands of cusps) has its first optimisation
    stopped by a counted work budget, which leaves the escape search its time; before, a share
    of the time left stopped it, so the clock decided where. (Seed 2: on some seeds, 0 and 1 among
    them, the vertex stage ends on its own rule before the budget, and the budget is not tested.)"""
    code = ("import sys, time, json\n"
            "if sys.argv[1] == 'slower':\n"
            "    pc = time.perf_counter; t0 = pc()\n"
            "    def clock():\n"
            "        e = pc() - t0; return t0 + (e if e < 1.0 else 1.0 + 6.0 * (e - 1.0))\n"
            "    time.perf_counter = clock\n"
            "import nhplan; from nhplan.planning import plan\n"
            "s = nhplan.load_map('tests/data/tpcap/Case7.csv'); q = s.queries[0]; v = s.default_vehicle()\n"
            "a, b = q.states(v); r = plan(s.world, v, a, b, seed=2, time_limit=120, optimize_time=60)\n"
            "print(json.dumps([r.solved, bool(r.stats.get('time_capped')), r.stats['optimization'][0]['vertex']['stopped'],"
            " r.metrics['length'], r.samples[::25].round(9).tolist()]))\n")
    from tests.conftest import ROOT
    outs = [json.loads(subprocess.run([sys.executable, "-c", code, clock], cwd=ROOT, capture_output=True, text=True,
                                      check=True).stdout) for clock in ("real", "slower")]
    assert outs[0][:2] == [True, False] and outs[0][2].startswith("work budget"), outs[0][:4]
    assert outs[0] == outs[1]


def test_plot_has_what_the_issue_lists():
    spec = nhplan.load_map(MAPS / "parking.yaml")
    q = spec.query("leave")
    r = plan(spec.world, spec.default_vehicle(), q.start, q.goal, seed=0, query="leave")
    ax = r.plot()
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"holonomic path", "forward", "start", "goal"} <= labels
    assert f"{r.metrics['length']:.1f} m" in ax.get_title() and "cusp" in ax.get_title()
    assert any(t.get_text().endswith(" m") for t in ax.texts)          # the scale bar
    import matplotlib.pyplot as plt
    plt.close(ax.figure)


@pytest.mark.parametrize("vehicle", ["car", "car-2-trailers"])
def test_no_subdivision_is_given_time_past_the_limit(monkeypatch, vehicle):
    # --time is a cap: a subdivision's minimum second (Budget.min_subdivision) is taken from the
    # time left, never past it (failing train queries ran to 5.3-5.4 s of their 5 before)
    import time
    import nhplan.planning.pipeline as P
    seen = []
    real = P.approximate

    def spy(*a, deadline, **k):
        seen.append(deadline)
        return real(*a, deadline=deadline, **k)
    monkeypatch.setattr(P, "approximate", spy)
    v = Vehicle.preset(vehicle)
    if v.model == "trailers":        # the train search finds nothing: the holonomic path and the lift
        import nhplan.planning.search as S
        monkeypatch.setattr(S, "train_search_portfolio", lambda *a, **k: S.SearchResult("timeout"))
    w = World((0, 0, 60, 20), [shapely.box(30, 0, 34, 12)])
    limit = 0.6
    t0 = time.perf_counter()
    r = plan(w, v, [15, 5, 0], [50, 5, 0], time_limit=limit, seed=0, optimize=False)
    assert seen, r.message
    # (the kernels' first warm-up is outside the clock: the limit starts after it)
    assert max(seen) <= t0 + limit + r.stats.get("warm_up_s", 0.0) + 0.05
