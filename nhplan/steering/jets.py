"""Truncated Taylor series ("jets") on numpy arrays, for the flat-output maps of the trailers.

A jet is an array ``c`` of shape ``(K + 1, ...)``: ``f(s) = sum_k c[k] s^k``, batched over the
trailing axes. Every operation is analytic (no ``abs``, no comparisons), so a complex step
through any composition gives exact derivatives.
"""

from __future__ import annotations

import numpy as np


def mul(a, b):
    """Cauchy product, truncated to the shorter order."""
    K = min(len(a), len(b))
    out = np.zeros((K,) + np.broadcast_shapes(a.shape[1:], b.shape[1:]), dtype=np.result_type(a, b))
    for k in range(K):
        out[k] = sum(a[j] * b[k - j] for j in range(k + 1))
    return out


def div(a, b):
    """``a / b`` (``b[0]`` nonzero)."""
    K = min(len(a), len(b))
    q = np.zeros((K,) + np.broadcast_shapes(a.shape[1:], b.shape[1:]), dtype=np.result_type(a, b))
    for k in range(K):
        q[k] = (a[k] - sum(b[j] * q[k - j] for j in range(1, k + 1))) / b[0]
    return q


def deriv(a):
    """``d/ds``: one order less."""
    k = np.arange(1, len(a)).reshape((-1,) + (1,) * (a.ndim - 1))
    return a[1:] * k


def integrate(da, c0):
    """The jet whose derivative is ``da`` and whose value at 0 is ``c0`` (one order more)."""
    k = np.arange(1, len(da) + 1).reshape((-1,) + (1,) * (da.ndim - 1))
    return np.concatenate([np.asarray(c0)[None], da / k])


def sincos(a):
    """``sin a``, ``cos a`` by the recurrences s' = c a', c' = -s a'."""
    s = np.zeros_like(a)
    c = np.zeros_like(a)
    s[0], c[0] = np.sin(a[0]), np.cos(a[0])
    for k in range(1, len(a)):
        s[k] = sum(j * a[j] * c[k - j] for j in range(1, k + 1)) / k
        c[k] = -sum(j * a[j] * s[k - j] for j in range(1, k + 1)) / k
    return s, c


def atan(u):
    """``arctan u`` from (atan u)' = u' / (1 + u^2)."""
    if len(u) == 1:
        return np.arctan(u)
    return integrate(div(deriv(u), one_plus(mul(u, u))[:-1]), np.arctan(u[0]))


def tan(a):
    s, c = sincos(a)
    return div(s, c)


def one_plus(u):
    out = u.copy()
    out[0] = out[0] + 1
    return out
