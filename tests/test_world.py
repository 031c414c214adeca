"""Map loading (format 1, ROS, MovingAI, TPCAP), its errors, and the clearance field."""

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as st, HealthCheck

from nhplan.errors import MapError, NhplanError
from nhplan.world import World, load_map
from nhplan.vehicles import Vehicle
from conftest import MAPS, DATA, ORACLES, BUNDLED_MAPS, random_world

GOOD = """
nhplan: 1
name: t
bounds: [0, 0, 20, 10]
obstacles:
  - polygon: [[1, 1], [3, 1], [3, 3]]
  - rectangle: {center: [10, 5], size: [4, 2], yaw: 90}
  - circle: {center: [16, 5], radius: 1}
queries:
  - {name: a, start: [2, 7, 0], goal: [18, 8, 180]}
"""


def test_load_format1(write_map):
    spec = load_map(write_map(GOOD))
    w = spec.world
    assert w.bounds == (0, 0, 20, 10)
    assert len(w.polygons) == 2 and len(w.circles) == 1
    # the rectangle is rotated by 90 degrees: 2 wide in x, 4 tall in y
    x0, y0, x1, y1 = w.polygons[1].bounds
    assert (x1 - x0, y1 - y0) == pytest.approx((2, 4))
    q = spec.query("a")
    assert q.goal[2] == pytest.approx(math.pi)


def test_radians(write_map):
    spec = load_map(write_map(GOOD.replace("name: t", "name: t\nangles: rad").replace("180]", "3.0]")))
    assert spec.query("a").goal[2] == 3.0


@pytest.mark.parametrize("name", BUNDLED_MAPS)
def test_bundled_maps_load_and_check(name):
    from nhplan.validate import check_map
    spec = load_map(MAPS / name)
    assert spec.queries, "every bundled map has named queries"
    rep = check_map(spec, spec.default_vehicle())
    assert rep.ok, [e.line() for e in rep.problems]


def test_bundled_maps_are_documented():
    for name in BUNDLED_MAPS:
        text = (MAPS / name).read_text()
        assert text.lstrip().startswith("#"), f"{name} opens with a comment saying what it is"


