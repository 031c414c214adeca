"""Compiled Picard iteration for the kinematics of the car with steering angle and of the car
towing trailers (:func:`nhplan.steering.chained._picard`'s inner loop).

The iteration ``Q <- q0 + h Qint rhs(Q, U)`` on Chebyshev-Lobatto nodes is the same as the numpy
one; here the right-hand side at each node is the train's compiled rates
(:func:`~nhplan.steering._kernels.train_rates`, which the train search and the driven runs
integrate with too; a car with steering angle is a train of no trailers), so an iteration costs
one small matrix product and no Python. The fixed point is unique, so both give it to the same
tolerance.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from nhplan.steering._kernels import train_rates


@njit(cache=True, nogil=True)
def _rhs(Q, U, sc, hitch, l, front, R):
    """``R[k] = rhs(Q[k], U[k])`` for every node ``k``: the state (x, y, yaw, trailer yaws) and,
    when ``sc`` >= 0, the steering angle last (column ``sc``); inputs (speed, turn rate) without
    a steering angle, (speed, steering rate) with one."""
    for k in range(Q.shape[0]):
        u1 = U[k, 0]
        if sc >= 0:
            phi = Q[k, sc]
            speed = u1 * math.cos(phi) if front else u1      # front drive: the front wheels' speed
            train_rates(Q[k, :sc], speed, math.tan(phi) / l, hitch, R[k, :sc])
            R[k, sc] = U[k, 1]
        else:
            train_rates(Q[k], u1, 0.0, hitch, R[k])
            R[k, 2] += U[k, 1]


@njit(cache=True, nogil=True)
def picard_fixed_point(q0, U, h, Qint, Q, sc, hitch, l, front, tol, iters):
    """Iterate from the nodes' states ``Q`` ``(M, n)`` (changed in place) until the largest change
    is below ``tol`` x max(1, the largest state value), at most ``iters`` times; whether it got
    there. ``sc``: the steering angle's column, last (-1: none); ``hitch`` the trailers' hitch
    lengths (none for car-steer); ``l`` the wheelbase; ``front``: front-wheel drive."""
    M, n = Q.shape
    R = np.empty((M, n))
    for _ in range(iters):
        _rhs(Q, U, sc, hitch, l, front, R)
        new = np.dot(Qint, R)
        change = 0.0
        big = 1.0
        for k in range(M):
            for j in range(n):
                x = q0[j] + h * new[k, j]
                c = abs(x - Q[k, j])
                if c > change:
                    change = c
                Q[k, j] = x
                if abs(x) > big:
                    big = abs(x)
        if change < tol * big:
            return True
    return False


@njit(cache=True, nogil=True)
def picard_runs(q0, U, h, Qint, Q, sc, hitch, l, front, tol, iters, from_start):
    """Pieces of constant inputs in turn, each from the end of the one before (the first from
    ``q0``): piece ``k`` has inputs ``U[k]`` (2,) for half its duration ``h[k]``, and its nodes'
    states ``Q[k]`` ``(M, n)`` hold its first iterate (``from_start``: the piece's start state at
    every node, set here) and get its solution (in place), as :func:`picard_fixed_point` gives
    them piece by piece. Returns how many pieces converged before the first that did not
    (``len(h)`` when all did): the caller halves that one."""
    K, M, n = Q.shape
    q = q0.copy()
    Ub = np.empty((M, 2))
    for k in range(K):
        if from_start:
            for i in range(M):
                for j in range(n):
                    Q[k, i, j] = q[j]
        for i in range(M):
            Ub[i, 0] = U[k, 0]
            Ub[i, 1] = U[k, 1]
        if not picard_fixed_point(q, Ub, h[k], Qint, Q[k], sc, hitch, l, front, tol, iters):
            return k
        for j in range(n):
            q[j] = Q[k, M - 1, j]
    return K


def warm_up():
    """Load (or compile) the kernel."""
    picard_fixed_point(np.zeros(4), np.zeros((3, 2)), 0.5, np.eye(3), np.zeros((3, 4)), 3, np.zeros(0), 1.0,
                       False, 1e-14, 2)
    picard_runs(np.zeros(4), np.zeros((1, 2)), np.full(1, 0.5), np.eye(3), np.zeros((1, 3, 4)), 3, np.zeros(0),
                1.0, False, 1e-14, 2, True)
