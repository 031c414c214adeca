"""The train search (nhplan.planning.search) and the trailer suite in maps/trailers.

Oracles: the vehicle's own vector fields integrated by scipy (not the search's kernels) and the
exact (shapely) collision check."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import nhplan
from nhplan.collision import CollisionChecker
from nhplan.planning import plan
from nhplan.planning.driven import follow_steering
from nhplan.planning.search import SearchConfig, drivable, runs_from_search, shoot_onto, train_search
from nhplan.planning.space import configuration_space
from nhplan.planning.subdivide import approximate
from nhplan.planning.pipeline import steering_for
from nhplan.vehicles import vehicle_from_spec
from tests.conftest import MAPS

SUITE = sorted((MAPS / "trailers").glob("*.yaml"))


def _train(n, hitch=3.0, radius=4.5):
    if n == 0:                  # the car alone (a spec cannot list no trailers)
        return replace(_train(1, hitch, radius), trailers=())
    return vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": radius,
                              "length": 4.5, "width": 1.8, "rear_overhang": 0.9,
                              "trailers": [{"hitch": hitch, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * n})


def _l_corridor(width, seed):
    """An L corridor of the given width, its inside corner placed at random (not a bundled map)."""
    rng = np.random.default_rng(seed)
    cx, cy = 22 + rng.uniform(-2, 2), 3 + width
    walls = [[(0, 0), (60, 0), (60, 3), (0, 3)],
             [(0, cy), (cx, cy), (cx, 60), (0, 60)],
             [(cx + width, 3), (60, 3), (60, 60), (cx + width, 60)]]
    import shapely
    w = nhplan.World((0, 0, 60, 60), [shapely.Polygon(p) for p in walls])
    return w, (14.0, 3 + 0.5 * width), (cx + 0.5 * width, 40.0)


def _integrate_fields(vehicle, x0, steps, steer_a, steer_b):
    """The train driven by the vehicle's vector fields (scipy, tight tolerances): steps (K,) signed
    arc lengths, the car's steering angle linear from steer_a to steer_b (K,) along each."""
    x = np.asarray(x0, dtype=float)
    out = [x]
    for d, a, b in zip(steps, steer_a, steer_b):
        v, L = (1.0 if d >= 0 else -1.0), abs(d)

        def rhs(t, q):
            kappa = math.tan(a + (b - a) * t / L) / vehicle.wheelbase
            return vehicle.vector_fields(q) @ np.array([v, v * kappa])
        x = solve_ivp(rhs, (0.0, L), x, rtol=1e-11, atol=1e-12).y[:, -1]
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_follow_steering_is_the_vehicles_kinematics(n):
    """The RK4 integration of the train (steering linear along each step) equals scipy's of
    Vehicle.vector_fields."""
    v = _train(n)
    rng = np.random.default_rng(n)
    steps = rng.choice([-1, 1], 20) * rng.uniform(0.05, 0.3, 20)
    pa, pb = rng.uniform(-1, 1, (2, 20)) * v.max_steer
    x0 = np.r_[1.0, 2.0, 0.3, 0.3 + rng.uniform(-0.3, 0.3, n)]
    X = follow_steering(x0, steps, pa, pb, v.wheelbase, np.array(v.hitches))
    Y = _integrate_fields(v, x0, steps, pa, pb)
    assert np.abs(X - Y).max() < 1e-7


def _nearby_bend():
    """A two-trailer train's 40 m motion (a turn in and out) and a goal 0.15 m and a degree off
    its end: (vehicle, hitches, steps, steering at the steps' starts and ends, start, goal)."""
    v = _train(2)
    h = np.array(v.hitches)
    steps = np.full(200, 0.2)
    phi = np.r_[np.zeros(60), np.linspace(0, 0.3, 10), np.full(60, 0.3), np.linspace(0.3, 0, 10), np.zeros(61)]
    pa, pb = phi[:-1], phi[1:]
    x0 = np.zeros(5)
    goal = follow_steering(x0, steps, pa, pb, v.wheelbase, h)[-1] + np.array([0.15, -0.1, 0.01, 0.02, -0.02])
    return v, h, steps, pa, pb, x0, goal


def test_shoot_onto_reaches_a_nearby_goal_exactly_and_refuses_past_the_limit():
    v, h, steps, pa, pb, x0, goal = _nearby_bend()
    out = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer)
    assert out is not None
    qa, qb, Y = out
    assert np.abs(Y[-1] - goal).max() < 1e-9
    assert np.abs(_integrate_fields(v, x0, steps, qa, qb)[-1] - goal).max() < 1e-8     # the scipy oracle
    assert max(np.abs(qa).max(), np.abs(qb).max()) < v.max_steer
    assert np.abs(qb[:-1] - qa[1:]).max() < 1e-12                   # the steering stays continuous
    assert abs(qa[0] - pa[0]) < 1e-12 and abs(qb[-1] - pb[-1]) < 1e-12       # and keeps its ends
    # a steering limit below what the path already uses leaves no room: refused
    assert shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=0.2) is None


def _long_turn():
    """A three-trailer train's 44 m motion, a left turn into a 15 m straight; its end, and a miss
    3 degrees off on the last trailer and 0.15 m off in position: what the analytic expansion
    leaves in an open field."""
    v = _train(3, hitch=2.5)
    h = np.array(v.hitches)
    steps = np.full(176, 0.25)
    phi = np.r_[np.zeros(40), np.linspace(0, 0.45, 8), np.full(60, 0.45), np.linspace(0.45, 0, 8), np.zeros(61)]
    pa, pb = phi[:-1], phi[1:]
    x0 = np.array([15.0, 10.0, 0.0, 0.0, 0.0, 0.0])
    end = follow_steering(x0, steps, pa, pb, v.wheelbase, h)[-1]
    return v, h, steps, pa, pb, x0, end, np.array([0.15, 0.12, -0.006, -0.007, -0.017, -0.054])


def test_shoot_onto_straightens_a_three_trailer_train_after_a_long_turn():
    # (the global sine modes stalled on this one in an early version; drivable tries the hats
    # when the sines fail)
    v, h, steps, pa, pb, x0, end, miss = _long_turn()
    goal = end + miss
    out = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer, length=44.0, modes="hat")
    assert out is not None
    qa, qb, Y = out
    assert np.abs(Y[-1] - goal).max() < 1e-9
    assert np.abs(_integrate_fields(v, x0, steps, qa, qb)[-1] - goal).max() < 1e-8     # the scipy oracle
    assert max(np.abs(qa).max(), np.abs(qb).max()) < v.max_steer
    assert np.abs(qb[:-1] - qa[1:]).max() < 1e-12


