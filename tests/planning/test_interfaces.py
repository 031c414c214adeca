"""The pipeline's interfaces, checked the same way for every vehicle and steering: the
configuration spaces, the steering's candidates and the local path interface, the vehicle's
kinematics written once (the trailer equations in every arithmetic, the two layouts of the
chained form), and one certificate for curves and sinusoids."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.collision import CollisionChecker
from nhplan.planning.certify import certify
from nhplan.planning.chain import PathChain
from nhplan.planning.space import ArticulatedSpace, SE2Space, configuration_space
from nhplan.steering import Dubins, ReedsShepp
from nhplan.steering.vehicle import ChainedSteering
from nhplan.vehicles import Vehicle, trailer_yaw_rates
from nhplan.world import World

VEHICLES = ["car", "dubins", "car-steer", "truck-trailer", "car-2-trailers"]
WORLD = World((0, 0, 60, 40))


def _steering(name):
    v = Vehicle.preset(name)
    if v.model == "car":
        return v, ReedsShepp(v.min_turning_radius)
    if v.model == "dubins":
        return v, Dubins(v.min_turning_radius)
    return v, ChainedSteering(v)


def _config(v, rng):
    """A random configuration in the open set the planner keeps its paths in."""
    q = v.configuration([rng.uniform(15, 45), rng.uniform(12, 28), rng.uniform(-math.pi, math.pi)])
    for i in range(len(v.trailers)):
        q[3 + i] = q[2 + i] - rng.uniform(-0.4, 0.4)
    if v.steer_column is not None:
        q[v.steer_column] = rng.uniform(-0.5, 0.5) * v.max_steer
    return q


@pytest.mark.parametrize("name", VEHICLES)
def test_the_space_suits_the_vehicle(name):
    v = Vehicle.preset(name)
    sp = configuration_space(v, WORLD.bounds)
    assert isinstance(sp, ArticulatedSpace if v.model in ("car-steer", "trailers") else SE2Space)
    assert sp.names == (v.configuration_names if sp.kind == "real" else v.state_names)
    assert len(sp.configuration([5, 5, 0.3])) == len(sp.names)
    assert sp.configuration([5, 5, 0.3])[2] == 0.3


@pytest.mark.parametrize("name", ["car-steer", "truck-trailer", "car-2-trailers"])
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10 ** 6))
def test_holonomic_coordinates_round_trip(name, seed):
    v = Vehicle.preset(name)
    sp = ArticulatedSpace(v, WORLD.bounds)
    P = np.array([_config(v, np.random.default_rng(seed + i)) for i in range(5)])
    H = sp.to_h(P)
    assert H.shape == (5, len(sp.low))
    back = sp.from_h(H)
    assert np.allclose(back, P, atol=1e-12)
    # angles scaled to metres: a hitch angle of 80 % of the limit is exactly the bound
    q = P[0].copy()
    q[3:3 + len(v.trailers)] = q[2] - sp.limit_fraction * v.max_hitch_angle     # first hitch at the bound
    q[sp.steer_column] = 0.0
    assert sp.in_bounds(q)
    q[sp.steer_column] = 0.9 * v.max_steer
    assert not sp.in_bounds(q)


@pytest.mark.parametrize("name", VEHICLES)
def test_interpolator_runs_from_end_to_end(name):
    v = Vehicle.preset(name)
    sp = configuration_space(v, WORLD.bounds)
    rng = np.random.default_rng(3)
    P = np.array([sp.configuration(_config(v, rng)) for _ in range(4)])
    at = sp.interpolator(P)
    assert np.allclose(at(0.0), P[0]) and np.allclose(at(1.0), P[-1])
    mids = np.array([at(u) for u in np.linspace(0, 1, 21)])
    assert np.all(np.isfinite(mids)) and mids.shape == (21, len(sp.names))


def _close(q, r, tol):
    """Equal to ``tol``, angles (every coordinate after x, y) modulo 2 pi."""
    e = np.asarray(q, dtype=float) - np.asarray(r, dtype=float)
    e[2:] = np.remainder(e[2:] + np.pi, 2 * np.pi) - np.pi
    return bool(np.abs(e).max() <= tol)


@pytest.mark.parametrize("name", VEHICLES)
def test_local_paths_satisfy_one_interface(name):
    v, steer = _steering(name)
    sp = configuration_space(v, WORLD.bounds)
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(6):
        a = sp.configuration(_config(v, rng))
        b = a.copy()
        b[:3] += [rng.uniform(-4, 4), rng.uniform(-2, 2), rng.uniform(-0.3, 0.3)]
        for p in steer.candidates(a, b):
            S, gear, s = p.sample(0.05)
            assert _close(S[0], a, 1e-9) and _close(S[-1], b, 1e-6)
            assert np.allclose(p.q0, a) and _close(p.end(), b, 1e-6)
            assert s[0] == 0 and np.all(np.diff(s) >= -1e-12) and s[-1] == pytest.approx(p.length, rel=1e-6)
            assert abs(sum(abs(x) for x in p.lengths) - p.length) < 1e-6 * max(1.0, p.length)
            g = np.sign(p.lengths)
            assert p.cusps == int(np.sum(g[1:] != g[:-1]))
            assert p.first_gear == gear[0] and p.last_gear == gear[-2]
            assert not p.empty and isinstance(p.word, str) and isinstance(p.segments(), dict)
            checked += 1
    assert checked >= 6


@pytest.mark.parametrize("name", VEHICLES)
def test_one_certificate_for_every_vehicle(name):
    # a free local path passes; moved through an obstacle, the same path is refused
    v, steer = _steering(name)
    sp = configuration_space(v, WORLD.bounds)
    a = sp.configuration([22.0, 20.0, 0.0])
    b = sp.configuration([34.0, 21.0, 0.1])
    ch = PathChain([next(steer.candidates(a, b))])
    kw = {} if sp.kind == "real" else {"radius": v.min_turning_radius, "forward_only": not v.reversible}
    ok = certify(ch, CollisionChecker(WORLD, v), a, b, **kw)
    assert ok.ok, ok.problems
    assert ok.continuous is True and ok.end_error < 1e-6 and ok.min_clearance > 0
    blocked = World((0, 0, 60, 40), circles=[(28.0, 20.5, 0.4)])
    bad = certify(ch, CollisionChecker(blocked, v), a, b, **kw)
    assert not bad.ok and any("collides" in m for m in bad.problems)


@settings(max_examples=40, deadline=None)
@given(yaws=st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4),
       hitch=st.lists(st.floats(0.5, 8.0), min_size=3, max_size=3))
def test_trailer_equations_agree_in_every_arithmetic(yaws, hitch):
    import sympy as sp
    from nhplan.steering import jets
    num = trailer_yaw_rates(np.array(yaws), hitch)
    sym = sp.symbols("a0:4")
    expr = trailer_yaw_rates(sym, hitch, lambda x: (sp.sin(x), sp.cos(x)))
    val = [float(e.subs(dict(zip(sym, yaws)))) for e in expr]
    J = np.zeros((3, 4))            # jets: constant series (first coefficient the value)
    J[0] = yaws
    jet = trailer_yaw_rates([J[:, i] for i in range(4)], hitch, jets.sincos, jets.mul)
    assert np.allclose(num, val, atol=1e-12) and np.allclose([j[0] for j in jet], num, atol=1e-12)


def test_trailer_axles_roll_without_slipping():
    # an independent check of the equations: driving the car a little with the trailers' yaws
    # moved by their rates, every trailer axle moves along its own heading
    v = Vehicle.preset("car-2-trailers")
    q = np.array([10.0, 10.0, 0.3, 0.1, -0.2])
    h = 1e-6
    dq = v.vector_fields(q) @ np.array([1.0, 0.2])
    poses = v.body_poses(np.array([q, q + h * dq]))
    d = poses[1] - poses[0]
    lateral = -d[:, 0] * np.sin(poses[0, :, 2]) + d[:, 1] * np.cos(poses[0, :, 2])
    assert np.abs(lateral).max() < 1e-10 and np.hypot(d[:, 0], d[:, 1]).min() > 1e-8


def test_steering_angle_last_is_the_same_chained_form():
    # the planner's layout (steer last) and the thesis' (x, y, steer, yaws) give the same z
    from nhplan.steering.chained import TrailerChain
    last = TrailerChain(2, [3.0, 4.0], steer=True, wheelbase=2.5, steer_last=True)
    first = TrailerChain(2, [3.0, 4.0], steer=True, wheelbase=2.5)
    q = np.array([1.0, 2.0, 0.2, 0.1, -0.1, 0.3])          # x, y, yaw, trailer yaws, steer
    perm = q[[0, 1, 5, 2, 3, 4]]
    z = last.to_chained(q)
    assert np.allclose(z, first.to_chained(perm), atol=1e-12)
    assert np.allclose(last.from_chained(z)[0], q, atol=1e-10)
    u = np.array([1.0, 0.3])
    assert np.allclose(last.rhs(q, u), first.rhs(perm, u)[[0, 1, 3, 4, 5, 2]], atol=1e-14)


@pytest.mark.parametrize("name", ["car", "truck-trailer", "car-2-trailers"])
def test_motion_bound_covers_every_footprint_point(name):
    # the certificate's continuity argument: between two samples no footprint point travels (path
    # length, from a 50 x finer sampling) farther than the bound; strict for curves (arc length
    # given), within 1 % for integrated sinusoids (chords of samples 0.5 m apart)
    v, steer = _steering(name)
    sp = configuration_space(v, WORLD.bounds)
    a = sp.configuration([22.0, 20.0, 0.2])
    b = sp.configuration([31.0, 23.0, 0.9])
    p = next(steer.candidates(a, b))
    fine, _, s = p.sample(0.01)
    k = np.arange(0, len(fine), 50)
    coarse = fine[k]
    bound = v.motion_bound(coarse, np.diff(s[k])) if sp.kind == "se2" else v.motion_bound(coarse)
    poses = v.body_poses(v.pose_states(fine))
    travel = np.zeros(len(k) - 1)
    for body, i in zip(v.bodies, range(poses.shape[1])):
        pts = body.corners(poses[:, i]) if body.radius is None else poses[:, i, None, :2]
        step = np.hypot(*np.diff(pts, axis=0).transpose(2, 0, 1))        # (M - 1, corners)
        cum = np.concatenate([np.zeros((1, step.shape[1])), np.cumsum(step, axis=0)])
        travel = np.maximum(travel, (cum[k[1:]] - cum[k[:-1]]).max(axis=1))
    slack = 1e-9 if sp.kind == "se2" else 0.01
    assert np.all(travel <= bound * (1 + slack) + 1e-12) and travel.max() > 0.3
