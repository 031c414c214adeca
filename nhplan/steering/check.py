"""``check_steering``: the self-test every steering method passes (in the spirit of
OMPL's ``StateSpace::sanityChecks``)."""

from __future__ import annotations

import math

import numpy as np


def _integrate(q0, kinds, lengths, r, n_per_m=400):
    """Integrate the car's kinematics (RK4) with the controls of each segment:
    speed = gear, turn rate = gear * curvature. Independent of the closed form."""
    x = np.array(q0[:3], dtype=float)
    out = [x.copy()]
    for k, l in zip(kinds, lengths):
        n = max(4, int(abs(l) * n_per_m))
        h = abs(l) / n
        v = math.copysign(1.0, l)
        w = v * ({"L": 1.0, "S": 0.0, "R": -1.0}[k]) / r
        f = lambda s: np.array([v * math.cos(s[2]), v * math.sin(s[2]), w])
        for _ in range(n):
            k1 = f(x); k2 = f(x + h / 2 * k1); k3 = f(x + h / 2 * k2); k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x.copy())
    return np.array(out)


def check_steering(steer, n: int = 200, seed: int = 0, step: float = 0.05, extent: float = 10.0) -> dict:
    """Run the steering contract on ``n`` random pairs; raise AssertionError on the first breach.

    Checks: d(a, a) = 0; path(a, b) starts at a and ends at b; integrating the
    segments' controls reproduces the samples and the goal; curvature <= 1/r;
    the gear matches the motion (no sideways slip); distance = path length;
    samples at most ``step`` apart; forward-only methods never reverse.

    Returns a dict of the worst errors seen.
    """
    rng = np.random.default_rng(seed)
    r = steer.radius
    worst = {"endpoint": 0.0, "integration": 0.0, "curvature_excess": 0.0, "length_vs_distance": 0.0,
             "max_spacing": 0.0}
    for i in range(n):
        a = np.r_[rng.uniform(-extent, extent, 2), rng.uniform(-2 * np.pi, 2 * np.pi)]
        b = np.r_[rng.uniform(-extent, extent, 2), rng.uniform(-2 * np.pi, 2 * np.pi)]
        if i % 10 == 0:
            b = a + np.r_[rng.normal(0, 1e-3, 2), rng.normal(0, 1e-3)]  # near pairs
        assert steer.distance(a, a) < 1e-9, f"distance(a, a) = {steer.distance(a, a)} for a = {a}"
        p = steer.path(a, b)
        d = steer.distance(a, b)
        assert abs(p.length - d) <= 1e-9 * max(1.0, d), f"path length {p.length} != distance {d}"
        worst["length_vs_distance"] = max(worst["length_vs_distance"], abs(p.length - d))
        S, g, s = p.sample(step)
        assert np.array_equal(S[0], a[:3]), "first sample is not q0"
        assert np.allclose(S[-1, :2], b[:2], atol=0, rtol=0), "last sample is not q1"
        assert abs(math.remainder(S[-1, 2] - b[2], 2 * math.pi)) < 1e-12
        if not steer.reversible:
            assert np.all(p.lengths >= 0) and np.all(g > 0), "a forward-only method reversed"
        # integrate the controls: the samples' segment ends and the goal must agree
        ends = _integrate(a, p.kinds, p.lengths, r)
        err = np.hypot(*(ends[-1, :2] - b[:2])) + abs(math.remainder(ends[-1, 2] - b[2], 2 * math.pi))
        assert err < 1e-7, f"integrated end misses the goal by {err}"
        worst["integration"] = max(worst["integration"], err)
        # closed-form samples near each integrated segment end
        idx = np.searchsorted(s, np.cumsum(np.abs(p.lengths)) - 1e-9)
        idx = np.minimum(idx, len(s) - 1)
        e2 = np.abs(S[idx, :2] - ends[1:, :2]).max() if len(idx) else 0.0
        assert e2 < 1e-7, f"samples and integration disagree by {e2}"
        # closed-form endpoint before snapping
        worst["endpoint"] = max(worst["endpoint"], float(np.abs(p.interpolate(1.0 - 1e-15)[:2] - b[:2]).max()))
        ds = np.hypot(np.diff(S[:, 0]), np.diff(S[:, 1]))
        assert np.all(ds <= step + 1e-12), f"samples {ds.max()} apart, more than step {step}"
        worst["max_spacing"] = max(worst["max_spacing"], float(ds.max(initial=0)))
        # curvature and gear from the samples alone
        arc = np.diff(s)
        dth = np.diff(S[:, 2])
        moving = arc > 1e-9
        if np.any(moving):
            kappa = np.abs(dth[moving]) / arc[moving]
            excess = float(kappa.max() - 1.0 / r)
            assert excess < 1e-6, f"curvature {kappa.max()} above 1/r = {1 / r}"
            worst["curvature_excess"] = max(worst["curvature_excess"], excess)
            mid = 0.5 * (S[1:, 2] + S[:-1, 2])
            dx, dy = np.diff(S[:, 0]), np.diff(S[:, 1])
            along = (np.cos(mid) * dx + np.sin(mid) * dy)[moving]
            side = (-np.sin(mid) * dx + np.cos(mid) * dy)[moving]
            assert np.all(np.sign(along) == g[:-1][moving]), "the gear does not match the motion"
            assert np.all(np.abs(side) <= 1e-9 + 1e-6 * arc[moving]), "sideways motion in the samples"
    return worst


