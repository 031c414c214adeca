"""Lie brackets, the filtration G1 ⊂ G2 ⊂ ..., growth vector, regularity, controllability.

Brackets are symbolic (sympy), [f, g] = (dg/dx) f - (df/dx) g; they are
evaluated numerically (lambdify). Level k of the filtration is spanned by the
brackets of the P. Hall basis elements of length <= k (a basis of the free Lie
algebra, so nothing redundant is computed and nothing is missed).

Ranks at a point are numerical: singular values of the matrix of evaluated
fields, with the tolerance ``tol * sigma_max`` reported alongside the gap
between the last singular value kept and the first one dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nhplan.analysis.brockett import brockett_condition
from nhplan.analysis.hall import hall_basis, length, to_string, witt_dimension
from nhplan.analysis.rank import numerical_rank


def lie_bracket(f, g, x):
    """[f, g] = (dg/dx) f - (df/dx) g for sympy column matrices ``f``, ``g`` over states ``x``."""
    import sympy as sp
    X = sp.Matrix(x)
    return g.jacobian(X) * f - f.jacobian(X) * g


#: the most Hall-basis brackets :class:`Brackets` computes unless told otherwise (each is a
#: symbolic vector field; their cost grows with the length and the state dimension)
MAX_BRACKETS = 5000
#: the largest systems analysed (states, inputs)
MAX_STATES, MAX_INPUTS = 64, 16


def check_size(system, max_brackets: int | None = None) -> None:
    """Refuse, up front, systems whose brackets cannot finish: too many states or inputs, or more
    brackets than ``max_brackets`` before the rank could possibly be full (Witt's formula)."""
    from nhplan.errors import NhplanError
    n, m = system.n, system.m
    if n > MAX_STATES or m > MAX_INPUTS:
        raise NhplanError(f"{system.name} has {n} states and {m} inputs; nhplan analyses at most {MAX_STATES} "
                          f"states and {MAX_INPUTS} inputs", entry="system")
    cap = MAX_BRACKETS if max_brackets is None else int(max_brackets)
    total, L = 0, 0
    while total < n:          # the rank is at most the number of brackets computed
        L += 1
        total += witt_dimension(m, L) if m > 1 else (1 if L == 1 else 0)
        if m == 1 and L > 1:
            break
        if total > cap:
            raise NhplanError(f"{system.name} needs brackets up to length {L} at least ({total:,} Hall basis "
                              f"elements), more than the limit of {cap:,} (max_brackets)", entry="system")


class Brackets:
    """The brackets of a system's input fields along a P. Hall basis, computed level by level
    on demand and cached (a level is only built when a rank question needs it).

    Parameters
    ----------
    system : System
    depth : int
        Longest bracket (level of the filtration) that may be asked for.
    """

    def __init__(self, system, depth: int, max_brackets: int | None = None):
        self.system = system
        self.depth = int(depth)
        self.max_brackets = MAX_BRACKETS if max_brackets is None else int(max_brackets)
        self.words, self.labels, self.symbolic, self._funcs = [], [], [], []
        self._cache = {i: system.fields[i] for i in range(system.m)}
        self.built = 0
        self.levels = np.zeros(0, dtype=int)

    def ensure(self, level: int) -> None:
        """Compute the brackets of every length up to ``level``."""
        import sympy as sp
        s = self.system
        level = min(int(level), self.depth)
        if level <= self.built:
            return
        total = sum(witt_dimension(s.m, L) for L in range(1, level + 1)) if s.m > 1 else 1
        if total > self.max_brackets:
            have = len(self.words)
            from nhplan.errors import NhplanError
            raise NhplanError(f"brackets up to length {level} are {total:,} Hall basis elements ({have:,} computed "
                              f"so far), more than the limit of {self.max_brackets:,} (max_brackets); raise it or "
                              f"lower the depth", entry="max_brackets")
        basis = hall_basis(s.m, level) if s.m > 1 else [0]
        names = ["g%d" % (i + 1) for i in range(s.m)]
        for L in range(self.built + 1, level + 1):
            new = [w for w in basis if length(w) == L]
            exprs = []
            for w in new:
                if w not in self._cache:
                    self._cache[w] = lie_bracket(self._cache[w[0]], self._cache[w[1]], s.x)
                exprs.append(self._cache[w])
            self.words += new
            self.labels += [to_string(w, names) for w in new]
            self.symbolic += exprs
            flat = [e for col in exprs for e in col]
            self._funcs.append((len(new), sp.lambdify([s.x], flat, modules="numpy", cse=True) if new else None))
        self.built = level
        self.levels = np.array([length(w) for w in self.words])

    def evaluate(self, point, level: int | None = None) -> np.ndarray:
        """``(n, N)``: every bracket field of length ``<= level`` at ``point``."""
        self.ensure(level or self.depth)
        n = self.system.n
        p = np.asarray(point, dtype=float)
        cols = []
        for k, (count, f) in enumerate(self._funcs[: (level or self.depth)]):
            if count:
                cols.append(np.array([float(v) for v in f(p)]).reshape(count, n).T)
        return np.hstack(cols) if cols else np.zeros((n, 0))


def symbolic_growth(br: Brackets, max_level: int | None = None) -> list[int]:
    """Generic ranks of G1, G2, ... computed symbolically (sympy, with simplification as the
    zero test). Exact where sympy decides zero correctly; slow beyond a few states, so it is
    only run on request (``nhplan analyze --symbolic``)."""
    import sympy as sp
    n = br.system.n
    out = []
    for k in range(1, (max_level or br.depth) + 1):
        br.ensure(k)
        cols = [br.symbolic[i] for i in range(len(br.words)) if br.levels[i] <= k]
        M = sp.Matrix.hstack(*cols)
        r = M.rank(iszerofunc=lambda e: sp.simplify(e) == 0, simplify=True)
        out.append(int(r))
        if r == n:
            break
    return out


@dataclass
class Filtration:
    """Ranks of G1 ⊂ G2 ⊂ ... at one point."""

    point: np.ndarray
    ranks: list
    spanning: list = field(default_factory=list)     # labels of brackets that raised the rank
    gaps: list = field(default_factory=list)          # (kept, dropped) singular values per level
    tol: float = 1e-8
    finite: bool = True


def filtration(br: Brackets, point, tol: float = 1e-8) -> Filtration:
    """Ranks of each level at ``point``, and a choice of brackets spanning the increments."""
    ranks, gaps, spanning = [], [], []
    basis_cols = []
    for k in range(1, br.depth + 1):
        M = br.evaluate(point, k)
        if not np.all(np.isfinite(M)):
            return Filtration(np.asarray(point, dtype=float), [], [], [], tol, False)
        cols = np.flatnonzero(br.levels[: M.shape[1]] <= k)
        r, _, kept, dropped = numerical_rank(M[:, cols], tol)
        ranks.append(r)
        gaps.append((kept, dropped))
        # greedy: brackets of this level that add a direction
        for c in np.flatnonzero(br.levels == k):
            trial = basis_cols + [c]
            if numerical_rank(M[:, trial], tol)[0] == len(trial):
                basis_cols = trial
                spanning.append(br.labels[c])
        if r == br.system.n:
            break
    return Filtration(np.asarray(point, dtype=float), ranks, spanning, gaps, tol)


@dataclass
class Analysis:
    """What :func:`analyze` found. See the fields; ``to_json`` gives the CLI's keys."""

    system: object
    point: np.ndarray
    depth: int
    growth_vector: list
    relative_growth_vector: list
    degree_of_nonholonomy: int | None
    controllable: bool
    regular: bool
    regular_reason: str
    generic_growth_vector: list
    spanning: list
    tol: float
    gaps: list
    brockett: dict
    notes: list
    time_s: float = 0.0
    symbolic_growth_vector: list | None = None

    def to_json(self) -> dict:
        s = self.system
        return {
            "system": s.name, "description": s.description, "n": s.n, "m": s.m,
            "state_names": list(s.state_names), "input_names": list(s.input_names),
            "point": [float(v) for v in self.point], "angle_unit": "rad", "depth": self.depth,
            "growth_vector": self.growth_vector, "relative_growth_vector": self.relative_growth_vector,
            "degree_of_nonholonomy": self.degree_of_nonholonomy,
            "degree_convention": "bracket levels beyond the inputs (Murray 1990); texts that count the "
                                 "inputs' level too give one more",
            "controllable": self.controllable, "regular": self.regular, "regular_reason": self.regular_reason,
            "generic_growth_vector": self.generic_growth_vector, "spanning_brackets": self.spanning,
            "rank_tolerance": self.tol,
            "singular_value_gaps": [[_num(a), _num(b)] for a, b in self.gaps],
            "brockett": self.brockett, "notes": self.notes, "time_s": self.time_s,
            "symbolic_growth_vector": self.symbolic_growth_vector,
        }


def _num(v):
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


def analyze(system, point=None, depth: int | None = None, tol: float = 1e-8, seed: int = 0,
            perturbations: int = 8, radius: float = 1e-3, symbolic: bool = False,
            max_brackets: int | None = None) -> Analysis:
    """Controllability analysis of ``system`` at ``point`` (default: the system's regular point).

    Parameters
    ----------
    depth : int, optional
        Longest bracket; default ``n - m + 1`` (enough when every level adds a direction).
    tol : float
        Relative singular-value threshold for ranks.
    perturbations, radius :
        Regularity test: the growth vector must be the same at this many random
        points within ``radius`` (each coordinate) of ``point``.
    symbolic : bool
        Also compute the generic growth vector symbolically (:func:`symbolic_growth`).
    max_brackets : int, optional
        Refuse (an :class:`~nhplan.errors.NhplanError`) to compute more Hall-basis brackets than
        this (default :data:`MAX_BRACKETS`); checked up front and before each level.

    Examples
    --------
    >>> from nhplan.analysis import get_system
    >>> a = analyze(get_system("car-steer"))
    >>> a.growth_vector, a.degree_of_nonholonomy, a.brockett["verdict"]
    ([2, 3, 4], 2, 'fails')
    """
    import time
    t0 = time.perf_counter()
    n, m = system.n, system.m
    depth = int(depth or max(1, n - m + 1))
    p = np.asarray(point if point is not None else system.point, dtype=float)
    if p.shape != (n,):
        from nhplan.errors import NhplanError
        raise NhplanError(f"expected {n} numbers ({', '.join(system.state_names)}), got {p.size}", entry="point")
    check_size(system, max_brackets)
    br = Brackets(system, depth, max_brackets)
    f0 = filtration(br, p, tol)
    notes = list(system.notes)
    if not f0.finite:
        notes.append("the vector fields are undefined at this point (a singularity of the model)")
    ranks = f0.ranks
    rng = np.random.default_rng(seed)
    near = [filtration(br, p + rng.uniform(-radius, radius, n), tol).ranks for _ in range(perturbations)]
    regular = f0.finite and all(r == ranks for r in near)
    if regular:
        why = f"the ranks are the same at {perturbations} random points within {radius:g} of it"
    else:
        higher = [r for r in near if r != ranks]
        why = (f"the ranks differ nearby (here {ranks}, nearby e.g. {higher[0] if higher else '?'}): a singular "
               f"configuration, where more bracket levels can be needed")
    # generic: the largest ranks over random points
    generic = []
    gen_pts = [np.where(np.isin(np.arange(n), system.angle_states), rng.uniform(-0.6, 0.6, n),
                        rng.uniform(-1, 1, n)) for _ in range(5)]
    for q in gen_pts:
        generic = _max_ranks(generic, filtration(br, q, tol).ranks)
    full = bool(ranks) and ranks[-1] == n
    degree = len(ranks) - 1 if full else None
    if not full:
        notes.append(f"rank {ranks[-1] if ranks else 0} < {n} after brackets of length {depth}: not shown "
                     f"controllable at this point (try a larger --depth)")
    rel = [ranks[0]] + [b - a for a, b in zip(ranks[:-1], ranks[1:])] if ranks else []
    bro = brockett_condition(system, p, tol)
    out = Analysis(system, p, depth, ranks, rel, degree, full, regular, why, generic, f0.spanning, tol, f0.gaps,
                   bro, notes, time.perf_counter() - t0)
    if symbolic:
        out.symbolic_growth_vector = symbolic_growth(br)
        out.time_s = time.perf_counter() - t0
    return out


def _max_ranks(a, b):
    L = max(len(a), len(b))
    a = a + [a[-1]] * (L - len(a)) if a else [0] * L
    b = b + [b[-1]] * (L - len(b)) if b else [0] * L
    out = [max(x, y) for x, y in zip(a, b)]
    # stop the list at the first level reaching its final value
    while len(out) > 1 and out[-1] == out[-2]:
        out.pop()
    return out
