"""nhplan.planning.reversing: a train backed along a curve by a driver's steering law."""

import math

import numpy as np
import pytest
import shapely

import nhplan
from nhplan.planning.driven import follow_steering
from nhplan.planning.reversing import (RATE, STEP, arrives_reversing, reverse_expansion, reverse_tail)
from nhplan.planning.search import LIMIT_SHARE


def _bay(bx=26.0, bw=4.5, start_yaw=math.pi):
    """A yard 70 m x 45 m with a bay ``bw`` m wide at ``x = bx`` in its north wall (14 m deep), the
    preset truck with its trailer at the west end facing ``start_yaw``, to be backed into the bay
    (not a bundled map: the scene of the generated docks of benchmarks/bench_trailer_fresh.py)."""
    top = 31.0
    world = nhplan.World((0, 0, 70, 45), [shapely.box(0, top, bx - bw / 2, 45), shapely.box(bx + bw / 2, top, 70, 45)])
    v = nhplan.Vehicle.preset("truck-trailer")
    return world, v, np.array([12.0, 8.0, start_yaw, start_yaw]), np.array([bx, top + 3.0, -math.pi / 2, -math.pi / 2])


def _tail(v, s, g, r_t_factor=2.0):
    steer_lim = LIMIT_SHARE * v.max_steer
    r_h = v.wheelbase / math.tan(steer_lim)
    h = np.array(v.hitches, dtype=float)
    return reverse_tail(s, g, h, v.wheelbase, steer_lim, LIMIT_SHARE * v.max_hitch_angle, r_t_factor * r_h,
                        3 * float(h.sum()), 1.5 * float(h[-1]), 3.0, RATE, STEP, 10), steer_lim


def test_the_tail_is_its_steering_driven_again():
    # the property the module rests on: a reversing train amplifies any difference, so the tail
    # must be exactly what its steering angles give when driven again from the start
    world, v, s, g = _bay()
    (S, steer), steer_lim = _tail(v, s, g)
    assert len(S) > 100
    X = follow_steering(S[0], np.full(len(S) - 1, -STEP), steer[:-1], steer[1:], v.wheelbase, np.array(v.hitches))
    assert np.abs(X - S).max() <= 1e-12
    # the steering within the search's limit, changing at most RATE per metre
    assert np.abs(steer).max() <= steer_lim + 1e-12
    assert np.abs(np.diff(steer)).max() <= RATE * STEP + 1e-12
    # backing the trailer into the bay: the lead axle ends near its goal, the trailer in line
    assert math.hypot(*(S[-1, :2] - g[:2])) < 1.0
    assert abs(math.remainder(S[-1, 3] - g[3], 2 * math.pi)) < math.radians(10)


def test_a_curve_too_tight_to_track_jackknifes():
    # the lead axle asked to turn tighter than the car can: the hitch angle runs away
    world, v, s, g = _bay()
    (S, steer), _ = _tail(v, s, g, r_t_factor=0.3)
    assert S.shape == (0, 4) and steer.shape == (0,)


@pytest.mark.parametrize("start, goal, expected", [
    ((0, 0, 0), (10, 10, -math.pi / 2), True),        # a bay facing out, the start below it
    ((0, 0, 0), (10, 10, math.pi / 2), False),        # the same place, entered forwards
    ((0, 0, 0), (10, 0, math.pi), True),
    ((0, 0, 0), (10, 0, 0), False),
    ((0, 0, 0), (0, 0, math.pi), False),              # no displacement: nothing to judge
    ((0, 0, 0), (1, 20, math.pi), False),             # a U turn's goal: about 90 degrees off
])
def test_arrives_reversing(start, goal, expected):
    assert arrives_reversing(np.array(start, float), np.array(goal, float)) is expected


def test_a_car_has_no_trailer_to_lead():
    v = nhplan.Vehicle.preset("car")
    assert reverse_expansion(v, np.zeros(3), np.array([10.0, 10.0, -math.pi / 2]), steer_lim=0.5, hitch_lim=1.0,
                             bend=lambda *a: None) is None