# ---- errors: every one names the file, the entry and the problem ---------------------
BAD = [
    ("missing-version", GOOD.replace("nhplan: 1\n", ""), None, "missing format version"),
    ("bad-version", GOOD.replace("nhplan: 1", "nhplan: 2"), "nhplan", "unsupported format version"),
    ("unknown-key", GOOD + "colour: red\n", None, "unknown key 'colour'"),
    ("typo-key", GOOD.replace("obstacles:", "obstacle:"), None, "did you mean 'obstacles'"),
    ("no-bounds", GOOD.replace("bounds: [0, 0, 20, 10]\n", ""), None, "missing required key 'bounds'"),
    ("xmin>=xmax", GOOD.replace("[0, 0, 20, 10]", "[20, 0, 20, 10]"), "bounds", "xmin (20) must be less than xmax"),
    ("ymin>=ymax", GOOD.replace("[0, 0, 20, 10]", "[0, 10, 20, 5]"), "bounds", "ymin (10) must be less"),
    ("bounds-len", GOOD.replace("[0, 0, 20, 10]", "[0, 0, 20]"), "bounds", "expected 4 numbers"),
    ("non-numeric", GOOD.replace("radius: 1", "radius: one"), "obstacles[2].circle.radius", "expected a number"),
    ("nan", GOOD.replace("radius: 1", "radius: .nan"), "obstacles[2].circle.radius", "finite"),
    ("inf", GOOD.replace("[10, 5]", "[.inf, 5]"), "obstacles[1].rectangle.center[0]", "finite"),
    ("bool", GOOD.replace("radius: 1", "radius: true"), "obstacles[2].circle.radius", "expected a number"),
    ("polygon-2", GOOD.replace("[[1, 1], [3, 1], [3, 3]]", "[[1, 1], [3, 1]]"), "obstacles[0].polygon",
     "at least 3 vertices, got 2"),
    ("polygon-closed-2", GOOD.replace("[[1, 1], [3, 1], [3, 3]]", "[[1, 1], [3, 1], [1, 1]]"),
     "obstacles[0].polygon", "at least 3 vertices"),
    ("self-intersecting", GOOD.replace("[[1, 1], [3, 1], [3, 3]]", "[[0, 0], [2, 2], [2, 0], [0, 2]]"),
     "obstacles[0].polygon", "not a simple polygon"),
    ("collinear", GOOD.replace("[[1, 1], [3, 1], [3, 3]]", "[[0, 0], [1, 1], [2, 2]]"),
     "obstacles[0].polygon", ""),
    ("radius-0", GOOD.replace("radius: 1", "radius: 0"), "obstacles[2].circle.radius", "must be positive"),
    ("radius-neg", GOOD.replace("radius: 1", "radius: -2"), "obstacles[2].circle.radius", "must be positive"),
    ("size-neg", GOOD.replace("size: [4, 2]", "size: [4, -2]"), "obstacles[1].rectangle.size", "positive"),
    ("no-kind", GOOD.replace("- circle: {center: [16, 5], radius: 1}", "- {}"), "obstacles[2]", "exactly one of"),
    ("two-kinds", GOOD.replace("- circle: {center: [16, 5], radius: 1}",
                               "- {circle: {center: [16, 5], radius: 1}, polygon: [[0,0],[1,0],[0,1]]}"),
     "obstacles[2]", "circle and polygon"),
    ("unknown-kind", GOOD.replace("- circle: {center: [16, 5], radius: 1}", "- {ellipse: 3}"),
     "obstacles[2]", "unknown obstacle kind 'ellipse'"),
    ("pose-short", GOOD.replace("start: [2, 7, 0]", "start: [2, 7]"), "queries[a].start", "at least 3"),
    ("pose-text", GOOD.replace("start: [2, 7, 0]", "start: [2, x, 0]"), "queries[a].start[1]", "expected a number"),
    ("dup-query", GOOD + "  - {name: a, start: [2, 7, 0], goal: [18, 8, 0]}\n", "queries[1].name", "duplicate"),
    ("dup-key", GOOD.replace("name: t\n", "name: t\nname: u\n"), "line", "duplicate key"),
    ("angles", GOOD.replace("name: t", "name: t\nangles: grad"), "angles", "'deg' or 'rad'"),
    ("yaml-syntax", GOOD.replace("bounds: [0, 0, 20, 10]", "bounds: [0, 0, 20, 10"), "line", "YAML syntax error"),
    ("not-mapping", "- 1\n- 2\n", None, "expected a mapping"),
    ("empty", "", None, "expected a mapping"),
]


@pytest.mark.parametrize("label,text,entry,words", BAD, ids=[b[0] for b in BAD])
def test_bad_map_errors(write_map, label, text, entry, words):
    path = write_map(text)
    with pytest.raises(MapError) as ei:
        load_map(path)
    e = ei.value
    line = e.line()
    assert e.file == path and line.startswith(path)
    assert "\n" not in line
    if entry:
        assert e.entry and e.entry.startswith(entry), line
    assert words in line


def test_missing_file(tmp_path):
    with pytest.raises(MapError, match="no such file"):
        load_map(tmp_path / "nope.yaml")


def test_unknown_format(tmp_path):
    p = tmp_path / "m.txt"
    p.write_text("hello")
    with pytest.raises(MapError, match="unknown map format"):
        load_map(p)


# ---- fuzzing: anything either loads or raises the project's own error ------------------
_scalars = st.one_of(st.integers(-5, 30), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=4),
                     st.booleans(), st.none())
_values = st.recursive(_scalars, lambda c: st.one_of(st.lists(c, max_size=5),
                                                      st.dictionaries(st.sampled_from(
                                                          ["polygon", "rectangle", "circle", "center", "size",
                                                           "radius", "yaw", "name", "start", "goal", "x"]), c,
                                                          max_size=3)), max_leaves=20)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=st.fixed_dictionaries({"nhplan": st.sampled_from([1, 1, 1, 2, "1"])},
                                 optional={"bounds": st.one_of(st.lists(st.integers(-5, 30), max_size=5), _values),
                                           "obstacles": st.lists(_values, max_size=4),
                                           "queries": st.lists(_values, max_size=2),
                                           "angles": st.sampled_from(["deg", "rad", "x"]),
                                           "vehicle": _values}))