def check_sinusoid(steering, pairs: int = 20, seed: int = 0, spread: float = 0.6) -> list[str]:
    """The self-test of a sinusoidal steering method (the counterpart of :func:`check_steering`):
    on random pairs inside the chained form's domain, the path starts at the start, the final
    error is below 1e-8, and re-integrating the true vector fields with the returned inputs
    reproduces the samples to 1e-6 (open-loop integration of a
    reversing trailer amplifies the integrator's own error; a wrong input is off by far more). Pairs whose path leaves the domain (a clear error) are
    skipped, at most half of them. Returns the problems found (empty when all pass)."""
    import numpy as np
    rng = np.random.default_rng(seed)
    chain = steering.chain
    n = chain.n
    problems = []
    skipped = 0
    for k in range(pairs):
        if getattr(chain, "planar", False):
            q0 = _random_planar(chain, rng, spread)
            q1 = _random_planar(chain, rng, spread)
            q1[:2] = q0[:2] + rng.normal(0, 2, 2)
            q1[chain.yaw_column:] += q0[chain.yaw_column] - q1[chain.yaw_column] + rng.uniform(-spread, spread)
        else:
            q0, q1 = rng.normal(0, 1, n), rng.normal(0, 1, n)
        from nhplan.errors import NhplanError
        try:
            p = steering.path(q0, q1)
            t, Q, u, z = p.sample()
        except NhplanError:
            skipped += 1          # the pair (or the path between) leaves the chained form's domain
            continue
        if not np.allclose(Q[0], q0, atol=1e-9):
            problems.append(f"pair {k}: the path does not start at the start")
        if not p.goal_error < 1e-8:
            problems.append(f"pair {k}: final error {p.goal_error:.2e}")
        tr, Qr = p.reintegrate()
        if not np.abs(Qr - Q).max() < 1e-6:
            problems.append(f"pair {k}: re-integrating the inputs drifts by {np.abs(Qr - Q).max():.2e}")
    if skipped > pairs // 2:
        problems.append(f"{skipped} of {pairs} pairs left the domain")
    return problems


def _random_planar(chain, rng, spread):
    """A random state of a planar chained vehicle: position, yaw, then within +-spread the steering
    angle and every hitch angle."""
    import numpy as np
    q = np.empty(chain.n)
    q[:2] = rng.normal(0, 3, 2)
    yc = chain.yaw_column
    q[2:yc] = rng.uniform(-spread, spread, yc - 2)           # trailers-steer: the steering angle
    q[yc] = rng.uniform(-np.pi, np.pi)
    rest = chain.n - yc - 1
    if getattr(chain, "N", None):                              # trailers: yaws from hitch angles
        q[yc + 1:] = q[yc] - np.cumsum(rng.uniform(-spread, spread, rest))
    else:                                                      # car-steer: the steering angle
        q[yc + 1:] = rng.uniform(-spread, spread, rest)
    return q
