"""Shared fixtures: paths to bundled maps and to the test data in ``tests/data``, a writer for temporary map files,
and a seeded random world like the benchmark's."""

from __future__ import annotations

import os
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "maps"
DATA = ROOT / "tests" / "data"      # external data copied into the project (see its README)
ORACLES = DATA / "oracles"
HOSTILE = DATA / "hostile"

BUNDLED_MAPS = sorted(p.name for p in MAPS.glob("*.yaml"))

# the clearance-field cache of every test (and every nhplan the tests start) in a fresh folder,
# never the user's
os.environ["NHPLAN_CACHE_DIR"] = tempfile.mkdtemp(prefix="nhplan-test-cache-")


@pytest.fixture
def write_map(tmp_path):
    """write_map(text) -> path of a YAML file holding the (dedented) text."""
    def _write(text: str, name: str = "m.yaml") -> str:
        p = tmp_path / name
        p.write_text(textwrap.dedent(text))
        return str(p)
    return _write


def random_world(seed: int = 0, size: float = 40.0, n_rect: int = 35, n_circ: int = 15):
    """A size x size m world with rotated rectangles and circles (50 obstacles by default)."""
    import shapely
    from nhplan.geometry import rectangle_corners
    from nhplan.world import World
    rng = np.random.default_rng(seed)
    polys = []
    for _ in range(n_rect):
        c = rng.uniform(2, size - 2, 2)
        L, W = rng.uniform(0.5, 4.0, 2)
        polys.append(shapely.Polygon(rectangle_corners(np.r_[c, rng.uniform(0, np.pi)], -L / 2, L / 2, W / 2)))
    circles = [(*rng.uniform(2, size - 2, 2), rng.uniform(0.3, 1.5)) for _ in range(n_circ)]
    return World((0, 0, size, size), polys, circles, name=f"random{seed}")


@pytest.fixture(scope="session")
def world50():
    return random_world(0)
