"""Reeds-Shepp and Dubins steering against oracles nobody here wrote: OMPL (live and
its tables), rsplan, Dubins.jl, and public test suites' published values."""

import csv
import math

import numpy as np
import pytest

from nhplan.steering import Dubins, ReedsShepp, check_steering, METHODS
from conftest import ORACLES

ob = pytest.importorskip("ompl.base")


def _rows(name):
    with open(ORACLES / name) as f:
        return list(csv.DictReader(f))


def _q(r, k):
    return [float(r[f"x{k}"]), float(r[f"y{k}"]), float(r[f"th{k}"])]


@pytest.mark.parametrize("cls,name,col", [(ReedsShepp, "reeds_shepp_lengths_ompl_rsplan.csv", "length_ompl"),
                                          (Dubins, "dubins_lengths_ompl.csv", "length_ompl")])
def test_oracle_tables(cls, name, col):
    rows = _rows(name)
    assert len(rows) == 1099
    for r in rows:
        L = cls(float(r["turning_radius"])).distance(_q(r, 0), _q(r, 1))
        ref = float(r[col])
        assert abs(L - ref) <= 1e-9 * max(1.0, ref), (r["id"], L, ref)


def test_rs_batch_equals_table():
    rows = _rows("reeds_shepp_lengths_ompl_rsplan.csv")
    for R in {float(r["turning_radius"]) for r in rows}:
        sub = [r for r in rows if float(r["turning_radius"]) == R]
        a = np.array([_q(r, 0) for r in sub])
        b = np.array([_q(r, 1) for r in sub])
        np.testing.assert_allclose(ReedsShepp(R).distance(a, b), [float(r["length_rsplan"]) for r in sub],
                                   rtol=1e-9, atol=1e-9)


def test_rs_segment_lengths_sum_like_rsplan():
    """rsplan's word may differ on ties, but its signed lengths sum to the same length."""
    for r in _rows("reeds_shepp_lengths_ompl_rsplan.csv")[::7]:
        p = ReedsShepp(float(r["turning_radius"])).path(_q(r, 0), _q(r, 1))
        ref = sum(abs(float(v)) for v in r["rsplan_signed_segment_lengths"].split(";") if v)
        assert p.length == pytest.approx(ref, rel=1e-9, abs=1e-9)


def test_dubins_words_match_dubinsjl():
    for r in _rows("dubins_words_dubinsjl.csv"):
        res = Dubins.word_lengths(r["word"], float(r["d"]), float(r["alpha"]), float(r["beta"]))
        assert (res is not None) == (r["feasible"] == "1"), r
        if res is not None:
            assert res == pytest.approx([float(r["t"]), float(r["p"]), float(r["q"])], abs=1e-9)


def test_dubins_shortest_table():
    for r in _rows("dubins_shortest_from_dubinsjl_table.csv"):
        q0 = [float(r["x0"]), float(r["y0"]), float(r["th0"])]
        q1 = [float(r["x1"]), float(r["y1"]), float(r["th1"])]
        d = Dubins(float(r["rho"]))
        assert d.distance(q0, q1) == pytest.approx(float(r["shortest_length"]), abs=1e-9)
        assert d.path(q0, q1).word.replace("+", "") in r["shortest_words"].split("|") or \
            d.path(q0, q1).length == pytest.approx(float(r["shortest_length"]), abs=1e-9)


def test_published_values():
    checked = 0
    for r in _rows("published_expected_values.csv"):
        if not r["expected_kind"].startswith("shortest_length"):
            continue
        checked += 1
        cls = Dubins if r["kind"] == "dubins" else ReedsShepp
        q0 = [float(r[k]) for k in ("x0", "y0", "th0")]
        q1 = [float(r[k]) for k in ("x1", "y1", "th1")]
        for radius in r["turning_radius"].split(","):          # "1,2,4,6": the same value for each
            L = cls(float(radius)).distance(q0, q1)
            assert L == pytest.approx(float(r["expected"].split()[0]), abs=1e-3)
            if r["ompl_2_0_1_value"]:
                assert L == pytest.approx(float(r["ompl_2_0_1_value"]), rel=1e-9)
    assert checked >= 6


def _live_pairs(seed=0, n=3000):
    rng = np.random.default_rng(seed)
    a = np.c_[rng.uniform(-20, 20, (n, 2)), rng.uniform(-7, 7, n)]          # headings beyond +-pi
    b = np.c_[rng.uniform(-20, 20, (n, 2)), rng.uniform(-7, 7, n)]
    k = n // 10
    b[:k] = a[:k]                                                           # identical poses
    b[k:2 * k] = a[k:2 * k] + rng.choice([-1, 1], (k, 3)) * 1e-9             # offsets of 1e-9
    b[2 * k:3 * k, :2] = a[2 * k:3 * k, :2]                                  # pure rotations
    b[3 * k:4 * k] = a[3 * k:4 * k] + np.c_[rng.uniform(-0.5, 0.5, (k, 2)), rng.uniform(-0.3, 0.3, k)]
    # exact ties: the mirror images and pi rotations
    b[4 * k:4 * k + 20] = np.c_[a[4 * k:4 * k + 20, :2] + [0, 1.0], a[4 * k:4 * k + 20, 2:] * 0] * [1, 1, 0]
    a[4 * k:4 * k + 20, 2] = 0
    b[4 * k + 20:4 * k + 40] = a[4 * k + 20:4 * k + 40] + [0, 0, math.pi]
    radii = rng.choice([0.5, 1.0, 2.5, 4.0], n)
    return a, b, radii