def test_a_bend_past_the_steering_limit_is_pulled_back_within_it(monkeypatch):
    # the three-trailer turn with a limit just above the turn's 0.45 rad: the least-norm bend of
    # the unweighted hats steers to 0.515 rad on the turn, past 0.48; the pull (a penalty on the
    # excess) finds another bend of the same modes within the limit that still ends on the goal
    # exactly. Without the pull (no iterations) the same call is refused
    import nhplan.planning.search as search
    v, h, steps, pa, pb, x0, end, miss = _long_turn()
    goal, limit = end + miss, 0.48
    free = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=None, length=44.0, modes="hat",
                      weighted=False)
    assert free is not None and max(np.abs(free[0]).max(), np.abs(free[1]).max()) > limit
    out = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=limit, length=44.0, modes="hat", weighted=False)
    assert out is not None
    qa, qb, Y = out
    assert max(np.abs(qa).max(), np.abs(qb).max()) < limit
    assert np.abs(Y[-1] - goal).max() < 1e-9
    assert np.abs(_integrate_fields(v, x0, steps, qa, qb)[-1] - goal).max() < 1e-8     # the scipy oracle
    assert np.abs(qb[:-1] - qa[1:]).max() < 1e-12                   # the steering stays continuous
    assert abs(qa[0] - pa[0]) < 1e-12 and abs(qb[-1] - pb[-1]) < 1e-12
    monkeypatch.setattr(search, "PULL_ITERATIONS", 0)
    assert shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=limit, length=44.0, modes="hat",
                      weighted=False) is None


def test_a_bend_that_crawls_is_given_up_and_one_that_converges_is_not(monkeypatch):
    # the three-trailer case above, its goal three times as far off: the same modes unweighted
    # crawl there (each accepted step gains little) and never converge; the stall rule gives
    # them up in well under half the integrations. At the case's own goal the converging bends
    # (sines and hats) are the same with and without the rule
    import nhplan.planning.driven as driven
    import nhplan.planning.search as search
    v, h, steps, pa, pb, x0, end, miss = _long_turn()
    calls = []
    real = driven.follow_steering

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)
    monkeypatch.setattr(driven, "follow_steering", counted)

    def run(goal, modes, weighted, ratio):
        monkeypatch.setattr(search, "STALL_RATIO", ratio)
        calls.clear()
        out = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer, length=44.0, modes=modes,
                         weighted=weighted)
        return out, len(calls)
    crawl, with_rule = run(end + 3 * miss, "sine", False, search.STALL_RATIO)
    crawl_all, without = run(end + 3 * miss, "sine", False, math.inf)
    assert crawl is None and crawl_all is None
    assert with_rule < 0.5 * without
    for modes in ("sine", "hat"):
        bend, _ = run(end + miss, modes, True, search.STALL_RATIO)
        bend_all, _ = run(end + miss, modes, True, math.inf)
        assert bend is not None and all(np.array_equal(a, b) for a, b in zip(bend, bend_all))


def test_a_bend_is_the_same_whether_its_steps_are_solved_in_mode_or_residual_space():
    # the Levenberg-Marquardt step (J'J + lam I)^-1 J'r equals J'(JJ' + lam I)^-1 r (the
    # push-through identity): shoot_onto solves the small one; the long-hand step, solved here
    # in the modes' space for 150 hats, is the same to rounding
    rng = np.random.default_rng(3)
    for m, nb in [(6, 150), (4, 12), (3, 40)]:
        J, r = rng.normal(size=(m, nb)), rng.normal(size=m)
        lam = 1e-3 * (J * J).sum(axis=0).max()
        big = np.linalg.solve(J.T @ J + lam * np.eye(nb), -(J.T @ r))
        small = -J.T @ np.linalg.solve(J @ J.T + lam * np.eye(m), r)
        assert np.allclose(big, small, rtol=1e-8, atol=1e-10)


def test_a_bend_the_fast_check_refuses_on_the_coarse_model_is_given_up_early():
    # the coarse bend's states are handed to ``accept`` before the fine Newton steps: refused
    # there, shoot_onto answers None (no fine integration); accepted, the fine bend is the same as
    # without the test, and it is what the test saw to RK4's error
    v, h, steps, pa, pb, x0, goal = _nearby_bend()
    seen = []

    def accept(qa, qb, X):
        seen.append(X.copy())
        return ok
    ok = False
    assert shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer, accept=accept) is None
    assert len(seen) == 1
    ok = True
    qa, qb, Y = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer, accept=accept)
    ra, rb, Z = shoot_onto(x0, steps, pa, pb, v.wheelbase, h, goal, max_steer=v.max_steer)
    assert np.array_equal(qa, ra) and np.array_equal(Y, Z)
    assert np.abs(seen[-1] - Y).max() < 1e-4 and np.abs(Y[-1] - goal).max() < 1e-9


@pytest.mark.parametrize("n", [1, 2, 3])
def test_an_analytic_expansion_says_when_it_circles_round(n):
    """``_expand_to_goal``'s last value: whether its forward tail turns more than half a turn
    beyond the heading it changes, measured here on the tail's own headings. A train on the
    goal's line 30 m behind it drives straight in; one beside the goal, level with it, can only
    reach the goal's line by circling round (a loop)."""
    from nhplan.planning.search import LIMIT_SHARE, _expand_to_goal
    v = _train(n, hitch=3.0)
    cc = CollisionChecker(nhplan.World((0, 0, 120, 80)), v)
    m = 3 + n
    hitches = np.array(v.hitches)
    kmax = math.tan(LIMIT_SHARE * v.max_steer) / v.wheelbase
    starts, dx, dy, rr, bd = cc._pack()
    f = cc.field
    fargs = (f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h, bd, starts, dx, dy, rr, 0.15)
    goal = v.complete_state([80.0, 40.0, 0.0])[:m]
    seen = set()
    for start in ([50.0, 40.0, 0.0], [78.0, 48.0, 0.0], [70.0, 30.0, 0.5]):
        s = v.complete_state(start)[:m]
        ok, states, gear, curv, loops = _expand_to_goal(s, goal, hitches, 1 / kmax, 0.25, float(hitches.sum()),
                                                        math.radians(6.0), LIMIT_SHARE * v.max_hitch_angle, *fargs)
        assert ok
        turned = np.abs(np.diff(np.unwrap(states[:, 2]))).sum()
        need = abs(math.remainder(goal[2] - s[2], 2 * math.pi))
        assert loops == bool(gear[-1] > 0 and turned > need + math.pi + 1e-6), (start, turned, need)
        seen.add(loops)
    assert seen == {True, False}


