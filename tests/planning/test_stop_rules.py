"""The planner stops when the answer is known: a car path at the Reeds-Shepp distance (a lower
bound on every path's length) is neither optimised nor restarted."""

import math

import pytest

from nhplan.planning import plan
from nhplan.steering import ReedsShepp
from nhplan.vehicles import Vehicle
from nhplan.world import World, load_map
from tests.conftest import MAPS


@pytest.mark.parametrize("start, goal", [([3, 6, 0], [10, 6, 0]), ([3, 6, 0], [12, 8, math.radians(30)]),
                                         ([12, 6, math.pi], [4, 5, math.pi])])
def test_a_path_at_the_lower_bound_is_final(start, goal):
    world = World((0, 0, 30, 14), circles=[(25, 12, 0.5)])
    car = Vehicle.preset("car")
    r = plan(world, car, start, goal, time_limit=5.0, seed=0)
    assert r.solved
    bound = ReedsShepp(car.min_turning_radius).distance(r.start, r.goal)
    assert r.metrics["length"] == pytest.approx(bound, rel=1e-3)
    assert r.stats["stopped"].startswith("lower bound") and r.stats["lower_bound"] == pytest.approx(bound)
    assert r.metrics["time_s"]["optimize"] == 0.0 and r.stats["attempts"] == 1


def test_a_path_above_the_bound_is_optimised():
    spec = load_map(MAPS / "parking.yaml")
    car = spec.default_vehicle()
    s0, g0 = spec.query("park").states(car)
    r = plan(spec.world, car, s0, g0, time_limit=5.0, seed=0)
    assert r.solved and not r.stats["stopped"].startswith("lower bound")
    assert r.metrics["length"] > r.stats["lower_bound"] * 1.001
    assert r.metrics["time_s"]["optimize"] > 0
