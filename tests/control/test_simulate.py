"""Closed-loop runs: the executed motion checked as a plan is (collisions, jack-knifes), the
run stopped where it failed, seeds reproduce runs, Monte-Carlo trials are paired, and the
thesis' Fig. 7.1: an open-loop park goes wrong with a 3 degree steering error, LQR does not."""

import math

import numpy as np
import pytest
import shapely

from nhplan.collision import CollisionChecker
from nhplan.control import Disturbances, Reference, monte_carlo, track
from nhplan.control.reference import plan_for_tracking
from nhplan.vehicles import Vehicle
from nhplan.world import World, load_map
from tests.conftest import MAPS, driven_reference

NOISY = Disturbances(initial_sigma=(0.1, math.radians(2)), steer_bias_range=math.radians(3),
                     noise=(0.02, math.radians(0.5)))


def test_a_collision_ends_the_run_where_it_happened():
    car = Vehicle.preset("car")
    ref, _ = driven_reference(car, 1, length=20.0, steer=lambda s: 0.0, start=[2.0, 5.0, 0.0, 0.0])
    # a post just beside the straight path: the open loop with a steering bias drifts into it
    world = World((0, 0, 30, 12), [shapely.box(12.0, 6.3, 12.5, 6.8)])
    cc = CollisionChecker(world, car)
    assert cc.exact_valid(ref.states()[:, :3]).all()
    r = track(ref, "open-loop", checker=cc, disturbances=Disturbances(steer_bias=math.radians(3)))
    assert r.status == "collision" and "hit an obstacle" in r.event
    assert not cc.exact_valid(r.X[-1:, :3])[0]          # the last state is the first bad one
    assert cc.exact_valid(r.X[:-1, :3]).all()            # every state before it is free
    assert r.t[-1] < 20.0
    ok = track(ref, "lqr", checker=cc, disturbances=Disturbances(steer_bias=math.radians(3)))
    assert ok.status == "reached"


def test_a_jack_knife_is_caught():
    veh = Vehicle.preset("truck-trailer")
    ref, _ = driven_reference(veh, -1, length=30.0, steer=lambda s: 0.0)
    ref.start = ref.start.copy()
    ref.start[3] += math.radians(5)
    r = track(ref, "open-loop")
    assert r.status == "jack-knife" and "hitch angle" in r.event
    assert abs(veh.hitch_angles(r.X[-1, :veh.n])[0]) >= veh.max_hitch_angle
    assert np.all(np.abs(veh.hitch_angles(r.X[:-1, :veh.n])) < veh.max_hitch_angle)


def test_the_same_seed_gives_the_same_run():
    ref, _ = driven_reference(Vehicle.preset("car"), 1, length=10.0)
    a, b = (track(ref, "lqr", disturbances=NOISY, seed=7) for _ in range(2))
    c = track(ref, "lqr", disturbances=NOISY, seed=8)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.U, b.U)
    assert not np.array_equal(a.X, c.X)


def test_monte_carlo_trials_are_paired_and_starts_are_free():
    car = Vehicle.preset("car")
    ref, _ = driven_reference(car, 1, length=12.0, start=[3.0, 2.4, 0.0, 0.0])
    world = World((0, 0, 30, 12), [shapely.box(0, 0, 30, 1.2)])        # a curb 0.3 m from the car's side
    cc = CollisionChecker(world, car)
    mc = monte_carlo(ref, ["lqr", "open-loop"], trials=12, checker=cc, disturbances=NOISY, seed=3)
    for a, b in zip(mc.runs["lqr"], mc.runs["open-loop"]):
        assert a.disturbances == b.disturbances             # the same draw for both
        assert np.allclose(a.X[0], b.X[0])
        assert cc.exact_valid(a.X[:1, :3])[0]              # never a start inside the curb
    assert len({r.disturbances.steer_bias for r in mc.runs["lqr"]}) == 12
    assert sum(r.stats["start_redraws"] for r in mc.runs["lqr"]) > 0      # some draws were in the curb
    s = mc.summary()
    assert s["lqr"]["trials"] == 12 and 0 <= s["open-loop"]["success_rate"] <= s["lqr"]["success_rate"]
    assert "lqr" in mc.table()


