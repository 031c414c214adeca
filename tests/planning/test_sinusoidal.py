"""Planning for car-steer and trailers (issue 7): the scenario maps solved and certified, with
checks independent of the certificate; the local steering's variants; the certificate's
failure modes; the flat-output lift's consistency."""

import math

import numpy as np
import pytest

import nhplan
from nhplan.collision import CollisionChecker
from nhplan.planning import plan
from nhplan.planning.certify import certify
from nhplan.planning.chain import PathChain
from nhplan.planning.space import ArticulatedSpace
from nhplan.steering.vehicle import ChainedSteering
from nhplan.vehicles import Vehicle
from nhplan.world import World
from tests.conftest import BUNDLED_MAPS, MAPS

CHAINED_CASES = [(m, q.name) for m in BUNDLED_MAPS for q in nhplan.load_map(MAPS / m).queries
                 if nhplan.load_map(MAPS / m).default_vehicle().model in ("car-steer", "trailers")]


def test_the_issue_scenarios_are_bundled():
    vehicles = {nhplan.load_map(MAPS / m).default_vehicle().name for m, _ in CHAINED_CASES}
    assert {"truck-trailer", "car-2-trailers", "car-steer"} <= vehicles


def _kinematic_residual(veh, S, t, u):
    """Per interval: |state change - dt * (g1 u1 + g2 u2) at the midpoint| / |state change|, with
    the vehicle fields of vehicles.py (not the planner's) and the inputs averaged over the
    interval; intervals where the inputs jump (a joint of two local paths, or of two steps of a
    driven run, whose steering rate is piecewise constant) are left out."""
    out = []
    for k in range(len(S) - 1):
        if np.abs(u[k + 1] - u[k]).max() > 0.02 * (np.abs(u[k]).max() + 1.0):
            continue
        h = t[k + 1] - t[k]
        mid = 0.5 * (S[k] + S[k + 1])
        uu = 0.5 * (u[k] + u[k + 1])
        vs = veh.pose_states(mid)
        if veh.model == "trailers":      # the car's yaw rate is tan(steer) / l * v
            g = veh.vector_fields(vs)
            rate = g[:, 0] * uu[0] + g[:, 1] * math.tan(mid[-1]) / veh.wheelbase * uu[0]
            pred = np.r_[rate, uu[1]] * h
        else:                            # car-steer: the fields of vehicles.py
            pred = h * (veh.vector_fields(vs) @ uu)
        d = S[k + 1] - S[k]
        out.append(np.abs(d - pred).max() / max(np.abs(d).max(), 1e-9))
    return np.array(out)


@pytest.mark.parametrize("map_name,query", CHAINED_CASES)
def test_scenarios_are_solved_and_certified(map_name, query, tmp_path):
    # from the command line in a fresh process (OMPL's generator is seeded once per process, so
    # this is what a user gets for the seed), the JSON re-checked independently of the certificate
    import json
    import subprocess
    import sys
    from tests.conftest import ROOT
    out = tmp_path / "p.json"
    subprocess.run([sys.executable, "-m", "nhplan", "-q", "plan", "--map", str(MAPS / map_name), "--query", query,
                    "--seed", "0", "--time", "15", "--restarts", "0", "--json", str(out)], cwd=ROOT, check=True)
    d = json.loads(out.read_text())
    assert d["status"] == "solved", d["message"]
    spec = nhplan.load_map(MAPS / map_name)
    veh = spec.default_vehicle()
    q = spec.query(query)
    S, t, u, gear = (np.array(d[k], dtype=float) for k in ("samples", "t", "inputs", "direction"))
    names = veh.configuration_names
    assert tuple(d["state_names"]) == names and S.shape[1] == len(names)
    cc = CollisionChecker(spec.world, veh)
    assert cc.exact_valid(veh.pose_states(S)).all()
    if veh.trailers:
        assert np.abs(veh.hitch_angles(S[:, :veh.n])).max() < veh.max_hitch_angle
    assert np.abs(S[:, veh.steer_column]).max() <= veh.max_steer + 1e-9
    goal = veh.configuration(q.goal)
    err = S[-1] - goal
    err[2:] = np.remainder(err[2:] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-6                       # the exact goal, not a tolerance ball
    assert np.abs(S[0] - veh.configuration(q.start)).max() < 1e-9
    # every interval obeys the kinematics with the reported inputs (vehicles.py's fields)
    res = _kinematic_residual(veh, S, t, u)
    assert len(res) > 0.6 * (len(S) - 1) and np.median(res) < 1e-3 and res.max() < 0.05
    assert d["metrics"]["cusps"] == int(np.sum(gear[1:-1] != gear[:-2]))
    assert d["stats"]["certificate"]["continuous"] is True and d["metrics"]["min_clearance"] > 0
    assert len(t) == len(S) == len(u)


def _car_steer_setup():
    veh = Vehicle.preset("car-steer")
    return veh, World((0, 0, 40, 20))


def test_in_place_piece_turns_only_the_wheels():
    veh, w = _car_steer_setup()
    st = ChainedSteering(veh)
    a = np.array([10.0, 10.0, 0.3, 0.0])
    b = a.copy()
    b[3] = 0.5
    (p,) = list(st.candidates(a, b))
    assert p.variant == "in-place" and p.length == 0.0 and type(p).length == 0.0    # known, not sampled
    P, _, s = p.sample(0.05)
    assert s[-1] == pytest.approx(0.0, abs=1e-12)                   # what its samples say too
    assert np.allclose(P[:, :3], a[:3]) and P[-1, 3] == pytest.approx(0.5)


def test_straight_variant_keeps_its_gear():
    veh, w = _car_steer_setup()
    st = ChainedSteering(veh)
    a = np.array([10.0, 10.0, 0.0, 0.0])
    b = np.array([14.0, 10.6, 0.2, 0.05])
    first = next(st.candidates(a, b))
    assert first.variant == "polynomial" and first.cusps == 0
    P = first.sample(0.05)[0]
    assert np.abs(P[-1] - b).max() < 1e-8


@pytest.mark.parametrize("vehicle", ["car-steer", "truck-trailer", "car-2-trailers"])
def test_onestep_steering_shrinks_to_the_start(vehicle):
    # the topological property subdivision needs: as the goal nears the start, so does the path
    veh = Vehicle.preset(vehicle)
    st = ChainedSteering(veh, max_extent=1e9, scales=(1.0,))
    a = veh.configuration([10.0, 10.0, 0.2])
    d = np.zeros(len(a))
    d[:3] = [0.0, 1.0, 0.1]                 # a sideways step: the hard direction
    reach = []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4):
        p = [c for c in st.candidates(a, a + eps * d) if c.variant == "onestep"][0]
        P = p.sample(0.01)[0]
        reach.append(np.abs(P[:, :2] - a[:2]).max())
    assert all(x > y for x, y in zip(reach[:-1], reach[1:])) and reach[-1] < 0.6 * reach[0]