def _yard(seed):
    """A yard with boxes scattered about (benchmarks/bench_trailer_fresh.py's ``yard``, not bundled)."""
    import shapely
    rng = np.random.default_rng(seed)
    n, hitch = int(rng.integers(1, 4)), float(rng.uniform(2.5, 3.5))
    v = _train(n, hitch=hitch, radius=float(rng.uniform(4.0, 5.5)))
    start, goal = np.array([16.0, 10.0, 0.0]), np.array([68.0, 40.0, float(rng.choice([0.0, math.pi / 2, math.pi]))])
    k, boxes = int(rng.integers(6, 12)), []
    while len(boxes) < k:
        x, y = rng.uniform(5, 75), rng.uniform(5, 45)
        b = shapely.box(x, y, x + rng.uniform(2, 6), y + rng.uniform(2, 6))
        if b.distance(shapely.Point(start[:2])) >= 14 and b.distance(shapely.Point(goal[:2])) >= 14:
            boxes.append(b)
    return nhplan.World((0, 0, 80, 50), boxes), v, start, goal


def test_a_circling_candidate_is_kept_aside_while_the_search_looks_for_a_shorter_way_in(monkeypatch):
    # a yard nobody tuned on (two trailers, goal facing east): the search's first candidate comes
    # in by a loop; kept aside, the search finds a way in without one within its patience, and the
    # first path is far shorter than with every candidate taken as it comes
    import nhplan.planning.search as S
    from nhplan.steering import ReedsShepp
    world, v, start, goal = _yard(1103)
    r = plan(world, v, start, goal, seed=0, optimize=False)
    real = S._path_to
    monkeypatch.setattr(S, "_path_to", lambda *a, **k: real(*a, **k)[:3] + (False,))
    eager = plan(world, v, start, goal, seed=0, optimize=False)
    assert r.solved and eager.solved
    car = ReedsShepp(v.min_turning_radius).distance(start, goal)
    assert r.metrics["length"] <= 1.3 * car < 0.8 * eager.metrics["length"]
    assert CollisionChecker(world, v).exact_valid(v.pose_states(r.samples)).all()


def test_an_open_field_is_crossed_in_one_sweep_not_a_loop():
    # a field nobody tuned on (70 m x 50 m, walls at the edges only), three trailers turning
    # through 90 degrees: the start's analytic expansion is one sweeping turn; before it was kept,
    # the search overshot into a loop (the bundled open field: 2.6x the car's Reeds-Shepp length)
    from nhplan.steering import ReedsShepp
    v = _train(3, hitch=2.5)
    cc = CollisionChecker(nhplan.World((0, 0, 70, 50)), v)
    s0 = np.array([12.0, 14.0, 0.0, 0.0, 0.0, 0.0])
    g = np.array([47.0, 33.0] + [math.pi / 2] * 4)
    r = train_search(cc, v, s0, g)
    assert r.status == "solved" and r.cusps == 0
    L = float(np.abs(r.driven.steps).sum())
    car = ReedsShepp(v.min_turning_radius).distance(s0[:3], g[:3])       # a lower bound on any path
    assert L <= 1.6 * car
    assert np.abs(r.states[-1, :6] - g).max() < 1e-9


@pytest.mark.parametrize("n, width, seed", [(1, 6.5, 0), (2, 7.0, 1), (3, 9.0, 2)])
def test_search_turns_a_corridor_forwards_exactly_free_and_drivable(n, width, seed):
    """An L corridor nobody tuned on: the search's path is free by the exact check, has no cusp,
    ends on the goal, and is driven with a continuous steering angle (scipy re-integration)."""
    v = _train(n)
    w, (sx, sy), (gx, gy) = _l_corridor(width, seed)
    cc = CollisionChecker(w, v)
    s0 = v.complete_state([sx, sy, 0.0])
    g0 = v.complete_state([gx, gy, math.pi / 2])
    r = train_search(cc, v, s0, g0, margin=0.15, deadline=time.perf_counter() + 30)
    assert r.status == "solved"
    P = r.states
    assert cc.exact_valid(P[:, :-1]).all()
    assert r.cusps == 0
    assert np.abs(P[-1, :-1] - g0).max() < 1e-9 and P[-1, -1] == 0.0
    steer = P[:, -1]
    assert np.abs(steer).max() < v.max_steer
    # continuous: a change of curvature is spread over SearchConfig.ramp (1 m), four states
    assert np.abs(np.diff(steer)).max() <= 2 * v.max_steer * 0.25 / SearchConfig().ramp + 1e-3
    d = r.driven
    assert np.abs(d.steer_b[:-1] - d.steer_a[1:]).max() < 1e-12          # no jump while driving
    Y = _integrate_fields(v, P[0, :-1], d.steps, d.steer_a, d.steer_b)
    assert np.abs(Y - P[:, :-1]).max() < 1e-8


def test_search_backs_a_truck_into_a_bay_with_few_cusps():
    spec = nhplan.load_map(MAPS / "trailers" / "dock-side.yaml")
    v = spec.default_vehicle()
    s0, g0 = spec.query("dock").states(v)
    cc = CollisionChecker(spec.world, v)
    r = train_search(cc, v, s0, g0, margin=0.15, deadline=time.perf_counter() + 30)
    assert r.status == "solved" and r.cusps <= 2
    assert cc.exact_valid(r.states[:, :-1]).all()
    assert r.gear[-2] < 0                               # the trailer goes in backwards


def _wall_behind(n):
    """A yard 70 m x 40 m with three boxes, ``n`` trailers at its west end facing east, to be parked
    facing west 12 m from the east wall, which leaves a train no room to come round and in
    forwards (the scene of the generated yards Y1107 ff. of benchmarks/bench_trailer_fresh.py,
    laid out afresh: not tuned on)."""
    import shapely
    v = _train(n)
    w = nhplan.World((0, 0, 70, 40), [shapely.box(30, 12, 34, 16), shapely.box(44, 2, 47, 6),
                                      shapely.box(20, 30, 24, 34)])
    return w, v, np.array([12.0, 8.0, 0.0]), np.array([58.0, 28.0, math.pi])


