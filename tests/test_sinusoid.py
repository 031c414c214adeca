"""Sinusoidal steering on the chained form: the thesis' amplitude formula, exact endpoints,
feasibility by re-integrating the true kinematics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.errors import NhplanError
from nhplan.steering.chained import CarSteerChain, IdentityChain, SinusoidSteering, chain_for
from nhplan.steering.sinusoid import Stage, integrate_stage, stage_increment, steer_chained


@pytest.mark.parametrize("n", [4, 5, 6, 7, 8])
@pytest.mark.parametrize("a,b", [(0.8, 1.3), (2.0, -0.7), (6.0, 3.0)])
def test_amplitude_formula(n, a, b):
    # thesis §6.3: v1 = a sin wt, v2 = b cos kwt return z1 .. z_(k+1) and move z_(k+2) by the formula
    w = 2 * math.pi
    k = n - 2
    rng = np.random.default_rng(n)
    z0 = rng.normal(0, 1, n)
    st_ = Stage(1.0, a1=a, b=np.r_[np.zeros(k - 1), b])
    z = integrate_stage(st_, z0)[1][-1]
    assert np.allclose(z[:k + 1], z0[:k + 1], atol=1e-12)
    assert z[k + 1] - z0[k + 1] == pytest.approx(stage_increment(a, b, k, w), rel=1e-10, abs=1e-14)
    # the closed form (a / 2w)^k b / k! * 2pi / w
    assert stage_increment(a, b, k, w) == pytest.approx((a / (2 * w)) ** k * b / math.factorial(k) * 2 * math.pi / w)


def test_spectral_integration_against_quadrature():
    from scipy.integrate import solve_ivp
    st_ = Stage(1.0, a0=0.3, a1=2.0, b0=-0.2, b=np.array([0.5, -1.0, 0.7]))
    z0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5])
    ch = IdentityChain(5)
    sol = solve_ivp(lambda t, z: ch.rhs(z, st_.inputs(np.array([t]))[0]), (0, 1), z0, method="DOP853",
                    rtol=1e-13, atol=1e-13)
    assert np.allclose(integrate_stage(st_, z0)[1][-1], sol.y[:, -1], atol=1e-11)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 8), seed=st.integers(0, 10**6), method=st.sampled_from(["sinusoid", "onestep"]))
def test_goal_reached_to_1e_8(n, seed, method):
    rng = np.random.default_rng(seed)
    z0, z1 = rng.normal(0, 1, n), rng.normal(0, 1, n)
    p = steer_chained(z0, z1, method)
    assert p.goal_error < 1e-8
    t, z, v = p.sample(40)
    assert np.allclose(z[0], z0) and np.allclose(z[-1], z1, atol=1e-8)


def test_onestep_amplitude_shrinks_with_the_distance():
    # the topological property: as the goal approaches the start the whole path shrinks to it
    z0 = np.zeros(5)
    sizes = []
    for d in (1e-1, 1e-2, 1e-3, 1e-4):
        p = steer_chained(z0, d * np.array([1.0, -0.5, 0.3, 0.2, 0.7]), "onestep")
        z = p.sample(200)[1]
        sizes.append(np.abs(z).max())
    assert all(b < a for a, b in zip(sizes, sizes[1:]))
    # a1 = w d^(1/(n-1)): the excursion shrinks like d^(1/4) for n = 5
    for d, size in zip((1e-1, 1e-2, 1e-3, 1e-4), sizes):
        assert size <= 3 * d ** 0.25


@pytest.mark.parametrize("front", [False, True])
def test_car_steer_round_trip_and_domain(front):
    ch = CarSteerChain(2.7, front)
    rng = np.random.default_rng(1)
    q = np.column_stack([rng.normal(0, 3, 50), rng.normal(0, 3, 50), rng.uniform(-1.5, 1.5, 50),
                         rng.uniform(-1.2, 1.2, 50)])
    assert np.abs(ch.from_chained(ch.to_chained(q)) - q).max() < 1e-10
    with pytest.raises(NhplanError, match="domain"):
        ch.to_chained([0, 0, math.pi / 2, 0])
    with pytest.raises(NhplanError, match="domain"):
        ch.to_chained([0, 0, 0.1, -math.pi / 2])


@pytest.mark.parametrize("system", ["car-steer", "car-steer:front", "chained:4", "chained:6"])
@pytest.mark.parametrize("method", ["sinusoid", "onestep"])
def test_steered_inputs_really_drive_the_system(system, method):
    ch = chain_for(system)
    if ch.planar:
        q0, q1 = np.array([1.0, 2.0, 0.3, 0.1]), np.array([4.0, 3.0, 0.8, -0.2])
    else:
        rng = np.random.default_rng(3)
        q0, q1 = rng.normal(0, 0.5, ch.n), rng.normal(0, 0.5, ch.n)
    p = SinusoidSteering(ch, method).path(q0, q1)
    assert p.goal_error < 1e-8
    t, Q, u, z = p.sample()
    tr, Qr = p.reintegrate()
    assert np.abs(Qr - Q).max() < 1e-7        # the true kinematics, integrated, follow the samples
    assert np.allclose(Q[0], q0) and np.abs(Qr[-1] - q1).max() < 1e-7


def test_rotated_frame_keeps_world_headings_valid():
    # a start heading of 170 deg is fine: steering works in a frame rotated to the start
    ch = CarSteerChain(2.7)
    q0 = np.array([0.0, 0.0, math.radians(170), 0.0])
    q1 = np.array([-3.0, 0.5, math.radians(160), 0.0])
    p = SinusoidSteering(ch, "sinusoid").path(q0, q1)
    assert p.goal_error < 1e-9
    with pytest.raises(NhplanError, match="domain"):
        SinusoidSteering(ch, "sinusoid").path(q0, np.array([0, 0, math.radians(-80), 0.0]))


@pytest.mark.parametrize("N", [1, 2])
@pytest.mark.parametrize("method", ["sinusoid", "onestep"])
def test_trailers_through_their_chained_form(N, method):
    ch = chain_for(f"trailers:{N}")
    q0 = np.r_[1.0, 2.0, 0.3, np.full(N, 0.3)]
    q1 = np.r_[4.0, 2.5, 0.5, np.linspace(0.45, 0.35, N)]
    p = SinusoidSteering(ch, method).path(q0, q1)
    assert p.goal_error < 1e-8
    t, Q, u, z = p.sample()
    # the states come from integrating the true kinematics; their chained image must follow the
    # chained solution: a check of the Lie-derivative coordinates and of the input map
    c, s = math.cos(0.3), math.sin(0.3)
    Ql = Q.copy()
    Ql[:, 0] = c * (Q[:, 0] - 1.0) + s * (Q[:, 1] - 2.0)
    Ql[:, 1] = -s * (Q[:, 0] - 1.0) + c * (Q[:, 1] - 2.0)
    Ql[:, 2:] -= 0.3
    zz = np.array([ch.to_chained(q) for q in Ql])
    assert np.abs(zz - z).max() < 1e-7


def test_trailer_domain_is_enforced():
    ch = chain_for("trailers:1")
    with pytest.raises(NhplanError, match="hitch"):
        SinusoidSteering(ch).path(np.zeros(4), np.array([1.0, 0, 1.2, -0.5]))


def test_front_wheel_car_figure_6_4():
    # thesis Figure 6.4: (x, y, theta, phi) = (-5, 1, 0.05, 1) to (0, 0.5, 0, 0) in three stages after z1, z2
    p = SinusoidSteering(chain_for("car-steer:front"), "sinusoid").path(np.array([-5, 1, 0.05, 1.0]),
                                                                         np.array([0, 0.5, 0, 0.0]))
    assert len(p.chained.stages) == 3 and p.goal_error < 1e-9
    t, Q, u, z = p.sample()
    tr, Qr = p.reintegrate()
    assert np.abs(Qr - Q).max() < 1e-7


def test_hopper_turns_the_body_and_returns_the_leg():
    from nhplan.steering.examples import steer_hopper
    for dth in (math.radians(5), math.radians(-12), math.radians(20)):
        p = steer_hopper([0.1, 0.2, 0.0], [0.1, 0.2, dth])
        assert p.goal_error < 1e-10
        t, Q, U = p.simulate()
        assert Q[:, 1].min() > -1          # the leg never shrinks to nothing


@pytest.mark.parametrize("m", [2, 3, 4])
def test_brockett_two_step(m):
    from nhplan.steering.examples import steer_brockett
    n = m + m * (m - 1) // 2
    rng = np.random.default_rng(m)
    q0, q1 = rng.normal(0, 1, n), rng.normal(0, 1, n)
    p = steer_brockett(m, q0, q1)
    assert len(p.stages) == 2 and p.goal_error < 1e-9


def test_rolling_sphere_correction_closes_the_error():
    from nhplan.steering.examples import steer_rolling_sphere
    p = steer_rolling_sphere(np.zeros(5), np.array([0.0, 0.0, 0.0, 0.1, 0.0]))
    assert p.errors[0] > 1e-3            # the approximate design alone misses on the true system
    assert p.goal_error < 1e-6 and p.errors[-1] == pytest.approx(p.goal_error)


def test_parallel_parking_alternatives_reach_the_same_place():
    from nhplan.steering.examples import parallel_parking
    paths = parallel_parking(0.5, variants=[(6.0, 0.0, 1), (8.0, 0.0, 1), (6.0, 0.0, 2)])
    ends = [p.end() for _, p in paths]
    for e in ends:
        assert np.allclose(e, [0, 0.5, 0, 0], atol=1e-9)
    # and they are different manoeuvres
    peaks = [np.abs(p.simulate()[1][:, 3]).max() for _, p in paths]
    assert len({round(v, 3) for v in peaks}) == 3


@pytest.mark.parametrize("N", [1, 2])
def test_trailer_chained_round_trip(N):
    ch = chain_for(f"trailers:{N}")
    rng = np.random.default_rng(N)
    for _ in range(20):
        rel = rng.uniform(-0.9, 0.9, N)                  # hitch angles within the domain
        th0 = rng.uniform(-0.5, 0.5)
        yaws = th0 - np.cumsum(rel)
        if abs(yaws[-1]) >= 1.4:
            continue
        q = np.r_[rng.normal(0, 3, 2), th0, yaws]
        assert np.abs(ch.from_chained(ch.to_chained(q)) - q).max() < 1e-10


@pytest.mark.parametrize("system", ["car-steer", "car-steer:front", "trailers:1", "trailers:2", "chained:5"])
@pytest.mark.parametrize("method", ["sinusoid", "onestep"])
def test_sinusoid_self_test(system, method):
    from nhplan.steering.check import check_sinusoid
    assert check_sinusoid(SinusoidSteering(chain_for(system), method), pairs=6, seed=7, spread=0.4) == []
