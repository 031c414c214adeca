"""Step 3: shorten a feasible path by random shortcuts with the same steering method.

Two configurations on the path are joined by the steering method; when the new
local path is collision-free and cheaper (length plus ``cusp_cost`` per cusp),
it replaces the stretch between them. This removes the useless manoeuvres the
subdivision leaves behind. Seeded numpy randomness, so a seed gives one result.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nhplan.planning.chain import PathChain, cost


@dataclass
class ShortcutStats:
    attempts: int = 0
    accepted: int = 0
    length_before: float = 0.0
    length_after: float = 0.0
    cusps_before: int = 0
    cusps_after: int = 0
    stopped: str = ""


def shortcut(chain: PathChain, steering, checker, *, seed: int = 0, step: float = 0.05,
             rounds: int = 1500, patience: int = 300, cusp_cost: float = 1.0,
             local_span: float | None = None, deadline: float = math.inf) -> tuple[PathChain, ShortcutStats]:
    """Random shortcuts until ``patience`` attempts in a row fail, ``rounds`` are spent or time is up.

    A third of the attempts join two cusps a few cusps apart (or a cusp and an
    end), a third two uniformly random points of the path, and the rest points
    at most ``local_span`` apart (default 6 turning radii), which succeed more
    often among obstacles.
    """
    rng = np.random.default_rng(seed)
    span = float(local_span or 6.0 * getattr(steering, "radius", 1.0))
    st = ShortcutStats(length_before=chain.length, cusps_before=chain.cusps)
    best = cost(chain.length, chain.cusps, cusp_cost)
    fails = 0
    while True:
        if st.attempts >= rounds:
            st.stopped = f"{rounds} attempts"
            break
        if fails >= patience:
            st.stopped = f"{patience} attempts in a row without improvement"
            break
        if time.perf_counter() > deadline:
            st.stopped = "time budget"
            break
        st.attempts += 1
        L = chain.length
        if L <= 0 or len(chain) == 0:
            break
        u = rng.random()
        cusp_s = chain.cusp_positions() if u < 0.35 else ()
        if len(cusp_s):
            # join two cusps (or a cusp and an end) a few cusps apart: removes manoeuvres
            c = np.concatenate([[0.0], cusp_s, [L]])
            i = int(rng.integers(0, len(c) - 1))
            j = min(len(c) - 1, i + 1 + int(rng.integers(0, 3)))
            s0, s1 = c[i], c[j]
        elif u < 0.65:
            s0, s1 = np.sort(rng.uniform(0.0, L, 2))
        else:
            s0 = rng.uniform(0.0, L)
            s1 = min(L, s0 + rng.uniform(0.0, span))
        # snap near the ends so the start and goal themselves can be joined
        if s0 < 0.02 * L:
            s0 = 0.0
        if s1 > 0.98 * L:
            s1 = L
        if s1 - s0 < 1e-6:
            fails += 1
            continue
        a, b = chain.state(s0), chain.state(s1)
        p = steering.path(a, b)
        if p.length >= s1 - s0 - 1e-9 and p.cusps >= chain.cusps_between(s0, s1):
            fails += 1
            continue
        cand = chain.replace(s0, s1, p)
        c = cost(cand.length, cand.cusps, cusp_cost)
        if c >= best - 1e-9:
            fails += 1
            continue
        S = p.sample(step)[0]
        if not checker.valid(S, 0.0).all():
            fails += 1
            continue
        chain, best = cand, c
        st.accepted += 1
        fails = 0
    st.length_after, st.cusps_after = chain.length, chain.cusps
    return chain, st