@pytest.mark.parametrize("n", [2, 3])
def test_a_long_train_facing_away_backs_straight_in_from_a_line_up(n):
    # a train of two or three trailers whose goal faces away from it: the portfolio's search to the
    # train lined up ahead of the goal (LINEUPS) answers, the path ending in one straight reversal
    # onto the goal exactly; without the line-ups both grids run out of nodes
    from nhplan.planning.search import LIMIT_SHARE, LINEUPS, PORTFOLIO, farthest_lineup, train_search_portfolio
    world, v, start, goal = _wall_behind(n)
    cc = CollisionChecker(world, v)
    s0, g0 = v.complete_state(start), v.complete_state(goal)
    capped = [replace(c, max_nodes=5_000) for c in PORTFOLIO]
    assert train_search_portfolio(cc, v, s0, g0, margin=0.15, cfgs=capped, lineups=()).status == "no path"
    r = train_search_portfolio(cc, v, s0, g0, margin=0.15, cfgs=capped)
    assert r.status == "solved" and r.grid >= len(capped) and r.cusps == 1
    assert r.lineup in [f * sum(v.hitches) for f in LINEUPS] + [farthest_lineup(
        cc, v, g0, max(LINEUPS) * sum(v.hitches), margin=0.15, hitch_lim=LIMIT_SHARE * v.max_hitch_angle)]
    # the last run: backwards, wheels straight, the train in line, r.lineup m long, onto the goal
    last = np.flatnonzero(r.gear[:-1] != r.gear[-2])[-1] + 1
    tail = r.states[last:]
    assert np.all(r.gear[last:] == -1) and np.abs(tail[:, -1]).max() < 1e-6     # (a bend may touch it)
    assert np.abs(np.remainder(tail[:, 2:-1] - goal[2] + np.pi, 2 * np.pi) - np.pi).max() < 1e-6
    assert np.hypot(*(tail[0, :2] - tail[-1, :2])) == pytest.approx(r.lineup, abs=1e-6)
    err = r.states[-1, :-1] - g0
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-9
    # the states are the train's own motion (scipy on the vector fields) and free (exactly)
    X = _integrate_fields(v, s0, r.driven.steps, r.driven.steer_a, r.driven.steer_b)
    assert np.abs(X[-1] - r.states[-1, :-1]).max() < 1e-6
    assert cc.exact_valid(r.states[:, :-1]).all()
    # and through the planner: certified, with the line-up in its report
    p = plan(world, v, start, goal, seed=0, optimize=False)
    assert p.solved and p.metrics["cusps"] == 1 and p.stats["search"][0]["lineup_m"] == pytest.approx(r.lineup)
    assert cc.exact_valid(v.pose_states(p.samples)).all()


def test_aim_onto_moves_the_end_of_a_long_reversal_by_a_tiny_miss_exactly():
    # three trailers in line, 10 m forwards then 24 m straight back: a miss of 1e-6-1e-4 rad in
    # the trailers' headings (what two accurate integrations differ by after such a reversal) is
    # steered away on the fine integration, to 1e-12 by scipy's too, by steering changes of
    # ~1e-6 rad within the last 20 m, continuous, the stretch's ends kept. The along-track
    # position, which the steering barely moves, cannot be aimed: None
    from nhplan.planning.search import aim_onto
    v = _train(3, hitch=2.8)
    h = np.array(v.hitches)
    steps = np.r_[np.full(40, 0.25), np.full(96, -0.25)]
    pa = pb = np.zeros(len(steps))
    x0 = np.zeros(6)
    end = follow_steering(x0, steps, pa, pb, v.wheelbase, h)[-1]
    target = end + np.array([0, 0, 0, 1e-6, -1e-5, 1e-4])
    qa, qb, Y = aim_onto(x0, steps, pa, pb, v.wheelbase, h, target, 20.0)
    assert np.abs(Y[-1] - target).max() < 1e-10
    assert np.abs(_integrate_fields(v, x0, steps, qa, qb)[-1] - target).max() < 1e-10     # the scipy oracle
    assert np.abs(qb[:-1] - qa[1:]).max() < 1e-15 and np.abs(np.r_[qa, qb]).max() < 1e-5
    changed = np.flatnonzero((qa != pa) | (qb != pb))
    assert np.abs(steps[changed[0]:]).sum() <= 20.0 + 1e-9 and qb[-1] == pb[-1]
    assert aim_onto(x0, steps, pa, pb, v.wheelbase, h, end + np.array([0.01, 0, 0, 0, 0, 0]), 20.0) is None
    # a miss of 4e-3 rad (what a 40 m reversal of three trailers ended by, A1533 of
    # bench_trailer_fresh.py --angled: within pipeline.AIM_MISS) is aimed away as exactly
    target = end + np.array([0, 0, 0, 1e-4, -1e-3, 4e-3])
    qa, qb, Y = aim_onto(x0, steps, pa, pb, v.wheelbase, h, target, 20.0)
    assert np.abs(_integrate_fields(v, x0, steps, qa, qb)[-1] - target).max() < 1e-9
    assert np.abs(np.r_[qa, qb]).max() < 1e-4


def test_a_train_backed_in_from_far_is_aimed_so_the_certificate_ends_on_the_goal():
    # bench_trailer_fresh.py --trains, seed 1325: three 2.83 m trailers backed 34 m into a bay from
    # a line-up. The search's path ends on the goal to 5e-13 by its own integration, the
    # certificate's ends 2e-4 rad off (the last trailer's heading: the reversal amplifies the two
    # integrations' ~1e-11 difference ~10^7 times), so it refused the path; aimed off by that miss
    # (pipeline._Query._aimed) the certificate's integration ends on the goal
    import shapely
    v = _train(3, hitch=2.834280934780831, radius=4.383824882929075)
    world = nhplan.World((0, 0, 80, 50), [shapely.box(0, 35.1972, 31.3761, 50), shapely.box(36.2491, 35.1972, 80, 50),
                                          shapely.box(7.4964, 17.872, 9.4964, 19.872)])
    start, goal = [12.0, 10.0, math.pi], [33.81262115, 39.7971572, -math.pi / 2]
    p = plan(world, v, start, goal, seed=0, optimize=False)
    assert p.solved and p.metrics["cusps"] >= 1 and p.stats["search"][0].get("lineup_m", 0) > 30
    aimed = p.stats["aimed"]
    assert aimed["miss"] > 1e-6 and aimed["tries"][-1]["certified"]
    assert p.stats["certificate"]["end_error"] < 1e-6 and p.stats["driven"]["certified"]
    cc = CollisionChecker(world, v)
    assert cc.exact_valid(v.pose_states(p.samples)).all()


