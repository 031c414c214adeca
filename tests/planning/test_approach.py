"""Manoeuvre trees: every arc a one-segment local path of the steering from its parent to its
child, free by the exact check; breadth first; out of a parallel slot (a scene made here) in a
few manoeuvres where the slot allows it; and the roadmap takes the way out."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as st

from nhplan.collision import CollisionChecker
from nhplan.planning import plan
from nhplan.planning.approach import MOTIONS, manoeuvre_tree
from nhplan.steering import ReedsShepp
from nhplan.vehicles import Vehicle
from nhplan.world import World

CAR = Vehicle.preset("car")
RS = ReedsShepp(CAR.min_turning_radius)


def parallel_slot(spare: float):
    """A kerb along y = 0 and two parked cars 0.2 m off it, ``spare`` m more than the car's length
    apart; the car parked midway between them (its rear axle is the reference point)."""
    body = CAR.bodies[0]
    gap = body.length + spare
    world = World((-15, -1, 25, 14), polygons=[shapely.box(-15, -1, 25, 0), shapely.box(-5, 0.2, 0, 2.1),
                                               shapely.box(gap, 0.2, gap + 5, 2.1)], name=f"slot+{spare}")
    return world, np.array([spare / 2 + body.rear_overhang, 0.2 + 1.9 / 2, 0.0])


@pytest.mark.parametrize("spare", [1.2, 2.0, 4.0])
def test_every_arc_is_a_free_one_segment_path_from_parent_to_child(spare):
    world, q = parallel_slot(spare)
    cc = CollisionChecker(world, CAR)
    T = manoeuvre_tree(q, RS, cc)
    assert len(T) > 1 and T.parent[0] == -1 and np.allclose(T.V[0], q)
    cap = 0.5 * np.pi * RS.radius
    depth = np.zeros(len(T), dtype=int)
    for i in range(1, len(T)):
        a, p = T.arcs[i], T.parent[i]
        assert p < i                                          # breadth first: parents come first
        depth[i] = depth[p] + 1
        assert len(a.kinds) == 1 and 4 * 0.05 - 1e-9 <= a.length <= cap + 1e-9
        assert np.allclose(a.q0, T.V[p]) and np.allclose(a.q1, T.V[i])
        assert np.allclose(a.end(), T.V[i], atol=1e-9)        # the closed-form end of the arc
        assert CC_exact_free(cc, a)
    assert np.all(np.diff(depth) >= 0)                        # nodes in order of manoeuvres
    kinds = {(a.kinds[0], int(np.sign(a.lengths[0]))) for a in T.arcs[1:]}
    assert kinds <= {("LSR"[c - 1], g) for c, g in MOTIONS}


def CC_exact_free(cc, arc):
    return bool(cc.exact_valid(arc.sample(0.02)[0]).all())


@pytest.mark.parametrize("spare, most", [(2.0, 2), (4.0, 1)])
def test_out_of_a_parallel_slot_in_few_manoeuvres(spare, most):
    world, q = parallel_slot(spare)
    cc = CollisionChecker(world, CAR)
    T = manoeuvre_tree(q, RS, cc)
    depth = np.zeros(len(T), dtype=int)
    for i in range(1, len(T)):
        depth[i] = depth[T.parent[i]] + 1
    out = np.atleast_1d(cc.clearance(T.V)) >= 1.0                 # clear of the kerb and both cars
    assert out.any() and depth[out].min() <= most


def test_a_roomy_end_gets_no_tree_and_a_tight_one_does():
    world, q = parallel_slot(2.0)
    r = plan(world, CAR, [5.0, 8.0, 0.0], q, seed=0, time_limit=10.0)
    assert r.solved
    trees = r.stats["optimization"][0]["roadmap"]["manoeuvre_trees"]
    assert len(trees) == 1 and trees[0] > 1               # only the goal, in the slot, is tight
    # the way in: a parking manoeuvre, not the subdivision's wriggle
    assert r.metrics["cusps"] <= 3, r.metrics["cusps"]


# --- the escape search ---------------------------------------------------------------------

@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.sampled_from([1, 2, 3]), st.floats(-7.0, 7.0))
def test_advance_many_is_advance(th, c, d):
    from nhplan.planning.approach import _advance_many
    from nhplan.steering._kernels import advance
    P = np.array([[1.5, -2.0, th], [0.0, 3.0, -th]])
    got = _advance_many(P, c, d, 2.5)
    for p, g in zip(P, got):
        assert np.allclose(g, advance(p[0], p[1], p[2], c, d, 2.5), atol=1e-12)


def notch(spare: float, side: float):
    """A wall as thick as the car is wide with a gap ``spare`` m longer than the car, a thin
    barrier ``side`` m beyond the wall's far face: the car parked in the gap (TPCAP case 7's kind
    of slot, made here with the `car` preset)."""
    body = CAR.bodies[0]
    w, L = body.width, body.length
    polys = [shapely.box(-20, 0, 0, w), shapely.box(L + spare, 0, 30, w),           # the wall, gap at [0, L + spare]
             shapely.box(-20, w + side, 30, w + side + 0.1)]                      # the barrier beyond it
    world = World((-20, -15, 30, w + side + 0.3), polygons=polys, name=f"notch+{spare}")
    return world, np.array([spare / 2 + body.rear_overhang, w / 2, 0.0])


@pytest.mark.parametrize("spare,side", [(0.9, 0.2), (1.2, 0.2)])
def test_escape_leaves_a_tight_notch_by_free_arcs_to_open_space(spare, side):
    from nhplan.planning.approach import ESCAPE_CLEARANCE, escape_manoeuvre
    world, q = notch(spare, side)
    cc = CollisionChecker(world, CAR)
    assert 0 < cc.clearance(q) < ESCAPE_CLEARANCE
    e = escape_manoeuvre(q, RS, cc)
    assert e is not None
    # one segment per piece, joined end to end from the root exactly, full lock or straight
    assert np.array_equal(e.pieces[0].q0, q)
    for a, b in zip(e.pieces, e.pieces[1:]):
        assert np.allclose(a.end(), b.q0, atol=1e-12) and np.array_equal(a.q1, b.q0)
    for p in e.pieces:
        assert len(p.kinds) == 1 and np.allclose(p.end(), p.q1, atol=1e-9)
    assert np.allclose(e.pieces[-1].q1, e.end)
    gears = [p.first_gear for p in e.pieces]
    assert e.cusps == sum(a != b for a, b in zip(gears, gears[1:])) <= 15
    # free by the exact check every centimetre, and in open space at its end
    Q = np.concatenate([p.sample(0.01)[0] for p in e.pieces])
    assert (cc.clearance(Q) > 0).all()
    assert cc.clearance(e.end) >= ESCAPE_CLEARANCE
    # reversed, it drives from open space into the notch and ends on the root exactly
    back = [p.reversed() for p in reversed(e.pieces)]
    assert np.array_equal(back[-1].q1, q)


def test_tpcap_case_7_parks_with_the_escape_in_tens_of_cusps_not_hundreds():
    # the TPCAP slot (tests/data/tpcap, from the competition's benchmark): before the escape
    # search the shortcuts left 277-441 cusps; the fewest-cusp way out is some twenty
    import json
    import subprocess
    import sys
    from conftest import DATA
    out = subprocess.run([sys.executable, "-m", "nhplan", "-q", "plan", "--map", str(DATA / "tpcap" / "Case7.csv"),
                          "--seed", "0", "--time", "20", "--json", "-"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["status"] == "solved" and d["stats"]["certificate"]["ok"]
    assert d["stats"]["escape"]["goal"]["kept"]
    assert d["metrics"]["cusps"] <= 30


def _joined_free_cusps(cc, pieces, a, b):
    """The pieces run from ``a`` to ``b`` end to end, free by the exact check every centimetre;
    their cusps (within the pieces and where they join)."""
    assert np.allclose(pieces[0].q0, a) and np.allclose(pieces[-1].q1, b)
    for p, q in zip(pieces, pieces[1:]):
        assert np.allclose(p.end(), q.q0, atol=1e-9)
    assert np.allclose(pieces[-1].end(), b, atol=1e-9)
    Q = np.concatenate([p.sample(0.01)[0] for p in pieces])
    assert (cc.clearance(Q) > 0).all()
    return sum(p.cusps for p in pieces) + sum(p.last_gear != q.first_gear for p, q in zip(pieces, pieces[1:]))


@pytest.mark.parametrize("spare, most", [(1.6, 3), (2.0, 3), (4.0, 2)])
def test_slot_manoeuvre_parks_in_three_free_curves_with_few_cusps(spare, most):
    from nhplan.planning.approach import slot_manoeuvre
    world, q = parallel_slot(spare)
    cc = CollisionChecker(world, CAR)
    street = np.array([-10.0, 5.0, 0.0])
    p = slot_manoeuvre(q, street, RS, cc, cusp_cost=3.0)       # car-steer's price of a cusp
    assert p is not None and 1 <= len(p) <= 3 and all(x.length > 0 for x in p)
    assert _joined_free_cusps(cc, p, street, q) <= most
    # never shorter than the Reeds-Shepp distance (a lower bound on every path), and a driver's
    # manoeuvre, not a detour: within twice it
    d = float(RS.distance(street, q))
    assert d - 1e-9 <= sum(x.length for x in p) <= 2 * d


def test_slot_manoeuvre_is_none_where_no_curve_reaches_the_end():
    from nhplan.planning.approach import slot_manoeuvre
    world, q = parallel_slot(0.3)                  # 0.15 m at either end: no curve gets in
    cc = CollisionChecker(world, CAR)
    assert slot_manoeuvre(q, np.array([-10.0, 5.0, 0.0]), RS, cc) is None


@pytest.mark.parametrize("into", [True, False])
def test_the_plan_takes_the_slot_manoeuvre_at_either_end(into, monkeypatch):
    # with the shortcuts and the escape search off the subdivided path keeps its cusps; the slot
    # manoeuvre then parks in (or leaves: the goal's way reversed) with two at most, certified
    import nhplan.planning.pipeline as P
    monkeypatch.setattr(P, "optimize_chain", lambda chain, *a, **k: (chain, {}))
    monkeypatch.setattr(P._Query, "escape", lambda self: None)
    world, q = parallel_slot(2.0)
    street = np.array([-10.0, 5.0, 0.0])
    a, b = (street, q) if into else (q, street)
    r = plan(world, CAR, a, b, seed=0, restarts=0, cusp_cost=3.0)
    assert r.solved and r.stats["certificate"]["ok"]
    assert r.stats["cusps_before"] > 2
    which = "goal" if into else "start"
    assert r.stats["slot"][which]["found"] and r.stats["slot"][which]["kept"]
    cc = CollisionChecker(world, CAR)
    assert _joined_free_cusps(cc, r.chain.pieces, a, b) == r.metrics["cusps"] <= 2