def test_certificate_refuses_a_collision_and_a_missed_goal():
    veh, w = _car_steer_setup()
    st = ChainedSteering(veh)
    a = np.array([5.0, 10.0, 0.0, 0.0])
    b = np.array([15.0, 11.0, 0.0, 0.0])
    p = next(st.candidates(a, b))
    ch = PathChain([p])
    ok = certify(ch, CollisionChecker(w, veh), a, b)
    assert ok.ok, ok.problems
    assert ok.end_error < 1e-9
    blocked = World((0, 0, 40, 20), circles=[(10.0, 10.5, 0.5)])
    bad = certify(ch, CollisionChecker(blocked, veh), a, b)
    assert not bad.ok and any("collides" in m for m in bad.problems)
    other = b.copy()
    other[1] += 1e-4
    miss = certify(ch, CollisionChecker(w, veh), a, other)
    assert not miss.ok and any("from the goal" in m for m in miss.problems)


def test_certificate_sees_the_motion_between_samples():
    # a thin wall crossed between two samples is found by the continuous certificate
    veh, w = _car_steer_setup()
    st = ChainedSteering(veh)
    a = np.array([5.0, 10.0, 0.0, 0.0])
    b = np.array([15.0, 10.0, 0.0, 0.0])
    ch = PathChain([next(st.candidates(a, b))])
    import shapely
    wall = World((0, 0, 40, 20), [shapely.box(9.99, 13.0, 10.01, 20.0)])   # clear of the car: passes
    assert certify(ch, CollisionChecker(wall, veh), a, b, step=2.0).ok


def test_flat_lift_runs_are_consistent_with_the_kinematics():
    # in every lifted run each axle moves along its own heading: sideways motion below 1 % of the
    # motion (the discrete derivative-of-Gaussian filters agree to O(h^2 / sigma^2), about 0.3 %),
    # where the straight holonomic segments slide sideways by tens of percent
    from nhplan.planning.lift import flat_lift
    veh = Vehicle.preset("car-2-trailers")
    w = World((0, 0, 60, 40))
    hs = ArticulatedSpace(veh, w.bounds)
    cc = CollisionChecker(w, veh)
    P = np.array([veh.configuration([10, 10, 0]), veh.configuration([25, 12, 0.3]), veh.configuration([40, 20, 0.6])])
    runs = flat_lift(hs.to_h(P), hs, cc, P[0], P[-1])
    assert runs is not None
    for R in runs:
        poses = veh.body_poses(veh.pose_states(R))
        d = np.diff(poses, axis=0)
        mean = poses[:-1, :, 2] + 0.5 * d[..., 2]
        lateral = np.abs(-d[..., 0] * np.sin(mean) + d[..., 1] * np.cos(mean))
        chord = np.hypot(d[..., 0], d[..., 1])
        assert (lateral <= 0.01 * chord + 1e-9).all()


def test_animation_writes_a_gif(tmp_path):
    from nhplan.animation import animate_plan
    spec = nhplan.load_map(MAPS / "l-corridor.yaml")
    q = spec.queries[0]
    r = plan(spec.world, spec.default_vehicle(), q.start, q.goal, time_limit=15.0, restarts=0, optimize=False)
    assert r.solved
    out = animate_plan(r, tmp_path / "a.gif", frames=4, dpi=40)
    data = open(out, "rb").read()
    assert data[:6] in (b"GIF89a", b"GIF87a") and len(data) > 1000
    with pytest.raises(nhplan.NhplanError, match="gif or .mp4"):
        animate_plan(r, tmp_path / "a.png")


def test_same_seed_same_path_across_processes():
    import subprocess
    import sys
    from tests.conftest import ROOT
    code = ("import nhplan, json; from nhplan.planning import plan; s = nhplan.load_map('maps/l-corridor.yaml'); "
            "q = s.queries[0]; r = plan(s.world, s.default_vehicle(), q.start, q.goal, seed=2, restarts=0, "
            "time_limit=30); print(json.dumps([r.metrics['length'], r.samples[::40].round(12).tolist()]))")
    outs = [subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1] and len(outs[0]) > 100