def test_a_line_up_is_the_train_in_line_ahead_of_the_goal_on_a_free_line():
    from nhplan.planning.search import lineup
    world, v, start, goal = _wall_behind(2)
    cc = CollisionChecker(world, v)
    g0 = v.complete_state(goal)
    for d in (3.0, 12.0, 20.5):
        s = lineup(cc, v, g0, d, margin=0.15)
        assert np.allclose(s - g0, [-d, 0, 0, 0, 0], atol=1e-12)
    assert lineup(cc, v, g0, 60.0, margin=0.15) is None          # the line leaves the yard
    g1 = v.complete_state([58.0, 32.0, math.pi])                 # a line through the box at x = 20-24
    assert lineup(cc, v, g1, 12.0, margin=0.15) is not None and lineup(cc, v, g1, 40.0, margin=0.15) is None
    bent = g0.copy()
    bent[4] += 0.2                                               # the goal's last trailer not in line
    assert lineup(cc, v, bent, 12.0, margin=0.15) is None


def _bay(n=3, hitch=3.0, radius=4.6, bx=50.0, bw=4.8):
    """An 80 m x 50 m yard with a bay ``bw`` m wide at ``x = bx`` in its north wall, as deep as
    the train in line plus 2 m, the train at the west end facing east, its goal in the bay facing
    out (south), the car 1 m inside: the scene of bench_trailer_fresh.py --trains laid out here
    with values of its own (not one of the generated seeds)."""
    import shapely
    v = _train(n, hitch=hitch, radius=radius)
    front = 4.5 - 0.9
    top = 50.0 - (front + n * hitch + 0.7 + 2.0)
    world = nhplan.World((0, 0, 80, 50), [shapely.box(0, top, bx - bw / 2, 50), shapely.box(bx + bw / 2, top, 80, 50)])
    return world, v, np.array([12.0, 10.0, 0.0]), np.array([bx, top + front + 1.0, -math.pi / 2])


@pytest.mark.parametrize("scene", ["bay", "box on the line"])
def test_the_farthest_line_up_is_where_the_slide_along_the_line_stops(scene):
    # the bay's line runs south to the yard's edge; the wall-behind yard's line at y = 32 into
    # its box at x = 20-24. The farthest line-up is free by lineup(); one a slack and two samples
    # further is not; the train there is exactly free by shapely at the margin
    from nhplan.planning.reversing import STEP
    from nhplan.planning.search import FARTHEST_SLACK, farthest_lineup, lineup, _lined_up
    if scene == "bay":
        world, v, _, goal = _bay()
    else:
        world, v, _, _ = _wall_behind(2)
        goal = np.array([58.0, 32.0, math.pi])
    cc = CollisionChecker(world, v)
    g0 = v.complete_state(goal)
    far = farthest_lineup(cc, v, g0, 60.0, margin=0.15)
    assert 5.0 < far < 55.0
    assert lineup(cc, v, g0, far, margin=0.15) is not None
    assert lineup(cc, v, g0, far + FARTHEST_SLACK + 2 * STEP, margin=0.15) is None
    # shapely's oracle: the slide up to far + slack keeps 0.15 m from everything (the train
    # moved sideways by the margin either way is still exactly free)
    S = _lined_up(g0, far + FARTHEST_SLACK, STEP)
    for side in (-0.15, 0.15):
        moved = S.copy()
        moved[:, 0] += side * math.cos(g0[2] + math.pi / 2)
        moved[:, 1] += side * math.sin(g0[2] + math.pi / 2)
        assert cc.exact_valid(moved).all()
    ahead = S.copy()
    ahead[:, 0] += 0.15 * math.cos(g0[2])
    ahead[:, 1] += 0.15 * math.sin(g0[2])
    assert cc.exact_valid(ahead).all()
    assert farthest_lineup(cc, v, g0, 10.0, margin=0.15) == pytest.approx(10.0 - FARTHEST_SLACK)
    bent = g0.copy()
    bent[-1] += 0.2                                              # no straight reversal reaches it
    assert farthest_lineup(cc, v, bent, 60.0, margin=0.15) == 0.0


def test_a_three_trailer_train_backs_into_a_bay_from_its_farthest_line_up():
    # a bay with 35 m of yard in front: the line-ups of LINEUPS that fit (2 and 3 x the hitches)
    # are too near for three trailers to arrive at straight (their searches' candidates came with
    # the last trailer 3-5 deg off and were all refused: none answered in 15 s); the farthest
    # line-up, 3.9 x ahead, answers, and the train backs in from there in one straight reversal
    from nhplan.planning.search import LINEUPS, LIMIT_SHARE, farthest_lineup, train_search_portfolio
    world, v, start, goal = _bay()
    cc = CollisionChecker(world, v)
    s0, g0 = v.complete_state(start), v.complete_state(goal)
    D = sum(v.hitches)
    far = farthest_lineup(cc, v, g0, max(LINEUPS) * D, margin=0.15, hitch_lim=LIMIT_SHARE * v.max_hitch_angle)
    r = train_search_portfolio(cc, v, s0, g0, margin=0.15)
    assert r.status == "solved" and r.lineup == far and far > 3.5 * D and r.cusps == 1
    err = r.states[-1, :-1] - g0
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-9
    assert cc.exact_valid(r.states[:, :-1]).all()
    # scipy's integration agrees up to the reversal (35 m of three trailers backing amplify the
    # integrators' ~1e-11 difference to ~1e-4: the pipeline aims the path at the certificate's
    # own goal, below)
    back = np.flatnonzero(r.driven.steps < 0)[0]
    X = _integrate_fields(v, s0, r.driven.steps[:back], r.driven.steer_a[:back], r.driven.steer_b[:back])
    assert np.abs(X[-1] - r.states[back, :-1]).max() < 1e-8
    p = plan(world, v, start, goal, seed=0, optimize=False)
    assert p.solved and p.stats["search"][0].get("lineup_m") == pytest.approx(far, abs=1e-3)
    assert p.stats["certificate"]["end_error"] < 1e-6 and p.stats["driven"]["certified"]


