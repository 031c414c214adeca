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
    assert p.design_error > 1e-6 and p.converged       # the correction was needed, and it closed the gap


def test_rolling_sphere_kernel_compile_is_not_the_steerings_time(monkeypatch):
    # after an install numba compiles the sphere's kernels (7 s on a slow day of this VM): that
    # is outside the deadline, as a plan's warm-up is outside its clock
    import time
    import nhplan.steering.examples as E

    monkeypatch.setattr(E, "warm_up", lambda: 30.0)            # a compile that took 30 s
    p = E.steer_rolling_sphere(np.zeros(5), np.array([0.0, 0.0, 0.0, 0.1, 0.0]), deadline=time.perf_counter())
    assert p.converged and p.goal_error < 1e-8, p.notes      # the deadline moved by those 30 s


@pytest.mark.parametrize("goal", [(0, 0, 0.1, 0, 0), (0, 0, 0.3, 0.2, 0), (0.2, -0.1, 0.5, 0.4, 0.3),
                                  (0, 0, 3.0, 2.0, 0)])
def test_rolling_sphere_long_steps_reach_the_goal(goal):
    # steps that once never finished: sub-steps with bounded amplitudes, the last one corrected;
    # the end is re-checked by an independent integrator (DOP853) on the final stages
    import time
    from scipy.integrate import solve_ivp
    from nhplan.steering.examples import _fields, steer_rolling_sphere
    t0 = time.perf_counter()
    p = steer_rolling_sphere(np.zeros(5), np.array(goal, dtype=float), deadline=time.perf_counter() + 30)
    assert p.converged and p.goal_error < 1e-8, p.notes
    assert time.perf_counter() - t0 < 30
    f = _fields(p.system)
    x = p.simulate(per_stage=1)[1][-13]         # the state three sub-steps before the end
    for stage in p.stages[-12:]:
        x = solve_ivp(lambda t, y, stage=stage: f(y) @ stage.u(t, 2), (0, stage.T), x, method="DOP853",
                      rtol=1e-12, atol=1e-12).y[:, -1]
    assert np.max(np.abs(x - goal)) < 1e-8


def test_parallel_parking_alternatives_reach_the_same_place():
    # thesis Fig. 6.6: amplitude, phase and number of cycles change the manoeuvre, not the end
    from nhplan.steering.examples import parallel_parking
    paths = parallel_parking(0.5, variants=[(6.0, 0.0, 1), (8.0, 0.0, 1), (6.0, math.pi / 2, 1),
                                            (6.0, 1.0, 1), (6.0, 0.0, 2)])
    for _, p in paths:
        assert np.allclose(p.end(), [0, 0.5, 0, 0], atol=1e-9)
        t, Q, u = p.simulate()
        tr, Qr = p.reintegrate()           # the car's own kinematics, driven by the car's inputs
        assert np.abs(Qr - Q).max() < 1e-9
    # and they are different manoeuvres: the steering peaks and the reach in x differ
    shapes = {(round(np.abs(p.simulate()[1][:, 3]).max(), 3), round(np.abs(p.simulate()[1][:, 0]).max(), 3))
              for _, p in paths}
    assert len(shapes) == len(paths)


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


@pytest.mark.parametrize("system", ["car-steer", "car-steer:front", "trailers:1", "trailers:2", "trailers:3",
                                    "trailers-steer:1", "trailers-steer:2", "chained:5"])
@pytest.mark.parametrize("method", ["sinusoid", "onestep"])
def test_sinusoid_self_test(system, method):
    from nhplan.steering.check import check_sinusoid
    assert check_sinusoid(SinusoidSteering(chain_for(system), method), pairs=6, seed=7, spread=0.4) == []


