"""Driven runs (nhplan.planning.driven): local paths with known inputs, and car-steer parking
through them.

Oracles: the vehicle's own vector fields integrated by scipy, the exact (shapely) collision check
and the certificate's own integration (Picard on the chained form's kinematics); parking slots
generated here (not bundled, not tuned on)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import shapely
from scipy.integrate import solve_ivp

import nhplan
from nhplan.planning.certify import certify
from nhplan.planning.driven import DrivenPiece, driven_chain, follow_steering
from nhplan.planning.pipeline import steering_for
from nhplan.planning.space import configuration_space
from nhplan.collision import CollisionChecker
from tests.conftest import MAPS, ROOT

VEHICLES = ["car-steer", "truck-trailer", "tractor-2-trailers"]


def _vehicle(name):
    if name == "tractor-2-trailers":
        from nhplan.vehicles import vehicle_from_spec
        return vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": 4.5,
                                  "trailers": [{"hitch": 3.0, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * 2})
    return nhplan.Vehicle.preset(name)


def _fields(vehicle, q0, steps, pa, pb):
    """The end configuration by scipy on Vehicle.vector_fields: car-steer's steering angle is a
    state (input: its rate); a train's is not (input: the yaw rate v tan(steer) / wheelbase)."""
    q = np.asarray(q0, dtype=float)
    n = vehicle.n
    x = q[:n].copy()
    for d, a, b in zip(steps, pa, pb):
        v, L = (1.0 if d >= 0 else -1.0), abs(d)
        if vehicle.model == "car-steer":
            x[3] = a

            def rhs(t, s):
                return vehicle.vector_fields(s) @ np.array([v, (b - a) / L])
        else:
            def rhs(t, s):
                return vehicle.vector_fields(s) @ np.array([v, v * math.tan(a + (b - a) * t / L) / vehicle.wheelbase])
        x = solve_ivp(rhs, (0.0, L), x, rtol=1e-11, atol=1e-12).y[:, -1]
    return np.r_[x[:3 + len(vehicle.trailers)], pb[-1]] if vehicle.model == "trailers" else x