def test_fuzz_structured(tmp_path, doc):
    import yaml
    p = tmp_path / "fuzz.yaml"
    p.write_text(yaml.safe_dump(doc))
    try:
        load_map(p)
    except NhplanError as e:
        assert "\n" not in e.line()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_mutated_text(tmp_path, data):
    """Random byte edits of a good map file."""
    text = bytearray(GOOD.encode())
    for _ in range(data.draw(st.integers(1, 6))):
        i = data.draw(st.integers(0, len(text) - 1))
        op = data.draw(st.sampled_from(["del", "ins", "sub"]))
        ch = data.draw(st.sampled_from(list(b"[]{}:,-.0123456789 \nabcxyz'\"#&*!|>")))
        if op == "del":
            del text[i]
        elif op == "ins":
            text.insert(i, ch)
        else:
            text[i] = ch
    p = tmp_path / "mut.yaml"
    p.write_bytes(bytes(text))
    try:
        load_map(p)
    except NhplanError:
        pass


# ---- other formats ---------------------------------------------------------------------
def test_ros_testmap_matches_nav2():
    """navigation2's expected occupancy grid for its testmap (oracle written by others)."""
    exp = json.loads((ORACLES / "ros_map_loader_expected.json").read_text())["expected_occupancy_grid"]
    with pytest.warns(UserWarning, match="origin yaw"):
        spec = load_map(DATA / "ros" / "testmap.yaml")
    g = spec.world.grid
    assert g.occupied.shape == (exp["height"], exp["width"])
    assert g.resolution == exp["resolution"]
    assert g.origin == tuple(exp["origin_xyyaw"][:2])
    assert g.occupancy.ravel().tolist() == exp["data_row_major"]


def test_ros_cells_are_the_truth():
    spec = load_map(DATA / "ros" / "TenByTen.yaml")
    g = spec.world.grid
    union = shapely.union_all(spec.world.polygons)
    assert union.area == pytest.approx(g.occupied.sum() * g.resolution ** 2)
    i, j = np.argwhere(g.occupied)[0]
    x0, y0 = g.origin
    assert union.contains(shapely.Point(x0 + (j + 0.5) * g.resolution, y0 + (i + 0.5) * g.resolution))


def test_ros_missing_image():
    """tests/data/ros/empty_room.yaml names empty.pgm, which is not there: a real broken reference."""
    with pytest.raises(MapError, match="image file .*empty.pgm.* does not exist") as ei:
        load_map(DATA / "ros" / "empty_room.yaml")
    assert ei.value.entry == "image"


def test_movingai_and_scen():
    with pytest.warns(UserWarning, match="skipped 12 line"):
        spec = load_map(DATA / "movingai" / "arena.map")
    assert spec.world.bounds == (0, 0, 49, 49)
    assert len(spec.queries) == 130
    # first scenario: start cell (19, 26) -> centre (19.5, 49 - 26 - 0.5)
    assert spec.queries[0].start[:2].tolist() == [19.5, 22.5]
    spec2 = load_map(DATA / "movingai" / "Berlin_0_256.map")
    assert len(spec2.queries) == 930
    g = spec2.world.grid
    # scenario starts are on free cells
    for q in spec2.queries[:50]:
        j, i = int(q.start[0]), int(q.start[1])
        assert not g.occupied[i, j]


def test_tpcap_local_frame_and_angles():
    spec = load_map(DATA / "tpcap" / "Case1.csv")
    q = spec.query("case")
    assert abs(q.start[0]) < 1 and abs(q.start[1]) < 1       # local frame at the start
    assert -math.pi <= q.goal[2] < math.pi
    assert spec.default_vehicle().name == "tpcap"
    text = (DATA / "tpcap" / "Case1.csv").read_text()
    V = [float(t) for t in text.split(",")]
    assert spec.world.offset[0] + q.goal[0] == pytest.approx(V[3])