@pytest.mark.parametrize("cls,space", [(ReedsShepp, "ReedsSheppStateSpace"), (Dubins, "DubinsStateSpace")])
def test_live_against_ompl(cls, space):
    a, b, radii = _live_pairs()
    s0 = s1 = None
    for R in np.unique(radii):
        sp = getattr(ob, space)(float(R))
        s0, s1 = sp.allocState(), sp.allocState()
        idx = np.flatnonzero(radii == R)
        ours = cls(float(R)).distance(a[idx], b[idx])
        for i, L in zip(idx, ours):
            s0.setXY(a[i, 0], a[i, 1]); s0.setYaw(a[i, 2])
            s1.setXY(b[i, 0], b[i, 1]); s1.setYaw(b[i, 2])
            ref = sp.distance(s0, s1)
            assert abs(L - ref) <= 1e-9 * max(1.0, ref), (a[i], b[i], R, L, ref)


def test_broadcasting():
    rs = ReedsShepp(2.0)
    a = np.zeros(3)
    b = np.array([[1.0, 2.0, 0.3], [3.0, -1.0, 2.0]])
    assert rs.distance(a, b).shape == (2,)
    assert rs.distance(a, b)[1] == pytest.approx(rs.distance(a, b[1]))
    assert isinstance(rs.distance(a, b[0]), float)


@pytest.mark.parametrize("name", sorted(METHODS))
@pytest.mark.parametrize("radius", [0.7, 1.0, 4.0])
def test_check_steering(name, radius):
    worst = check_steering(METHODS[name](radius), n=120, seed=int(radius * 10))
    assert worst["length_vs_distance"] < 1e-9


@pytest.mark.parametrize("name", sorted(METHODS))
def test_integrated_endpoint_hits_goal(name):
    a, b, radii = _live_pairs(seed=5, n=2000)
    for i in range(len(a)):
        p = METHODS[name](float(radii[i])).path(a[i], b[i])
        e = p.end()
        tol = 1e-9
        if name == "dubins" and np.abs(b[i] - a[i]).max() < 1e-6:
            # OMPL's Dubins treats poses within 1e-6 as colocated (a straight of length d);
            # we keep its distance, so a heading offset of 1e-9 stays: allow that offset
            tol = 1e-9 + 2 * np.abs(b[i] - a[i]).max()
        assert np.hypot(*(e[:2] - b[i, :2])) < tol
        assert abs(math.remainder(e[2] - b[i, 2], 2 * math.pi)) < tol


def test_sample_contract():
    p = ReedsShepp(3.0).path([0, 0, 0.2], [12, 9, -1.0])
    S, g, s = p.sample(0.05)
    assert S.shape[1] == 3 and len(g) == len(S) == len(s)
    assert np.array_equal(S[0], [0, 0, 0.2]) and S[-1, :2].tolist() == [12, 9]
    assert s[-1] == pytest.approx(p.length)
    assert p.interpolate(0.0) == pytest.approx([0, 0, 0.2])
    assert p.interpolate(1.0) == pytest.approx([12, 9, -1.0])
    mid = p.interpolate(0.5)
    k = np.argmin(np.abs(s - p.length / 2))
    assert np.hypot(*(mid[:2] - S[k, :2])) < 0.05


def test_word_gear_not_segment_sign_confusion():
    """A pure reverse straight: one segment, reverse gear; and a sideways shift has cusps."""
    p = ReedsShepp(1.0).path([0, 0, 0], [-3, 0, 0])
    assert p.word == "S-" and p.lengths == pytest.approx([-3.0], abs=1e-12)
    S, g, s = p.sample(0.5)
    assert np.all(g == -1) and np.all(np.diff(S[:, 0]) < 0)
    side = ReedsShepp(2.0).path([0, 0, 0], [0, 1, 0])
    assert side.cusps >= 1


def test_topological_property():
    """Reeds-Shepp: as b -> a the path stays in a ball around a that shrinks to 0
    (a sideways step of delta costs about sqrt(delta)). Dubins: it does not."""
    rs, du = ReedsShepp(1.0), Dubins(1.0)
    a = np.zeros(3)
    radii_rs, radii_du = [], []
    for delta in [1e-1, 1e-2, 1e-3, 1e-4, 1e-6]:
        for b in ([0, delta, 0], [delta, delta, delta], [-delta, 0, -delta]):
            S, _, _ = rs.path(a, b).sample(delta / 4)
            radii_rs.append((delta, np.hypot(S[:, 0], S[:, 1]).max()))
        S, _, _ = du.path(a, [0, delta, 0]).sample(0.01)
        radii_du.append(np.hypot(S[:, 0], S[:, 1]).max())
    for delta, rad in radii_rs:
        assert rad <= 4 * math.sqrt(delta), (delta, rad)
    assert radii_rs[-1][1] < 1e-2
    assert min(radii_du) > 1.5   # a sideways step always needs a loop of radius ~r
    assert ReedsShepp.locally_controllable and not Dubins.locally_controllable