def _run(vehicle, rng, gear=1, K=24):
    steps = gear * rng.uniform(0.1, 0.3, K)
    knots = np.cumsum(rng.uniform(-0.08, 0.08, K + 1))
    knots = np.clip(knots, -0.8 * vehicle.max_steer, 0.8 * vehicle.max_steer)
    q0 = vehicle.configuration([2.0, 3.0, 0.4])
    q0[-1] = knots[0]
    return q0, steps, knots[:-1], knots[1:]


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("gear", [1, -1])
def test_a_driven_piece_ends_where_the_vector_fields_take_it(name, gear):
    v = _vehicle(name)
    q0, steps, pa, pb = _run(v, np.random.default_rng(len(name) + gear), gear)
    p = DrivenPiece(v, q0, steps, pa, pb)
    assert np.abs(p.q1 - _fields(v, q0, steps, pa, pb)).max() < 1e-8
    assert p.cusps == 0 and p.first_gear == gear and p.length == pytest.approx(np.abs(steps).sum())
    P, g, s = p.sample(0.05)
    assert np.array_equal(P[0], q0) and np.array_equal(P[-1], p.q1)
    assert (g == gear).all() and np.diff(s).max() <= 0.05 + 1e-12
    # the footprint moves along the gear: the reference point's chords point the way it faces
    d = np.diff(P[:, :2], axis=0)
    assert (gear * (d[:, 0] * np.cos(P[:-1, 2]) + d[:, 1] * np.sin(P[:-1, 2])) > 0).all()


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("gear", [1, -1])
def test_a_driven_pieces_states_between_its_sub_steps_are_its_motion(name, gear):
    """The certificate's first iterate (``states_near``, cubic Hermite between the RK4 sub-steps
    with the train's own rates there) is the motion itself to ~1e-9, checked at every sub-step's
    midpoint against the same run driven with twice the sub-steps (a linear interpolant is
    1e-5 off there, so the rates must be right); the ends and the sub-steps exactly."""
    from nhplan.planning.driven import _drive_all
    v = _vehicle(name)
    q0, steps, pa, pb = _run(v, np.random.default_rng(11 + gear), gear)
    p = DrivenPiece(v, q0, steps, pa, pb)
    m = len(q0) - 1
    fine = _drive_all(q0[:m], steps, pa, pb, v.wheelbase, p.hitches, 2 * p.sub)
    mid = 0.5 * (p._s[1:] + p._s[:-1])
    got = p.states_near(mid)
    assert np.abs(got[:, :m] - fine[1::2]).max() < 1e-9
    linear = np.stack([np.interp(mid, p._s, p._P[:, j]) for j in range(m)], axis=1)
    assert np.abs(linear - fine[1::2]).max() > 1e-7          # what the Hermite rates buy
    frac = (np.arange(p.sub) + 0.5) / p.sub                 # the steering: linear along each step
    assert np.allclose(got[:, -1], (pa[:, None] + (pb - pa)[:, None] * frac[None, :]).ravel(), atol=1e-12)
    assert np.allclose(p.states_near(p._s), p._P, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", VEHICLES)
def test_the_certificate_integrates_a_driven_chain_to_its_end(name):
    """Two runs with a cusp and a jump of the steering there: the chain turns the wheels at rest
    (an in-place piece), and the certificate's own integration of the pieces' inputs ends where
    the pieces say, in the open and free."""
    v = _vehicle(name)
    rng = np.random.default_rng(7)
    q0, s1, a1, b1 = _run(v, rng, 1, 20)
    _, s2, a2, b2 = _run(v, rng, -1, 12)
    k2 = np.clip(np.r_[a2, b2[-1]] - a2[0] + b1[-1] - 0.2 * np.sign(b1[-1]), -0.8 * v.max_steer, 0.8 * v.max_steer)
    a2, b2 = k2[:-1], k2[1:]
    steps, pa, pb = np.r_[s1, s2], np.r_[a1, a2], np.r_[b1, b2]
    w = nhplan.World((-30, -30, 30, 30))
    st = steering_for(v)
    ch = driven_chain(v, st, q0, steps, pa, pb, goal_steer=0.0)
    assert [p.word for p in ch.pieces] == ["driven", "in-place", "driven", "in-place"]
    assert ch.cusps == 1
    for a, b in zip(ch.pieces[:-1], ch.pieces[1:]):
        assert np.abs(a.q1 - b.q0).max() < 1e-12
    goal = ch.pieces[-1].q1
    assert goal[-1] == 0.0
    sp = configuration_space(v, w.bounds)
    c = certify(ch, CollisionChecker(w, v), q0, goal, space=sp, step=0.05)
    assert c.ok, c.problems
    assert c.end_error < 1e-9
    assert np.abs(goal[:-1] - _fields(v, q0, steps, pa, pb)[:-1]).max() < 1e-8


@pytest.mark.parametrize("name", VEHICLES)
def test_an_in_place_piece_turns_only_the_wheels_and_its_inputs_say_so(name):
    """Where only the steering angle jumps the chain turns the wheels at rest: the piece's own
    states, its inputs integrated by the certificate's Picard iteration and scipy on the vehicle's
    vector fields all keep every coordinate but the steering angle, which goes linearly from one
    end to the other; no gear, no length, no cusp. A piece asked to move anything else is refused."""
    from nhplan.steering.chained import _picard_pieces
    from nhplan.steering.vehicle import InPlacePiece
    from nhplan.errors import NhplanError
    v = _vehicle(name)
    st = steering_for(v)
    sc, m = v.steer_column, len(v.configuration_names)
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = np.r_[rng.uniform(-10, 10, 2), rng.uniform(-math.pi, math.pi), rng.uniform(-0.3, 0.3, m - 3)]
        a[sc] = rng.uniform(-0.9, 0.9) * v.max_steer
        b = a.copy()
        b[sc] = rng.uniform(-0.9, 0.9) * v.max_steer
        (p,) = list(st.candidates(a, b))
        assert isinstance(p, InPlacePiece) and p.word == "in-place"
        assert p.length == 0.0 and p.cusps == 0 and p.first_gear == 0 and p.lengths.size == 0
        t = np.linspace(0.0, p.duration, 7)
        P = p.states_at(t)
        assert np.array_equal(np.delete(P, sc, axis=1), np.tile(np.delete(a, sc), (7, 1)))
        assert np.allclose(P[:, sc], a[sc] + (b[sc] - a[sc]) * t / p.duration, atol=1e-15)
        assert np.all(p.speed_at(t) == 0.0)
        rhs = configuration_space(v, (-50, -50, 50, 50)).chain.rhs
        _, end = _picard_pieces(rhs, a, p.path.input_pieces(), nodes=p.picard_nodes)
        assert np.abs(end - b).max() < 1e-13
        (u,) = [c for *_, c in p.input_pieces()]
        assert u[0, 0] == 0.0                          # no speed: the fields' other input does nothing
        if v.model == "car-steer":                     # the steering rate is car-steer's second input
            x = solve_ivp(lambda _t, s: v.vector_fields(s) @ u[0], (0.0, p.duration), a[:v.n],
                          rtol=1e-12, atol=1e-13).y[:, -1]
            assert np.abs(x - b[:v.n]).max() < 1e-10
    moved = b.copy()
    moved[0] += 0.01
    with pytest.raises(NhplanError):
        InPlacePiece(v, a, moved, sc)


def test_the_certificate_refuses_a_driven_run_through_an_obstacle():
    v = _vehicle("car-steer")
    q0, steps, pa, pb = _run(v, np.random.default_rng(3), 1, 30)
    p = DrivenPiece(v, q0, steps, pa, pb)
    mid = p.sample(0.5)[0][len(p.sample(0.5)[0]) // 2]
    w = nhplan.World((-30, -30, 30, 30), [shapely.Point(mid[0], mid[1]).buffer(0.3)])
    c = certify(driven_chain(v, steering_for(v), q0, steps, pa, pb), CollisionChecker(w, v), q0, p.q1,
                space=configuration_space(v, w.bounds), step=0.05)
    assert not c.ok and any("collides" in m for m in c.problems)


def test_follow_steering_samples_the_piece():
    v = _vehicle("truck-trailer")
    q0, steps, pa, pb = _run(v, np.random.default_rng(11))
    X = follow_steering(q0[:-1], steps, pa, pb, v.wheelbase, np.array(v.hitches))
    p = DrivenPiece(v, q0, steps, pa, pb)
    assert np.abs(X[-1] - p.q1[:-1]).max() < 1e-12
    assert len(X) == len(steps) + 1


# ----------------------------------------------------------------------------- car-steer parking
_PARK = """
import json, sys, numpy as np, shapely, nhplan, nhplan.collision
from nhplan.planning import plan
L, side, x0, seed = float(sys.argv[1]), sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
v = nhplan.Vehicle.preset("car-steer")
cy = 2.1 if side == "south" else 9.9
kerb = shapely.box(0, 0, 36, 1) if side == "south" else shapely.box(0, 11, 36, 12)
obs = [kerb, shapely.box(x0 - 4.9, cy - 0.9, x0 - 0.3, cy + 0.9), shapely.box(x0 + L + 0.3, cy - 0.9, x0 + L + 4.9, cy + 0.9)]
w = nhplan.World((0, 0, 36, 12), obs)
pad = (L - 0.6 - 4.5) / 2
if side == "south":
    start, goal = [3.0, 6.0, 0.0, 0.0], [x0 + 1.2 + pad, cy, 0.0, 0.0]
else:
    start, goal = [33.0, 6.0, np.pi, 0.0], [x0 + L - 1.2 - pad, cy, np.pi, 0.0]
r = plan(w, v, start, goal, time_limit=10, seed=seed)
P, g = r.samples, r.gear
ds = np.hypot(*np.diff(P[:, :2], axis=0).T)
jump = np.flatnonzero((ds <= 1e-9) & (np.abs(np.diff(P[:, 3])) > 1e-9))
cusp = np.flatnonzero(g[1:] != g[:-1])
S = r.s
print(json.dumps({"status": str(r.status.value), "cusps": r.chain.cusps, "driven": r.stats.get("driven", {}),
                  "jumps": S[jump].tolist(), "cusp_at": S[cusp + 1].tolist(), "length": float(S[-1]),
                  "rate": float(np.max(np.abs(np.diff(P[:, 3]))[ds > 1e-9] / ds[ds > 1e-9])),
                  "exact": bool(nhplan.collision.CollisionChecker(w, v).exact_valid(P).all())}))
"""


@pytest.mark.parametrize("L, side, x0", [(6.6, "south", 12.0), (7.2, "north", 15.0)])
def test_car_steer_parks_in_generated_slots_with_two_cusps_and_steers_only_while_rolling(L, side, x0):
    """Parallel slots made here (6.6 and 7.2 m, kerb south or north, between two parked cars): the
    car-steer preset parks with at most 3 cusps (a driver needs 2), its path driven as it is (no
    subdivision), and the wheels turn at zero speed only where the car stops anyway: at a cusp or
    at the ends. (A fresh process: OMPL's random stream then depends on the seed alone.)"""
    out = subprocess.run([sys.executable, "-c", _PARK, str(L), side, str(x0), "0"], capture_output=True, text=True,
                         cwd=ROOT, timeout=300)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["status"] == "solved", out.stderr[-2000:]
    assert r["cusps"] <= 3
    assert r["driven"]["certified"] is True and r["exact"]
    stops = np.array([0.0, r["length"]] + r["cusp_at"])
    assert len(r["cusp_at"]) == r["cusps"]
    assert all(np.abs(stops - s).min() < 1e-6 for s in r["jumps"])
    # while rolling, the steering angle changes at a finite rate (the shortest ramp: 0.15 m)
    assert r["rate"] <= 2 * nhplan.Vehicle.preset("car-steer").max_steer / 0.15 + 1e-6


_SUITE = """
import json, sys, nhplan
from nhplan.planning import plan
spec = nhplan.load_map(sys.argv[1])
v = spec.default_vehicle()
r = plan(spec.world, v, *spec.queries[0].states(v), time_limit=10, seed=0, restarts=0)
print(json.dumps({"solved": r.solved, "cusps": r.chain.cusps, "driven": r.stats.get("driven", {}),
                  "words": sorted({p.word for p in r.chain.pieces}), "end_error": r.stats["certificate"]["end_error"]}))
"""


@pytest.mark.parametrize("name, most", [("parallel-car-steer", 3), ("perpendicular-car-steer", 2)])
def test_car_steer_parks_the_suite_slots_through_driven_runs(name, most):
    out = subprocess.run([sys.executable, "-c", _SUITE, str(MAPS / "trailers" / f"{name}.yaml")], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["solved"] and r["cusps"] <= most, (name, r)
    assert r["driven"]["certified"]
    assert set(r["words"]) <= {"driven", "in-place"}
    assert r["end_error"] < 1e-6


# -- the bend's Jacobian: the RK4 map's forward sensitivity -----------------------------------

from hypothesis import given, settings, strategies as st  # noqa: E402

from nhplan.planning.driven import follow_steering_tangent  # noqa: E402


def _random_motion(rng, trailers, K, nb, gears=1):
    """A random train state, K steps (in one gear, or each its own with ``gears`` K), a
    continuous steering profile and nb random mode directions: (s0, steps, pa, pb, Da, Db, h)."""
    steps = rng.uniform(0.05, 0.6, K) * rng.choice([-1.0, 1.0], gears)
    pa = rng.uniform(-0.5, 0.5, K)
    pb = np.r_[pa[1:], rng.uniform(-0.5, 0.5)]
    Da, Db = rng.normal(0, 0.1, (K, nb)), rng.normal(0, 0.1, (K, nb))
    h = rng.uniform(1.0, 5.0, trailers)
    s0 = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-3, 3), np.zeros(trailers)]
    s0[3:] = s0[2] + rng.uniform(-0.4, 0.4, trailers)
    return s0, steps, pa, pb, Da, Db, h


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 3), st.integers(1, 3), st.integers(0, 2**31 - 1))
def test_the_steering_sensitivity_is_the_derivative_of_the_driven_map(trailers, sub, seed):
    # oracle: central differences of follow_steering itself, in each of nb random directions
    rng = np.random.default_rng(seed)
    K, nb = int(rng.integers(1, 40)), int(rng.integers(1, 10))
    s0, steps, pa, pb, Da, Db, h = _random_motion(rng, trailers, K, nb)
    x, S = follow_steering_tangent(s0, steps, pa, pb, Da, Db, 2.7, h, sub)
    assert np.array_equal(x, follow_steering(s0, steps, pa, pb, 2.7, h, sub)[-1])
    e = 1e-6
    J = np.empty_like(S)
    for q in range(nb):
        dc = np.zeros(nb)
        dc[q] = e
        plus = follow_steering(s0, steps, pa + Da @ dc, pb + Db @ dc, 2.7, h, sub)[-1]
        minus = follow_steering(s0, steps, pa - Da @ dc, pb - Db @ dc, 2.7, h, sub)[-1]
        J[:, q] = (plus - minus) / (2 * e)
    assert np.allclose(S, J, rtol=1e-6, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 3), st.integers(1, 3), st.integers(1, 60), st.integers(0, 2**31 - 1))