def test_tpcap_huge_coordinates(tmp_path):
    text = (DATA / "tpcap" / "Case1.csv").read_text()
    V = [float(t) for t in text.split(",")]
    n = int(V[6])
    shifted = list(V)
    for k in (0, 3):
        shifted[k] += 4e9
        shifted[k + 1] += 9e9
    shifted[2] -= 2 * math.pi
    for k in range(7 + n, len(V), 2):
        shifted[k] += 4e9
        shifted[k + 1] += 9e9
    p = tmp_path / "huge.csv"
    p.write_text(",".join(repr(v) for v in shifted))
    a, b = load_map(DATA / "tpcap" / "Case1.csv"), load_map(p)
    assert b.query("case").start[2] == pytest.approx(a.query("case").start[2], abs=1e-9)
    assert b.world.polygons[0].area == pytest.approx(a.world.polygons[0].area, rel=1e-6)


# ---- the clearance field ---------------------------------------------------------------
def test_field_is_exact_at_grid_points():
    w = random_world(3, size=20.0, n_rect=8, n_circ=4)
    f = w.clearance_field(0.1, band=2.0)
    rng = np.random.default_rng(1)
    union = shapely.union_all(w.polygons)
    ii = rng.integers(0, f.shape[0], 400)
    jj = rng.integers(0, f.shape[1], 400)
    x, y = f.xs[jj], f.ys[ii]
    d = shapely.distance(shapely.points(x, y), union)
    for cx, cy, r in w.circles:
        d = np.minimum(d, np.maximum(np.hypot(x - cx, y - cy) - r, 0))
    d = np.minimum(d, np.minimum.reduce([x - 0, 20 - x, y - 0, 20 - y]))
    np.testing.assert_allclose(f.values[ii, jj], np.minimum(d, 2.0), atol=1e-9)


def test_field_lower_bound_holds_off_grid(world50):
    f = world50.clearance_field(0.05)
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 40, 3000), rng.uniform(0, 40, 3000)
    union = shapely.union_all(world50.polygons)
    d = shapely.distance(shapely.points(x, y), union)
    for cx, cy, r in world50.circles:
        d = np.minimum(d, np.maximum(np.hypot(x - cx, y - cy) - r, 0))
    d = np.minimum(d, np.minimum.reduce([x, 40 - x, y, 40 - y]))
    lb = f.lower_bound(x, y)
    assert np.all(lb <= d + 1e-9)
    assert np.all(lb >= np.minimum(d, f.band) - 2 * 0.05)   # and not far below


def test_unknown_query_name(write_map):
    from nhplan.errors import QueryError
    path = write_map(GOOD)
    spec = load_map(path)
    with pytest.raises(QueryError) as ei:
        spec.query("park")
    assert ei.value.line() == f"{path}: query: no query named 'park'; queries in this map: a"


def test_pose_length_for_trailers(write_map):
    from nhplan.errors import QueryError
    from nhplan.vehicles import Vehicle
    spec = load_map(write_map(GOOD.replace("start: [2, 7, 0]", "start: [2, 7, 0, 0, 0]")))
    with pytest.raises(QueryError, match=r"expected 3 or 4 numbers \(x, y, yaw, trailer1_yaw\), got 5"):
        spec.query("a").states(Vehicle.preset("truck-trailer"))
    s, g = spec.query("a").states(Vehicle.preset("car-2-trailers"))
    assert s.tolist() == [2, 7, 0, 0, 0] and g[3:].tolist() == [math.pi, math.pi]


def test_unhashable_yaml_key_is_a_clear_error(write_map):
    # found by the byte-mutation fuzzer: a sequence used as a mapping key
    from nhplan.errors import NhplanError
    m = write_map("nhplan: 1\nbounds: [0, 0, 10, 10]\n? [1, 1]\n")
    with pytest.raises(NhplanError, match="plain value"):
        load_map(m)


