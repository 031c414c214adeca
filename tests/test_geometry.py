"""Angles, frames and the disk cover of a footprint rectangle (property-based)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.geometry import from_local, rectangle_disk_cover, to_local, wrap_angle


@given(st.floats(-1e6, 1e6))
def test_wrap_angle(a):
    w = float(wrap_angle(a))
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-6)


@given(st.lists(st.floats(-100, 100), min_size=3, max_size=3), st.lists(st.floats(-100, 100), min_size=3, max_size=3))
def test_local_roundtrip(p, o):
    back = from_local(to_local(np.array(p), o), o)
    assert back == pytest.approx(np.array(p), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(length=st.floats(0.2, 12.0), half_width=st.floats(0.1, 1.5), rear=st.floats(0.0, 1.0),
       overshoot=st.floats(0.02, 0.2))
def test_disk_cover_covers_and_stays_close(length, half_width, rear, overshoot):
    xb, xf = -rear * length, length - rear * length
    dx, dy, r = rectangle_disk_cover(xb, xf, half_width, overshoot)
    rng = np.random.default_rng(0)
    # (1) covers: random points of the rectangle (and its corners) lie in some disk
    px = np.r_[rng.uniform(xb, xf, 4000), xb, xb, xf, xf]
    py = np.r_[rng.uniform(-half_width, half_width, 4000), -half_width, half_width, -half_width, half_width]
    inside = ((px[:, None] - dx) ** 2 + (py[:, None] - dy) ** 2 <= (r * (1 + 1e-9)) ** 2).any(axis=1)
    assert inside.all()
    # (2) close: every point of every disk is within `overshoot` of the rectangle
    a = np.linspace(0, 2 * np.pi, 720)
    bx = dx[:, None] + r[:, None] * np.cos(a)
    by = dy[:, None] + r[:, None] * np.sin(a)
    ox = np.maximum(np.maximum(xb - bx, bx - xf), 0)
    oy = np.maximum(np.abs(by) - half_width, 0)
    assert np.hypot(ox, oy).max() <= overshoot * (1 + 1e-9)
