"""The fast checks are conservative and agree with each other; the exact check is exact."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as st

from nhplan.collision import CollisionChecker
from nhplan.vehicles import Vehicle
from nhplan.world import World

VEHICLES = ["car", "tpcap", "point", "truck-trailer", "car-2-trailers", "car-steer"]


def _random_states(v, n, rng, size=40.0):
    s = np.c_[rng.uniform(0, size, n), rng.uniform(0, size, n), rng.uniform(-np.pi, np.pi, n)]
    if v.model == "trailers":
        rel = rng.uniform(-1.2, 1.2, (n, len(v.trailers)))
        s = np.c_[s, s[:, 2:3] - np.cumsum(rel, axis=1)]
    elif v.model == "car-steer":
        s = np.c_[s, rng.uniform(-1, 1, n)]
    return s


@pytest.mark.parametrize("name", VEHICLES)
def test_fast_check_never_passes_a_collision(world50, name):
    v = Vehicle.preset(name)
    cc = CollisionChecker(world50, v)
    s = _random_states(v, 20000, np.random.default_rng(7))
    fast = cc.valid(s)
    exact = cc.exact_valid(s)
    assert not np.any(fast & ~exact), "the fast check called a colliding pose free"
    assert fast.sum() > 300  # and it passes plenty of free poses


@pytest.mark.parametrize("name", VEHICLES)
def test_scalar_equals_vectorised(world50, name):
    v = Vehicle.preset(name)
    cc = CollisionChecker(world50, v)
    s = _random_states(v, 3000, np.random.default_rng(8))
    vec = cc.valid(s)
    assert [cc.is_valid(q) for q in s] == vec.tolist()
    if v.n == 3:
        f = cc.scalar_checker()
        assert [f(*q) for q in s] == vec.tolist()


def _states_within_limits(world, name, n, seed):
    """A preset vehicle, its checker in ``world`` and n random states of it, those within its limits."""
    v = Vehicle.preset(name)
    cc = CollisionChecker(world, v)
    s = _random_states(v, n, np.random.default_rng(seed))
    return v, cc, s[cc.within_limits(s)]


@pytest.mark.parametrize("name", VEHICLES)
def test_a_positive_clearance_bound_means_free(world50, name):
    """The certificate calls a sample free without the exact check where this bound is positive."""
    v, cc, s = _states_within_limits(world50, name, 20000, 11)
    lb = cc.clearance_lb(s)
    exact = cc.exact_valid(s)
    assert not np.any((lb > 0) & ~exact), "a pose with a positive clearance bound collides"
    assert (lb > 0).sum() > 300 and (~exact).sum() > 300     # both kinds are there


@pytest.mark.parametrize("name", ["car", "point", "truck-trailer"])
def test_clearance_bounds(world50, name):
    v, cc, s = _states_within_limits(world50, name, 3000, 9)
    exact = cc.clearance(s)
    lb = cc.clearance_lb(s)
    assert np.all(lb <= exact + 1e-9)
    # slack of the bound: disks' overshoot plus twice the grid offset
    assert np.all(np.maximum(lb, 0) >= np.minimum(exact, 1.0) - cc.overshoot - math.sqrt(2) * cc.field.h - 1e-4)
    # the exact clearance agrees with shapely's distance between polygons
    union = shapely.union_all(world50.polygons +
                              [shapely.Point(c[:2]).buffer(c[2], 512) for c in world50.circles])
    k = np.flatnonzero(exact > 0)[:50]
    for i in k:
        fp = shapely.union_all(v.footprint(s[i]))
        d = min(fp.distance(union), fp.distance(world50.bounds_box.exterior))
        assert exact[i] == pytest.approx(d, abs=2e-3)  # buffer() polygons under-approximate circles


def test_few_false_rejections(world50):
    """Under 2 % of poses whose exact clearance exceeds two cells are rejected."""
    v = Vehicle.preset("car")
    cc = CollisionChecker(world50, v)
    s = _random_states(v, 20000, np.random.default_rng(10))
    clear = cc.clearance(s) > 2 * cc.field.h
    rejected = ~cc.valid(s)
    assert (rejected & clear).sum() / clear.sum() < 0.02


def test_known_cases():
    w = World((0, 0, 20, 10), polygons=[shapely.box(9, 0, 11, 3)], circles=[(15, 8, 1)])
    cc = CollisionChecker(w, Vehicle.preset("car"))   # body x in [-0.9, 3.6], |y| <= 0.9
    assert cc.is_valid([3, 5, 0])
    assert not cc.is_valid([6, 3.5, 0])        # the front reaches x = 9.6 at y 2.6..4.4: overlaps the box
    assert cc.clearance([3, 5, 0]) == pytest.approx(2.1)   # rear at x = 2.1 from the left edge
    assert "leaves the bounds" in cc.describe_collision([0.5, 5, 0])
    assert "polygon 0" in cc.describe_collision([6, 3.5, 0])
    assert "circle 0" in cc.describe_collision([14, 8, 0])
    assert not cc.exact_valid(np.array([[6, 3.5, 0]]))[0]
    # touching counts as a collision: the front at x = 9.0 touches the box
    assert not cc.exact_valid(np.array([[5.4, 2, 0]]))[0]
    assert cc.exact_valid(np.array([[5.3, 2, 0]]))[0]


def test_margin_is_demanded():
    w = World((0, 0, 20, 10))
    cc = CollisionChecker(w, Vehicle.preset("car"), margin=0.5)
    s = np.array([[3.0, 1.35, 0.0]])       # 0.45 m from the bottom edge
    assert CollisionChecker(w, Vehicle.preset("car")).valid(s)[0]
    assert not cc.valid(s)[0]


def test_jackknife_limit():
    w = World((0, 0, 40, 40))
    v = Vehicle.preset("truck-trailer")
    cc = CollisionChecker(w, v)
    ok = [20, 20, 0, math.radians(30)]
    bad = [20, 20, 0, math.radians(85)]
    assert cc.is_valid(ok) and cc.exact_valid(np.array([ok]))[0]
    assert not cc.is_valid(bad) and not cc.valid(np.array([bad]))[0] and not cc.exact_valid(np.array([bad]))[0]
    assert "jack-knifed" in cc.describe_collision(bad)


def test_segment_free_agrees_with_checking_every_state(world50):
    from nhplan.planning.space import segment_states
    car = Vehicle.preset("car")
    cc = CollisionChecker(world50, car)
    reach = car.reach
    rng = np.random.default_rng(4)
    A = np.column_stack([rng.uniform(0, 40, 800), rng.uniform(0, 40, 800), rng.uniform(-4, 4, 800)])
    B = A + np.column_stack([rng.normal(0, 2, 800), rng.normal(0, 2, 800), rng.normal(0, 1.5, 800)])
    fast = [cc.segment_free(a, b, reach, 0.05, 0.1) for a, b in zip(A, B)]
    slow = [bool(cc.valid(segment_states(a, b, reach, 0.05), 0.1).all()) for a, b in zip(A, B)]
    assert fast == slow and 0 < sum(fast) < len(fast)


def test_half_turn_is_checked_the_way_it_is_interpolated():
    # a yaw step of exactly pi is ambiguous; the check and the interpolation must agree on it
    from nhplan.geometry import wrap_angle as shorter_arc
    from nhplan.planning.space import segment_states
    w = World((0, 0, 20, 20), circles=[(10.0, 12.6, 0.4)])
    cc = CollisionChecker(w, Vehicle.preset("car"))
    a, b = np.array([9.0, 10.0, np.pi / 2]), np.array([9.0, 10.0, 3 * np.pi / 2])
    S = segment_states(a, b, cc.vehicle.reach, 0.05)
    assert S[-1, 2] - S[0, 2] == pytest.approx(float(shorter_arc(np.pi)))
    assert cc.segment_free(a, b, cc.vehicle.reach, 0.05, 0.0) == bool(cc.valid(S, 0.0).all())


@pytest.mark.parametrize("name", ["car", "truck-trailer", "car-2-trailers"])
@pytest.mark.parametrize("stride", [1, 3, 4, 50])
def test_the_early_exit_check_is_the_fast_check(world50, name, stride):
    """_kernel_all_free (every stride-th pose first, stopping at the first hit) answers whether
    every pose passes _kernel_valid, on runs of poses that pass and that fail anywhere."""
    from nhplan.collision import _kernel_all_free, _kernel_valid
    v = Vehicle.preset(name)
    cc = CollisionChecker(world50, v)
    rng = np.random.default_rng(stride)
    starts, dx, dy, r, bd = cc._pack()
    f = cc.field
    args = (f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h, bd, starts, dx, dy, r, 0.1)
    free = _random_states(v, 4000, rng)
    free = free[cc.valid(free, 0.1)]
    bad = _random_states(v, 4000, rng)
    bad = bad[~cc.valid(bad, 0.1) & cc.within_limits(bad)]
    seen = set()
    for _ in range(300):
        n = int(rng.integers(0, 12))
        S = free[rng.integers(0, len(free), n)]
        if n and rng.random() < 0.5:
            S[rng.integers(0, n)] = bad[rng.integers(0, len(bad))]
        poses = np.ascontiguousarray(v.body_poses(S)) if n else np.zeros((0, len(v.bodies), 3))
        want = bool(_kernel_valid(poses, *args).all())
        assert _kernel_all_free(poses, *args, stride) == want
        seen.add(want)
    assert seen == {True, False}


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 40), st.integers(0, 10_000))
def test_rectangles_are_shapelys_polygons(n, seed):
    from nhplan.collision import _rectangles
    c = np.random.default_rng(seed).uniform(-100, 100, (n, 4, 2))
    got = _rectangles(c)
    assert len(got) == n and all(shapely.equals_exact(got, shapely.polygons(c), 0.0))