# ---- grid fields by the exact transform, the disk cache ---------------------------------------
@pytest.mark.parametrize("cell,k", [(1.0, 1), (1.0, 4), (0.5, 2), (0.05, 2), (0.2, 3)])
def test_grid_field_is_the_exact_distance_to_the_cells(cell, k):
    # oracle: the per-edge exact field of the same cells as polygons (shapely's union of squares)
    from nhplan.world import ClearanceField, OccupancyGrid, World, _grid_world
    rng = np.random.default_rng(int(100 * cell) + k)
    occ = rng.random((30, 45)) < 0.1
    w = _grid_world(OccupancyGrid(occ, cell), "g")
    poly = World(w.bounds, w.polygons)
    a, b = ClearanceField(w, cell / k), ClearanceField(poly, cell / k)
    assert a.values.dtype == np.float32 and a.values.shape == b.values.shape
    np.testing.assert_allclose(a.values, b.values, atol=3e-7)
    # and the banded transform agrees with scipy's unbanded exact one within the band
    from nhplan._fields import square_distance
    from nhplan.world import grid_distance
    full = grid_distance(occ, k, cell / k)                       # band inf: scipy
    np.testing.assert_allclose(np.minimum(full, 3.0), square_distance(occ, k, cell / k, 3.0), atol=3e-7)


def test_grid_field_never_frees_a_colliding_pose():
    from nhplan.collision import CollisionChecker
    from nhplan.vehicles import Vehicle
    from nhplan.world import OccupancyGrid, _grid_world
    rng = np.random.default_rng(5)
    occ = rng.random((60, 60)) < 0.05
    w = _grid_world(OccupancyGrid(occ, 0.5), "g")
    assert abs(w.default_resolution() * round(0.5 / w.default_resolution()) - 0.5) < 1e-12
    cc = CollisionChecker(w, Vehicle.preset("car"))
    S = np.c_[rng.uniform(0, 30, 20000), rng.uniform(0, 30, 20000), rng.uniform(-3, 3, 20000)]
    fast, exact = cc.valid(S), cc.exact_valid(S)
    assert not np.any(fast & ~exact) and fast.sum() > 100


def test_default_grid_resolution_is_a_fraction_of_the_cell():
    from nhplan.world import OccupancyGrid, _grid_world
    for cell, shape, most in [(0.05, (400, 400), 0.025), (1.0, (256, 256), 0.0625), (1.0, (1024, 1024), 0.25)]:
        w = _grid_world(OccupancyGrid(np.zeros(shape, dtype=bool), cell), "g")
        h = w.default_resolution()
        assert h <= most + 1e-12 and abs(cell / h - round(cell / h)) < 1e-9


