"""Fuzzing: random worlds, vehicles and queries (near and far from the origin) through ``plan()``
with small budgets, and mutated map files through the loaders.

``plan()`` must return a status within its budget (plus a margin for set-up), never raise for a
valid query, and every path it calls solved must pass the independent check below, written
here from the vehicle's numbers: the footprint rectangle at every sample and half-way between
samples inside the bounds and clear of the obstacles (shapely), no sideways motion, curvature
at most 1/r, the ends exact. The loaders must return a map or raise ``NhplanError``: nothing else.
"""

from __future__ import annotations

import math
import time

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from conftest import MAPS, DATA
from nhplan.errors import NhplanError

FUZZ = settings(max_examples=20, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


# ------------------------------------------------------------------ an independent check
def _footprint(pose, length, width, rear):
    import shapely
    x, y, th = pose[:3]
    c, s = math.cos(th), math.sin(th)
    pts = [(-rear, -width / 2), (length - rear, -width / 2), (length - rear, width / 2), (-rear, width / 2)]
    return shapely.Polygon([(x + c * px - s * py, y + s * px + c * py) for px, py in pts])


def independent_check(result, doc, vehicle):
    """Problems (a list of words) with a path called solved, checked from the map's own numbers."""
    import shapely
    S = np.asarray(result.samples, dtype=float)
    problems = []
    # ends (headings modulo a turn)
    for which, q, row in (("start", result.start, S[0]), ("goal", result.goal, S[-1])):
        if math.hypot(row[0] - q[0], row[1] - q[1]) > 1e-6 or \
                abs(math.remainder(row[2] - q[2], 2 * math.pi)) > 1e-6:
            problems.append(f"{which} missed: {row[:3]} vs {q[:3]}")
    b = doc["bounds_world"]
    box = shapely.box(*b)
    obstacles = []
    for o in doc["obstacles_world"]:
        obstacles.append(shapely.Polygon(o) if isinstance(o, list) else shapely.Point(o[0], o[1]).buffer(o[2], 256))
    obs = shapely.union_all(obstacles) if obstacles else shapely.Polygon()
    names = list(result.names)
    trailer_cols = [names.index(f"trailer{i + 1}_yaw") for i in range(len(vehicle.trailers))]

    def bodies(p):
        """(pose, length, width, rear overhang, radius) of the car and each trailer, chained by hitches."""
        x, y = p[0], p[1]
        out = [((x, y, p[2]), vehicle.body)]
        for tr, col in zip(vehicle.trailers, trailer_cols):
            x, y = x - tr.hitch * math.cos(p[col]), y - tr.hitch * math.sin(p[col])
            out.append(((x, y, p[col]), tr.body))
        return out

    poses = [S[0]]
    for a, c in zip(S[:-1], S[1:]):
        mid = (a + c) / 2
        for col in [2] + trailer_cols:
            mid[col] = a[col] + math.remainder(c[col] - a[col], 2 * math.pi) / 2
        poses += [mid, c]
    hit = None
    for p in poses:
        for pose, body in bodies(p):
            if body.radius is not None:
                fp = shapely.Point(pose[0], pose[1]).buffer(body.radius, 256)
            else:
                fp = _footprint(pose, body.length, body.width, body.rear_overhang)
            if not box.contains(fp) or fp.intersects(obs):
                hit = p
        if hit is not None:
            problems.append(f"collision at {hit[:3]}")
            break
    if trailer_cols:      # hitch angles inside the limit (no jack-knife), every trailer rolling without slip
        prev = S[:, [2] + trailer_cols[:-1]]
        rel = np.abs(np.remainder(prev - S[:, trailer_cols] + math.pi, 2 * math.pi) - math.pi)
        if rel.max() >= vehicle.max_hitch_angle:
            problems.append(f"hitch angle {math.degrees(rel.max()):.1f} deg")
        for k, col in enumerate(trailer_cols):
            axle = np.array([bodies(p)[k + 1][0][:2] for p in S])
            da = np.diff(axle, axis=0)
            h = np.stack([np.cos(S[:-1, col]), np.sin(S[:-1, col])], axis=1)
            dsa = np.hypot(da[:, 0], da[:, 1])
            lat = np.abs(h[:, 0] * da[:, 1] - h[:, 1] * da[:, 0])
            if np.any(lat > 0.05 * dsa + 1e-6):
                problems.append(f"trailer {k + 1} slides sideways {lat.max():.3g} m")
    if "steer" in names and vehicle.model == "car-steer":
        if np.abs(S[:, names.index("steer")]).max() > vehicle.max_steer + 1e-9:
            problems.append("steering angle beyond its limit")
    d = np.diff(S[:, :2], axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    heading = np.stack([np.cos(S[:-1, 2]), np.sin(S[:-1, 2])], axis=1)
    moving = ds > 1e-9
    lateral = np.abs(heading[:, 0] * d[:, 1] - heading[:, 1] * d[:, 0])
    # a chord of an arc of radius r and length ds leaves the start heading by ds^2/(2r) sideways
    slack = ds ** 2 / (2 * vehicle.min_turning_radius) * 1.01 + 1e-9
    if np.any(lateral[moving] > slack[moving]):
        problems.append(f"sideways motion {lateral[moving].max():.3g} m")
    dth = np.abs(np.remainder(np.diff(S[:, 2]) + math.pi, 2 * math.pi) - math.pi)
    # the chord is shorter than the arc: allow the chord-arc ratio at the sample spacing
    kappa = dth[moving] / ds[moving]
    if kappa.size and kappa.max() > (1.0 / vehicle.min_turning_radius) * 1.01 + 1e-6:
        problems.append(f"curvature {kappa.max():.3g} > 1/r")
    return problems


# ------------------------------------------------------------------ random worlds
@st.composite
def scenes(draw):
    W = draw(st.floats(20, 50))
    H = draw(st.floats(14, 36))
    far = draw(st.sampled_from([0.0, 0.0, 1.0e6, 4.5e9]))
    n = draw(st.integers(0, 6))
    obstacles = []
    for _ in range(n):
        cx, cy = draw(st.floats(0, W)), draw(st.floats(0, H))
        if draw(st.booleans()):
            L, Wd, yaw = draw(st.floats(0.3, 6)), draw(st.floats(0.3, 6)), draw(st.floats(-180, 180))
            obstacles.append(("rect", cx, cy, L, Wd, yaw))
        else:
            obstacles.append(("circle", cx, cy, draw(st.floats(0.2, 3))))
    def pose():
        return [draw(st.floats(W / 4, W - 3)), draw(st.floats(3, H - 3)), draw(st.floats(-720, 720))]
    start, goal = pose(), pose()
    if draw(st.integers(0, 9)) == 0:
        goal = list(start)
    vehicle = draw(st.sampled_from(["car", "car", "tpcap", "point", "dubins", "car-steer", "truck-trailer",
                                    "car-2-trailers"]))
    return dict(W=W, H=H, far=far, obstacles=obstacles, start=start, goal=goal, vehicle=vehicle,
                seed=draw(st.integers(0, 50)), time=draw(st.sampled_from([0.5, 1.0])))


def _map_text(sc):
    far = sc["far"]
    # a far map can hold the scene exactly only on the doubles' grid there
    grid = 2.0 ** -20 if far else 0.0
    snap = (lambda v: round(v / grid) * grid) if grid else (lambda v: v)
    obs, world_obs = [], []
    from nhplan.geometry import rectangle_corners
    for o in sc["obstacles"]:
        if o[0] == "rect":
            _, cx, cy, L, Wd, yaw = o
            c = rectangle_corners(np.array([cx, cy, math.radians(yaw)]), -L / 2, L / 2, Wd / 2)
            pts = [[snap(float(x)), snap(float(y))] for x, y in c]
            obs.append({"polygon": [[x + far, y + far] for x, y in pts]})
            world_obs.append(pts)
        else:
            _, cx, cy, r = o
            obs.append({"circle": {"center": [snap(cx) + far, snap(cy) + far], "radius": r}})
            world_obs.append((snap(cx), snap(cy), r))
    q = {"name": "q", "start": [snap(sc["start"][0]) + far, snap(sc["start"][1]) + far, sc["start"][2]],
         "goal": [snap(sc["goal"][0]) + far, snap(sc["goal"][1]) + far, sc["goal"][2]]}
    doc = {"nhplan": 1, "bounds": [far, far, snap(sc["W"]) + far, snap(sc["H"]) + far], "obstacles": obs,
           "queries": [q], "vehicle": sc["vehicle"]}
    # the scene in the frame nhplan plans in (the far translation removed), from our own numbers
    return yaml.safe_dump(doc), {"bounds_world": [0.0, 0.0, snap(sc["W"]), snap(sc["H"])], "obstacles_world": world_obs}


@FUZZ
@given(sc=scenes())
def test_plan_fuzz(sc, tmp_path):
    from nhplan.planning import plan
    from nhplan.result import PlanStatus
    from nhplan.world import load_map
    text, scene = _map_text(sc)
    p = tmp_path / "fuzz.yaml"
    p.write_text(text)
    spec = load_map(p)
    veh = spec.default_vehicle()
    s, g = spec.queries[0].states(veh)
    t0 = time.perf_counter()
    r = plan(spec.world, veh, s, g, time_limit=sc["time"], seed=sc["seed"], restarts=1)
    elapsed = time.perf_counter() - t0
    assert r.status is not PlanStatus.ERROR, (r.message, r.stats.get("traceback"))
    # the budget covers the search and the subdivision; certification and set-up come on top
    assert elapsed < 4 * sc["time"] + 6.0, (elapsed, r.status, r.metrics.get("time_s"))
    if r.solved:
        assert spec.world.offset == (sc["far"], sc["far"])
        problems = independent_check(r, scene, veh)
        assert not problems, problems


# ------------------------------------------------------------------ loaders
SEEDS = [MAPS / "parking.yaml", MAPS / "cluttered.yaml", DATA / "tpcap" / "Case3.csv", DATA / "movingai" / "arena.map"]


@settings(max_examples=150, deadline=None, derandomize=True)
@given(which=st.sampled_from(SEEDS), edits=st.lists(st.tuples(st.floats(0, 1), st.sampled_from(["flip", "insert",
                                                                                              "delete", "cut"]),
                                                              st.integers(0, 255)), min_size=1, max_size=6))
def test_loader_survives_mutated_bytes(which, edits, tmp_path_factory):
    from nhplan.world import load_map
    data = bytearray(which.read_bytes())
    for pos, kind, byte in edits:
        i = int(pos * max(len(data) - 1, 0))
        if kind == "flip" and data:
            data[i] = byte
        elif kind == "insert":
            data[i:i] = bytes([byte])
        elif kind == "delete" and data:
            del data[i]
        elif kind == "cut":
            del data[i:]
    d = tmp_path_factory.mktemp("mut")
    p = d / which.name
    p.write_bytes(bytes(data))
    scen = which.with_name(which.name + ".scen")
    if scen.exists():
        (d / scen.name).write_bytes(scen.read_bytes()[: 4000])
    try:
        load_map(p)
    except NhplanError as e:
        assert "\n" not in e.line()


_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10 ** 30, 10 ** 30) | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12)
_keys = st.sampled_from(["nhplan", "name", "bounds", "obstacles", "queries", "vehicle", "angles", "description",
                         "image", "resolution", "origin"])


@settings(max_examples=150, deadline=None, derandomize=True)
@given(doc=st.dictionaries(_keys, _values, max_size=6),
       base=st.booleans(), alias=st.booleans())
def test_loader_survives_wrong_structure(doc, base, alias, tmp_path_factory):
    from nhplan.world import load_map
    if base:        # a valid map with some entries replaced
        good = yaml.safe_load((MAPS / "parking.yaml").read_text())
        good.update(doc)
        doc = good
    text = yaml.safe_dump(doc, allow_unicode=True)
    if alias:
        text = "x: &a [1, 2]\n" + text + "y: *a\n"
    p = tmp_path_factory.mktemp("struct") / "m.yaml"
    p.write_text(text)
    try:
        spec = load_map(p)
    except NhplanError as e:
        assert "\n" not in e.line()
        return
    assert not alias                 # aliases are never accepted
    for q in spec.queries:
        assert np.all(np.isfinite(q.start)) and np.all(np.isfinite(q.goal))
