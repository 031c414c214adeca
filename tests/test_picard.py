"""The compiled Picard iteration (nhplan.steering._picard) against the numpy one it replaces, and
against scipy's DOP853 (an integrator nobody here wrote), for the car with steering angle (rear
and front drive) and the car towing trailers (without a steering angle, and with one last, the
planner's layout)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp
from numpy.polynomial import chebyshev as C

from nhplan.steering.chained import CarSteerChain, TrailerChain, _kernel_spec, _picard

CHAINS = [CarSteerChain(2.7), CarSteerChain(2.7, front=True), TrailerChain(1, 2.0),
          TrailerChain(3, [2.5, 3.0, 2.0]), TrailerChain(1, 2.0, steer=True, wheelbase=2.5, steer_last=True),
          TrailerChain(2, [2.5, 3.0], steer=True, wheelbase=2.6, steer_last=True)]


def _start(chain, rng):
    q = np.zeros(chain.n)
    q[:2] = rng.uniform(-5, 5, 2)
    angles = getattr(chain, "angle_columns", [2])
    q[angles] = rng.uniform(-0.2, 0.2) + rng.uniform(-0.15, 0.15, len(angles))
    sc = getattr(chain, "steer_column", 3 if isinstance(chain, CarSteerChain) else None)
    if sc is not None:
        q[sc] = rng.uniform(-0.3, 0.3)
    return q


@pytest.mark.parametrize("chain", CHAINS, ids=lambda c: f"{type(c).__name__}-{c.n}")
def test_the_kinematics_have_a_compiled_form(chain):
    assert _kernel_spec(chain.rhs) is not None
    assert _kernel_spec(lambda Q, U: chain.rhs(Q, U)) is None          # anything else: numpy


def test_the_steering_angle_first_layout_keeps_the_numpy_loop():
    # the analysis systems' trailers-steer (thesis eq. 5.10: x, y, steer, yaw, ...): not the planner's
    assert _kernel_spec(TrailerChain(2, [2.5, 3.0], steer=True, wheelbase=2.6).rhs) is None


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(0, len(CHAINS) - 1), T=st.floats(0.5, 6.0))
def test_the_compiled_iteration_has_the_numpy_fixed_point(seed, k, T):
    chain = CHAINS[k]
    rng = np.random.default_rng(seed)
    q0 = _start(chain, rng)
    # speed up to about 1.5 either way; the steering rate's series at most 0.6 / T (for car-steer
    # and trailers-steer: the angle stays below 0.9 rad, away from tan's pole at 90 deg)
    coef = np.column_stack([rng.uniform(-1, 1, 4) * [1, 0.3, 0.1, 0.05], rng.uniform(-0.15, 0.15, 4) / T])
    sol, q = _picard(chain.rhs, q0, 0.0, T, coef)
    ref_sol, ref = _picard(lambda Q, U: chain.rhs(Q, U), q0, 0.0, T, coef)        # the numpy loop
    assert len(sol) == len(ref_sol)
    assert np.allclose(q, ref, rtol=0, atol=1e-11)
    # and the true kinematics by an adaptive Runge-Kutta
    rhs = lambda t, y: chain.rhs(y, C.chebval(2 * t / T - 1, coef))
    dop = solve_ivp(rhs, (0.0, T), q0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    assert np.allclose(q, dop, rtol=0, atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(0, len(CHAINS) - 1), n=st.integers(1, 12),
       iters=st.sampled_from([12, 40]), nodes=st.sampled_from([8, 20, 40]))
def test_runs_of_constant_inputs_in_one_call_are_the_pieces_one_by_one(seed, k, n, iters, nodes):
    """_picard_pieces (a run of constant-input pieces in one compiled call) gives, bit for bit,
    what _picard gives piece after piece, each from the end of the one before; with few
    iterations some pieces do not contract, and with few nodes some series do not decay, and
    both are halved the same way."""
    from nhplan.steering.chained import _picard_pieces
    chain = CHAINS[k]
    rng = np.random.default_rng(seed)
    q0 = _start(chain, rng)
    ends = np.r_[0.0, np.cumsum(rng.uniform(0.2, 4.0, n))]
    pieces = [(a, b, np.array([[rng.choice([-1.0, 1.0]), rng.uniform(-0.1, 0.1)]]))
              for a, b in zip(ends[:-1], ends[1:])]
    if n > 3:                       # a piece of varying inputs inside the run: it breaks the run
        pieces[2] = (pieces[2][0], pieces[2][1], np.array([[1.0, 0.02], [0.1, 0.01]]))
    sol, q = _picard_pieces(chain.rhs, q0, pieces, nodes=nodes, iters=iters)
    ref, r = [], q0
    for a, b, coef in pieces:
        part, r = _picard(chain.rhs, r, a, b, coef, iters=iters, nodes=nodes)
        ref += part
    assert np.array_equal(q, r)
    assert len(sol) == len(ref)
    for (a, b, c), (ra, rb, rc) in zip(sol, ref):
        assert a == ra and b == rb and np.array_equal(c, rc)


@pytest.mark.parametrize("chain", CHAINS, ids=lambda c: f"{type(c).__name__}-{c.n}")
def test_a_series_that_has_not_decayed_is_halved_until_it_has(chain):
    """Too few nodes for a piece: its converged series keeps large last terms, and the piece is
    halved until every part's series has decayed; the end is then the one many nodes give."""
    from nhplan.steering.chained import _picard_pieces, tail_small
    from nhplan.steering.sinusoid import _ops
    q0 = _start(chain, np.random.default_rng(4))
    pieces = [(0.0, 4.0, np.array([[1.0, 0.05]])), (4.0, 8.0, np.array([[1.0, -0.05]]))]
    s01, Vinv, Qint = _ops(8)
    few, q = _picard_pieces(chain.rhs, q0, pieces, nodes=8)
    many, ref = _picard_pieces(chain.rhs, q0, pieces, nodes=40)
    assert len(many) == 2 and len(few) > 2               # 40 nodes suffice for 4 m; 8 do not
    assert np.allclose(q, ref, rtol=0, atol=1e-11)
    # every accepted part has decayed: its values at its 8 nodes give the same series back
    for a, b, c in few:
        assert len(c) <= 8
        full = np.zeros((8, c.shape[1]))
        full[:len(c)] = c
        assert tail_small(full[None], C.chebval(2 * s01 - 1, full).T[None])[0]
