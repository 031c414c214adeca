"""Manoeuvre trees: every arc a one-segment local path of the steering from its parent to its
child, free by the exact check; breadth first; out of a parallel slot (a scene made here) in a
few manoeuvres where the slot allows it; and the roadmap takes the way out."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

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
