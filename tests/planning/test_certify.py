"""The certificate: every way a path can be wrong is caught."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.collision import CollisionChecker
from nhplan.planning.certify import certify
from nhplan.planning.chain import PathChain
from nhplan.steering import ReedsShepp
from nhplan.steering.base import LocalPath
from nhplan.vehicles import Vehicle
from nhplan.world import World

CAR = Vehicle.preset("car")


@pytest.fixture(scope="module")
def cc():
    return CollisionChecker(World((0, 0, 30, 20), circles=[(15, 10, 1.5)]), CAR)


def test_a_good_path_passes(cc):
    rs = ReedsShepp(4.0)
    ch = PathChain([rs.path([3, 3, 0], [12, 4, 0.3]), rs.path([12, 4, 0.3], [20, 3, 0])])
    c = certify(ch, cc, [3, 3, 0], [20, 3, 0], radius=4.0)
    assert c.ok, c.problems
    assert c.continuous is True
    assert c.end_error < 1e-9
    assert c.min_clearance == pytest.approx(float(cc.clearance(c.samples).min()))


def test_collision_is_caught(cc):
    rs = ReedsShepp(4.0)
    ch = PathChain([rs.path([3, 10, 0], [27, 10, 0])])        # straight through the circle
    c = certify(ch, cc, [3, 10, 0], [27, 10, 0], radius=4.0)
    assert not c.ok and any("collides" in p and "circle 0" in p for p in c.problems)


def test_the_exact_check_runs_only_where_the_clearance_bound_is_not_positive(cc, monkeypatch):
    rs = ReedsShepp(4.0)
    ch = PathChain([rs.path([3, 8.2, 0], [27, 8.2, 0])])    # its axle 0.3 m below the circle ...
    seen = []
    real = CollisionChecker.exact_valid
    monkeypatch.setattr(CollisionChecker, "exact_valid", lambda self, S: seen.append(len(S)) or real(self, S))
    c = certify(ch, cc, [3, 8.2, 0], [27, 8.2, 0], radius=4.0)
    lb = cc.clearance_lb(c.samples)
    assert not c.ok and any("collides" in p for p in c.problems)   # ... so its body hits it
    assert seen == [int((lb <= 0).sum())] and 0 < seen[0] < len(c.samples) / 2
    seen.clear()
    far = PathChain([rs.path([3, 3, 0], [22, 3, 0])])
    assert certify(far, cc, [3, 3, 0], [22, 3, 0], radius=4.0).ok and seen == []


def test_wrong_goal_is_caught(cc):
    rs = ReedsShepp(4.0)
    ch = PathChain([rs.path([3, 3, 0], [10, 3, 0])])
    c = certify(ch, cc, [3, 3, 0], [10, 3 + 1e-5, 0], radius=4.0)
    assert not c.ok and any("miss" in p for p in c.problems)


def test_tight_curvature_is_caught(cc):
    tight = ReedsShepp(2.0)                    # the car cannot turn this sharply
    ch = PathChain([tight.path([5, 3, 0], [8, 6, math.pi / 2])])
    c = certify(ch, cc, [5, 3, 0], [8, 6, math.pi / 2], radius=4.0)
    assert not c.ok and any("curvature" in p for p in c.problems)


def test_sideways_jump_is_caught(cc):
    rs = ReedsShepp(4.0)
    a = rs.path([3, 3, 0], [8, 3, 0])
    b = rs.path([8, 3.01, 0], [12, 3.01, 0])   # 1 cm to the side: the wheels would slip
    c = certify(PathChain([a, b]), cc, [3, 3, 0], [12, 3.01, 0], radius=4.0)
    assert not c.ok
    assert any("sideways" in p for p in c.problems) and any("miss" in p for p in c.problems)


def test_a_joint_gap_within_the_tolerance_is_not_a_chord_longer_than_its_arc(cc):
    # a cut chain can join its pieces a nanometre apart (a sliver of a piece dropped at a cut,
    # vertex positions rounded): the ends check allows tol there, so the chord check must too
    rs = ReedsShepp(4.0)
    a = rs.path([3, 3, 0], [8, 3, 0])
    gap = 3e-9
    b = rs.path([8 + gap, 3, 0], [12, 3, 0])          # along the motion: a chord 3 nm longer than the arcs
    c = certify(PathChain([a, b]), cc, [3, 3, 0], [12, 3, 0], radius=4.0)
    assert c.ok, c.problems
    far = rs.path([8 + 2e-6, 3, 0], [12, 3, 0])       # beyond tol: refused
    c2 = certify(PathChain([a, far]), cc, [3, 3, 0], [12, 3, 0], radius=4.0)
    assert not c2.ok and any("miss" in p for p in c2.problems)


def test_forward_only_vehicle_must_not_reverse(cc):
    p = LocalPath(np.array([5.0, 3, 0]), np.array([3.0, 3, 0]), 4.0, ("S",), np.array([-2.0]), "x")
    c = certify(PathChain([p]), cc, [5, 3, 0], [3, 3, 0], radius=4.0, forward_only=True)
    assert not c.ok and any("reverses" in p for p in c.problems)


def test_grazing_between_samples_is_not_certified():
    # a wall corner that pokes between two samples spaced 1 m apart
    import shapely
    w = World((0, 0, 30, 20), [shapely.box(10.0, 4.02, 10.2, 6.0)])
    cc = CollisionChecker(w, Vehicle.preset("point"))        # disc radius 0.5 at y = 3.5
    p = LocalPath(np.array([5.0, 3.5, 0]), np.array([15.0, 3.5, 0]), 1.0, ("S",), np.array([10.0]), "x")
    c = certify(PathChain([p]), cc, [5, 3.5, 0], [15, 3.5, 0], radius=1.0, step=1.0)
    # samples at x = 5, 6, ... all clear the wall by 0.02 m: the certificate must still hold
    assert c.ok and c.continuous
    w2 = World((0, 0, 30, 20), [shapely.box(10.35, 3.9, 10.65, 6.0)])   # overlaps the disc only between samples
    cc2 = CollisionChecker(w2, Vehicle.preset("point"))
    S = p.sample(1.0)[0]
    assert cc2.exact_valid(S).all()                           # the samples alone would pass
    c2 = certify(PathChain([p]), cc2, [5, 3.5, 0], [15, 3.5, 0], radius=1.0, step=1.0)
    assert not c2.ok


# -- the clearance minimum: exact, from a fraction of the exact work --------------------------

from hypothesis import HealthCheck, assume, given, settings, strategies as st  # noqa: E402

from nhplan.planning.certify import _Clearance  # noqa: E402


@pytest.fixture(scope="module")
def open_field():
    # obstacles far from most of the map: the field's band clips, so the motion bound decides
    import shapely
    w = World((0, 0, 120, 80), [shapely.box(100, 60, 104, 75)], circles=[(10, 70, 1.0)])
    return CollisionChecker(w, CAR)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(20, 100), st.floats(5, 60), st.floats(-math.pi, math.pi),
       st.floats(20, 100), st.floats(5, 60), st.floats(-math.pi, math.pi))
def test_the_certified_clearance_is_the_exact_minimum(open_field, x0, y0, t0, x1, y1, t1):
    rs = ReedsShepp(4.0)
    a, b = [x0, y0, t0], [x1, y1, t1]
    assume(rs.distance(a, b) > 0.5)
    c = certify(PathChain([rs.path(a, b)]), open_field, a, b, radius=4.0)
    exact = open_field.clearance(c.samples)
    assert c.min_clearance == pytest.approx(float(exact.min()), abs=1e-12)


def test_the_motion_bound_never_overstates_a_clearance(open_field):
    rng = np.random.default_rng(3)
    rs = ReedsShepp(4.0)
    filled = total = 0
    for _ in range(20):
        a = [*rng.uniform([20, 5], [100, 60]), rng.uniform(-math.pi, math.pi)]
        b = [*rng.uniform([20, 5], [100, 60]), rng.uniform(-math.pi, math.pi)]
        S = rs.path(a, b).sample(0.1)[0]
        if len(S) < 40:
            continue
        ell = CAR.motion_bound(S)
        clr = _Clearance(open_field, S, ell)
        exact = open_field.clearance(S)
        assert clr.min() == float(exact.min())
        assert (clr.lb <= exact + 1e-12).all()
        filled += int((~np.isnan(clr.exact)).sum())
        total += len(S)
    assert filled < total / 2           # it did not simply compute every sample


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 50.0), st.floats(1e-6, 5.0), st.integers(2, 60)), min_size=1, max_size=30))
def test_joined_linspace_is_the_loop_of_linspaces(segs):
    from nhplan.planning.certify import _joined_linspace
    a = np.array([s[0] for s in segs])
    b = a + np.array([s[1] for s in segs])
    k = np.array([s[2] for s in segs])
    ref = np.concatenate([np.linspace(x, y, z)[1 if j else 0:] for j, (x, y, z) in enumerate(zip(a, b, k))])
    assert np.array_equal(_joined_linspace(a, b, k), ref)
