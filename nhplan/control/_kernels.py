"""The plant's integration step, compiled (numba): the same equations as
:func:`nhplan.control.plant.vehicle_rates`, for one state, so that a simulated second costs
microseconds, not the milliseconds small numpy arrays would."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _rates(Y, out, p, wheelbase, hitches, v, tan_wheel, lat):
    c, s = math.cos(Y[2]), math.sin(Y[2])
    out[0] = v * c - lat * s
    out[1] = v * s + lat * c
    out[2] = v * tan_wheel / wheelbase
    if p > 3:
        # the car's axle moves along psi at |(v, lat)|, signed like v; each trailer turns with
        # the part of the towing axle's velocity across it (vehicles.trailer_yaw_rates)
        sign = -1.0 if v < 0 else 1.0
        prev = Y[2] + math.atan2(lat, abs(v) if v != 0 else 1.0) * sign
        vel = sign * math.hypot(v, lat)
        for i in range(p - 3):
            d = prev - Y[3 + i]
            out[3 + i] = math.sin(d) * vel / hitches[i]
            vel = math.cos(d) * vel
            prev = Y[3 + i]


@njit(cache=True, nogil=True)
def advance(X, p, wheelbase, hitches, v, lat, command, max_steer, rate_step, bias, h, substeps, trace):
    """``substeps`` RK4 steps of ``h`` seconds from plant state ``X`` (in place): the pose part
    ``X[:p]`` by the kinematics, the steering angle ``X[-1]`` by the servo (towards ``command``
    within +-max_steer, at most ``rate_step`` rad per sub-step; inf: at once). ``trace[k]``
    receives the state after sub-step ``k``."""
    m = X.shape[0]
    target = min(max(command, -max_steer), max_steer)
    k1 = np.empty(p)
    k2 = np.empty(p)
    k3 = np.empty(p)
    k4 = np.empty(p)
    Y = np.empty(m)
    for k in range(substeps):
        if math.isinf(rate_step):
            X[m - 1] = target
        else:
            X[m - 1] += min(max(target - X[m - 1], -rate_step), rate_step)
        tw = math.tan(X[m - 1] + bias)
        _rates(X, k1, p, wheelbase, hitches, v, tw, lat)
        for j in range(p):
            Y[j] = X[j] + 0.5 * h * k1[j]
        _rates(Y, k2, p, wheelbase, hitches, v, tw, lat)
        for j in range(p):
            Y[j] = X[j] + 0.5 * h * k2[j]
        _rates(Y, k3, p, wheelbase, hitches, v, tw, lat)
        for j in range(p):
            Y[j] = X[j] + h * k3[j]
        _rates(Y, k4, p, wheelbase, hitches, v, tw, lat)
        for j in range(p):
            X[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        for j in range(m):
            trace[k, j] = X[j]


@njit(cache=True, inline="always")
def _predict(z, out, p, wheelbase, hitches, v, command, dt, tmp):
    """One midpoint step of the kinematics from estimate ``z`` (pose, bias) with the wheels at
    ``command + bias``."""
    tw = math.tan(command + z[p])
    _rates(z, tmp, p, wheelbase, hitches, v, tw, 0.0)
    for j in range(p):
        out[j] = z[j] + 0.5 * dt * tmp[j]
    _rates(out, tmp, p, wheelbase, hitches, v, tw, 0.0)
    for j in range(p):
        out[j] = z[j] + dt * tmp[j]
    out[p] = z[p]


@njit(cache=True, nogil=True)
def ekf_step(z, P, v, command, dt, meas, Qn, Rn, p, wheelbase, hitches):
    """One extended-Kalman-filter step for the pose and a constant steering bias ``z = (pose,
    bias)`` (in place): predict with the command held over ``dt`` (Jacobian by central
    differences of the same step), then update with a measured pose ``meas`` (``p`` values;
    yaw innovations wrapped). ``Qn (p+1,)``, ``Rn (p,)``: process and measurement variances."""
    m = p + 1
    tmp = np.empty(p)
    zp = np.empty(m)
    _predict(z, zp, p, wheelbase, hitches, v, command, dt, tmp)
    F = np.zeros((m, m))
    a = np.empty(m)
    b = np.empty(m)
    e = np.empty(m)
    for j in range(m):
        for i in range(m):
            e[i] = z[i]
        e[j] = z[j] + 1e-6
        _predict(e, a, p, wheelbase, hitches, v, command, dt, tmp)
        e[j] = z[j] - 1e-6
        _predict(e, b, p, wheelbase, hitches, v, command, dt, tmp)
        for i in range(m):
            F[i, j] = (a[i] - b[i]) / 2e-6
    P[:, :] = F @ P @ F.T
    for i in range(m):
        P[i, i] += Qn[i]
    S = P[:p, :p].copy()
    for i in range(p):
        S[i, i] += Rn[i]
    K = P[:, :p] @ np.linalg.inv(S)
    y = np.empty(p)
    for i in range(p):
        y[i] = meas[i] - zp[i]
        if i >= 2:
            y[i] = (y[i] + math.pi) % (2 * math.pi) - math.pi
    for i in range(m):
        acc = 0.0
        for j in range(p):
            acc += K[i, j] * y[j]
        z[i] = zp[i] + acc
    P[:, :] = P - K @ P[:p, :]
    P[:, :] = 0.5 * (P + P.T)
