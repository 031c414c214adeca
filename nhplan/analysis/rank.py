"""Numerical rank with its evidence: the one linear-algebra question both the Lie-algebra
analysis (:mod:`nhplan.analysis.lie`) and Brockett's test (:mod:`nhplan.analysis.brockett`) ask."""

from __future__ import annotations

import math

import numpy as np


def numerical_rank(M: np.ndarray, tol: float = 1e-8) -> tuple[int, float, float, float]:
    """(rank, threshold, smallest kept singular value, largest dropped) of ``M``.

    Singular values above ``tol`` times the largest count; the two values either side of the
    threshold say how clear the decision was.

    >>> numerical_rank(np.array([[1.0, 0.0], [0.0, 1e-12]]))[0]
    1
    """
    if M.size == 0:
        return 0, 0.0, math.nan, math.nan
    s = np.linalg.svd(M, compute_uv=False)
    thr = tol * max(s[0], 1e-300)
    r = int(np.sum(s > thr))
    return r, float(thr), float(s[r - 1]) if r else math.nan, float(s[r]) if r < len(s) else 0.0