def test_field_cache_round_trip_and_refuses_a_bad_entry(tmp_path, monkeypatch):
    import nhplan.world as W
    monkeypatch.setenv("NHPLAN_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(W, "CACHE_MIN_POINTS", 10)
    w = random_world(2, size=20.0, n_rect=6, n_circ=2)
    f1 = W.cached_field(w, 0.1, 3.0)
    files = list((tmp_path / "fields").glob("*.field"))
    assert len(files) == 1
    built = []
    monkeypatch.setattr(W.ClearanceField, "_build", lambda self, *a: built.append(1) or np.zeros(self.shape))
    f2 = W.cached_field(w, 0.1, 3.0)                     # read back: nothing built
    assert not built and np.array_equal(f1.values, f2.values) and np.array_equal(f1.safe, f2.safe)
    # another map, resolution or band is another entry
    assert W.field_key(w, 0.1, 3.0) != W.field_key(w, 0.1, 2.0) != W.field_key(w, 0.05, 3.0)
    other = random_world(3, size=20.0, n_rect=6, n_circ=2)
    assert W.field_key(other, 0.1, 3.0) != W.field_key(w, 0.1, 3.0)
    # a corrupt entry (flipped bytes, truncated) is rebuilt, never trusted
    data = files[0].read_bytes()
    files[0].write_bytes(data[: len(data) // 2])
    W.cached_field(w, 0.1, 3.0)
    assert built == [1]
    # off: nothing read or written
    W.set_field_cache(False)
    try:
        assert W.field_cache_dir() is None
    finally:
        W.set_field_cache(True)


def test_tampered_cache_values_are_rebuilt(tmp_path, monkeypatch):
    import nhplan.world as W
    monkeypatch.setenv("NHPLAN_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(W, "CACHE_MIN_POINTS", 10)
    w = random_world(4, size=20.0, n_rect=6, n_circ=2)
    f1 = W.cached_field(w, 0.1, 3.0)
    (path,) = (tmp_path / "fields").glob("*.field")
    data = path.read_bytes()
    # the same entry with every value 1 m larger (an entry that claims more clearance), its tag,
    # key and checksum kept
    head = len(data) - f1.values.nbytes
    tampered = np.frombuffer(data[head:], dtype=f1.values.dtype) + 1.0
    path.write_bytes(data[:head] + tampered.astype(f1.values.dtype).tobytes())
    built = []
    real = W.ClearanceField._build
    monkeypatch.setattr(W.ClearanceField, "_build", lambda self, *a: built.append(1) or real(self, *a))
    f2 = W.cached_field(w, 0.1, 3.0)
    assert built == [1] and np.array_equal(f2.values, f1.values)
    # an entry for another key under this key's name (a foreign file) is rebuilt too
    other = data.replace(W.field_key(w, 0.1, 3.0).encode(), b"0" * 64, 1)
    path.write_bytes(other)
    W.cached_field(w, 0.1, 3.0)
    assert built == [1, 1]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10 ** 6), density=st.floats(0.02, 0.7))
def test_grid_rectangles_are_exactly_the_cells(seed, density):
    # the merged rectangles' union is the union of the occupied squares, cell by cell, and they do
    # not overlap (their areas add up to the cells')
    from nhplan.world import OccupancyGrid
    occ = np.random.default_rng(seed).random((17, 23)) < density
    g = OccupancyGrid(occ, 0.5, (1.0, -2.0))
    boxes = g.rectangles()
    assert sum(b.area for b in boxes) == pytest.approx(0.25 * occ.sum(), abs=1e-9)
    u = shapely.union_all(boxes) if occ.any() else shapely.Polygon()
    ref = shapely.union_all([shapely.box(1 + 0.5 * j, -2 + 0.5 * i, 1.5 + 0.5 * j, -1.5 + 0.5 * i)
                             for i, j in zip(*np.nonzero(occ))]) if occ.any() else shapely.Polygon()
    assert u.area == pytest.approx(0.25 * occ.sum(), abs=1e-9)
    assert u.symmetric_difference(ref).area < 1e-9


def test_a_multi_part_obstacle_is_split_into_its_polygons_so_the_field_sees_every_part():
    # a wall with a slanted slot cut right through it is a MultiPolygon: kept whole, its field
    # had no rings and the fast check saw nothing there (the exact check did); split, both
    # checks agree with shapely on every probe, inside either part and in the slot
    import shapely
    from shapely import affinity
    from nhplan.collision import CollisionChecker
    slot = affinity.rotate(shapely.box(-10, -2.5, 30, 2.5), 120, origin=(0, 0))
    wall = shapely.box(0, 38, 80, 50).difference(affinity.translate(slot, 40, 38))
    assert wall.geom_type == "MultiPolygon"
    w = World((0, 0, 80, 50), [shapely.GeometryCollection([wall]), shapely.Polygon()])
    assert len(w.polygons) == 2 and all(p.geom_type == "Polygon" for p in w.polygons)
    assert sum(p.area for p in w.polygons) == pytest.approx(wall.area)
    cc = CollisionChecker(w, Vehicle.preset("point"))
    rng = np.random.default_rng(5)
    pts = np.c_[rng.uniform(0, 80, 400), rng.uniform(30, 50, 400), np.zeros(400)]
    inside = shapely.contains_xy(wall, pts[:, 0], pts[:, 1])
    assert inside.any() and (~inside).any()
    dist = shapely.distance(wall, shapely.points(pts[:, :2]))            # the point's disc: 0.5 m
    near = dist <= 0.5
    assert near.any() and (~near).any()
    assert not cc.valid(pts[near], 0.0).any() and not cc.exact_valid(pts[near]).any()
    far = (dist > 0.55) & (pts[:, 1] < 49.4) & (np.abs(pts[:, 0] - 40) < 39.4)        # (the bounds)
    assert cc.exact_valid(pts[far]).all() and cc.valid(pts[far], 0.0).all()
    with pytest.raises(TypeError, match="LineString"):
        World((0, 0, 10, 10), [shapely.LineString([(0, 0), (1, 1)])])