def _angled_bay(tilt, n=2, hitch=3.1, radius=4.8, bx=40.0, bw=5.2):
    """:func:`_bay` with the bay cut into the wall ``tilt`` deg off its normal (positive: leaning
    east), the wall 1 m thick beyond the bay's end (bench_trailer_fresh.py --angled laid out here
    with values of its own)."""
    import shapely
    from shapely import affinity
    v = _train(n, hitch=hitch, radius=radius)
    front = 4.5 - 0.9
    depth = front + n * hitch + 0.7 + 2.0
    top = 50.0 - depth * math.cos(math.radians(tilt)) - 1.0
    axis = math.radians(90.0 - tilt)
    bay = affinity.rotate(shapely.box(-10.0, -bw / 2, depth, bw / 2), axis, origin=(0, 0), use_radians=True)
    wall = shapely.box(0, top, 80, 50).difference(affinity.translate(bay, bx, top))
    world = nhplan.World((0, 0, 80, 50), [wall])
    inside = front + 1.0
    goal = np.array([bx + inside * math.cos(axis), top + inside * math.sin(axis), axis - math.pi])
    return world, v, np.array([12.0, 10.0, 0.0]), goal


def test_a_goal_in_a_bay_is_backed_into_whichever_way_the_bay_faces():
    # a bay leaning 30 deg west of the wall's normal faces out 111 deg from the bearing from a start
    # at the yard's west end: not "away" by the bearing (arrives_reversing), but its line behind is
    # the bay's end wall, so the portfolio searches its line-ups and backs the train straight in
    # from one; a goal in an L corridor's leg (its line behind free) is not backed into
    from nhplan.planning.reversing import arrives_reversing
    from nhplan.planning.search import LIMIT_SHARE, backed_into, train_search_portfolio
    world, v, start, goal = _angled_bay(-30.0)
    cc = CollisionChecker(world, v)
    s0, g0 = v.complete_state(start), v.complete_state(goal)
    lim = LIMIT_SHARE * v.max_hitch_angle
    assert not arrives_reversing(s0, g0) and backed_into(cc, v, s0, g0, margin=0.15, hitch_lim=lim)
    r = train_search_portfolio(cc, v, s0, g0, margin=0.15)
    assert r.status == "solved" and r.lineup > 0 and r.cusps == 1
    err = r.states[-1, :-1] - g0
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-9 and cc.exact_valid(r.states[:, :-1]).all()
    w2, a2, b2 = _l_corridor(8.0, 3)
    cc2 = CollisionChecker(w2, v)
    a2, b2 = v.complete_state([*a2, 0.0]), v.complete_state([*b2, math.pi / 2])
    assert not backed_into(cc2, v, a2, b2, margin=0.15, hitch_lim=lim)
    # the same leg's goal moved down to the corridor's south wall, the last trailer's back 1 m
    # (and the margin) from it: its line behind is blocked, and it is backed into
    b3 = v.complete_state([b2[0], 3.0 + 0.15 + 1.0 + 0.7 + 2 * 3.1, math.pi / 2])
    assert cc2.valid(b3[None, :], 0.15)[0] and backed_into(cc2, v, a2, b3, margin=0.15, hitch_lim=lim)


def test_search_says_no_path_when_walled_off():
    import shapely
    v = _train(1)
    w = nhplan.World((0, 0, 40, 20), [shapely.box(19, 0, 21, 20)])
    r = train_search(CollisionChecker(w, v), v, v.complete_state([8, 10, 0]), v.complete_state([32, 10, 0]),
                     deadline=time.perf_counter() + 20, cfg=SearchConfig(max_nodes=50_000))
    assert r.status in ("no path", "timeout") and r.states is None


def test_drivable_refuses_a_path_it_cannot_bend_onto_the_goal():
    v = _train(2)
    S = np.zeros((11, 5))
    S[:, 0] = np.linspace(0, 2.5, 11)
    G, C = np.ones(11, dtype=int), np.zeros(11)
    far = np.array([2.5, 3.0, 0.0, 0.0, 0.0])           # 3 m sideways in 2.5 m of driving
    assert drivable(S, G, C, wheelbase=v.wheelbase, hitches=np.array(v.hitches), goal=far,
                    kmax=1.0 / v.min_turning_radius) is None


def test_a_bend_is_not_tried_where_the_motion_fails_before_its_stretch(monkeypatch):
    """A two-trailer train 60 m straight ahead, its goal where a little steering in the last 20 m
    takes it (0.49 m aside, the trailers 0.7 and 1.4 deg off), and a ``free`` test that
    refuses x in [a, a + 2]: the bends span the last 40 m (sines, then hats) or 20 m, and change
    nothing before that. With the wall at 10 m every stretch starts past it: no shot is made, and
    the answer is None, as the shots' would be. With the wall at 30 m only the 20 m stretch starts
    past it: the four 40 m shots are made (and refused), the two 20 m ones not. With no wall the
    first shot answers, on the goal."""
    import nhplan.planning.search as S
    v = _train(2)
    h = np.array(v.hitches)
    steps, pa = np.full(240, 0.25), np.zeros(240)
    x0 = np.zeros(5)
    bump = np.r_[np.zeros(160), 0.02 * np.sin(np.linspace(0, 2 * np.pi, 81))]
    goal = follow_steering(x0, steps, bump[:-1], bump[1:], v.wheelbase, h)[-1]
    shots = []
    real = S.shoot_onto
    monkeypatch.setattr(S, "shoot_onto", lambda *a, **k: shots.append(k["length"]) or real(*a, **k))

    def bend(a):
        shots.clear()
        free = (lambda P: True) if a is None else (lambda P: not ((P[:, 0] > a) & (P[:, 0] < a + 2)).any())
        return S.bend_onto(x0, steps, pa, pa, wheelbase=v.wheelbase, hitches=h, goal=goal,
                           kmax=1.0 / v.min_turning_radius, free=free)
    assert bend(10.0) is None and shots == []
    assert bend(30.0) is None and shots == [40.0] * 4
    d = bend(None)
    assert d is not None and shots == [40.0] and np.abs(d.P[-1, :-1] - goal).max() < 1e-9


