"""Time-varying point stabilisation: where Brockett's condition fails, these laws converge."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.control.stabilize import homogeneous_law, stabilize
from nhplan.errors import NhplanError

STARTS = np.random.default_rng(2026).uniform(-1, 1, (20, 5))


def _start(system, u):
    if system == "car":                        # within 1 m and 30 deg
        return [u[0], u[1], math.radians(30) * u[2]]
    if system == "car-steer":
        return [u[0], u[1], math.radians(30) * u[2], math.radians(15) * u[3]]
    return list(u[:int(system.split(":")[1])])


@pytest.mark.parametrize("system", ["chained:3", "car"])
def test_homogeneous_law_reaches_the_origin_from_20_starts(system):
    rates = []
    for u in STARTS:
        r = stabilize(system, _start(system, u), time=30.0)
        assert r.law == "homogeneous" and r.reached, (u, r.distance[-1])
        assert r.distance[-1] < 1e-5
        rates.append(r.rate)
    assert min(rates) > 0.3                    # exponential, not the t^-1/2 of smooth feedback


@pytest.mark.parametrize("system", ["chained:3", "chained:4", "chained:5", "car", "car-steer"])
def test_sampled_law_reaches_the_origin(system):
    for u in STARTS[:6]:
        r = stabilize(system, _start(system, u), law="sampled", time=12.0)
        assert r.reached and r.time_to_tolerance <= 8.0 + 1e-9, (u, r.distance[-1])


@pytest.mark.parametrize("system", ["chained:3", "car", "car-steer"])
def test_brocketts_verdict_is_shown_beside_it(system):
    r = stabilize(system, _start(system, STARTS[0]), time=10.0)
    assert r.brockett == "fails" and "Corollary 5.5.2" in r.brockett_reason
    assert "no continuous static feedback" in r.headline()


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 20), st.lists(st.floats(-2, 2), min_size=3, max_size=3), st.floats(0.1, 5))
def test_the_law_is_homogeneous_of_degree_one(t, z, lam):
    """v(t, delta_lam z) = lam v(t, z) with delta_lam z = (lam z1, lam z2, lam^2 z3): what makes
    the closed loop's convergence exponential (M'Closkey & Murray)."""
    law = homogeneous_law()
    z = np.array(z)
    if np.abs(z).max() < 1e-6:
        return
    scaled = np.array([lam * z[0], lam * z[1], lam * lam * z[2]])
    assert np.allclose(law(t, scaled), lam * law(t, z), rtol=1e-9, atol=1e-12)


def test_the_wrong_sign_diverges():
    """The sign of the sin term matters in our convention (z3' = z2 v1): flipped, it pushes out."""
    law = homogeneous_law(b=-4.0)
    from scipy.integrate import solve_ivp
    sol = solve_ivp(lambda t, z: [*(v := law(t, z)), z[1] * v[0]], (0, 20), [0.3, -0.2, 0.5], rtol=1e-9)
    assert np.abs(sol.y[:, -1]).max() > 1.0


@pytest.mark.parametrize("kwargs, entry", [
    (dict(system="chained:3", start=[1, 2]), "start"),
    (dict(system="chained:9", start=[0] * 9), "system"),
    (dict(system="truck", start=[0, 0, 0]), "system"),
    (dict(system="chained:4", start=[0.1] * 4, law="homogeneous"), "law"),
    (dict(system="car", start=[0, 0, 0], law="pomet"), "law"),
    (dict(system="car", start=[0, 0, 2.0]), "start"),
    (dict(system="car", start=[0, 0, 0.1], time=-1.0), "time"),
])
def test_bad_requests_name_the_argument(kwargs, entry):
    with pytest.raises(NhplanError) as e:
        stabilize(kwargs.pop("system"), kwargs.pop("start"), **kwargs)
    assert e.value.entry == entry


def test_json_and_figure(tmp_path):
    r = stabilize("car", [0.5, 0.3, 0.2], time=20.0)
    d = r.to_json()
    assert d["format"] == "nhplan-stabilize/1" and d["reached"] and d["brockett"]["verdict"] == "fails"
    assert len(d["t"]) == len(d["states"]) == len(d["inputs"])
    from nhplan.plotting import save_figure
    save_figure(r.plot(), tmp_path / "s.png")
    assert (tmp_path / "s.png").stat().st_size > 10_000