def _lie_derivative_coordinates(N, steer):
    """The chained coordinates by the recursion z_(k-1) = L_g1 z_k / L_g1 z1, symbolically (sympy):
    an independent oracle for the Taylor-series maps (fast enough for N <= 2)."""
    import sympy as sp
    from nhplan.analysis.systems import trailers
    s = trailers(N, steer=steer, d=[1.0] * N)
    X = sp.Matrix(s.x)
    g1 = s.fields[0]
    th = s.x[3:] if steer else s.x[2:]
    xN = s.x[0] - sum(sp.cos(t) for t in th[1:])
    yN = s.x[1] - sum(sp.sin(t) for t in th[1:])
    z = [None] * s.n
    z[0], z[-1] = xN, yN
    Lz1 = (sp.Matrix([xN]).jacobian(X) * g1)[0]
    for k in range(s.n - 1, 1, -1):
        z[k - 1] = (sp.Matrix([z[k]]).jacobian(X) * g1)[0] / Lz1
    return sp.lambdify([s.x], z, "numpy")


@pytest.mark.parametrize("N,steer", [(1, False), (2, False), (1, True)])
def test_trailer_chain_equals_the_lie_derivative_recursion(N, steer):
    from nhplan.steering.chained import TrailerChain
    ch = TrailerChain(N, steer=steer)
    Z = _lie_derivative_coordinates(N, steer)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.r_[rng.normal(0, 2, 2), rng.uniform(-0.7, 0.7, ch.n - 2)]
        assert np.abs(ch.to_chained(q) - np.array(Z(q), dtype=float)).max() < 1e-11


@settings(max_examples=40, deadline=None)
@given(N=st.integers(1, 5), steer=st.booleans(), seed=st.integers(0, 10 ** 6))
def test_trailer_chain_round_trip_for_any_number_of_trailers(N, steer, seed):
    from nhplan.steering.chained import TrailerChain
    ch = TrailerChain(N, steer=steer)
    rng = np.random.default_rng(seed)
    yc = ch.yaw_column
    q = np.empty(ch.n)
    q[:2] = rng.normal(0, 3, 2)
    q[2:yc] = rng.uniform(-1.2, 1.2, yc - 2)
    q[yc] = rng.uniform(-0.6, 0.6)
    q[yc + 1:] = q[yc] - np.cumsum(rng.uniform(-1.2, 1.2, N))      # hitch angles up to ~69 deg
    if abs(q[-1]) >= 1.4:
        return
    z = ch.to_chained(q)
    assert np.abs(ch.from_chained(z)[0] - q).max() < 1e-9 * max(1.0, np.abs(z).max())


def test_trailer_chain_velocities_are_the_kinematics():
    # d state/dt from the complex step through the inverse map equals g1 u1 + g2 u2 with the inputs
    from nhplan.steering.chained import TrailerChain
    for steer in (False, True):
        ch = TrailerChain(3, steer=steer)
        rng = np.random.default_rng(5)
        q = np.r_[0.3, -0.2, rng.uniform(-0.4, 0.4, ch.n - 2)]
        z = ch.to_chained(q)
        v = np.array([[0.7, -1.3]])
        u = ch.inputs(q[None], z[None], v)[0]
        h = 1e-6          # central difference of the forward map along the kinematics
        dz = (ch.to_chained(q + h * ch.rhs(q, u)) - ch.to_chained(q - h * ch.rhs(q, u))) / (2 * h)
        want = np.r_[v[0], z[1:-1] * v[0, 0]]
        assert np.abs(dz - want).max() < 1e-6


def test_trailer_chain_domain():
    # states with a hitch angle at 90 deg or more are refused; every finite z, however large, is the
    # image of a state inside the domain (hitch angles -> 90 deg only as z -> infinity), so a
    # chained path never leaves the domain between its ends
    from nhplan.steering.chained import TrailerChain
    ch = TrailerChain(2)
    with pytest.raises(NhplanError, match="domain"):
        ch.to_chained(np.array([0, 0, 1.7, 0.0, 0.0]))
    rng = np.random.default_rng(11)
    Z = rng.normal(0, 1, (200, ch.n)) * np.logspace(-2, 3, 200)[:, None]
    Q = ch.from_chained(Z)
    rel = Q[:, 2:-1] - Q[:, 3:]
    assert np.all(np.abs(rel) < math.pi / 2) and np.all(np.abs(Q[:, -1]) < math.pi / 2)
    back = ch.to_chained(Q[:50])
    assert np.abs(back - Z[:50]).max() < 1e-8 * np.abs(Z[:50]).max()