def test_the_adjoint_sensitivity_is_the_forward_one(trailers, sub, nb, seed):
    # the reverse-mode Jacobian (used for many modes) against the forward sensitivity, whose own
    # oracle is the central differences above: the same RK4 map, differentiated the other way round
    from nhplan.planning.driven import ADJOINT_MODES, _follow_steering_adjoint, _follow_steering_tangent
    rng = np.random.default_rng(seed)
    K = int(rng.integers(1, 50))
    s0, steps, pa, pb, Da, Db, h = _random_motion(rng, trailers, K, nb, gears=K)
    x1, S1 = _follow_steering_tangent(s0, steps, pa, pb, Da, Db, 2.7, h, sub)
    x2, S2 = _follow_steering_adjoint(s0, steps, pa, pb, Da, Db, 2.7, h, sub)
    assert np.array_equal(x1, x2)
    assert np.allclose(S1, S2, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(S1).max())))
    # the public function picks one by the number of modes, with the same answer
    x3, S3 = follow_steering_tangent(s0, steps, pa, pb, Da, Db, 2.7, h, sub)
    assert np.array_equal(x3, x1) and np.allclose(S3, S1, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(S1).max())))
    assert np.array_equal(S3, S2 if nb > ADJOINT_MODES * len(s0) else S1)
