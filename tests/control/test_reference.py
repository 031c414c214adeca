"""References: a plan cut at its cusps, the car's wheel angle recovered from its path, the
path JSON read back, bad documents refused."""

import copy
import json
import math

import numpy as np
import pytest

from nhplan.control.reference import Reference, plan_for_tracking, tracking_vehicle
from nhplan.errors import NhplanError
from nhplan.planning import plan
from nhplan.vehicles import Vehicle
from nhplan.world import World, load_map
from tests.conftest import MAPS, driven_reference


@pytest.fixture(scope="module")
def park_plan():
    spec = load_map(MAPS / "parking.yaml")
    veh = spec.default_vehicle()
    s0, g0 = spec.query("park").states(veh)
    return spec, plan(spec.world, veh, s0, g0, time_limit=3.0, seed=0, optimize=False)


def test_segments_are_the_plans_stretches_between_cusps(park_plan):
    spec, r = park_plan
    assert r.solved
    ref = Reference.from_plan(r)
    assert ref.cusps == r.metrics["cusps"] and len(ref.segments) == ref.cusps + 1
    assert ref.length == pytest.approx(r.metrics["length"], abs=1e-9)
    gears = [g.gear for g in ref.segments]
    assert all(a == -b for a, b in zip(gears, gears[1:]))
    assert np.allclose(ref.start[:3], r.start) and np.allclose(ref.goal[:3], r.goal, atol=1e-6)
    for a, b in zip(ref.segments, ref.segments[1:]):
        assert np.allclose(a.X[-1, :3], b.X[0, :3])          # each segment starts where the last ended
    assert ref.max_steer <= r.vehicle.max_steer + 1e-6


@pytest.mark.parametrize("gear", [1, -1])
def test_the_cars_wheel_angle_is_recovered_from_its_path(gear):
    car = Vehicle.preset("car")
    ref, S = driven_reference(car, gear)
    seg = ref.segments[0]
    # the reference's wheel angle on each sample interval is the one that drove it
    assert np.abs(seg.X[:-1, -1] - S[:-1, -1]).max() < 2e-3
    assert seg.gear == gear


def test_wheels_turned_at_rest_leave_each_segment_increasing_on_the_angle_it_rolls_on():
    """A car-steer path whose wheels turn standing still (samples at one arc length, as a driven
    path's in-place pieces give them, at its start and at its cusp): every segment's arc length
    increases strictly (the tracker interpolates in it), and at a repeated arc length the segment
    keeps the last sample, the angle the car then rolls on."""
    veh = Vehicle.preset("car-steer")
    names = veh.configuration_names
    S = np.array([[0, 0, 0, 0.0], [0, 0, 0, 0.2], [0, 0, 0, 0.3],     # the wheels turn at rest
                  [1, 0, 0, 0.3], [2, 0, 0, 0.3],
                  [2, 0, 0, -0.1],                                   # at the cusp
                  [1, 0, 0, -0.1], [0.5, 0, 0, -0.1]])
    s = np.array([0, 0, 0, 1, 2, 2, 3, 3.5])
    gear = np.array([1, 1, 1, 1, 1, -1, -1, -1])
    ref = Reference.from_samples(veh, S, gear, s, names)
    assert [g.gear for g in ref.segments] == [1, -1]
    for g in ref.segments:
        assert np.all(np.diff(g.s) > 0)
    assert ref.segments[0].X[0, -1] == 0.3 and ref.segments[0].length == 2.0
    assert ref.segments[1].X[0, -1] == -0.1 and ref.segments[1].length == 1.5
    assert np.isfinite(ref.segments[0].at(np.linspace(0, 2, 9))).all()


def test_json_round_trip_gives_the_same_reference(park_plan):
    spec, r = park_plan
    doc = json.loads(json.dumps(r.to_json()))
    a, b = Reference.from_plan(r), Reference.from_json(doc, r.vehicle, spec.offset)
    assert len(a.segments) == len(b.segments)
    for x, y in zip(a.segments, b.segments):
        assert np.allclose(x.X, y.X) and np.allclose(x.s, y.s) and x.gear == y.gear


@pytest.mark.parametrize("change, entry", [
    (lambda d: d.update(format="other"), "format"),
    (lambda d: d.update(status="timeout"), "status"),
    (lambda d: d.update(state_names=["x", "y"]), "state_names"),
    (lambda d: d.update(samples="nope"), "samples"),
    (lambda d: d["samples"][3].append(1.0), "samples"),
    (lambda d: d["direction"].__setitem__(2, 0), "samples"),
    (lambda d: d["s"].__setitem__(5, -1.0), "s"),
    (lambda d: d.pop("s"), "samples"),
])
def test_bad_path_documents_name_the_entry(park_plan, change, entry):
    spec, r = park_plan
    doc = copy.deepcopy(r.to_json())
    change(doc)
    with pytest.raises(NhplanError) as e:
        Reference.from_json(doc, r.vehicle, file="p.json")
    assert e.value.entry == entry and e.value.file == "p.json"


def test_a_plan_of_another_vehicle_is_refused(park_plan):
    spec, r = park_plan
    with pytest.raises(NhplanError, match="another vehicle"):
        Reference.from_json(r.to_json(), Vehicle.preset("truck-trailer"))


@pytest.mark.parametrize("name", ["car", "truck-trailer", "point"])
def test_tracking_vehicle_reserves_steering_and_room(name):
    v = Vehicle.preset(name)
    t = tracking_vehicle(v, math.radians(4), 0.2)
    assert math.degrees(v.max_steer - t.max_steer) == pytest.approx(4.0)
    for a, b in zip(v.bodies, t.bodies):
        if a.radius is not None:
            assert b.radius == pytest.approx(a.radius + 0.2)
        else:
            assert (b.length, b.width, b.rear_overhang) == pytest.approx((a.length + 0.4, a.width + 0.4,
                                                                          a.rear_overhang + 0.2))
            assert b.x_front == pytest.approx(a.x_front + 0.2)
    with pytest.raises(NhplanError):
        tracking_vehicle(v, v.max_steer)


def test_a_plan_for_tracking_keeps_its_room_and_reserve():
    world = World((0, 0, 30, 12), circles=[(15, 6, 1.5)])
    car = Vehicle.preset("car")
    r = plan_for_tracking(world, car, [3, 6, 0], [24, 6, 0], time_limit=3.0, seed=1)
    assert r.solved and r.vehicle is car
    ref = Reference.from_plan(r)
    assert ref.max_steer <= car.max_steer - math.radians(5) + 1e-3
    from nhplan.collision import CollisionChecker
    clear = CollisionChecker(world, car).clearance(r.samples)
    assert clear.min() >= r.stats["tracking"]["clearance"] - 1e-6 and r.stats["tracking"]["clearance"] == 0.1
