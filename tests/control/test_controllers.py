"""Controllers on references the vehicle can drive exactly: every one converges where it
applies, forwards and reversing; open loop shows why feedback is needed."""

import math

import numpy as np
import pytest

from nhplan.control import Disturbances, make_controller, track
from nhplan.errors import NhplanError
from nhplan.vehicles import Vehicle
from tests.conftest import driven_reference

VEHICLES = ["car", "car-steer", "truck-trailer", "car-2-trailers"]
OFFSET = Disturbances(initial_error=(0.0, 0.25, math.radians(3)))


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("gear", [1, -1])
def test_open_loop_from_the_exact_start_ends_at_the_goal(name, gear):
    veh = Vehicle.preset(name)
    ref, _ = driven_reference(veh, gear, length=12.0, steer=lambda s: 0.1 * math.sin(s / 2.0))
    r = track(ref, "open-loop")
    assert r.position_error < 0.02 and r.status == "reached"


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("gear", [1, -1])
def test_lqr_removes_an_initial_error_in_either_gear(name, gear):
    """(A reversing train's slowest mode needs some 40 m to settle to millimetres.)"""
    veh = Vehicle.preset(name)
    ref, _ = driven_reference(veh, gear, length=40.0)
    r = track(ref, "lqr", disturbances=OFFSET)
    assert r.status == "reached"
    assert r.position_error < 0.01 and r.heading_error < math.radians(0.5)
    e = r.errors()
    assert abs(e["cross"][0]) > 0.2                # it started off the path
    assert np.abs(e["cross"][-20:]).max() < 0.01    # and ended on it


@pytest.mark.parametrize("gear", [1, -1])
@pytest.mark.parametrize("controller", ["pure-pursuit", "stanley"])
def test_path_followers_converge_for_the_car(controller, gear):
    ref, _ = driven_reference(Vehicle.preset("car"), gear, length=25.0)
    r = track(ref, controller, disturbances=Disturbances(initial_error=(0.0, 0.2, 0.0)))
    assert r.position_error < 0.06 and r.heading_error < math.radians(3.0)
    assert np.abs(r.errors()["cross"][-30:]).max() < 0.05


def test_reversing_a_trailer_is_unstable_open_loop_and_held_by_lqr():
    """A 1 deg hitch error grows reversing (the trailer folds), not driving forwards; LQR holds it."""
    veh = Vehicle.preset("truck-trailer")
    hitch = Disturbances(initial_error=(0.0, 0.0, 0.0))
    out = {}
    for gear in (1, -1):
        ref, S = driven_reference(veh, gear, length=30.0, steer=lambda s: 0.0)
        ref.start = ref.start.copy()
        ref.start[3] += math.radians(1.0)          # the trailer 1 deg off
        out[gear] = track(ref, "open-loop", disturbances=hitch)
        if gear < 0:
            held = track(ref, "lqr", disturbances=hitch)
    fwd, rev = (np.abs(out[g].X[-1, 3] - out[g].X[-1, 2]) for g in (1, -1))
    assert fwd < math.radians(0.2) < math.radians(10) < rev
    assert held.reached and abs(held.X[-1, 3] - held.X[-1, 2]) < math.radians(0.5)


def test_the_filter_learns_a_misaligned_steering():
    ref, _ = driven_reference(Vehicle.preset("car"), 1, length=30.0)
    bias = math.radians(2.5)
    r = track(ref, "lqr", disturbances=Disturbances(steer_bias=bias, noise=(0.02, math.radians(0.5))), seed=3)
    assert r.reached and abs(r.stats["bias_estimate"] - bias) < math.radians(0.3)
    plain = track(ref, "lqr", disturbances=Disturbances(steer_bias=bias), controller_options={"estimate": False})
    assert abs(plain.errors()["cross"][-1]) > abs(r.errors()["cross"][-1])


@pytest.mark.parametrize("name", ["truck-trailer", "car-2-trailers"])
@pytest.mark.parametrize("controller", ["pure-pursuit", "stanley"])
def test_single_car_controllers_refuse_trailers(name, controller):
    with pytest.raises(NhplanError, match="does not apply") as e:
        make_controller(controller, Vehicle.preset(name))
    assert e.value.entry == "controller"


def test_unknown_controller():
    with pytest.raises(NhplanError, match="controllers: open-loop, lqr"):
        make_controller("mpc", Vehicle.preset("car"))


@pytest.mark.parametrize("controller", ["pure-pursuit", "stanley", "lqr"])
def test_a_u_turn_that_passes_its_end_line_halfway_is_followed_to_its_end(controller):
    """A forward U-turn: 30 m west, half a turn at full lock, 2 m east. Halfway along, the car
    is 5 m beyond the line through the goal (across the goal's heading) while driving the other
    way; that is no overshoot of the end (the warehouse's pick, planned forwards, ended 12 m
    short for Stanley this way), and every controller follows the path to its end."""
    car = Vehicle.preset("car")
    lock = 0.95 * car.max_steer
    turn = math.pi * car.wheelbase / math.tan(lock)

    def steer(s):
        return lock if 30.0 <= s < 30.0 + turn else 0.0
    ref, S = driven_reference(car, 1, length=30.0 + turn + 2.0, steer=steer, start=[40.0, 0.0, math.pi, 0.0])
    end = S[-1]
    half = S[len(S) // 2]
    assert abs(math.remainder(end[2], 2 * math.pi)) < 0.05 and half[0] - end[0] > 4.0   # the case as meant
    r = track(ref, controller)
    assert r.status == "reached"
    assert r.position_error < 0.1