def test_a_truck_facing_away_backs_into_the_bay_in_one_gear(monkeypatch):
    # the truck at the west end faces west, the bay is north-east of it: a driver backs the whole
    # way. Before the reversing expansion the planner pulled forward once in the middle (two cusps)
    from nhplan.planning import plan
    world, v, s, g = _bay()
    r = plan(world, v, s[:3], g[:3], seed=0)
    assert r.solved and r.metrics["cusps"] == 0 and r.chain.cusps == 0
    assert np.all(r.gear[np.diff(np.r_[r.s, r.s[-1] + 1]) > 1e-9][:-1] == -1)
    err = r.samples[-1, :4] - g
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi     # the headings once round
    assert np.abs(err).max() <= 1e-6
    # without it (the same planner otherwise) the path has a cusp: the expansion is what removes it
    import nhplan.planning.reversing as rv
    monkeypatch.setattr(rv, "arrives_reversing", lambda a, b: False)
    r2 = plan(world, v, s[:3], g[:3], seed=0)
    assert r2.solved and r2.metrics["cusps"] >= 1


def test_a_reference_that_loops_is_not_followed():
    # the truck faces the bay: backing in from there means looping round (a reference 2.4-3.8 x
    # the lead axle's distance), and failed bends cost seconds; the search's pull forward is the way
    world, v, s, g = _bay(bx=20.0, start_yaw=0.0)
    calls = []
    assert reverse_expansion(v, s, g, steer_lim=LIMIT_SHARE * v.max_steer, hitch_lim=LIMIT_SHARE * v.max_hitch_angle,
                             bend=lambda *a: calls.append(a)) is None
    assert calls == []
    # a bay further east seen from a truck facing away: a tail is offered to the bend
    world, v, s, g = _bay(bx=30.0, start_yaw=math.pi)
    reverse_expansion(v, s, g, steer_lim=LIMIT_SHARE * v.max_steer, hitch_lim=LIMIT_SHARE * v.max_hitch_angle,
                      bend=lambda *a: calls.append(a))
    assert len(calls) >= 1


def test_a_truck_facing_the_bay_drives_past_and_backs_in_by_the_steering_law(monkeypatch):
    # from a search node reached driving forwards, the reversing tail is driven again closed loop
    # from where the drivable path really ends, and the whole is bent onto the goal exactly
    from nhplan.planning import plan
    import nhplan.planning.reversing as rv
    world, v, s, g = _bay(bx=40.0, start_yaw=0.0)
    used = []
    original = rv.reverse_extension

    def spy(*a, **k):
        out = original(*a, **k)
        used.append(out is not None)
        return out
    monkeypatch.setattr(rv, "reverse_extension", spy)
    r = plan(world, v, s[:3], g[:3], seed=0)
    assert r.solved and r.metrics["cusps"] == 1
    assert any(used)
    err = r.samples[-1, :4] - g
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() <= 1e-6


@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_driver_law_leads_one_trailer_in_from_off_its_line_and_longer_trains_from_none(n):
    # why the train search tries the tails from its nodes for one trailer only and lines longer
    # trains up instead (search.LINEUPS): from straight states 10-30 m ahead of a goal, up to 1 m
    # and 0.1 rad off its line, the tails lead one trailer in from most; two or three, every hitch
    # angle unstable, from none; exactly in line, every train backs straight in
    from nhplan.planning.reversing import near_tails
    from nhplan.vehicles import vehicle_from_spec
    v = vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": 4.5, "length": 4.5,
                           "width": 1.8, "rear_overhang": 0.9,
                           "trailers": [{"hitch": 3.0, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * n})
    g = np.r_[68.0, 40.0, [math.pi] * (n + 1)]
    lims = dict(steer_lim=LIMIT_SHARE * v.max_steer, hitch_lim=LIMIT_SHARE * v.max_hitch_angle)
    off = 0
    for d in (10.0, 20.0, 30.0):
        for dy in (-1.0, -0.5, 0.5, 1.0):
            for dth in (-0.1, 0.05, 0.1):
                s = g.copy()
                s[0] -= d
                s[1] += dy
                s[2:] += dth
                off += bool(near_tails(v, s, g, **lims))
        s = g.copy()
        s[0] -= d
        assert near_tails(v, s, g, **lims)
    assert off >= 24 if n == 1 else off == 0
