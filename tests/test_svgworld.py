"""Bench-MR polygon worlds (SVG): obstacles with their group transforms, Bench-MR's frame (y
negated), the published queries, bad files."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as hst

from conftest import DATA
from nhplan.errors import NhplanError
from nhplan.world import load_map

WORLD = DATA / "benchmr" / "parking1.svg"


def test_the_bench_mr_world_loads_in_its_frame():
    spec = load_map(WORLD)
    w = spec.world
    assert len(w.polygons) == 13
    lo = np.min([p.bounds[:2] for p in w.polygons], axis=0)
    hi = np.max([p.bounds[2:] for p in w.polygons], axis=0)
    # the drawing is 18.66 x 14.41 user units; y negated puts it below the x axis
    assert -0.01 <= lo[0] and hi[0] <= 18.66 and -14.42 <= lo[1] and hi[1] <= 0.01
    # the bounds hold the drawing and the queries, with room
    assert w.bounds[0] <= -4.9 and w.bounds[2] >= 23.6 and w.bounds[1] <= -19.4 and w.bounds[3] >= 4.9


def test_a_vertex_is_where_the_raw_svg_and_its_group_translate_put_it():
    """Independent of svgelements: the first absolute point of path815 plus the layer's translate,
    y negated."""
    root = ET.parse(WORLD).getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    g = root.find("s:g", ns)
    tx, ty = map(float, re.match(r"translate\(([-\d.]+),([-\d.]+)\)", g.get("transform")).groups())
    d = next(p for p in g.findall("s:path", ns) if p.get("id") == "path815").get("d")
    x, y = map(float, re.match(r"m ([-\d.]+),([-\d.]+)", d).groups())
    expect = shapely.Point(x + tx, -(y + ty))
    spec = load_map(WORLD)
    assert min(p.exterior.distance(expect) for p in spec.world.polygons) < 1e-9


def test_the_published_queries_come_from_the_json_beside_the_world():
    import json
    spec = load_map(WORLD)
    doc = json.loads((DATA / "benchmr" / "parking1_queries.json").read_text())
    pub = doc["environments"]["parking1"]["queries"]
    assert [q.name for q in spec.queries] == [f"q{i}" for i in range(len(pub))]
    for q, p in zip(spec.queries, pub):
        assert np.allclose(q.start, [p["start"]["x"], p["start"]["y"], p["start"]["theta"]])
        assert np.allclose(q.goal, [p["goal"]["x"], p["goal"]["y"], p["goal"]["theta"]])


def test_a_query_of_ones_own_in_the_aisle_is_planned_and_certified():
    from nhplan.planning import plan
    spec = load_map(WORLD)
    veh = spec.default_vehicle()
    r = plan(spec.world, veh, np.array([2.0, -7.5, 0.0]), np.array([16.0, -7.2, 0.0]), seed=0, time_limit=5)
    assert r.solved and r.metrics["length"] >= 14.0


def _svg(shapes: str, tx: float, ty: float, w: float = 40, h: float = 30) -> str:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}mm" height="{h}mm" viewBox="0 0 {w} {h}">'
            f'<g transform="translate({tx},{ty})">{shapes}</g></svg>')


@given(hst.lists(hst.tuples(hst.floats(1, 30), hst.floats(1, 20), hst.floats(0.5, 8), hst.floats(0.5, 8),
                            hst.booleans()), min_size=1, max_size=6),
       hst.floats(-5, 5), hst.floats(-5, 5))
@settings(max_examples=40, deadline=None)
def test_rectangles_drawn_as_rects_or_relative_paths_land_where_bench_mr_puts_them(tmp_path_factory, rects, tx, ty):
    parts = []
    for x, y, w, h, as_path in rects:
        parts.append(f'<path d="m {x},{y} h {w} v {h} h {-w} z" />' if as_path
                     else f'<rect x="{x}" y="{y}" width="{w}" height="{h}" />')
    p = tmp_path_factory.mktemp("svg") / "world.svg"
    p.write_text(_svg("".join(parts), tx, ty))
    spec = load_map(p)
    want = shapely.union_all([shapely.box(x + tx, -(y + h + ty), x + w + tx, -(y + ty)) for x, y, w, h, _ in rects])
    got = shapely.union_all(spec.world.polygons)
    assert got.symmetric_difference(want).area < 1e-6 * max(1.0, want.area)


@pytest.mark.parametrize("text, says", [
    ("this is not xml <", "not a readable SVG"),
    ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"></svg>', "no filled shapes"),
    ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1e300 10"><rect x="0" y="0" width="1e300" height="2"/></svg>',
     "coordinates"),
])
def test_bad_svg_files_are_one_line(tmp_path, text, says):
    p = tmp_path / "bad.svg"
    p.write_text(text)
    with pytest.raises(NhplanError) as e:
        load_map(p)
    assert says in e.value.line() and str(p) in e.value.line() and "\n" not in e.value.line()


@pytest.mark.parametrize("doc, says", [
    ("{not json", "not valid JSON"),
    ('{"environments": {}}', "expected environments.bad.queries"),
    ('{"environments": {"bad": {"queries": [{"start": {"x": 1, "y": 2}, "goal": {"x": 1, "y": 2, "theta": 0}}]}}}',
     "queries[0].start"),
    ('{"environments": {"bad": {"queries": [{"start": {"x": 1, "y": 2, "theta": "NaN"}, '
     '"goal": {"x": 1, "y": 2, "theta": 0}}]}}}', "finite"),
])
def test_bad_query_files_name_the_file_and_entry(tmp_path, doc, says):
    p = tmp_path / "bad.svg"
    p.write_text(_svg('<rect x="1" y="1" width="2" height="2"/>', 0, 0))
    (tmp_path / "bad_queries.json").write_text(doc)
    with pytest.raises(NhplanError) as e:
        load_map(p)
    assert says in e.value.line() and "bad_queries.json" in e.value.line()
