"""nhplan.planning.shooting: driven runs shortened by single shooting, checked by the certificate
and against an optimum nhplan did not compute (IPOPT's, tests/data/oracles)."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nhplan
from nhplan.collision import CollisionChecker
from nhplan.planning import plan
from nhplan.planning.certify import certify
from nhplan.planning.driven import DrivenPiece, follow_steering
from nhplan.planning.pipeline import steering_for
from nhplan.planning.shooting import MIN_GAIN, _bilinear, _Problem, axis_disks, shorten_run, shorten_runs
from nhplan.planning.space import configuration_space
from nhplan.vehicles import Body, vehicle_from_spec
from tests.conftest import MAPS, ORACLES

OPEN_FIELD = MAPS / "trailers" / "open-three-trailers.yaml"


@settings(max_examples=60, deadline=None)
@given(length=st.floats(0.5, 12.0), width=st.floats(0.4, 3.0), back=st.floats(0.0, 1.0),
       u=st.floats(0.0, 1.0), w=st.floats(-0.5, 0.5))
def test_axis_disks_cover_the_body(length, width, back, u, w):
    body = Body(length=length, width=width, rear_overhang=back * length)
    dx, dy, r = axis_disks(body)
    x, y = body.x_back + u * length, w * width           # any point of the rectangle
    assert (np.hypot(x - dx, y - dy) <= r + 1e-9).any()
    # and they poke out at the sides by little: at most what half a width of length adds
    assert r.max() <= math.hypot(0.25 * width + 1e-9, 0.5 * width) + 1e-9 or len(r) == 1


@settings(max_examples=60, deadline=None)
@given(a=st.floats(-2, 2), b=st.floats(-2, 2), c=st.floats(-5, 5), x=st.floats(0.0, 9.0), y=st.floats(0.0, 4.0))
def test_bilinear_reproduces_a_linear_field(a, b, c, x, y):
    # bilinear interpolation is exact for a x + b y + c, inside the grid; off it, the value at the
    # edge minus the distance to it
    h = 0.5
    ys, xs = np.mgrid[0:9, 0:19] * h
    f = SimpleNamespace(values=a * xs + b * ys + c, shape=xs.shape, x0=0.0, y0=0.0, h=h)
    assert _bilinear(f, np.array([x]), np.array([y]))[0] == pytest.approx(a * x + b * y + c, abs=1e-9)
    out = _bilinear(f, np.array([x + 20.0]), np.array([y]))[0]
    assert out == pytest.approx(a * 9.0 + b * y + c - (x + 11.0), abs=1e-9)


def test_rate_jacobian_is_the_rates_derivative():
    pr = _Problem.__new__(_Problem)
    pr.n, pr.scale = 9, 30.0
    x = np.r_[np.random.default_rng(1).uniform(-0.5, 0.5, 10), 1.1]
    J = pr.rate_jacobian()
    num = np.array([(pr.rate(x + 1e-7 * e) - pr.rate(x)) / 1e-7 for e in np.eye(len(x))]).T
    assert np.abs(J - num).max() < 1e-6


def _field(spec_or_seed):
    """``(world, vehicle, start, goal)``: the suite's open field, or a generated one (the scene of
    seed ``spec_or_seed`` in benchmarks/bench_train_optimum.py, the same draws; nobody tuned on it)."""
    if spec_or_seed == "suite":
        spec = nhplan.load_map(OPEN_FIELD)
        veh = spec.default_vehicle()
        s0, g0 = spec.queries[0].states(veh)
        return spec.world, veh, np.asarray(s0)[:3], np.asarray(g0)[:3]
    rng = np.random.default_rng(spec_or_seed)
    n = int(rng.integers(1, 4))
    hitch, radius = float(rng.uniform(2.5, 3.5)), float(rng.uniform(4.0, 5.5))
    veh = vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": radius,
                             "length": 4.5, "width": 1.8, "rear_overhang": 0.9,
                             "trailers": [{"hitch": hitch, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * n})
    start = np.array([30.0, 50.0, 0.0])
    dx, dy = rng.uniform(12, 35), rng.uniform(-25, 25)
    goal = np.array([30 + dx, 50 + dy, math.radians(rng.uniform(-150, 150))])
    return nhplan.World((0, 0, 100, 100)), veh, start, goal


@pytest.mark.parametrize("scene", ["suite", 1001, 1004])
def test_a_shortened_path_is_shorter_exact_and_certified(scene):
    world, veh, start, goal = _field(scene)
    r = plan(world, veh, start, goal, seed=0, optimize=False)
    assert r.solved
    cc = CollisionChecker(world, veh)
    new, info = shorten_runs(r.chain, steering_for(veh), cc, margin=r.stats["margin"])
    assert new is not r.chain and new.length < r.chain.length * (1 - MIN_GAIN)
    c = certify(new, cc, r.start, r.goal, space=configuration_space(veh, world.bounds), radius=None, step=0.05)
    assert c.ok, c.problems
    assert c.end_error < 1e-6
    assert cc.exact_valid(veh.pose_states(c.samples)).all()
    assert np.abs(veh.hitch_angles(c.samples[:, :veh.n])).max() < veh.max_hitch_angle
    assert np.abs(c.samples[:, -1]).max() <= veh.max_steer + 1e-9
    assert new.length >= r.stats["lower_bound"]
    # deterministic: the same run gives the same path
    again, _ = shorten_runs(r.chain, steering_for(veh), cc, margin=r.stats["margin"])
    assert again.length == new.length


def test_the_open_field_is_within_two_percent_of_the_trains_optimum():
    # the optimum of an interior-point optimiser nobody here wrote (casadi + IPOPT, seven starts
    # that agree; benchmarks/bench_train_optimum.py). First: it is a real path of this train under
    # nhplan's own kinematics (its curvature profile driven again ends on the goal)
    oracle = json.loads((ORACLES / "train_optimum_open_field.json").read_text())
    world, veh, start, goal = _field("suite")
    k = np.array(oracle["curvature"])
    phi = np.arctan(k * veh.wheelbase)
    z0, z1 = veh.complete_state(start), veh.complete_state(goal)
    X = follow_steering(z0, np.full(len(k), oracle["length"] / len(k)), phi, phi, veh.wheelbase, np.array(veh.hitches))
    err = X[-1] - z1
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-5
    assert np.abs(veh.hitch_angles(X)).max() < veh.max_hitch_angle
    r = plan(world, veh, start, goal, seed=0)
    assert r.solved and r.metrics["cusps"] == 0
    L = r.metrics["length"]
    assert L <= 1.02 * oracle["length"]          # 44.0 m (1.046x) before the shooting stage
    assert L >= 0.99 * oracle["length"]          # and not shorter than an optimum: a sanity check


def test_a_run_already_shortest_is_left_alone():
    # a straight drive with the trailer in line: nothing is shorter
    veh = nhplan.Vehicle.preset("truck-trailer")
    world = nhplan.World((0, 0, 60, 20))
    cc = CollisionChecker(world, veh)
    q0 = np.r_[veh.complete_state([10.0, 10.0, 0.0]), 0.0]
    p = DrivenPiece(veh, q0, np.full(80, 0.25), np.zeros(80), np.zeros(80))
    d, info = shorten_run(veh, cc, p, margin=0.15)
    assert d is None and info["refused"] == "no shorter"


def test_short_and_long_reversing_runs_are_not_tried():
    veh = nhplan.Vehicle.preset("truck-trailer")
    cc = CollisionChecker(nhplan.World((0, 0, 80, 20)), veh)
    q0 = np.r_[veh.complete_state([60.0, 10.0, 0.0]), 0.0]
    short = DrivenPiece(veh, q0, np.full(8, 0.5), np.zeros(8), np.zeros(8))
    back = DrivenPiece(veh, q0, np.full(80, -0.5), np.zeros(80), np.zeros(80))
    assert shorten_run(veh, cc, short, margin=0.15)[1]["skipped"] == "short"
    assert shorten_run(veh, cc, back, margin=0.15)[1]["skipped"] == "a long reversing run"


@pytest.mark.parametrize("map_name", ["trailers/l8-three-trailers.yaml", "trailers/u9-two-trailers.yaml"])
def test_corridor_plans_stay_certified_with_the_stage(map_name):
    # between walls the optimiser's clearance rows keep the runs off them; whatever it proposes,
    # the plan keeps only what the certificate passes, and never a longer path
    spec = nhplan.load_map(MAPS / map_name)
    veh = spec.default_vehicle()
    s0, g0 = spec.queries[0].states(veh)
    r = plan(spec.world, veh, s0, g0, seed=0, restarts=0)
    assert r.solved
    shot = r.stats["optimization"][0]["shooting"]
    assert shot["runs"]                                      # the stage ran
    assert r.metrics["length"] <= r.stats["length_before"] + 1e-9
    assert CollisionChecker(spec.world, veh).exact_valid(veh.pose_states(r.samples)).all()


def test_a_loop_is_replaced_from_the_cars_curve():
    # a generated field where the search's first path loops (60 m where the car's forward curve
    # is 23 m): SLSQP from the run keeps the loop, from the car's Dubins curve it has none. (Its
    # twin, F1009, looped too, 68 m against 25 m, until an analytic expansion whose longest
    # approach circles round tried the shorter ones: its first path is 27 m now, below.)
    from nhplan.steering import Dubins
    seed = 1002
    world, veh, start, goal = _field(seed)
    r = plan(world, veh, start, goal, seed=0, restarts=0)
    assert r.solved and r.stats["length_before"] > 2.0 * Dubins(veh.min_turning_radius).distance(start, goal)
    runs = r.stats["optimization"][0]["shooting"]["runs"]
    assert runs[0]["start"] == "dubins"
    assert r.metrics["length"] <= 1.3 * Dubins(veh.min_turning_radius).distance(start, goal)
    assert CollisionChecker(world, veh).exact_valid(veh.pose_states(r.samples)).all()


def test_an_analytic_expansion_that_circles_tries_the_shorter_approaches():
    # F1009: the search's first candidate came in by a loop (68 m where the car's forward curve is
    # 25 m): the longest straight approach's start was behind the train; a shorter one drives in
    from nhplan.steering import Dubins
    world, veh, start, goal = _field(1009)
    r = plan(world, veh, start, goal, seed=0, optimize=False)
    assert r.solved and r.metrics["length"] <= 1.2 * Dubins(veh.min_turning_radius).distance(start, goal)


def test_the_plans_clock_stops_it():
    # a safety net only (the counted iterations end it first): a deadline already past stops
    # SLSQP at its first iteration, and whatever comes back is the run or a checked shorter one
    world, veh, start, goal = _field("suite")
    r = plan(world, veh, start, goal, seed=0, optimize=False)
    cc = CollisionChecker(world, veh)
    p = next(q for q in r.chain.pieces if isinstance(q, DrivenPiece))
    d, info = shorten_run(veh, cc, p, margin=r.stats["margin"], deadline=0.0)
    assert all(v["iterations"] == 1 for v in info["starts"].values())
    assert d is None or float(np.abs(d.steps).sum()) < p.length
