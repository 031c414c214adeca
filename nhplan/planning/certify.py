"""Step 4: certify a feasible path before anyone calls it solved.

Checked on the dense samples of the chain (spacing at most ``step`` in arc
length, hence in x, y):

* every sample is collision-free by the **exact** check (shapely; circles
  analytic) and inside the vehicle's limits;
* the rolling constraint holds: each chord between samples is parallel to the
  mean heading (no sideways motion; exact for arcs and straights), its
  direction matches the gear, the curvature ``|dyaw| / ds`` is at most ``1/r``,
  and a forward-only vehicle never reverses;
* the ends are the start and the goal to ``tol`` (1e-6), the pieces join to
  ``tol``, integrating each piece's controls in closed form;
* **between** samples (single-body vehicles): every body point moves at most
  ``ds + reach |dyaw|`` from one sample to the next, so the motion is free if
  the exact clearances satisfy ``c_i + c_{i+1} > ds + reach |dyaw|``; intervals
  where this cannot be shown yet are resampled finer (up to 4 levels). A path
  that passes is collision-free continuously, not only at the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nhplan.planning.holonomic import body_reach


@dataclass
class Certificate:
    ok: bool
    problems: list = field(default_factory=list)
    samples: np.ndarray | None = None
    gear: np.ndarray | None = None
    s: np.ndarray | None = None
    min_clearance: float = 0.0
    end_error: float = 0.0
    max_lateral: float = 0.0
    max_curvature: float = 0.0
    continuous: bool | None = None
    refined: int = 0


def _angle_err(a, b):
    return abs(math.remainder(float(a) - float(b), 2 * math.pi))


def certify(chain, checker, start, goal, *, radius: float, step: float = 0.05, tol: float = 1e-6,
            forward_only: bool = False) -> Certificate:
    """Check a :class:`~nhplan.planning.chain.PathChain`; see the module docstring.

    Returns
    -------
    Certificate
        ``ok`` and, when not ok, ``problems`` in words.
    """
    problems = []
    S, gear, s = chain.sample(step)
    cert = Certificate(False, problems, S, gear, s)
    if len(S) == 0:
        problems.append("the path is empty")
        return cert
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    # ends and joints, by closed-form integration of every piece from its own start
    errs = [float(np.hypot(*(chain.pieces[0].q0[:2] - start[:2]))), _angle_err(chain.pieces[0].q0[2], start[2])]
    for p, nxt in zip(chain.pieces[:-1], chain.pieces[1:]):
        e = p.end()
        errs += [float(np.hypot(*(e[:2] - nxt.q0[:2]))), _angle_err(e[2], nxt.q0[2])]
    e = chain.pieces[-1].end()
    errs += [float(np.hypot(*(e[:2] - goal[:2]))), _angle_err(e[2], goal[2])]
    cert.end_error = max(errs)
    if cert.end_error > tol:
        problems.append(f"the pieces miss the start, each other or the goal by {cert.end_error:.2e} (> {tol:g})")
    # spacing
    d = np.diff(S[:, :2], axis=0)
    chord = np.hypot(d[:, 0], d[:, 1])
    ds = np.diff(s)
    if len(chord) and chord.max() > step * (1 + 1e-9):
        problems.append(f"samples {chord.max():.3f} m apart (> {step:g})")
    # rolling constraint
    if len(chord):
        dth = np.diff(S[:, 2])
        mid = S[:-1, 2] + 0.5 * dth
        c, sn = np.cos(mid), np.sin(mid)
        lat = np.abs(-sn * d[:, 0] + c * d[:, 1])
        lon = c * d[:, 0] + sn * d[:, 1]
        cert.max_lateral = float(lat.max())
        if cert.max_lateral > tol:
            problems.append(f"sideways motion of {cert.max_lateral:.2e} m between samples (the wheels would slip)")
        moving = chord > 1e-9
        wrong = moving & (np.sign(lon) != gear[:-1])
        if wrong.any():
            k = int(np.argmax(wrong))
            problems.append(f"motion against the gear at s = {s[k]:.2f} m")
        if forward_only and (gear < 0).any():
            problems.append("a forward-only vehicle reverses")
        # |dyaw| <= ds / r, with an absolute slack for intervals of 1e-9 m and less
        over = np.abs(dth) - ds / radius * (1 + 1e-6) - 1e-9
        nz = ds > 1e-6
        kappa = np.abs(dth[nz]) / ds[nz]
        cert.max_curvature = float(kappa.max()) if kappa.size else 0.0
        if (over > 0).any():
            k = int(np.argmax(over))
            problems.append(f"curvature {abs(dth[k]) / max(ds[k], 1e-300):.4f} 1/m beyond 1/r = "
                            f"{1 / radius:.4f} at s = {s[k]:.2f} m")
        if (chord > ds + 1e-9).any():
            problems.append("a chord longer than its arc")
    # exact collision check of every sample
    ok = checker.exact_valid(S)
    if not ok.all():
        k = int(np.argmin(ok))
        problems.append(f"sample {k} (s = {s[k]:.2f} m) collides: {checker.describe_collision(S[k])}")
        cert.min_clearance = 0.0
        return cert
    clr = _Clearance(checker, S)
    cert.min_clearance = clr.min()
    if len(checker.vehicle.bodies) == 1 and len(S) > 1:
        cert.continuous, cert.refined = _swept_free(chain, checker, S, s, clr, body_reach(checker.vehicle))
        if not cert.continuous:
            problems.append("the motion between two samples could not be shown collision-free "
                            "(it grazes an obstacle within the sampling step)")
    cert.ok = not problems
    return cert


class _Clearance:
    """Exact clearances computed only where they matter.

    The fast lower bound ``lb`` (never above the exact clearance, and at most
    ``delta = sqrt(2) h + overshoot`` below it) decides most questions; the
    exact value (shapely) is computed on demand, and for every sample whose
    bound is within ``delta`` of the smallest, so that the minimum is exact.
    """

    def __init__(self, checker, S):
        self.cc, self.S = checker, S
        self.lb = np.maximum(checker.clearance_lb(S), 0.0)
        self.exact = np.full(len(S), np.nan)
        f = checker.field
        delta = math.sqrt(2) * f.h + checker.overshoot + 1e-5
        clipped = self.lb.min() + delta >= f.band - max(r for _, r in checker.bound_disks) - 2 * f.h
        self._fill(np.arange(len(S)) if clipped else np.flatnonzero(self.lb <= self.lb.min() + delta))

    def _fill(self, idx):
        idx = idx[np.isnan(self.exact[idx])]
        if len(idx):
            self.exact[idx] = self.cc.clearance(self.S[idx])

    def min(self):
        return float(np.nanmin(self.exact))

    def best(self, idx):
        """Exact where known, else the lower bound."""
        return np.where(np.isnan(self.exact[idx]), self.lb[idx], self.exact[idx])


def _swept_free(chain, checker, S, s, clr, reach, levels: int = 4, split: int = 8):
    """Prove every interval between samples free (see module docstring); refine where needed."""
    # use the arc length (not the chord) for the point travel on arcs
    ell = np.diff(s) + reach * np.abs(np.diff(S[:, 2]))
    c = clr.best(np.arange(len(S)))
    bad = np.flatnonzero(c[:-1] + c[1:] <= ell)
    if len(bad):                      # the bound was not enough: use the exact clearances there
        clr._fill(np.unique(np.concatenate([bad, bad + 1])))
        c = clr.best(np.arange(len(S)))
        bad = np.flatnonzero(c[:-1] + c[1:] <= ell)
    refined = 0
    for k in bad:
        todo = [(s[k], s[k + 1], 0)]
        while todo:
            a, b, lev = todo.pop()
            ts = np.linspace(a, b, split + 1)
            Sa = np.array([chain.state(t) for t in ts])
            refined += len(ts)
            if not checker.exact_valid(Sa).all():
                return False, refined
            ca = checker.clearance(Sa)
            dth = np.remainder(np.diff(Sa[:, 2]) + math.pi, 2 * math.pi) - math.pi
            ella = np.diff(ts) + reach * np.abs(dth)
            for j in np.flatnonzero(ca[:-1] + ca[1:] <= ella):
                if lev + 1 >= levels:
                    return False, refined
                todo.append((ts[j], ts[j + 1], lev + 1))
    return True, refined
