"""Bench-MR polygon worlds: Inkscape SVG files whose filled shapes are the obstacles.

Bench-MR (Heiden et al. 2021) reads each shape of the SVG in user units (Inkscape millimetres,
used as metres) with its group transforms applied, and negates y: a point (x, y) of the drawing
is (x, -y) in the world. The world's bounds are the drawing's viewBox in that frame. Queries come
from a JSON file beside the world, ``NAME_queries.json`` (Bench-MR's published start/goal pairs):
``{"environments": {"NAME": {"queries": [{"start": {"x", "y", "theta"}, "goal": {...}}, ...]}}}``
with theta in radians. The bounds are the drawing's viewBox, its shapes and the queries' positions,
grown by :data:`MARGIN` on every side. The parsing is ``svgelements``' (paths, arcs, transforms), not ours.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from nhplan.errors import MapError
from nhplan.spec import read_bytes

#: room (m) around the drawing and the queries: Bench-MR bounds its polygon worlds loosely, and its
#: published starts lie on the drawing's edge
MARGIN = 5.0
#: points per curved segment when a path's arcs and Béziers are flattened
CURVE_POINTS = 16


def _rings(shape):
    """The closed rings of an svgelements shape as ``(K, 2)`` arrays (user units, transformed)."""
    from svgelements import Close, Line, Move, Path
    path = Path(shape)
    rings, cur = [], []
    for seg in path:
        if isinstance(seg, Move):
            if len(cur) >= 3:
                rings.append(np.array(cur))
            cur = [(seg.end.x, seg.end.y)]
        elif isinstance(seg, (Line, Close)):
            if seg.end is not None:
                cur.append((seg.end.x, seg.end.y))
        else:
            t = np.linspace(0.0, 1.0, CURVE_POINTS + 1)[1:]
            cur += [tuple(p) for p in np.asarray(seg.npoint(t))]
    if len(cur) >= 3:
        rings.append(np.array(cur))
    return rings


def load_svg(path: str):
    """A Bench-MR SVG polygon world (see the module docstring) as a MapSpec."""
    import shapely
    from svgelements import SVG, Shape, SVGElement
    from nhplan.world import MapSpec, World, check_extent
    data = read_bytes(path, MapError)
    import io
    try:
        svg = SVG.parse(io.BytesIO(data), reify=True, ppi=25.4)   # 1 mm = 1 unit: user units kept
    except Exception as e:  # noqa: BLE001 - svgelements raises many kinds on bad XML
        raise MapError(f"not a readable SVG: {type(e).__name__}: {' '.join(str(e).split())[:120]}",
                       file=path) from None
    vb = svg.viewbox
    scale = 1.0
    if vb is not None and vb.width and svg.width:
        scale = float(svg.width) / float(vb.width)     # undo the viewport's scaling to user units
    polys = []
    for k, e in enumerate(svg.elements()):
        if not isinstance(e, Shape) or isinstance(e, SVG):
            continue
        ident = e.values.get("id") if isinstance(e, SVGElement) else None
        entry = f"shape {ident or k}"
        for ring in _rings(e):
            pts = ring / scale * (1.0, -1.0)           # Bench-MR's frame: y negated
            if not np.all(np.isfinite(pts)):
                raise MapError("has coordinates that are not finite", file=path, entry=entry)
            p = shapely.Polygon(pts)
            if not p.is_valid:
                p = p.buffer(0)
            if p.is_empty or p.area <= 0:
                continue                              # a stroke or a degenerate outline: not an obstacle
            polys.extend(getattr(p, "geoms", [p]))
    if not polys:
        raise MapError("has no filled shapes (obstacles)", file=path)
    stem = os.path.splitext(path)[0]
    side = stem + "_queries.json"
    queries = _queries(side, os.path.basename(stem)) if os.path.exists(side) else []
    pts = [np.array(p.bounds).reshape(2, 2) for p in polys] + [np.array([q.start[:2], q.goal[:2]]) for q in queries]
    if vb is not None and vb.width and vb.height:
        pts.append(np.array([[vb.x, -(vb.y + vb.height)], [vb.x + vb.width, -vb.y]], dtype=float))
    pts = np.vstack(pts)
    lo, hi = pts.min(axis=0) - MARGIN, pts.max(axis=0) + MARGIN
    bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    check_extent(bounds)
    name = os.path.basename(path)
    world = World(bounds, polys, name=name)
    return MapSpec(world, queries, None, path, "rad", sidecar=side if os.path.exists(side) else "")


def _queries(path: str, env: str):
    """Bench-MR's published queries for world ``env`` from its JSON file."""
    from nhplan.world import Query
    try:
        doc = json.loads(read_bytes(path, MapError).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise MapError(f"not valid JSON: {' '.join(str(e).split())[:100]}", file=path) from None
    envs = doc.get("environments") if isinstance(doc, dict) else None
    if not isinstance(envs, dict) or env not in envs:
        raise MapError(f"expected environments.{env}.queries", file=path)
    qs = envs[env].get("queries") if isinstance(envs[env], dict) else None
    if not isinstance(qs, list):
        raise MapError("expected a list", file=path, entry=f"environments.{env}.queries")
    out = []
    for i, q in enumerate(qs):
        entry = f"environments.{env}.queries[{i}]"
        ends = []
        for which in ("start", "goal"):
            p = q.get(which) if isinstance(q, dict) else None
            try:
                v = [float(p[k]) for k in ("x", "y", "theta")]
            except (TypeError, KeyError, ValueError):
                raise MapError("expected {x, y, theta}", file=path, entry=f"{entry}.{which}") from None
            if not all(math.isfinite(x) for x in v):
                raise MapError("expected finite numbers", file=path, entry=f"{entry}.{which}")
            ends.append(np.array(v))
        out.append(Query(f"q{i}", ends[0], ends[1], entry=entry))
    return out