def test_a_bend_spans_the_last_run_but_never_more_than_bend_longest(monkeypatch):
    # a 150 m run, one gear, its goal a little aside: the first bend spans the run's last
    # BEND_LONGEST m, not all of it (a yard's 150 m bends took 0.1-0.6 s a try and rarely
    # converged); a 60 m run's first bend spans all 60 m
    import nhplan.planning.search as S
    v = _train(2)
    h = np.array(v.hitches)
    shots = []
    real = S.shoot_onto
    monkeypatch.setattr(S, "shoot_onto", lambda *a, **k: shots.append(k["length"]) or real(*a, **k))
    for run, first in [(150.0, S.BEND_LONGEST), (60.0, 60.0)]:
        K = int(run / 0.25)
        steps, pa = np.full(K, 0.25), np.zeros(K)
        x0 = np.zeros(5)
        bump = np.r_[np.zeros(K - 80), 0.02 * np.sin(np.linspace(0, 2 * np.pi, 81))]
        goal = follow_steering(x0, steps, bump[:-1], bump[1:], v.wheelbase, h)[-1]
        shots.clear()
        d = S.bend_onto(x0, steps, pa, pa, wheelbase=v.wheelbase, hitches=h, goal=goal,
                        kmax=1.0 / v.min_turning_radius, free=lambda P: True, last=run)
        assert d is not None and np.abs(d.P[-1, :-1] - goal).max() < 1e-9
        assert shots[0] == pytest.approx(first) and max(shots) <= S.BEND_LONGEST


def test_driven_runs_are_subdivided_at_their_vertices_without_cusps():
    spec = nhplan.load_map(MAPS / "trailers" / "l7-two-trailers.yaml")
    v = spec.default_vehicle()
    s0, g0 = spec.queries[0].states(v)
    cc = CollisionChecker(spec.world, v)
    sp = configuration_space(v, spec.world.bounds)
    start, goal = sp.configuration(s0), sp.configuration(g0)
    r = train_search(cc, v, s0, g0, margin=0.15, deadline=time.perf_counter() + 30)
    runs = runs_from_search(sp, r, goal)
    assert np.abs(runs[-1][-1] - goal).max() == 0.0
    ap = approximate(runs, sp, steering_for(v), cc, start, goal, max_depth=14, strict_depth=10, driven=True)
    assert ap.ok
    ends = {tuple(np.round(q, 9)) for R in runs for q in R}
    for p in ap.pieces:
        assert p.empty or p.cusps == 0
        assert tuple(np.round(p.q0, 9)) in ends or tuple(np.round(start, 9)) == tuple(np.round(p.q0, 9))


# -------------------------------------------------------------------------- the suite
@pytest.mark.parametrize("path", SUITE, ids=lambda p: p.stem)
def test_suite_maps_are_documented_and_their_ends_free(path):
    text = path.read_text()
    assert text.startswith("# Trailer suite (issue 16):") and "Units:" in text
    spec = nhplan.load_map(path)
    v = spec.default_vehicle()
    assert v.model in ("trailers", "car-steer")
    cc = CollisionChecker(spec.world, v)
    for q in spec.queries:
        s0, g0 = q.states(v)
        assert cc.exact_valid(np.array([s0, g0])).all()


def test_the_suite_covers_what_the_issue_lists():
    trains = {len(nhplan.load_map(p).default_vehicle().trailers) for p in SUITE}
    models = {nhplan.load_map(p).default_vehicle().model for p in SUITE}
    assert len(SUITE) >= 12 and {1, 2, 3} <= trains and models == {"trailers", "car-steer"}


@pytest.mark.parametrize("name, max_cusps", [("l7-two-trailers", 0), ("dock-side", 2), ("open-three-trailers", 0)])
def test_plan_certifies_the_suite_with_few_cusps(name, max_cusps):
    """The issue's cases through the whole pipeline: certified (the exact goal from the integrated
    kinematics), the cusps a driver would make."""
    spec = nhplan.load_map(MAPS / "trailers" / f"{name}.yaml")
    v = spec.default_vehicle()
    q = spec.queries[0]
    r = plan(spec.world, v, *q.states(v), seed=0)
    assert r.solved, r.message
    assert r.stats["certificate"]["end_error"] < 1e-6
    assert r.metrics["cusps"] <= max_cusps
    assert r.stats["search"][0]["status"] == "solved"


def test_trailer_plans_are_deterministic():
    spec = nhplan.load_map(MAPS / "trailers" / "u8-one-trailer.yaml")
    v = spec.default_vehicle()
    a = plan(spec.world, v, *spec.queries[0].states(v), seed=3, restarts=0)
    b = plan(spec.world, v, *spec.queries[0].states(v), seed=3, restarts=0)
    assert a.solved and np.array_equal(a.samples, b.samples)


def test_a_restart_whose_search_finds_nothing_ends_there(monkeypatch):
    # the 6 m L's second restart searches on a grid too coarse for the corridor (no path): the
    # holonomic path and the lift, the first path's fallback, are not run for a restart
    import nhplan.planning.pipeline as P
    calls = []
    real = P.holonomic_path
    monkeypatch.setattr(P, "holonomic_path", lambda *a, **k: calls.append(1) or real(*a, **k))
    spec = nhplan.load_map(MAPS / "trailers" / "l6-one-trailer.yaml")
    v = spec.default_vehicle()
    r = plan(spec.world, v, *spec.queries[0].states(v), seed=0)
    assert r.solved and r.stats["attempts"] == 3
    assert [s["status"] for s in r.stats["search"]] == ["solved", "solved", "no path"]
    assert r.stats["restarts_unsearched"] == [2] and not calls


def test_the_drivable_ramp_keeps_the_primitives_heading_and_drifts_by_its_offsets_only():
    """A train of two trailers driven along primitives of constant curvature (straight, full lock
    left, full lock right, straight, half lock, straight) and again along :func:`drivable`'s
    ramps (the curvature averaged over 1 m): through every change the ramp turns the heading as
    the primitives do, so the car and both trailers end within 1e-3 rad of the primitives'
    headings, and the position drifts by no more than the ramps' sideways offsets, |dk| (1 m)^2 / 24
    each (a linear ramp of the curvature centred on the change). Averaging the steering angle
    instead (tan is convex: it turns less at each change) ends 0.13 m and 2e-3 rad off here."""
    from nhplan.planning.search import _ramped_runs
    wb, hitches, kmax, ds = 2.6, np.array([3.0, 3.0]), 1 / 4.5, 0.25
    C = np.r_[np.zeros(20), np.full(40, kmax), np.full(40, -kmax), np.zeros(20), np.full(30, 0.5 * kmax), np.zeros(20)]
    x0 = np.zeros(5)
    S = follow_steering(x0, np.full(len(C), ds), np.arctan(C * wb), np.arctan(C * wb), wb, hitches)
    steps, pa, pb = (np.concatenate(v) for v in _ramped_runs(S, np.ones(len(S), dtype=int), np.r_[C, C[-1]], wb, 1.0))
    assert np.isclose(np.abs(steps).sum(), ds * len(C), rtol=1e-3)
    assert np.abs(np.tan(np.r_[pa, pb]) / wb).max() <= kmax + 1e-12
    X = follow_steering(x0, steps, pa, pb, wb, hitches)
    offsets = np.abs(np.diff(C)).sum() * 1.0 ** 2 / 24
    assert np.abs(X[-1, 2:] - S[-1, 2:]).max() < 1e-3
    assert np.hypot(*(X[:, :2] - S[:, :2]).T).max() <= 1.1 * offsets