@pytest.fixture(scope="module")
def car_steer_park():
    spec = load_map(MAPS / "parking-car-steer.yaml")
    veh = spec.default_vehicle()
    s0, g0 = spec.query("park").states(veh)
    r = plan_for_tracking(spec.world, veh, s0, g0, steer_reserve=0.0, clearance=0.0, time_limit=5.0, seed=0)
    assert r.solved
    return spec, veh, Reference.from_plan(r)


def test_thesis_fig_7_1_open_loop_park_fails_with_3_degrees_of_steering_error(car_steer_park):
    spec, veh, ref = car_steer_park
    cc = CollisionChecker(spec.world, veh)
    err = Disturbances(initial_steer=math.radians(3.0))
    open_loop = track(ref, "open-loop", checker=cc, disturbances=err)
    lqr = track(ref, "lqr", checker=cc, disturbances=err)
    assert not open_loop.reached and open_loop.position_error > 0.5
    assert lqr.reached and lqr.position_error <= 0.05 and lqr.heading_error <= math.radians(1.0)
    assert cc.exact_valid(lqr.X[:, :veh.n]).all()


def test_result_json_and_figure(car_steer_park, tmp_path):
    spec, veh, ref = car_steer_park
    r = track(ref, "lqr", checker=CollisionChecker(spec.world, veh))
    doc = r.to_json()
    assert doc["status"] == "reached" and len(doc["t"]) == len(doc["states"]) == len(doc["commands"])
    assert doc["state_names"] == ["x", "y", "yaw", "steer"]
    from nhplan.plotting import save_figure
    assert (tmp_path / "t.png").exists() is False
    save_figure(r.plot(), tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000


def test_a_slow_steering_servo_is_waited_for_and_tracked(car_steer_park):
    """With the servo limited to 30 deg/s the wheels turn standing at each cusp, the speed drops
    where the plan turns them fast, and the LQR (with the wheel angle as a state) still parks."""
    spec, veh, ref = car_steer_park
    cc = CollisionChecker(spec.world, veh)
    rate = math.radians(30)
    r = track(ref, "lqr", checker=cc, disturbances=Disturbances(initial_steer=math.radians(3), max_steer_rate=rate))
    assert r.reached and r.position_error < 0.05
    steer = r.X[:, -1]
    assert np.abs(np.diff(steer)).max() <= rate * 0.02 + 1e-9          # the servo's pace, never faster
    fast = track(ref, "lqr", checker=cc, disturbances=Disturbances(initial_steer=math.radians(3)))
    assert r.t[-1] > fast.t[-1]                                        # waiting and slowing took time


def test_lqr_drives_back_onto_the_plan_where_its_error_would_collide():
    """A post 0.15 m beside the car's path, 0.2 m ahead of its front: started 0.25 m towards it, the
    feedback has no room to remove the error before the post, so the LQR first drives the
    Reeds-Shepp path back to the plan's start (or plans again); told not to, it hits the post."""
    car = Vehicle.preset("car")
    ref, _ = driven_reference(car, 1, length=15.0, steer=lambda s: 0.0, start=[3.0, 5.0, 0.0, 0.0])
    world = World((0, 0, 30, 12), [shapely.box(6.8, 3.6, 7.2, 3.95)])
    cc = CollisionChecker(world, car)
    assert cc.exact_valid(ref.states()[:, :3]).all()
    off = Disturbances(initial_error=(0.0, -0.25, 0.0))
    r = track(ref, "lqr", checker=cc, disturbances=off)
    assert r.stats["rejoined"] and r.status == "reached"
    assert cc.exact_valid(r.X[:, :3]).all()
    blind = track(ref, "lqr", checker=cc, disturbances=off, rejoin=False)
    assert blind.status == "collision" and not blind.stats["rejoined"]
    # with room to spare, it just tracks the plan
    calm = track(ref, "lqr", checker=cc, disturbances=Disturbances(initial_error=(0.0, 0.25, 0.0)))
    assert not calm.stats["rejoined"] and calm.reached
