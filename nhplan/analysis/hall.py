"""P. Hall bases of free Lie algebras (thesis §6.3, appendix PhilipHall.m) and the
Grayson-Grossman vector fields of Theorem 6.1.

A Lie product is an ``int`` (generator ``i``) or a pair ``(A, B)`` meaning ``[A, B]``.
The basis is an ordered list satisfying

* (PH1) the generators ``X_1 ... X_m`` are in it;
* (PH2) shorter products come first;
* (PH3) ``[B_i, B_j]`` is in it iff ``B_i, B_j`` are, ``B_i < B_j``, and either ``B_j``
  is a generator or ``B_j = [B_l, B_r]`` with ``B_l <= B_i``.

Within one length, products are ordered by (index of the left factor, index of
the right factor), which reproduces the thesis' listing B1 ... B14 exactly.
"""

from __future__ import annotations

import math


def length(w) -> int:
    """Number of generators in a Lie product."""
    return 1 if isinstance(w, int) else length(w[0]) + length(w[1])


def hall_basis(m: int, k: int) -> list:
    """The P. Hall basis on ``m`` generators of all products of length ``<= k``.

    Examples
    --------
    >>> [to_string(w) for w in hall_basis(2, 3)]
    ['X', 'Y', '[X,Y]', '[X,[X,Y]]', '[Y,[X,Y]]']
    """
    if m < 1 or k < 1:
        raise ValueError("need m >= 1 generators and length k >= 1")
    basis = list(range(m))
    index = {w: i for i, w in enumerate(basis)}
    by_len = {1: list(basis)}
    for L in range(2, k + 1):
        new = []
        for la in range(1, L):
            lb = L - la
            for a in by_len.get(la, ()):
                for b in by_len.get(lb, ()):
                    if not index[a] < index[b]:          # (PH3a)
                        continue
                    if not isinstance(b, int) and not index[b[0]] <= index[a]:   # (PH3b)
                        continue
                    new.append((a, b))
        new.sort(key=lambda w: (index[w[0]], index[w[1]]))
        by_len[L] = new
        for w in new:
            index[w] = len(basis)
            basis.append(w)
    return basis


def witt_dimension(m: int, L: int) -> int:
    """Witt's formula: the dimension of the length-``L`` part of the free Lie algebra on ``m`` generators."""
    return sum(_mobius(d) * m ** (L // d) for d in range(1, L + 1) if L % d == 0) // L


def _mobius(n: int) -> int:
    out, p = 1, 2
    while p * p <= n:
        if n % p == 0:
            n //= p
            if n % p == 0:
                return 0
            out = -out
        p += 1
    return -out if n > 1 else out


def sizes(basis) -> list[int]:
    """Number of elements of each length 1 ... max."""
    k = max(length(w) for w in basis)
    return [sum(1 for w in basis if length(w) == L) for L in range(1, k + 1)]


def to_string(w, names=None) -> str:
    """``[X,[X,Y]]``; generators named X, Y, Z, then X4, X5 ... unless ``names`` is given."""
    if isinstance(w, int):
        if names is not None:
            return names[w]
        return "XYZ"[w] if w < 3 else f"X{w + 1}"
    return f"[{to_string(w[0], names)},{to_string(w[1], names)}]"


def nested_form(w, basis) -> list[int]:
    """Indices ``i_1 ... i_l`` and the final generator of ``[B_i1, [B_i2, ... [B_il, X] ...]]`` (thesis 6.7)."""
    index = {b: i for i, b in enumerate(basis)}
    out = []
    while not isinstance(w, int):
        out.append(index[w[0]])
        w = w[1]
    out.append(w)
    return out


def grayson_grossman(k: int):
    """The two vector fields of thesis Theorem 6.1 for order ``k``.

    Returns ``(h, X1, X2, basis)``: sympy symbols ``h1 ... hn``, the fields as sympy
    column matrices, and the P. Hall basis they are built on. ``X1 = d/dh1``,
    ``X2 = d/dh2 + sum_{i >= 3} h^alpha_i / alpha_i! d/dh_i`` where ``alpha_i(j)``
    counts ``B_j`` in the nested form of ``B_i``.
    """
    import sympy as sp
    basis = hall_basis(2, k)
    n = len(basis)
    h = sp.symbols(f"h1:{n + 1}")
    X1 = sp.zeros(n, 1)
    X1[0] = 1
    X2 = sp.zeros(n, 1)
    X2[1] = 1
    for i in range(2, n):
        form = nested_form(basis[i], basis)
        alpha = [0] * n
        for j in form[:-1]:
            alpha[j] += 1
        term = sp.Integer(1)
        for j, a in enumerate(alpha):
            if a:
                term *= h[j] ** a / math.factorial(a)
        X2[i] = term
    return h, X1, X2, basis