def test_a_second_grid_answers_where_the_standard_one_runs_out(monkeypatch):
    """A generated L corridor (not tuned on: seed 614 of benchmarks/bench_trailer_fresh.py, three
    3.04 m trailers round a corner 6.75 m wide) where the standard grid reaches candidate after
    candidate that the bend refuses (17 before it answers with 2 cusps, uncapped): capped at
    3,000 nodes it runs out; the portfolio's finer grid, interleaved with it, answers, exactly on the goal and
    free. Where the standard grid answers, the portfolio gives its answer. (Until session 24 the
    scene was seed 702's U, where the standard grid's closed cells shut the way round; since the
    drivable path averages the curvature, not the steering angle, the standard grid answers it.)"""
    from nhplan.planning.search import PORTFOLIO, train_search_portfolio
    hitch, width, cx = 3.039835588712133, 6.753565404045758, 21.009451943877306
    v = vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": 5.315837985750784,
                           "length": 4.5, "width": 1.8, "rear_overhang": 0.9,
                           "trailers": [{"hitch": hitch, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * 3})
    import shapely
    cy = 3 + width
    walls = [[(0, 0), (60, 0), (60, 3), (0, 3)], [(0, cy), (cx, cy), (cx, 60), (0, 60)],
             [(cx + width, 3), (60, 3), (60, 60), (cx + width, 60)]]
    cc = CollisionChecker(nhplan.World((0, 0, 60, 60), [shapely.Polygon(p) for p in walls]), v)
    s0 = v.complete_state([14.0, 3 + 0.5 * width, 0.0])
    g0 = v.complete_state([cx + 0.5 * width, 40.0, math.pi / 2])
    full = train_search(cc, v, s0, g0, margin=0.15)
    assert full.status == "solved" and full.refused >= 10
    capped = [replace(c, max_nodes=3_000) for c in PORTFOLIO]
    alone = train_search(cc, v, s0, g0, margin=0.15, cfg=capped[0])
    assert alone.status == "no path"
    r = train_search_portfolio(cc, v, s0, g0, margin=0.15, cfgs=capped)
    assert r.status == "solved" and r.grid == 1
    assert cc.exact_valid(r.states[:, :-1]).all() and np.abs(r.states[-1, :-1] - g0).max() < 1e-9
    # uncapped, the standard grid reaches candidate after candidate that the bend refuses; a
    # refusal counts as work (REFUSAL_WORK), so it yields its turn after a chunk's worth of
    # refusals and the finer grid answers (when refusals did not count, the standard grid kept the
    # turn through every refusal: this plan timed out)
    import nhplan.planning.search as S
    bends = []
    real = S.drivable
    monkeypatch.setattr(S, "drivable", lambda *a, **k: bends.append(1) or real(*a, **k))
    steps = S._search_steps(cc, v, s0, g0, margin=0.15, deadline=math.inf, cfg=PORTFOLIO[0])
    next(steps)                                   # the first chunk: it yields
    assert 2 <= len(bends) <= 1 + PORTFOLIO[0].chunk // S.REFUSAL_WORK + 1
    steps.close()
    u = train_search_portfolio(cc, v, s0, g0, margin=0.15)
    assert u.status == "solved" and u.grid == 1 and np.array_equal(u.states, r.states)
    # a corridor the standard grid answers: the same path
    w, (sx, sy), (gx, gy) = _l_corridor(7.0, 1)
    v2 = _train(2)
    cc2 = CollisionChecker(w, v2)
    a0, b0 = v2.complete_state([sx, sy, 0.0]), v2.complete_state([gx, gy, math.pi / 2])
    one = train_search(cc2, v2, a0, b0, margin=0.15)
    both = train_search_portfolio(cc2, v2, a0, b0, margin=0.15)
    assert both.grid == 0 and np.array_equal(one.states, both.states)


@pytest.mark.parametrize("n", [2, 3])
def test_the_analytic_expansion_fits_near_the_goal_in_a_corridor(n):
    """A train 11 m behind its goal in a straight corridor 7 m wide, on the goal's line: the
    expansion's straight final approach of the train's length fits (one of twice the train's
    length or more would start behind the train: a turn round the corridor, which the walls
    refuse), and it reaches the goal's pose with the trailers on its heading."""
    import shapely
    from nhplan.planning.search import LIMIT_SHARE, _expand_to_goal
    v = _train(n, hitch=3.0)
    w = nhplan.World((0, 0, 80, 13), [shapely.box(0, 0, 80, 3), shapely.box(0, 10, 80, 13)])
    cc = CollisionChecker(w, v)
    m = 3 + n
    s = v.complete_state([49.0, 6.5, 0.0])[:m]
    goal = v.complete_state([60.0, 6.5, 0.0])[:m]
    hitches = np.array(v.hitches)
    kmax = math.tan(LIMIT_SHARE * v.max_steer) / v.wheelbase
    starts, dx, dy, rr, bd = cc._pack()
    f = cc.field
    fargs = (f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h, bd, starts, dx, dy, rr, 0.15)
    approach = float(hitches.sum())
    assert approach < 11.0 < 2 * approach           # the longer approaches start behind the train
    ok, states, gear, curv, loops = _expand_to_goal(s, goal, hitches, 1 / kmax, 0.25, approach, math.radians(6.0),
                                                    LIMIT_SHARE * v.max_hitch_angle, *fargs)
    assert ok and (gear > 0).all() and not loops
    assert np.abs(states[-1, :3] - goal[:3]).max() < 1e-9
    assert np.abs(states[-1, 3:] - goal[3:]).max() < math.radians(6.0)
    assert cc.exact_valid(states).all()