def test_spectral_reintegration_agrees_with_dop853():
    ch = chain_for("trailers:2")
    p = SinusoidSteering(ch, "sinusoid").path(np.array([0, 0, 0.2, 0.1, 0.0]), np.array([3.0, 1.0, 0.1, 0.3, 0.2]))
    t, Q, u, z = p.sample()
    _, Qs = p.reintegrate("spectral")
    _, Qd = p.reintegrate("dop853")
    assert np.abs(Qs - Q).max() < 1e-9 and np.abs(Qd - Q).max() < 1e-7


def test_jets_against_known_series():
    from nhplan.steering import jets
    s = np.zeros(8)
    s[1] = 1.0                                         # the identity s
    sn, cs = jets.sincos(s)
    fact = [math.factorial(k) for k in range(8)]
    assert np.allclose(sn, [0, 1, 0, -1 / 6, 0, 1 / 120, 0, -1 / 5040])
    assert np.allclose(cs, [(-1) ** (k // 2) / fact[k] if k % 2 == 0 else 0 for k in range(8)])
    assert np.allclose(jets.atan(s), [0, 1, 0, -1 / 3, 0, 1 / 5, 0, -1 / 7])
    assert np.allclose(jets.tan(s)[:6], [0, 1, 0, 1 / 3, 0, 2 / 15])
    one_minus = np.r_[1.0, -1.0, np.zeros(6)]
    assert np.allclose(jets.div(np.r_[1.0, np.zeros(7)], one_minus), np.ones(8))   # 1/(1-s)


@pytest.mark.parametrize("m,k", [(2, 3), (3, 2)])
def test_chained_canonical_system_steered_chain_by_chain(m, k):
    # thesis eq. 6.9 / Theorem 6.5: maximally nonholonomic, every chain steered through its input pair
    from nhplan.analysis.lie import analyze
    from nhplan.analysis.systems import chained_canonical
    from nhplan.steering.examples import steer_chained_canonical
    s = chained_canonical(m, k)
    a = analyze(s, depth=k + 1)
    assert a.growth_vector[-1] == s.n
    rng = np.random.default_rng(m * 10 + k)
    q0, q1 = rng.normal(0, 1, s.n), rng.normal(0, 1, s.n)
    p = steer_chained_canonical(m, k, q0, q1)
    assert p.goal_error < 1e-8
    # each sinusoid stage drives exactly two inputs
    assert all(len(stg.terms) == 2 for stg in p.stages[1:])


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 25), st.integers(0, 10_000))
def test_chebyshev_at_is_numpys_chebval_piece_by_piece(n_pieces, seed):
    """The vectorised evaluation of piecewise series (pieces of 1-160 terms, times in, at the
    joints of and outside the pieces) against numpy's chebval applied piece by piece, the later
    piece at a joint."""
    from numpy.polynomial import chebyshev as C
    from nhplan.steering.sinusoid import chebyshev_at
    rng = np.random.default_rng(seed)
    pieces, a = [], rng.uniform(-5, 5)
    for _ in range(n_pieces):
        b = a + rng.uniform(0.01, 2.0)
        pieces.append((a, b, rng.normal(size=(int(rng.integers(1, 161)), 2))))
        a = b if rng.random() < 0.8 else b + rng.uniform(0, 0.5)        # gaps between some
    t = np.r_[rng.uniform(pieces[0][0] - 1, a + 1, 300), [p[0] for p in pieces], [p[1] for p in pieces]]
    ref = np.zeros((len(t), 2))
    for a0, b0, c in pieces:
        m = (t >= a0) & (t <= b0)
        ref[m] = C.chebval(np.clip(2 * (t[m] - a0) / (b0 - a0) - 1, -1, 1), c).T
    got = chebyshev_at(pieces, t, 2)
    assert np.abs(got - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())
